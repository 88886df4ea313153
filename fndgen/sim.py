"""Closed-loop simulation of the generated controllers (paper Sec. V, Sims #1 and #2).

The controller (compiled C through `fndgen.runtime.Controller`) is sampled every `control_period`
(default 1 ms) and its torque held constant (zero-order hold).  The plant is integrated along an
independent path: numeric Pinocchio forward dynamics (`pin.aba`) on the model loaded from the
URDF named in the scenario, fixed-step RK4 with `substeps` steps per control period (default 4,
i.e. 0.25 ms).  Nothing of the plant goes through casadi or the generated code.

Per control step k (t_k = k * control_period, k = 0..N) the run records the state, the torque
commanded at that state (held over [t_k, t_k+1)), task coordinates x, references x_d, the errors
x~ = x - x_d and x~dot = J dq - dx_d, the per-task storage V_i of (30) and max |S_jk| of the
controller's feedback scaling matrix S (Table I; for id2 with Omega_d frozen at q(0)).

A run that diverges (non-finite state or torque, |dq| > 1e3, |x~| > 1e3, or a controller error)
stops early with `diverged = True` and `t_diverged`; it is not an exception.

Torque-limited controllers (issue 4, docs/qp.md), selectable like the five laws of Table I:

  * `fnd_qp`      the FND-QP, metric W = Omega_d (`<robot>_fnd_qp`),
  * `identity_qp` the identity-metric QP, W = I (`<robot>_identity_qp`),
  * `fnd_clipped` the FND law (25) with tau clipped to [tau_min, tau_max].

The QPs run on the build's embedded C solver (`ctrl.embedded_qp()`, a build made with `--qp`) or,
if the build has none, on Python OSQP (`ctrl.fnd_qp`). The bounds are the scenario's
`torque_limits` (default: +-effort of the URDF). For these runs the result also holds tau_min,
tau_max, the solver status per step (`qp_status`, 0 = solved; -1 for fnd_clipped) and `solver`.
Their S_max is that of the unconstrained law (FND for fnd_qp / fnd_clipped, ID #1 for identity_qp):
the feedback scaling of the commanded law while no bound is active.
"""

from __future__ import annotations

import csv
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from .errors import FndgenError

#: Divergence thresholds on |dq| (rad/s | m/s) and on |x~| (rad | m).
DQ_LIMIT = 1e3
ERROR_LIMIT = 1e3

HOLDS = ("zoh", "continuous")

#: Table III row labels.
LABELS = {"fnd": "FND", "id1": "Inv. dyn. #1", "id2": "Inv. dyn. #2", "pdplus": "PD+", "nullspace": "Nullspace",
          "fnd_qp": "FND-QP (W = Ω_d)", "identity_qp": "QP (W = I)", "fnd_clipped": "FND clipped"}

#: Torque-limited controllers (docs/qp.md): name -> (QP metric or None for clipping, law of its S_max).
QP_CONTROLLERS = {"fnd_qp": ("fnd", "fnd"), "identity_qp": ("identity", "id1"), "fnd_clipped": (None, "fnd")}


def controller_names() -> tuple[str, ...]:
    """Every controller `simulate` accepts: the five laws of Table I and the torque-limited three."""
    from .runtime import Controller

    return tuple(Controller.CONTROLLERS) + tuple(QP_CONTROLLERS)

_DEG = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*deg\s*$")


# ============================================================================ scenario
@dataclass
class Term:
    """One reference term a (1 - cos(omega t + phase)) on task coordinate `index` (0..n-1)."""

    index: int
    a: float
    omega: float
    phase: float = 0.0


