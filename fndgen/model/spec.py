"""Load and validate a robot (URDF) and its tasks (YAML) into a `RobotSpec`.

Every problem raises `FndgenError` with a one-line message naming the file (and line).
Task semantics follow Section II-B of the paper: r tasks, dimensions m_i adding up to n.
"""

from __future__ import annotations

import hashlib
import keyword
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fndgen.model import yaml_lines
from fndgen.errors import FndgenError
from fndgen.model.yaml_lines import Map

AXES = ("x", "y", "z")
EULER = ("euler_xyz", "euler_zyx")
ORIENTATION_COORDINATES = (*EULER, "x", "y", "z")
TASK_TYPES = ("position", "orientation", "relative_position", "relative_orientation", "com", "joint")
FRAME_TASKS = ("position", "orientation", "relative_position", "relative_orientation")
ORIENTATION_TASKS = ("orientation", "relative_orientation")
EXPRESSED_IN = ("relative_to", "world")
_TASK_KEYS = {
    "position": {"frame", "axes"},
    "orientation": {"frame", "coordinates"},
    "relative_position": {"frame", "relative_to", "expressed_in", "axes"},
    "relative_orientation": {"frame", "relative_to", "coordinates"},
    "com": {"axes"},
    "joint": {"joints"},
}
_C_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Task:
    """One task x_i = f_i(q) of dimension m_i with its default gains K_ii, D_ii (26)-(27)."""

    name: str
    kind: str
    dim: int
    K: np.ndarray
    D: np.ndarray
    frame: str | None = None
    relative_to: str | None = None
    expressed_in: str | None = None
    axes: tuple[str, ...] = ()
    coordinates: str | None = None
    joints: tuple[str, ...] = ()
    description: str = ""
    line: int = 0
    joint_units: tuple[str, ...] = ()
    joint_angular: tuple[bool, ...] = ()
    damping_ratio: float | None = None  # D_ii from ζ and the law's desired inertia (laws/damping.py); D unused

    def units(self) -> list[str]:
        if self.kind in ORIENTATION_TASKS:
            return ["rad"] * self.dim
        if self.kind == "joint":
            return list(self.joint_units)
        return ["m"] * self.dim

    def angular(self) -> list[bool]:
        """Per coordinate: an angle on the circle (Euler/axis angles, continuous joints), whose
        error is compared modulo 2π."""
        if self.kind in ORIENTATION_TASKS:
            return [True] * self.dim
        if self.kind == "joint":
            return list(self.joint_angular)
        return [False] * self.dim

    def euler_pitch(self) -> int | None:
        """Index within the task of the Euler pitch (the Euler-rate map is singular at ±π/2)."""
        return 1 if self.kind in ORIENTATION_TASKS and self.coordinates in EULER else None


@dataclass
class RobotSpec:
    """Everything downstream stages need: the (reduced) model facts and the task list."""

    name: str
    urdf_path: Path
    tasks_path: Path
    gravity: np.ndarray
    locked_joints: dict[str, float]
    joint_names: list[str]
    joint_types: list[str]
    lower: np.ndarray
    upper: np.ndarray
    effort: np.ndarray
    velocity: np.ndarray
    q0: np.ndarray
    tasks: list[Task]
    frames: list[str] = field(default_factory=list)

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def continuous(self) -> list[bool]:
        """Per joint: a continuous joint (Pinocchio configuration (cos q, sin q), no limits)."""
        return [t == "continuous" for t in self.joint_types]

    def angular_coordinates(self) -> list[int]:
        """Indices of x whose errors are compared on the circle (TaskSpaceDynamics.errors)."""
        return [i for t, s in zip(self.tasks, self.task_slices())
                for i, a in zip(range(s.start, s.stop), t.angular()) if a]

    def euler_pitches(self) -> list[tuple[str, int]]:
        """(task name, index in x) of every Euler pitch coordinate."""
        return [(t.name, s.start + t.euler_pitch()) for t, s in zip(self.tasks, self.task_slices())
                if t.euler_pitch() is not None]

    def task_slices(self) -> list[slice]:
        out, start = [], 0
        for t in self.tasks:
            out.append(slice(start, start + t.dim))
            start += t.dim
        return out

    def default_gains(self) -> tuple[np.ndarray, np.ndarray]:
        """Block-diagonal K and D of (26)-(27) from the YAML."""
        n = self.dof
        K, D = np.zeros((n, n)), np.zeros((n, n))
        for t, s in zip(self.tasks, self.task_slices()):
            K[s, s], D[s, s] = t.K, t.D
        return K, D

    def input_hashes(self) -> dict[str, str]:
        return {
            self.urdf_path.name: hashlib.sha256(self.urdf_path.read_bytes()).hexdigest(),
            self.tasks_path.name: hashlib.sha256(self.tasks_path.read_bytes()).hexdigest(),
        }


