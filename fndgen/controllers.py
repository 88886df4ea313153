"""The one list of controllers: name -> label, law, scaling matrix, external-force feedback, kind.

Everything that names controllers (runtime, simulation, report, analysis, CLI) reads this registry.

kinds:
  * "law"      a closed-form law of Table I (or a variant of one), one C entry point;
  * "limited"  torque-limited (docs/qp.md): a QP with metric `metric`, or the law clipped (metric None).

`ext_feedback` marks variants that feed back the external forces: the law gets F_ext, tau_ext and
alpha = 1 ((25), closed loop (29)); the simulation supplies them from the plant's known disturbance or
from a per-step estimator.
"""

from __future__ import annotations

from dataclasses import dataclass

from fndgen.errors import FndgenError


@dataclass(frozen=True)
class ControllerInfo:
    name: str
    label: str
    law: str                    # the runtime law it calls (a `Controller` method, one C entry point)
    scaling: str                # the feedback scaling matrix it reports (`scaling_<name>`, Table I)
    kind: str = "law"           # "law" | "limited"
    ext_feedback: bool = False  # feeds back F_ext and tau_ext with alpha = 1
    metric: str | None = None   # limited only: QP metric ("fnd": W = Omega_d, "identity": W = I), None: clip


REGISTRY: dict[str, ControllerInfo] = {c.name: c for c in (
    ControllerInfo("fnd", "FND", "fnd", "fnd"),
    ControllerInfo("id1", "Inv. dyn. #1", "id1", "id1"),
    ControllerInfo("id2", "Inv. dyn. #2", "id2", "id2"),
    ControllerInfo("pdplus", "PD+", "pdplus", "pdplus"),
    ControllerInfo("nullspace", "Nullspace", "nullspace", "nullspace"),
    ControllerInfo("fnd_ext", "FND (α = 1)", "fnd", "fnd", ext_feedback=True),
    ControllerInfo("nullspace_ext", "Nullspace (F_ext)", "nullspace", "nullspace", ext_feedback=True),
    ControllerInfo("fnd_qp", "FND-QP (W = Ω_d)", "fnd", "fnd", kind="limited", metric="fnd"),
    ControllerInfo("identity_qp", "QP (W = I)", "id1", "id1", kind="limited", metric="identity"),
    ControllerInfo("fnd_clipped", "FND clipped", "fnd", "fnd", kind="limited"),
)}

#: The five laws of Table I, in the paper's order (default of `--controller all`, Sim #3, the report).
TABLE_I = ("fnd", "id1", "id2", "pdplus", "nullspace")

LABELS = {name: c.label for name, c in REGISTRY.items()}


def names(kind: str | None = None) -> tuple[str, ...]:
    """Registered names (of one kind, if given), in registry order."""
    return tuple(n for n, c in REGISTRY.items() if kind is None or c.kind == kind)


def get(name: str, where: str = "") -> ControllerInfo:
    """The entry of `name`; FndgenError naming the known ones otherwise."""
    if name not in REGISTRY:
        raise FndgenError(f"{where + ': ' if where else ''}unknown controller {name!r} (known: {', '.join(REGISTRY)})")
    return REGISTRY[name]


def label(name: str) -> str:
    return LABELS.get(name, name)