@dataclass
class Scenario:
    """A simulation set-up; see docs/scenarios.md for the YAML format."""

    name: str
    duration: float
    control_period: float = 1e-3
    substeps: int = 4
    urdf: Path | None = None
    tasks: Path | None = None
    q_init: np.ndarray | str | None = None       # None / "q_d0": q_d(0); else an n-vector
    q_offset: np.ndarray | None = None
    dq_init: np.ndarray | None = None
    q_d0: np.ndarray | str | None = None         # None / "q0": the build's q0
    offset: np.ndarray | None = None             # constant x_d - x(q_d0)
    terms: list[Term] = field(default_factory=list)
    gains: dict | None = None                    # {task: {"K": .., "D": ..}}; None: the build's defaults
    controllers: tuple[str, ...] | None = None
    wrap_angles: bool = True                     # record x_d shifted so that x - x_d is wrapped
    hold: str = "zoh"                            # "zoh" or "continuous", see simulate()
    tau_min: np.ndarray | None = None            # torque_limits (QP / clipped controllers); None: -effort
    tau_max: np.ndarray | None = None            # None: +effort of the URDF
    description: str = ""
    path: Path | None = None

    # ----------------------------------------------------------------- YAML
    @classmethod
    def load(cls, path) -> "Scenario":
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as e:
            raise FndgenError(f"{path}: cannot read scenario ({e.strerror})") from None
        try:
            doc = yaml.safe_load(text)
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            where = f":{mark.line + 1}" if mark is not None else ""
            problem = getattr(e, "problem", None) or str(e).splitlines()[0]
            raise FndgenError(f"{path}{where}: malformed YAML ({problem})") from None
        return cls.from_dict(doc, path)

    @classmethod
    def from_dict(cls, doc, path=None) -> "Scenario":
        where = str(path) if path is not None else "scenario"
        if not isinstance(doc, dict):
            raise FndgenError(f"{where}: a scenario must be a YAML mapping")
        known = {"name", "description", "robot", "duration", "control_period", "substeps", "initial",
                 "reference", "gains", "controllers", "wrap_angles", "hold", "torque_limits"}
        unknown = sorted(set(doc) - known)
        if unknown:
            raise FndgenError(f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(known))})")
        base = Path(path).parent if path is not None else Path(".")

        def num(v, what):
            if isinstance(v, str):
                m = _DEG.match(v)
                if m:
                    return math.radians(float(m.group(1)))
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise FndgenError(f"{where}: {what} must be a number (or '<number> deg'), got {v!r}")
            return float(v)

        def vec(v, what):
            if v is None:
                return None
            if not isinstance(v, list):
                raise FndgenError(f"{where}: {what} must be a list of numbers, got {v!r}")
            return np.array([num(e, f"{what}[{i}]") for i, e in enumerate(v)])

        robot = doc.get("robot") or {}
        if not isinstance(robot, dict):
            raise FndgenError(f"{where}: 'robot' must be a mapping with keys urdf, tasks")
        urdf = base / robot["urdf"] if robot.get("urdf") else None
        tasks = base / robot["tasks"] if robot.get("tasks") else None
        if "duration" not in doc:
            raise FndgenError(f"{where}: missing 'duration' (seconds)")
        duration = num(doc["duration"], "duration")
        dt = num(doc.get("control_period", 1e-3), "control_period")
        sub = doc.get("substeps", 4)
        if isinstance(sub, bool) or not isinstance(sub, int) or sub < 1:
            raise FndgenError(f"{where}: substeps must be a positive integer, got {sub!r}")
        if duration <= 0 or dt <= 0:
            raise FndgenError(f"{where}: duration and control_period must be positive")

        init = doc.get("initial") or {}
        if not isinstance(init, dict):
            raise FndgenError(f"{where}: 'initial' must be a mapping (q, q_offset, dq)")
        if set(init) - {"q", "q_offset", "dq"}:
            raise FndgenError(f"{where}: unknown initial key(s) {', '.join(sorted(set(init) - {'q', 'q_offset', 'dq'}))}")
        q_init = init.get("q")
        q_init = q_init if q_init in (None, "q_d0") else vec(q_init, "initial.q")
        ref = doc.get("reference") or {}
        if not isinstance(ref, dict):
            raise FndgenError(f"{where}: 'reference' must be a mapping (q_d0, offset, terms)")
        q_d0 = ref.get("q_d0")
        q_d0 = q_d0 if q_d0 in (None, "q0") else vec(q_d0, "reference.q_d0")

        # offset and terms are keyed by task name, resolved against the build in `resolve`
        offset, sign = ref.get("offset"), 1.0
        if "initial_error" in ref:
            if offset is not None:
                raise FndgenError(f"{where}: give reference.offset or reference.initial_error, not both")
            offset, sign = ref["initial_error"], -1.0     # x~(0) = x(q_d0) - x_d  =>  x_d = x(q_d0) - x~(0)
        if offset is not None and not isinstance(offset, dict):
            raise FndgenError(f"{where}: reference.offset / initial_error must map task names to numbers or lists")
        unknown = sorted(set(ref) - {"q_d0", "offset", "initial_error", "terms"})
        if unknown:
            raise FndgenError(f"{where}: unknown reference key(s) {', '.join(unknown)}")
        terms = ref.get("terms") or []
        if not isinstance(terms, list):
            raise FndgenError(f"{where}: reference.terms must be a list")
        raw_terms = []
        for i, t in enumerate(terms):
            if not isinstance(t, dict) or "task" not in t or "a" not in t or "omega" not in t:
                raise FndgenError(f"{where}: reference.terms[{i}] needs task, a, omega (optional axis, phase)")
            raw_terms.append((str(t["task"]), int(t.get("axis", 0)), num(t["a"], f"terms[{i}].a"),
                              num(t["omega"], f"terms[{i}].omega"), num(t.get("phase", 0.0), f"terms[{i}].phase")))
        raw_offset = None
        if offset is not None:
            raw_offset = {}
            for k, v in offset.items():
                raw_offset[str(k)] = [sign * num(e, f"offset.{k}") for e in v] if isinstance(v, list) else [
                    sign * num(v, f"offset.{k}")]

        gains = doc.get("gains")
        if gains in (None, "default"):
            gains = None
        elif not isinstance(gains, dict):
            raise FndgenError(f"{where}: gains must be 'default' or map task names to {{K, D}}")
        else:
            for k, v in gains.items():
                if not isinstance(v, dict) or set(v) - {"K", "D"} or not v:
                    raise FndgenError(f"{where}: gains.{k} must be a mapping with K and/or D")

        ctrls = doc.get("controllers")
        if ctrls is not None:
            known_ctrls = controller_names()
            ctrls = (ctrls,) if isinstance(ctrls, str) else tuple(ctrls)
            bad = [c for c in ctrls if c not in known_ctrls]
            if bad:
                raise FndgenError(f"{where}: unknown controller(s) {', '.join(map(str, bad))} "
                                  f"(known: {', '.join(known_ctrls)})")

        tau_min = tau_max = None
        lim = doc.get("torque_limits")
        if lim is not None:
            if not isinstance(lim, dict) or not lim or set(lim) - {"min", "max"}:
                raise FndgenError(f"{where}: torque_limits must be a mapping with max (a list of n numbers or "
                                  f"one number) and optionally min (default -max)")
            def bound(v, what):
                if isinstance(v, list):
                    return vec(v, what)
                return np.array([num(v, what)])          # one number: every joint (broadcast in resolve)
            tau_max = bound(lim["max"], "torque_limits.max") if "max" in lim else None
            tau_min = bound(lim["min"], "torque_limits.min") if "min" in lim else None
            if tau_min is None and tau_max is not None:
                tau_min = -tau_max
            if tau_max is None and tau_min is not None:
                raise FndgenError(f"{where}: torque_limits needs max (min defaults to -max)")

        wrap_angles = doc.get("wrap_angles", True)
        if not isinstance(wrap_angles, bool):
            raise FndgenError(f"{where}: wrap_angles must be true or false")
        hold = doc.get("hold", "zoh")
        if hold not in HOLDS:
            raise FndgenError(f"{where}: hold must be one of {', '.join(HOLDS)}, got {hold!r}")
        sc = cls(wrap_angles=wrap_angles, hold=hold, tau_min=tau_min, tau_max=tau_max,
                 name=str(doc.get("name") or (Path(path).stem if path else "scenario")), duration=duration,
                 control_period=dt, substeps=sub, urdf=urdf, tasks=tasks, q_init=q_init,
                 q_offset=vec(init.get("q_offset"), "initial.q_offset"), dq_init=vec(init.get("dq"), "initial.dq"),
                 q_d0=q_d0, gains=gains, controllers=ctrls, description=str(doc.get("description") or ""),
                 path=Path(path) if path is not None else None)
        sc._raw_offset, sc._raw_terms = raw_offset, raw_terms
        return sc

    _raw_offset: dict | None = None
    _raw_terms: list | None = None

    def with_(self, **changes) -> "Scenario":
        """A copy with some fields replaced (e.g. a shorter duration for tests)."""
        import copy
        out = copy.copy(self)
        for k, v in changes.items():
            if not hasattr(out, k):
                raise AttributeError(k)
            setattr(out, k, v)
        return out


