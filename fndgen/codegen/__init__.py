"""Emitted C: CasADi kernels of the entry points, the templates rendered around them (controller, observer,
QP, batch closed loop), and the typed manifest."""
