"""Task coordinates x = f(q) (2), Jacobian J = df/dq (3) and the drift term dJ/dt dq (4).

f is built from the symbolic frame placements (world, or relative R_Bᵀ(p_A − p_B), R_Bᵀ R_A) and the
centre of mass; J and dJ/dt come from CasADi AD:
J = jacobian(f, q), dJ/dt = sum_k dJ/dq_k dq_k (a directional derivative), so J̇q̇ = (dJ/dt) q̇.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from .dynamics import SymbolicDynamics
from .spec import AXES, ORIENTATION_TASKS, RobotSpec, Task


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


def euler_zyx(R: ca.SX) -> ca.SX:
    """(a, b, c) with R = Rx(a) Ry(b) Rz(c): rotations about world z, y, x (moving x, y, z); singular at b = ±π/2."""
    a = ca.atan2(-R[1, 2], R[2, 2])
    b = ca.atan2(R[0, 2], ca.sqrt(R[0, 0] ** 2 + R[0, 1] ** 2))
    c = ca.atan2(-R[0, 1], R[0, 0])
    return ca.vertcat(a, b, c)


EULER = {"euler_xyz": euler_xyz, "euler_zyx": euler_zyx}


def axis_angle(R: ca.SX, axis: str) -> ca.SX:
    """Rotation angle about one world axis, for frames that rotate about that axis only."""
    return {
        "x": ca.atan2(R[2, 1], R[1, 1]),
        "y": ca.atan2(R[0, 2], R[0, 0]),
        "z": ca.atan2(R[1, 0], R[0, 0]),
    }[axis]


def _position(task: Task, dyn: SymbolicDynamics) -> ca.SX:
    """World position of the frame, its position relative to relative_to (in B's or world axes), or the CoM."""
    if task.kind == "com":
        return dyn.com
    p = dyn.frame_position[task.frame]
    if task.kind == "relative_position":
        p = p - dyn.frame_position[task.relative_to]
        if task.expressed_in == "relative_to":
            p = ca.mtimes(dyn.frame_rotation[task.relative_to].T, p)
    return p


def _rotation(task: Task, dyn: SymbolicDynamics) -> ca.SX:
    """R_A, or R_Bᵀ R_A for a relative orientation."""
    R = dyn.frame_rotation[task.frame]
    if task.kind == "relative_orientation":
        R = ca.mtimes(dyn.frame_rotation[task.relative_to].T, R)
    return R


def task_coordinates(task: Task, spec: RobotSpec, dyn: SymbolicDynamics) -> ca.SX:
    """x_i = f_i(q) (2) for one task."""
    if task.kind in ORIENTATION_TASKS:
        R = _rotation(task, dyn)
        return EULER[task.coordinates](R) if task.coordinates in EULER else axis_angle(R, task.coordinates)
    if task.kind == "joint":
        return ca.vertcat(*[dyn.q[spec.joint_names.index(j)] for j in task.joints])
    p = _position(task, dyn)
    return ca.vertcat(*[p[AXES.index(a)] for a in task.axes])


def build(spec: RobotSpec, dyn: SymbolicDynamics) -> SymbolicTasks:
    q, dq = dyn.q, dyn.dq
    x = ca.vertcat(*[task_coordinates(t, spec, dyn) for t in spec.tasks])
    J = ca.jacobian(x, q)
    n = spec.dof
    Jdot = ca.reshape(ca.jtimes(ca.vec(J), q, dq), n, n)
    return SymbolicTasks(x=x, J=J, Jdot=Jdot, Jdot_dq=ca.mtimes(Jdot, dq))