@dataclass
class Setup:
    """A scenario resolved against a build: numeric initial state, gains and the reference."""

    q_init: np.ndarray
    dq_init: np.ndarray
    q_d0: np.ndarray
    x_origin: np.ndarray
    offset: np.ndarray
    terms: list[Term]
    K: np.ndarray
    D: np.ndarray
    tau_min: np.ndarray | None = None
    tau_max: np.ndarray | None = None

    def reference(self, t: float):
        """x_d, dx_d, ddx_d at time t, analytic."""
        x, dx, ddx = self.x_origin + self.offset, np.zeros_like(self.offset), np.zeros_like(self.offset)
        for term in self.terms:
            ph = term.omega * t + term.phase
            x[term.index] += term.a * (1.0 - math.cos(ph))
            dx[term.index] += term.a * term.omega * math.sin(ph)
            ddx[term.index] += term.a * term.omega ** 2 * math.cos(ph)
        return x, dx, ddx


def resolve(ctrl, sc: Scenario) -> Setup:
    """Turn the scenario's task-keyed entries into vectors for build `ctrl`."""
    n = ctrl.n
    where = str(sc.path) if sc.path else sc.name
    names = ctrl.task_names
    slices = dict(zip(names, ctrl.task_slices))

    def task(name):
        if name not in slices:
            raise FndgenError(f"{where}: unknown task {name!r} (build tasks: {', '.join(names)})")
        return slices[name]

    def nvec(v, what, default):
        if v is None:
            return default.copy()
        if isinstance(v, str):
            return default.copy()
        v = np.asarray(v, float)
        if v.shape != (n,):
            raise FndgenError(f"{where}: {what} must have {n} entries, got {v.size}")
        return v

    q0 = np.array(ctrl.manifest["q0"], float)
    q_d0 = nvec(sc.q_d0, "reference.q_d0", q0)
    q_init = nvec(sc.q_init, "initial.q", q_d0)
    if sc.q_offset is not None:
        q_init = q_init + nvec(sc.q_offset, "initial.q_offset", q0)
    dq_init = nvec(sc.dq_init, "initial.dq", np.zeros(n))

    offset = np.zeros(n)
    for name, vals in (sc._raw_offset or {}).items():
        s = task(name)
        if len(vals) != s.stop - s.start:
            raise FndgenError(f"{where}: reference.offset.{name} needs {s.stop - s.start} value(s), got {len(vals)}")
        offset[s] = vals
    terms = []
    for name, axis, a, omega, phase in (sc._raw_terms or []):
        s = task(name)
        if not 0 <= axis < s.stop - s.start:
            raise FndgenError(f"{where}: task {name} has no axis {axis}")
        terms.append(Term(s.start + axis, a, omega, phase))
    terms += [t for t in sc.terms]

    K, D = ctrl.K0.copy(), ctrl.D0.copy()
    for name, g in (sc.gains or {}).items():
        s = task(name)
        m = s.stop - s.start
        for G, key in ((K, "K"), (D, "D")):
            if key not in g:
                continue
            a = np.asarray(g[key], float)
            if a.ndim == 0:
                block = float(a) * np.eye(m)
            elif a.shape == (m,):
                block = np.diag(a)
            elif a.shape == (m, m):
                block = a
            else:
                raise FndgenError(f"{where}: gains.{name}.{key} must be a scalar, {m} diagonal values or {m}x{m}")
            G[s, s] = block
    x_origin = ctrl.tasks(q_d0, np.zeros(n))[0].copy()
    tau_min = tau_max = None
    if sc.tau_max is not None:
        def lim(v, what):
            v = np.asarray(v, float)
            if v.shape == (1,):
                return np.full(n, v[0])
            if v.shape != (n,):
                raise FndgenError(f"{where}: {what} must have {n} entries (or be one number), got {v.size}")
            return v
        tau_min, tau_max = lim(sc.tau_min, "torque_limits.min"), lim(sc.tau_max, "torque_limits.max")
        if np.any(tau_min > tau_max):
            raise FndgenError(f"{where}: torque_limits.min > torque_limits.max for some joint")
    return Setup(q_init, dq_init, q_d0, x_origin, offset, terms, K, D, tau_min, tau_max)


