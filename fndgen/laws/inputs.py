"""Runtime inputs shared by every control law: references, external forces, α and the gains."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca


@dataclass
class LawInputs:
    x_d: ca.SX      # (8) desired task coordinates
    dx_d: ca.SX
    ddx_d: ca.SX
    F_ext: ca.SX    # (12) external task-space forces
    tau_ext: ca.SX  # (1) external joint torques
    alpha: ca.SX    # α ∈ {0, 1} of (25)
    K: ca.SX        # (26); only the diagonal blocks are read
    D: ca.SX        # (27); only the diagonal blocks are read

    @classmethod
    def symbols(cls, n: int) -> "LawInputs":
        s = ca.SX.sym
        return cls(s("x_d", n), s("dx_d", n), s("ddx_d", n), s("F_ext", n), s("tau_ext", n),
                   s("alpha"), s("K", n, n), s("D", n, n))