def _read_yaml(path: Path) -> Map:
    data = yaml_lines.read(path, "tasks file")
    if not isinstance(data, Map):
        raise FndgenError(f"{path}: expected a mapping with a 'tasks' list at the top level")
    return data


class _Where:
    """Formats `file:line:` prefixes for errors about one mapping."""

    def __init__(self, path: Path, node: Map):
        self.path, self.node = path, node

    def __call__(self, key: str | None = None) -> str:
        line = self.node.key_lines.get(key, self.node.line) if key else self.node.line
        return f"{self.path}:{line}"

    def fail(self, key: str | None, message: str):
        raise FndgenError(f"{self(key)}: {message}")


# ----------------------------------------------------------------------------- URDF
def _load_urdf(path: Path):
    import pinocchio as pin

    if not path.is_file():
        raise FndgenError(f"{path}: URDF file not found")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise FndgenError(f"{path}:{e.position[0]}: malformed URDF XML: {e.msg if hasattr(e, 'msg') else e}") from None
    if root.tag != "robot":
        raise FndgenError(f"{path}: not a URDF: the root element is <{root.tag}>, expected <robot>")
    try:
        return pin.buildModelFromUrdf(str(path)), root
    except Exception as e:  # pinocchio raises plain RuntimeError/ValueError with its own text
        raise FndgenError(f"{path}: Pinocchio cannot load this URDF: {str(e).strip().splitlines()[0]}") from None


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _numbers(raw) -> bool:
    """A number or nested lists of numbers (YAML booleans and strings are not numbers)."""
    return _is_number(raw) or (isinstance(raw, list) and bool(raw) and all(_numbers(v) for v in raw))


def gain_block(a: np.ndarray, dim: int) -> np.ndarray | None:
    """The dim x dim block of a gain given as a scalar (times I), dim diagonal values or a dim x dim matrix
    ((26)-(27)); None for any other shape."""
    if a.ndim == 0:
        return float(a) * np.eye(dim)
    if a.shape == (dim,):
        return np.diag(a)
    if a.shape == (dim, dim):
        return a
    return None


def _gain(where: _Where, task: Map, key: str, dim: int) -> np.ndarray:
    if key not in task:
        where.fail(None, f"task '{task.get('name')}' has no {key} (a scalar, {dim} diagonal values or a {dim}x{dim} matrix)")
    raw = task[key]
    try:
        a = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or not _numbers(raw):
        where.fail(key, f"{key} of task '{task.get('name')}' must be numbers, got {raw!r}")
    if not np.all(np.isfinite(a)):
        where.fail(key, f"{key} of task '{task.get('name')}' must be finite, got {raw!r}")
    m = gain_block(a, dim)
    if m is None:
        where.fail(key, f"{key} of task '{task.get('name')}' has shape {a.shape}; expected a scalar, {dim} values or {dim}x{dim}")
    if not np.allclose(m, m.T, rtol=0, atol=1e-12 * max(1.0, np.abs(m).max())):
        where.fail(key, f"{key} of task '{task.get('name')}' is not symmetric positive definite (not symmetric)")
    eig = np.linalg.eigvalsh(m)
    if eig.min() <= 0:
        where.fail(key, f"{key} of task '{task.get('name')}' is not symmetric positive definite "
                        f"(smallest eigenvalue {eig.min():.3g})")
    return m