# ============================================================================ plant
class Plant:
    """Numeric Pinocchio forward dynamics (aba) of the URDF, independent of the generated C."""

    def __init__(self, urdf, manifest: dict):
        import pinocchio as pin

        self.pin = pin
        urdf = Path(urdf)
        if not urdf.is_file():
            raise FndgenError(f"{urdf}: URDF not found")
        try:
            model = pin.buildModelFromUrdf(str(urdf))
        except Exception as e:  # pinocchio raises plain exceptions on bad files
            raise FndgenError(f"{urdf}: cannot load URDF ({str(e).splitlines()[0] if str(e) else type(e).__name__})")
        locked = manifest.get("locked_joints") or {}
        if locked:
            q_ref = pin.neutral(model)
            for j, v in locked.items():
                q_ref[model.joints[model.getJointId(j)].idx_q] = v
            model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], q_ref)
        model.gravity.linear = np.array(manifest.get("gravity", [0, 0, -9.81]), float)
        names = [model.names[i] for i in range(1, model.njoints)]
        want = [j["name"] for j in manifest["joints"]]
        if names != want or model.nq != model.nv:
            raise FndgenError(f"{urdf}: joints {names} do not match the build's {want} "
                              f"(or the model has joints with nq != nv)")
        self.model, self.data = model, model.createData()

    def accel(self, q, dq, tau):
        return self.pin.aba(self.model, self.data, q, dq, tau)

    def rk4(self, q, dq, tau, h, steps):
        """`rk4` on this plant's forward dynamics."""
        return rk4(self.accel, q, dq, tau, h, steps)


def rk4(accel, q, dq, tau, h, steps):
    """`steps` RK4 steps of length h of q̈ = accel(q, q̇, τ); tau is a constant vector (zero-order hold)
    or a callable tau(q, dq) evaluated at every RK4 stage (continuous-time control law)."""
    if callable(tau):
        law = tau

        def f(q, dq, _):
            return accel(q, dq, law(q, dq))
    else:
        f = accel
    for _ in range(steps):
        a1 = f(q, dq, tau)
        q2, v2 = q + 0.5 * h * dq, dq + 0.5 * h * a1
        a2 = f(q2, v2, tau)
        q3, v3 = q + 0.5 * h * v2, dq + 0.5 * h * a2
        a3 = f(q3, v3, tau)
        q4, v4 = q + h * v3, dq + h * a3
        a4 = f(q4, v4, tau)
        q = q + h / 6.0 * (dq + 2 * v2 + 2 * v3 + v4)
        dq = dq + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return q, dq


