"""A generated entry point: named symbolic inputs and outputs of one C function."""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca


@dataclass
class Port:
    name: str
    expr: ca.SX
    doc: str = ""


@dataclass
class EntryPoint:
    """One generated C function `<robot>_<name>(inputs..., outputs...)`."""

    name: str
    inputs: list[Port]
    outputs: list[Port]
    doc: str
    batch: bool = False  # also emit `<robot>_<name>_batch`: q strided over items, other inputs shared
    guard: Port | None = None  # control laws: singularity measure checked by the C wrapper (status codes)

    def kernel_name(self, spec) -> str:
        return f"{spec.name}_{self.name}_kernel"
