"""Task coordinates x = f(q) (2), Jacobian J = df/dq (3) and the drift term dJ/dt dq (4).

f is built from the symbolic frame placements; J and dJ/dt come from CasADi AD:
J = jacobian(f, q), dJ/dt = sum_k dJ/dq_k dq_k (a directional derivative), so J̇q̇ = (dJ/dt) q̇.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .dynamics import SymbolicDynamics
from .spec import AXES, RobotSpec, Task


@dataclass
class SymbolicTasks:
    x: ca.SX        # (7) stacked task coordinates f(q)
    J: ca.SX        # (10) augmented Jacobian, n x n
    Jdot: ca.SX     # dJ/dt (q, dq), n x n
    Jdot_dq: ca.SX  # dJ/dt dq of (4)


def euler_xyz(R: ca.SX) -> ca.SX:
    """Roll, pitch, yaw (a, b, c) with R = Rz(c) Ry(b) Rx(a): rotations about world x, y, z."""
    roll = ca.atan2(R[2, 1], R[2, 2])
    pitch = ca.atan2(-R[2, 0], ca.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2))
    yaw = ca.atan2(R[1, 0], R[0, 0])
    return ca.vertcat(roll, pitch, yaw)


def axis_angle(R: ca.SX, axis: str) -> ca.SX:
    """Rotation angle about one world axis, for frames that rotate about that axis only."""
    return {
        "x": ca.atan2(R[2, 1], R[1, 1]),
        "y": ca.atan2(R[0, 2], R[0, 0]),
        "z": ca.atan2(R[1, 0], R[0, 0]),
    }[axis]


def task_coordinates(task: Task, spec: RobotSpec, dyn: SymbolicDynamics) -> ca.SX:
    """x_i = f_i(q) (2) for one task."""
    if task.kind == "position":
        p = dyn.frame_position[task.frame]
        return ca.vertcat(*[p[AXES.index(a)] for a in task.axes])
    if task.kind == "orientation":
        R = dyn.frame_rotation[task.frame]
        return euler_xyz(R) if task.coordinates == "euler_xyz" else axis_angle(R, task.coordinates)
    return ca.vertcat(*[dyn.q[spec.joint_names.index(j)] for j in task.joints])


def build(spec: RobotSpec, dyn: SymbolicDynamics) -> SymbolicTasks:
    q, dq = dyn.q, dyn.dq
    x = ca.vertcat(*[task_coordinates(t, spec, dyn) for t in spec.tasks])
    J = ca.jacobian(x, q)
    n = spec.dof
    Jdot = ca.reshape(ca.jtimes(ca.vec(J), q, dq), n, n)
    return SymbolicTasks(x=x, J=J, Jdot=Jdot, Jdot_dq=ca.mtimes(Jdot, dq))