def find_urdf(sc: Scenario, urdf=None) -> Path:
    if urdf is not None:
        return Path(urdf)
    if sc.urdf is None:
        raise FndgenError(f"{sc.path or sc.name}: scenario names no robot.urdf (or pass --urdf)")
    return sc.urdf


# ============================================================================ result
@dataclass
class SimResult:
    """One controller's run; arrays have one row per recorded control step."""

    controller: str
    scenario: str
    task_names: list[str]
    coord_names: list[str]
    joint_names: list[str]
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    x: np.ndarray
    x_d: np.ndarray
    dx_d: np.ndarray
    e: np.ndarray          # x - x_d
    de: np.ndarray         # J dq - dx_d
    V: np.ndarray          # per-task storage (30)
    S_max: np.ndarray      # max |S_jk| of the feedback scaling matrix
    dissipation: np.ndarray  # x~dot^T D x~dot (33)
    diverged: bool = False
    t_diverged: float = math.nan
    reason: str = ""
    control_period: float = 1e-3
    substeps: int = 4
    hold: str = "zoh"
    tau_min: np.ndarray | None = None      # torque-limited controllers only (QP / clipped)
    tau_max: np.ndarray | None = None
    qp_status: np.ndarray | None = None    # per step: QP status (0 = solved), -1 for fnd_clipped
    solver: str = ""                       # "embedded C", "python OSQP", "clip" or ""

    @property
    def label(self) -> str:
        return LABELS.get(self.controller, self.controller)

    def task_slices(self) -> list[slice]:
        out, start = [], 0
        for name in self.task_names:
            m = sum(1 for c in self.coord_names if c == name or c.startswith(name + "."))
            out.append(slice(start, start + m))
            start += m
        return out

    def task_error(self, i: int) -> np.ndarray:
        """Euclidean norm of task i's error x~_i over time."""
        return np.linalg.norm(self.e[:, self.task_slices()[i]], axis=1)

    def max_abs_tau(self) -> np.ndarray:
        return np.max(np.abs(self.tau), axis=0) if len(self.tau) else np.full(len(self.joint_names), np.nan)

    def settled_after(self, y: np.ndarray, level: float) -> float:
        """First recorded time after which y stays at or below `level` (nan: never, or the run diverged)."""
        above = np.nonzero(y > level)[0]
        k = above[-1] + 1 if len(above) else 0
        return float(self.t[k]) if k < len(self.t) and not self.diverged else math.nan

    def at_limit(self, rtol: float = 1e-6) -> np.ndarray:
        """Boolean (steps x n): tau_j within rtol * |bound| (absolute for a zero bound) of tau_min_j or
        tau_max_j; all False for a run without torque limits."""
        if self.tau_min is None or self.tau_max is None:
            return np.zeros(self.tau.shape, dtype=bool)
        tol_hi = rtol * np.maximum(np.abs(self.tau_max), 1.0)
        tol_lo = rtol * np.maximum(np.abs(self.tau_min), 1.0)
        return (self.tau >= self.tau_max - tol_hi) | (self.tau <= self.tau_min + tol_lo)

    def within_limits(self, rtol: float = 1e-9) -> bool:
        """Every commanded tau within [tau_min, tau_max] (up to rtol * |bound|); True without limits."""
        if self.tau_min is None or self.tau_max is None:
            return True
        return bool(np.all(self.tau <= self.tau_max + rtol * np.maximum(np.abs(self.tau_max), 1.0))
                    and np.all(self.tau >= self.tau_min - rtol * np.maximum(np.abs(self.tau_min), 1.0)))

    def save(self, folder) -> tuple[Path, Path]:
        """`<folder>/<scenario>_<controller>.npz` (all arrays) and `.csv` (main columns)."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        stem = folder / f"{self.scenario}_{self.controller}"
        arrays = {k: getattr(self, k) for k in ("t", "q", "dq", "tau", "x", "x_d", "dx_d", "e", "de", "V", "S_max",
                                                "dissipation")}
        np.savez(stem.with_suffix(".npz"), **arrays, controller=self.controller, scenario=self.scenario,
                 task_names=np.array(self.task_names), coord_names=np.array(self.coord_names),
                 joint_names=np.array(self.joint_names), diverged=self.diverged, t_diverged=self.t_diverged,
                 reason=self.reason, control_period=self.control_period, substeps=self.substeps, hold=self.hold,
                 **({} if self.tau_min is None else {"tau_min": self.tau_min, "tau_max": self.tau_max}),
                 **({} if self.qp_status is None else {"qp_status": self.qp_status}), solver=self.solver)
        header = (["t"] + [f"q_{j}" for j in self.joint_names] + [f"tau_{j}" for j in self.joint_names]
                  + [f"e_{c}" for c in self.coord_names] + [f"V_{t}" for t in self.task_names] + ["S_max"])
        data = np.column_stack([self.t, self.q, self.tau, self.e, self.V, self.S_max])
        with open(stem.with_suffix(".csv"), "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header)
            w.writerows([[f"{v:.9g}" for v in row] for row in data])
        return stem.with_suffix(".npz"), stem.with_suffix(".csv")


def load_result(npz) -> SimResult:
    z = np.load(npz)
    return SimResult(controller=str(z["controller"]), scenario=str(z["scenario"]),
                     task_names=[str(s) for s in z["task_names"]], coord_names=[str(s) for s in z["coord_names"]],
                     joint_names=[str(s) for s in z["joint_names"]],
                     **{k: z[k] for k in ("t", "q", "dq", "tau", "x", "x_d", "dx_d", "e", "de", "V", "S_max",
                                          "dissipation")},
                     diverged=bool(z["diverged"]), t_diverged=float(z["t_diverged"]), reason=str(z["reason"]),
                     control_period=float(z["control_period"]), substeps=int(z["substeps"]), hold=str(z["hold"]),
                     tau_min=z["tau_min"] if "tau_min" in z else None, tau_max=z["tau_max"] if "tau_max" in z else None,
                     qp_status=z["qp_status"] if "qp_status" in z else None,
                     solver=str(z["solver"]) if "solver" in z else "")


# ============================================================================ progress
class Progress:
    """Plain-text progress bar on stderr: `\\r[#####     ]  50% label`."""

    def __init__(self, label: str, enabled: bool, width: int = 30):
        self.label, self.enabled, self.width, self.last = label, enabled, width, -1

    def update(self, frac: float):
        if not self.enabled:
            return
        pct = int(100 * frac)
        if pct == self.last:
            return
        self.last = pct
        k = int(self.width * frac)
        sys.stderr.write(f"\r[{'#' * k}{' ' * (self.width - k)}] {pct:3d}% {self.label}")
        sys.stderr.flush()

    def done(self, note: str = ""):
        if self.enabled:
            if not note:
                self.update(1.0)
            sys.stderr.write(f" {note}\n" if note else "\n")
            sys.stderr.flush()


def _coord_names(ctrl) -> list[str]:
    out = []
    for t in ctrl.manifest["tasks"]:
        if t["dim"] == 1:
            out.append(t["name"])
        else:
            labels = t.get("axes") or [str(i) for i in range(t["dim"])]
            out += [f"{t['name']}.{a}" for a in labels]
    return out


# ============================================================================ run
def simulate(ctrl, sc: Scenario, controller: str = "fnd", urdf=None, plant: Plant | None = None,
             substeps: int | None = None, control_period: float | None = None, progress: bool | None = None,
             setup: Setup | None = None, hold: str | None = None) -> SimResult:
    """Run controller `controller` of build `ctrl` through scenario `sc`; see the module docstring.

    hold: "zoh" (default; torque computed once per control period and held) or "continuous"
    (the law is evaluated at every RK4 stage: the ideal continuous-time closed loop, used to check
    properties of the law itself, e.g. decoupling, free of sampling effects).
    """
    hold = hold or sc.hold
    if hold not in HOLDS:
        raise FndgenError(f"unknown hold {hold!r} (known: {', '.join(HOLDS)})")
    continuous = hold == "continuous"
    known = controller_names()
    if controller not in known:
        raise FndgenError(f"unknown controller {controller!r} (known: {', '.join(known)})")
    plant = plant or Plant(find_urdf(sc, urdf), ctrl.manifest)
    st = setup or resolve(ctrl, sc)
    dt = control_period or sc.control_period
    sub = substeps or sc.substeps
    steps = int(round(sc.duration / dt))
    n = ctrl.n
    K, D = st.K, st.D
    kwargs = {"K": K, "D": D}
    scale_kwargs = {}
    limited = controller in QP_CONTROLLERS
    statuses = None
    if limited:
        law, solver, tau_lo, tau_hi, statuses = limited_law(ctrl, controller, st.tau_min, st.tau_max)
        scale_name = QP_CONTROLLERS[controller][1]
    else:
        law, solver, tau_lo, tau_hi = ctrl.controller(controller), "", None, None
        scale_name = controller
    if controller == "id2":
        Omd_ref = ctrl.omega_d_ref(q_ref=st.q_init)
        kwargs["Omega_d_ref"] = Omd_ref
        scale_kwargs["Omega_d_ref"] = Omd_ref

    wrap = _angle_coordinates(ctrl) if sc.wrap_angles else None
    rows = steps + 1
    rec = {k: np.full((rows, n), np.nan) for k in ("q", "dq", "tau", "x", "x_d", "dx_d", "e", "de")}
    r = len(ctrl.task_names)
    V = np.full((rows, r), np.nan)
    S_max, diss = np.full(rows, np.nan), np.full(rows, np.nan)
    t_arr = np.arange(rows) * dt
    rec_status = np.full(rows, -2, dtype=int)
    q, dq = st.q_init.astype(float).copy(), st.dq_init.astype(float).copy()
    bar = Progress(f"{sc.name} {controller}", sys.stderr.isatty() if progress is None else progress)
    diverged, t_div, reason, k_end = False, math.nan, "", rows
    for k in range(rows):
        t = k * dt
        x_d, dx_d, ddx_d = st.reference(t)
        try:
            x, J, _ = ctrl.tasks(q, dq)
            if wrap is not None:
                # The generated orientation coordinates are atan2 angles in (-pi, pi]: shift x_d by a
                # multiple of 2 pi so that the recorded error x - x_d is the wrapped one (the laws
                # wrap their errors themselves).
                x_d[wrap] += 2 * np.pi * np.round((x[wrap] - x_d[wrap]) / (2 * np.pi))
            tau = law(q, dq, x_d, dx_d, ddx_d, **kwargs)
            if statuses is not None:
                rec_status[k] = statuses[-1]
                del statuses[:]           # only the latest is needed (continuous hold calls it per stage)
            Vk = ctrl.storage(q, dq, x_d, dx_d, K=K)
            S = ctrl.scaling(scale_name, q, **scale_kwargs)
        except FndgenError as err:
            diverged, t_div, reason, k_end = True, t, f"controller error: {err}", k
            break
        e, de = x - x_d, J @ dq - dx_d
        for key, val in (("q", q), ("dq", dq), ("tau", tau), ("x", x), ("x_d", x_d), ("dx_d", dx_d), ("e", e),
                         ("de", de)):
            rec[key][k] = val
        V[k], S_max[k], diss[k] = Vk, np.max(np.abs(S)), de @ D @ de
        bad = _divergence(q, dq, e, tau)
        if bad:
            diverged, t_div, reason, k_end = True, t, bad, k + 1
            break
        if k == rows - 1:
            break
        if continuous:
            q, dq = plant.rk4(q, dq, _law_at(law, t, dt, sub, st, kwargs), dt / sub, sub)
        else:
            q, dq = plant.rk4(q, dq, tau, dt / sub, sub)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            diverged, t_div, reason, k_end = True, t + dt, "non-finite state", k + 1
            break
        bar.update((k + 1) / rows)
    bar.done(f"diverged at t = {t_div:.3f} s ({reason})" if diverged else "")
    cut = slice(0, k_end)
    qp_status = rec_status[cut].copy() if statuses is not None else None
    return SimResult(controller=controller, scenario=sc.name, task_names=list(ctrl.task_names),
                     coord_names=_coord_names(ctrl), joint_names=[j["name"] for j in ctrl.manifest["joints"]],
                     t=t_arr[cut], **{k: v[cut] for k, v in rec.items()}, V=V[cut], S_max=S_max[cut],
                     dissipation=diss[cut], diverged=diverged, t_diverged=t_div, reason=reason,
                     control_period=dt, substeps=sub, hold=hold, tau_min=tau_lo, tau_max=tau_hi,
                     qp_status=qp_status, solver=solver)


def limited_law(ctrl, controller: str, tau_min=None, tau_max=None):
    """(law, solver, tau_min, tau_max, statuses) for a torque-limited controller (QP_CONTROLLERS).

    law(q, dq, x_d, dx_d, ddx_d, K=, D=) -> tau, with the signature of the Table I laws; every call appends
    the solver status to `statuses` (-1 for fnd_clipped). Bounds default to +-effort of the URDF. The QPs
    use the embedded C solver of a `--qp` build (warm started, one instance per build), else Python OSQP.
    """
    from .qp import default_tau_limits

    metric = QP_CONTROLLERS[controller][0]
    lo0, hi0 = default_tau_limits(ctrl.manifest)
    lo = lo0 if tau_min is None else np.asarray(tau_min, float)
    hi = hi0 if tau_max is None else np.asarray(tau_max, float)
    statuses: list[int] = []
    if metric is None:
        def law(q, dq, x_d, dx_d, ddx_d, K=None, D=None):
            statuses.append(-1)
            return np.clip(ctrl.fnd(q, dq, x_d, dx_d, ddx_d, K=K, D=D), lo, hi)

        return law, "clip", lo, hi, statuses
    solve, solver = (ctrl.embedded_qp().solve, "embedded C") if "qp" in ctrl.manifest else (ctrl.fnd_qp, "python OSQP")

    def law(q, dq, x_d, dx_d, ddx_d, K=None, D=None):
        tau, status = solve(q, dq, x_d, dx_d, ddx_d, lo, hi, metric=metric, K=K, D=D)
        statuses.append(status)
        return tau

    return law, solver, lo, hi, statuses


def peak_torques(ctrl, sc: Scenario, controller: str = "fnd", urdf=None, plant=None) -> np.ndarray:
    """max over the run of |tau_j| per joint for the (unconstrained) `controller` through `sc`: the rule
    behind robots/planar6/scenarios/qp_step.yaml's torque_limits (0.6 x this for FND)."""
    r = simulate(ctrl, sc, controller, urdf=urdf, plant=plant, progress=False)
    if r.diverged:
        raise FndgenError(f"{sc.name}: {controller} diverged ({r.reason}); no peak torques")
    return r.max_abs_tau()


