"""Symbolic rigid-body dynamics (1) from Pinocchio's own algorithms on casadi::SX.

The C++ bridge (`fndgen/bridge`, compiled once by `bridge_build`) evaluates Pinocchio's
`forwardKinematics`/`updateFramePlacements`, `crba`, `computeCoriolisMatrix`,
`computeGeneralizedGravity` and `aba` on SX and saves them as casadi Functions.
This module runs it and exposes the results as SX expressions in q and dq.
"""

from __future__ import annotations

import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from . import bridge_build
from .errors import FndgenError
from .spec import RobotSpec


@dataclass
class SymbolicDynamics:
    """M(q), C(q, dq), g(q) of (1), frame placements, and forward dynamics."""

    q: ca.SX
    dq: ca.SX
    M: ca.SX
    C: ca.SX
    g: ca.SX
    frame_position: dict[str, ca.SX]
    frame_rotation: dict[str, ca.SX]
    forward_dynamics: ca.Function  # (q, dq, tau) -> ddq, Pinocchio's aba


def _run_bridge(spec: RobotSpec, outdir: Path) -> None:
    args = [str(bridge_build.bridge_executable()), str(spec.urdf_path.resolve()), str(outdir)]
    args += [repr(float(v)) for v in spec.gravity]
    args += [str(len(spec.locked_joints))]
    for name, value in spec.locked_joints.items():
        args += [name, repr(float(value))]
    args += [str(len(spec.frames)), *spec.frames]
    proc = subprocess.run(args, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FndgenError(f"{spec.urdf_path}: the Pinocchio bridge failed: {proc.stderr.strip()}")


def build(spec: RobotSpec) -> SymbolicDynamics:
    """Run the bridge for `spec` and return SX expressions of the dynamics."""
    with tempfile.TemporaryDirectory(prefix="fndgen-bridge-") as tmp:
        _run_bridge(spec, Path(tmp))
        load = lambda name: ca.Function.load(str(Path(tmp) / f"{name}.casadi"))  # noqa: E731
        kin, crba, cor, grav, aba = (load(n) for n in ("kinematics", "crba", "coriolis", "gravity", "aba"))
    n = spec.dof
    if crba.size1_out(0) != n:
        raise FndgenError(f"{spec.urdf_path}: the bridge model has {crba.size1_out(0)} DOF, expected {n}")
    q, dq = ca.SX.sym("q", n), ca.SX.sym("dq", n)
    placements = kin.call([q]) if spec.frames else []
    return SymbolicDynamics(
        q=q, dq=dq, M=crba(q), C=cor(q, dq), g=grav(q),
        frame_position={f: placements[2 * k] for k, f in enumerate(spec.frames)},
        frame_rotation={f: placements[2 * k + 1] for k, f in enumerate(spec.frames)},
        forward_dynamics=aba,
    )