def _damping_ratio(where: _Where, task: Map, dim: int) -> float | None:
    """ζ of `damping_ratio: ζ` (instead of D): finite, positive, for tasks of dimension ≤ 3."""
    if "damping_ratio" not in task:
        return None
    name, z = task.get("name"), task["damping_ratio"]
    if "D" in task:
        where.fail("damping_ratio", f"task '{name}' gives both D and damping_ratio; give one")
    if isinstance(z, bool) or not isinstance(z, (int, float)) or not np.isfinite(z) or z <= 0:
        where.fail("damping_ratio", f"damping_ratio of task '{name}' must be a positive number, got {z!r}")
    if dim > 3:
        where.fail("damping_ratio", f"task '{name}' has dimension {dim}; damping_ratio needs a task of dimension "
                                    "1 to 3 (closed-form matrix square roots)")
    return float(z)


def _vector(where: _Where, node: Map, key: str, length: int) -> np.ndarray:
    try:
        a = np.asarray(node[key], dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or not _numbers(node[key]):
        where.fail(key, f"'{key}' must be a list of {length} numbers, got {node[key]!r}")
    if a.shape != (length,) or not np.all(np.isfinite(a)):
        where.fail(key, f"'{key}' must be a list of {length} finite numbers, got {node[key]!r}")
    return a


def _joint_type(jm) -> str | None:
    """fndgen's name of a Pinocchio joint model, None when it is not a 1-dof joint."""
    if jm.nv != 1:
        return None
    if jm.nq == 2:
        return "continuous"
    if jm.nq == 1:
        return "prismatic" if jm.shortname().startswith("JointModelP") else "revolute"
    return None


def _configuration(model, values: dict[str, float]):
    """Pinocchio configuration: neutral, with each named joint at its angle or position."""
    import pinocchio as pin

    q = pin.neutral(model)
    for j, v in values.items():
        jm = model.joints[model.getJointId(j)]
        q[jm.idx_q:jm.idx_q + jm.nq] = [v] if jm.nq == 1 else [np.cos(v), np.sin(v)]
    return q


def _axes(w: _Where, raw: Map, tname: str) -> tuple[str, ...]:
    axes = raw.get("axes", list(AXES))
    if (not isinstance(axes, list) or not axes or any(not isinstance(a, str) or a not in AXES for a in axes)
            or len(set(axes)) != len(axes)):
        w.fail("axes", f"task '{tname}': axes must be distinct entries of x, y, z, got {axes!r}")
    return tuple(axes)


def _frame(w: _Where, raw: Map, key: str, tname: str, model) -> str:
    frame = raw.get(key)
    if not isinstance(frame, str) or not model.existFrame(frame):
        known_frames = sorted({f.name for f in model.frames if f.name != "universe"})
        what = "frame" if key == "frame" else f"{key} frame"
        w.fail(key, f"task '{tname}': unknown {what} {frame!r} (frames: {', '.join(known_frames)})")
    return frame


def load(urdf_path: str | Path, tasks_path: str | Path) -> RobotSpec:
    """Parse and validate both inputs; the result is consistent (dimensions add up to n)."""
    import pinocchio as pin

    urdf_path, tasks_path = Path(urdf_path), Path(tasks_path)
    full, root = _load_urdf(urdf_path)
    doc = _read_yaml(tasks_path)
    top = _Where(tasks_path, doc)
    known = {"name", "gravity", "locked_joints", "q0", "tasks", "description"}
    for key in doc:
        if key not in known:
            top.fail(key, f"unknown key '{key}' (known: {', '.join(sorted(known))})")

    name = doc.get("name", root.get("name", urdf_path.stem))
    if not isinstance(name, str):
        top.fail("name", f"name must be a string (a C identifier), got {name!r}")
    if not _C_NAME.match(name) or keyword.iskeyword(name):
        top.fail("name", f"name {name!r} is not a valid C identifier")
    gravity = _vector(top, doc, "gravity", 3) if "gravity" in doc else np.array([0.0, 0.0, -9.81])

    locked = doc.get("locked_joints") or {}
    if locked and not isinstance(locked, Map):
        top.fail("locked_joints", "'locked_joints' must map joint names to values")
    at = _Where(tasks_path, locked)
    full_names = list(full.names)[1:]
    for j, v in locked.items():
        if j not in full_names:
            at.fail(j, f"unknown joint {j!r} in locked_joints (joints: {', '.join(full_names)})")
        if not _is_number(v) or not np.isfinite(v):
            at.fail(j, f"locked joint '{j}' needs a finite numeric value, got {v!r}")
        jm = full.joints[full.getJointId(j)]
        kind = _joint_type(jm)
        if kind is None:
            at.fail(j, f"only 1-dof joints can be locked: '{j}' ({jm.shortname()})")
        lo, hi = full.lowerPositionLimit[jm.idx_q], full.upperPositionLimit[jm.idx_q]
        if kind != "continuous" and not lo - 1e-12 <= v <= hi + 1e-12:
            at.fail(j, f"locked joint '{j}' = {v} is outside its limits [{lo:g}, {hi:g}]")
    model = full
    if locked:
        q_ref = _configuration(full, {j: float(v) for j, v in locked.items()})
        model = pin.buildReducedModel(full, [full.getJointId(j) for j in locked], q_ref)

    joint_names = list(model.names)[1:]
    joint_types = []
    for jid in range(1, model.njoints):
        jm = model.joints[jid]
        kind = _joint_type(jm)
        if kind is None:
            raise FndgenError(f"{urdf_path}: joint '{model.names[jid]}' ({jm.shortname()}) has nq={jm.nq}, nv={jm.nv}; "
                              "fndgen supports 1-dof revolute, prismatic and continuous joints (no floating/planar)")
        joint_types.append(kind)
    n = model.nv
    if n == 0:
        raise FndgenError(f"{urdf_path}: the robot has no movable joints")

    raw_tasks = doc.get("tasks")
    if not isinstance(raw_tasks, list) or not raw_tasks:
        top.fail("tasks", "'tasks' must be a non-empty list")
    tasks, seen, frames = [], {}, []
    joint_units = {j: ("m" if t == "prismatic" else "rad") for j, t in zip(joint_names, joint_types)}
    joint_angular = {j: t == "continuous" for j, t in zip(joint_names, joint_types)}
    for raw in raw_tasks:
        if not isinstance(raw, Map):
            top.fail("tasks", "each task must be a mapping with name, type and gains")
        w = _Where(tasks_path, raw)
        tname = raw.get("name")
        if "name" not in raw:
            w.fail(None, "task without a 'name'")
        if not isinstance(tname, str) or not tname:
            w.fail("name", f"a task name must be a non-empty string, got {tname!r}")
        if tname in seen:
            w.fail("name", f"duplicate task name '{tname}' (first at line {seen[tname]})")
        seen[tname] = w("name").rsplit(":", 1)[1]
        kind = raw.get("type")
        if kind not in TASK_TYPES:
            w.fail("type", f"task '{tname}': unknown type {kind!r} (known: {', '.join(TASK_TYPES)})")
        keys_ok = {"name", "type", "K", "D", "damping_ratio", "description"} | _TASK_KEYS[kind]
        for key in raw:
            if key not in keys_ok:
                w.fail(key, f"task '{tname}': unknown key '{key}' for a {kind} task "
                            f"(known: {', '.join(sorted(keys_ok))})")
        fields: dict = {}
        if kind in FRAME_TASKS:
            fields["frame"] = _frame(w, raw, "frame", tname, model)
        if kind.startswith("relative_"):
            if "relative_to" not in raw:
                w.fail(None, f"task '{tname}': a {kind} task needs 'relative_to' (the frame B it is measured from)")
            fields["relative_to"] = _frame(w, raw, "relative_to", tname, model)
            if fields["relative_to"] == fields["frame"]:
                w.fail("relative_to", f"task '{tname}': relative_to is the task's own frame "
                                      f"'{fields['frame']}'; a frame relative to itself is constant")
        for key in ("frame", "relative_to"):
            if key in fields and fields[key] not in frames:
                frames.append(fields[key])
        if kind == "relative_position":
            where = raw.get("expressed_in", "relative_to")
            if where not in EXPRESSED_IN:
                w.fail("expressed_in", f"task '{tname}': expressed_in must be one of "
                                       f"{', '.join(EXPRESSED_IN)}, got {where!r}")
            fields["expressed_in"] = where
        if kind in ("position", "relative_position", "com"):
            fields["axes"] = _axes(w, raw, tname)
            dim = len(fields["axes"])
        elif kind in ORIENTATION_TASKS:
            coords = raw.get("coordinates", "euler_xyz")
            if not isinstance(coords, str) or coords not in ORIENTATION_COORDINATES:
                w.fail("coordinates", f"task '{tname}': coordinates must be one of "
                                      f"{', '.join(ORIENTATION_COORDINATES)}, got {coords!r}")
            fields["coordinates"], dim = coords, (3 if coords in EULER else 1)
        else:
            joints = raw.get("joints")
            if isinstance(joints, str):
                joints = [joints]
            if (not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints)
                    or len(set(joints)) != len(joints)):
                w.fail("joints", f"task '{tname}': 'joints' must be a list of distinct joint names, got {joints!r}")
            for j in joints:
                if j in locked:
                    w.fail("joints", f"task '{tname}': joint '{j}' is locked")
                if j not in joint_names:
                    w.fail("joints", f"task '{tname}': unknown joint {j!r} (joints: {', '.join(joint_names)})")
            fields["joints"], dim = tuple(joints), len(joints)
            fields["joint_units"] = tuple(joint_units[j] for j in joints)
            fields["joint_angular"] = tuple(joint_angular[j] for j in joints)
        zeta = _damping_ratio(w, raw, dim)
        K = _gain(w, raw, "K", dim)
        D = np.zeros((dim, dim)) if zeta is not None else _gain(w, raw, "D", dim)
        tasks.append(Task(name=tname, kind=kind, dim=dim, K=K, D=D, description=str(raw.get("description", "")),
                          line=raw.line, damping_ratio=zeta, **fields))

    total = sum(t.dim for t in tasks)
    if total != n:
        top.fail("tasks", f"task dimensions add up to {total} but the robot has {n} DOF "
                          f"({' + '.join(f'{t.name}:{t.dim}' for t in tasks)}); they must be equal (Section II-B)")

    first_q = [model.joints[jid].idx_q for jid in range(1, model.njoints)]
    neutral = np.asarray(pin.neutral(model), float)
    cont = [t == "continuous" for t in joint_types]
    q0 = _vector(top, doc, "q0", n) if "q0" in doc else np.where(cont, 0.0, neutral[first_q])
    lower = np.where(cont, -np.inf, np.asarray(model.lowerPositionLimit, float)[first_q])
    upper = np.where(cont, np.inf, np.asarray(model.upperPositionLimit, float)[first_q])
    for i, (lo, hi, v) in enumerate(zip(lower, upper, q0)):
        if not lo - 1e-12 <= v <= hi + 1e-12:
            top.fail("q0", f"q0[{i}] = {v} for joint '{joint_names[i]}' is outside its limits [{lo}, {hi}]")

    return RobotSpec(
        name=name, urdf_path=urdf_path, tasks_path=tasks_path, gravity=gravity,
        locked_joints={k: float(v) for k, v in locked.items()}, joint_names=joint_names, joint_types=joint_types,
        lower=lower, upper=upper, effort=np.asarray(model.effortLimit, float),
        velocity=np.asarray(model.velocityLimit, float), q0=q0, tasks=tasks, frames=frames,
    )