def qp_metrics(r: SimResult, step_task: int = 0, fraction: float = 0.01) -> dict:
    """Figures of merit of a step in task `step_task` (index) for the torque-limit comparison (docs/qp.md):
    max over time of |x~_i| for every other task (and their max), the step task's time to `fraction` of its
    initial error (first time after which it stays below), its final error, max |tau_j|, and the fraction of
    control steps with each joint (and any joint) at a torque limit."""
    e0 = r.task_error(step_task)
    others = {n: float(np.max(r.task_error(i))) for i, n in enumerate(r.task_names) if i != step_task}
    t_conv = r.settled_after(e0, fraction * e0[0])
    lim = r.at_limit()
    return {"controller": r.controller, "label": r.label, "solver": r.solver, "others": others,
            "max_other": max(others.values()) if others else 0.0, "t_conv": t_conv, "final": float(e0[-1]),
            "max_tau": r.max_abs_tau(), "frac_at_limit": lim.mean(axis=0), "frac_any_limit": float(lim.any(axis=1).mean()),
            "within_limits": r.within_limits(),
            "qp_failures": int(np.sum(r.qp_status > 0)) if r.qp_status is not None else 0,
            "diverged": r.diverged}


def _law_at(law, t0, dt, sub, st, kwargs):
    """tau(q, dq) for the continuous-time mode; RK4 stages are visited in the order
    t0, t0+h/2, t0+h/2, t0+h, t0+h, ... so the stage time is tracked with a counter. The laws wrap
    orientation errors themselves (TaskSpaceDynamics.errors), so x_d is passed as the reference gives it."""
    h, count = dt / sub, [0]
    offsets = [0.0, 0.5, 0.5, 1.0]

    def tau(q, dq):
        i = count[0]
        count[0] += 1
        t = t0 + (i // 4 + offsets[i % 4]) * h
        return law(q, dq, *st.reference(t), **kwargs)

    return tau


def _angle_coordinates(ctrl):
    idx = [i for t, s in zip(ctrl.manifest["tasks"], ctrl.task_slices) if t["type"] == "orientation"
           for i in range(s.start, s.stop)]
    return np.array(idx, dtype=int) if idx else None


def _divergence(q, dq, e, tau) -> str:
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
        return "non-finite state"
    if not np.all(np.isfinite(tau)):
        return "non-finite torque"
    if np.max(np.abs(dq)) > DQ_LIMIT:
        return f"|dq| > {DQ_LIMIT:g}"
    if not np.all(np.isfinite(e)) or np.max(np.abs(e)) > ERROR_LIMIT:
        return f"|x error| > {ERROR_LIMIT:g}"
    return ""


def run_all(ctrl, sc: Scenario, controllers=None, urdf=None, progress=None, **kw) -> dict[str, SimResult]:
    """Run several controllers (default: the scenario's list, else the five of Table I) sharing one plant
    model; names may include the torque-limited QP_CONTROLLERS."""
    names = controllers or sc.controllers or ctrl.CONTROLLERS
    plant = Plant(find_urdf(sc, urdf), ctrl.manifest)
    setup = resolve(ctrl, sc)
    return {c: simulate(ctrl, sc, c, plant=plant, setup=setup, progress=progress, **kw) for c in names}


def convergence_check(ctrl, sc: Scenario, controller: str = "fnd", substeps=(4, 8), urdf=None,
                      progress=False) -> dict:
    """Run with two RK4 substep counts; max |difference| of q, dq (over all recorded steps) and of tau."""
    a, b = (simulate(ctrl, sc, controller, urdf=urdf, substeps=s, progress=progress) for s in substeps)
    m = min(len(a.t), len(b.t))
    return {"substeps": tuple(substeps), "max_q_diff": float(np.max(np.abs(a.q[:m] - b.q[:m]))),
            "max_dq_diff": float(np.max(np.abs(a.dq[:m] - b.dq[:m]))),
            "max_state_diff": float(max(np.max(np.abs(a.q[:m] - b.q[:m])), np.max(np.abs(a.dq[:m] - b.dq[:m])))),
            "max_tau_diff": float(np.max(np.abs(a.tau[:m] - b.tau[:m]))), "steps": m}


def step_variant(sc: Scenario, task: str, offset) -> Scenario:
    """Sc with the reference replaced by a constant step in `task` only (all other tasks start at zero error)."""
    out = sc.with_(terms=[], q_offset=None, dq_init=None, q_init=None)
    out._raw_terms = []
    out._raw_offset = {task: list(np.atleast_1d(np.asarray(offset, float)))}
    out.name = f"{sc.name}_step_{task}"
    return out
