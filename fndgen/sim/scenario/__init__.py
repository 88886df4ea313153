"""Scenario YAML -> typed `Scenario`, and `resolve(ctrl, sc) -> Setup` (vectors for one build).

The format is documented in docs/scenarios.md. Parsing checks every key and type and gives one-line
`FndgenError`s with file:line; task and joint names are checked against the build in `resolve`, frame
names against the plant model when the plant is built (fndgen.plant).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fndgen import controllers
from fndgen.model import yaml_lines
from fndgen.errors import FndgenError
from fndgen.codegen.manifest import Manifest
from fndgen.model.spec import gain_block
from fndgen.model.yaml_lines import Map

HOLDS = ("zoh", "continuous")
PLANTS = ("pinocchio", "mujoco")
MUJOCO_INTEGRATORS = ("rk4", "euler", "implicit", "implicitfast")
LOOP_TYPES = ("first_order", "second_order")
PROFILES = {"constant": (), "ramp": ("t0", "duration"), "smooth_step": ("t0", "duration"),
            "sine": ("frequency", "phase", "t0")}

_DEG = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*deg\s*$")


# ============================================================================ YAML with line numbers
class _Where:
    """file[:line] prefixes for error messages."""

    def __init__(self, path):
        self.file = str(path) if path is not None else "scenario"

    def __call__(self, doc=None, key=None) -> str:
        line = None
        if isinstance(doc, Map):
            line = doc.key_lines.get(key, doc.line) if key is not None else doc.line
        return f"{self.file}:{line}" if line else self.file


# ============================================================================ typed fields
@dataclass(frozen=True)
class TaskTerm:
    """One reference term a (1 - cos(omega t + phase)) on coordinate `axis` of task `task`."""

    task: str
    axis: int
    a: float
    omega: float
    phase: float = 0.0


@dataclass(frozen=True)
class Term:
    """A reference term resolved to task coordinate `index` (0..n-1)."""

    index: int
    a: float
    omega: float
    phase: float = 0.0


@dataclass(frozen=True)
class TorqueLoop:
    """Applied torque tau_a following the reference r: first order tau_a' = w (r - tau_a), or second order
    tau_a'' = w^2 (r - tau_a) - 2 zeta w tau_a', with w = 2 pi bandwidth_hz."""

    kind: str
    bandwidth_hz: float
    damping: float = 1.0

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.bandwidth_hz


@dataclass(frozen=True)
class Actuation:
    """Commanded -> applied torque: delay of `delay` control samples, saturation at `saturation` x effort
    (None: none), then the torque loop (None: applied = reference)."""

    torque_loop: TorqueLoop | None = None
    delay: int = 0
    saturation: float | None = None


@dataclass(frozen=True)
class Friction:
    """tau_f = -(viscous dq + coulomb tanh(dq / velocity_scale)); arrays of 1 (every joint) or n values."""

    viscous: np.ndarray
    coulomb: np.ndarray
    velocity_scale: float = 0.01


@dataclass(frozen=True)
class Noise:
    """Gaussian measurement noise on q and dq (standard deviations, 1 or n values), seeded."""

    q: np.ndarray
    dq: np.ndarray
    seed: int = 0


@dataclass(frozen=True)
class ModelError:
    """The plant from another URDF, or the controller's with per-body mass, centre of mass and rotational
    inertia each scaled by a factor drawn uniformly in [1 - scale, 1 + scale] (seeded)."""

    plant_urdf: Path | None = None
    scale: float = 0.0
    seed: int = 0


@dataclass(frozen=True)
class Profile:
    """s(t): constant 1; ramp / smooth_step from 0 at t0 to 1 at t0 + duration (smooth_step: quintic
    6u^5 - 15u^4 + 10u^3); sine sin(2 pi frequency (t - t0) + phase) for t >= t0, else 0."""

    kind: str = "constant"
    t0: float = 0.0
    duration: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0

    def __call__(self, t: float) -> float:
        if self.kind == "constant":
            return 1.0
        if t < self.t0:
            return 0.0
        if self.kind == "sine":
            return math.sin(2.0 * math.pi * self.frequency * (t - self.t0) + self.phase)
        u = 1.0 if self.duration <= 0 else min((t - self.t0) / self.duration, 1.0)
        return u if self.kind == "ramp" else u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


@dataclass(frozen=True)
class Wrench:
    """Force and torque (world axes) at the origin of `frame`, times profile(t)."""

    frame: str
    force: np.ndarray
    torque: np.ndarray
    profile: Profile


@dataclass(frozen=True)
class JointTorque:
    joint: str
    torque: float
    profile: Profile


@dataclass(frozen=True)
class Disturbance:
    wrenches: tuple[Wrench, ...] = ()
    joint_torques: tuple[JointTorque, ...] = ()


@dataclass(frozen=True)
class EStop:
    """Stop when |dq_j| > velocity_j or |tau_j| (commanded) > torque_j; default bounds: the URDF's velocity
    and effort limits times the scales."""

    velocity: np.ndarray | None = None
    torque: np.ndarray | None = None
    velocity_scale: float = 1.0
    torque_scale: float = 1.0


@dataclass(frozen=True)
class ObserverSpec:
    """The build's generated momentum observer (docs/observer.md) as the F_ext source of the controllers
    with external-force feedback: gains K_O (1 or n values, 1/s)."""

    K_O: np.ndarray


@dataclass(frozen=True)
class Scenario:
    """A simulation set-up; see docs/scenarios.md for the YAML format."""

    name: str
    duration: float
    control_period: float = 1e-3
    substeps: int = 4
    urdf: Path | None = None
    tasks: Path | None = None
    q_init: np.ndarray | None = None             # None: q_d(0); else an n-vector
    q_offset: np.ndarray | None = None
    dq_init: np.ndarray | None = None
    q_d0: np.ndarray | None = None               # None: the build's q0
    offset: dict[str, tuple[float, ...]] | None = None   # constant x_d - x(q_d0) per task
    terms: tuple[TaskTerm, ...] = ()
    gains: dict | None = None                    # {task: {"K": .., "D": ..}}; None: the build's defaults
    controllers: tuple[str, ...] | None = None
    wrap_angles: bool = True                     # record x_d shifted so that x - x_d is wrapped
    hold: str = "zoh"                            # "zoh" or "continuous", see sim.simulate()
    tau_min: np.ndarray | None = None            # torque_limits (QP / clipped controllers); None: -effort
    tau_max: np.ndarray | None = None            # None: +effort of the URDF
    actuation: Actuation | None = None
    friction: Friction | None = None
    noise: Noise | None = None
    model_error: ModelError | None = None
    disturbance: Disturbance | None = None
    emergency_stop: EStop | None = None
    observer: ObserverSpec | None = None
    plant: str = "pinocchio"                     # "pinocchio" or "mujoco" (fndgen.mujoco_plant)
    plant_integrator: str = "rk4"                # MuJoCo's integrator for plant "mujoco"
    description: str = ""
    path: Path | None = None

    @property
    def where(self) -> str:
        return str(self.path) if self.path else self.name

    @classmethod
    def load(cls, path) -> "Scenario":
        path = Path(path)
        doc = yaml_lines.read(path, "scenario")
        return cls.from_dict(doc, path)

    @classmethod
    def from_dict(cls, doc, path=None) -> "Scenario":
        return _Parser(path).scenario(doc)

    def with_(self, **changes) -> "Scenario":
        """A copy with some fields replaced (e.g. a shorter duration for tests)."""
        return dataclasses.replace(self, **changes)


def find_urdf(sc: Scenario, urdf=None) -> Path:
    """The plant's URDF: `urdf` if given, else the scenario's robot.urdf."""
    if urdf is not None:
        return Path(urdf)
    if sc.urdf is None:
        raise FndgenError(f"{sc.where}: scenario names no robot.urdf (or pass --urdf)")
    return sc.urdf


def step_variant(sc: Scenario, task: str, offset) -> Scenario:
    """`sc` with the reference replaced by a constant step in `task` only (all other tasks start at zero
    error, at rest in q_d(0))."""
    return sc.with_(terms=(), q_offset=None, dq_init=None, q_init=None, name=f"{sc.name}_step_{task}",
                    offset={task: tuple(float(v) for v in np.atleast_1d(np.asarray(offset, float)))})


# ============================================================================ parser
class _Parser:
    TOP = {"name", "description", "robot", "duration", "control_period", "substeps", "initial", "reference",
           "gains", "controllers", "wrap_angles", "hold", "torque_limits", "actuation", "friction", "noise",
           "model_error", "disturbance", "emergency_stop", "observer", "plant"}

    def __init__(self, path):
        self.path = Path(path) if path is not None else None
        self.at = _Where(path)
        self.base = self.path.parent if self.path is not None else Path(".")

    # ----------------------------------------------------------------- primitives
    def fail(self, doc, key, msg):
        raise FndgenError(f"{self.at(doc, key)}: {msg}")

    def mapping(self, doc, key, allowed, what):
        v = doc.get(key)
        if v is None:
            return None
        if not isinstance(v, dict):
            self.fail(doc, key, f"'{key}' must be a mapping ({', '.join(sorted(allowed))})")
        unknown = sorted(set(v) - set(allowed))
        if unknown:
            self.fail(v, unknown[0], f"unknown {what} key(s) {', '.join(map(str, unknown))} "
                                     f"(known: {', '.join(sorted(allowed))})")
        return v

    def num(self, v, what, doc=None, key=None):
        if isinstance(v, str):
            m = _DEG.match(v)
            if m:
                return math.radians(float(m.group(1)))
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(doc, key, f"{what} must be a number (or '<number> deg'), got {v!r}")
        return float(v)

    def vec(self, v, what, doc=None, key=None):
        if v is None:
            return None
        if not isinstance(v, list):
            self.fail(doc, key, f"{what} must be a list of numbers, got {v!r}")
        return np.array([self.num(e, f"{what}[{i}]", doc, key) for i, e in enumerate(v)])

    def scalar_or_vec(self, doc, key, what, default=None, nonneg=True):
        """One number (every joint: shape (1,)) or a list (per joint, length checked in resolve)."""
        if key not in doc:
            return default
        v = doc[key]
        a = self.vec(v, what, doc, key) if isinstance(v, list) else np.array([self.num(v, what, doc, key)])
        if nonneg and np.any(a < 0):
            self.fail(doc, key, f"{what} must not be negative")
        return a

    def positive(self, doc, key, what, default=None, integer=False, allow_zero=False):
        if key not in doc:
            return default
        v = doc[key]
        if integer:
            if isinstance(v, bool) or not isinstance(v, int) or v < (0 if allow_zero else 1):
                self.fail(doc, key, f"{what} must be a {'non-negative' if allow_zero else 'positive'} integer, got {v!r}")
            return v
        x = self.num(v, what, doc, key)
        if not (x >= 0 if allow_zero else x > 0) or not math.isfinite(x):
            self.fail(doc, key, f"{what} must be {'non-negative' if allow_zero else 'positive'}, got {v!r}")
        return x

    def seed(self, doc):
        s = doc.get("seed", 0)
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            self.fail(doc, "seed", f"seed must be a non-negative integer, got {s!r}")
        return s

    # ----------------------------------------------------------------- sections
    def scenario(self, doc) -> Scenario:
        if not isinstance(doc, dict):
            raise FndgenError(f"{self.at.file}: a scenario must be a YAML mapping")
        unknown = sorted(set(doc) - self.TOP)
        if unknown:
            self.fail(doc, unknown[0], f"unknown key(s) {', '.join(map(str, unknown))} "
                                       f"(known: {', '.join(sorted(self.TOP))})")
        robot = doc.get("robot") or {}
        if not isinstance(robot, dict):
            self.fail(doc, "robot", "'robot' must be a mapping with keys urdf, tasks")
        if "duration" not in doc:
            raise FndgenError(f"{self.at(doc)}: missing 'duration' (seconds)")
        duration = self.num(doc["duration"], "duration", doc, "duration")
        dt = self.num(doc.get("control_period", 1e-3), "control_period", doc, "control_period")
        sub = doc.get("substeps", 4)
        if isinstance(sub, bool) or not isinstance(sub, int) or sub < 1:
            self.fail(doc, "substeps", f"substeps must be a positive integer, got {sub!r}")
        if duration <= 0 or dt <= 0:
            self.fail(doc, "duration", "duration and control_period must be positive")
        wrap_angles = doc.get("wrap_angles", True)
        if not isinstance(wrap_angles, bool):
            self.fail(doc, "wrap_angles", "wrap_angles must be true or false")
        hold = doc.get("hold", "zoh")
        if hold not in HOLDS:
            self.fail(doc, "hold", f"hold must be one of {', '.join(HOLDS)}, got {hold!r}")
        init = self.initial(doc)
        ref = self.reference(doc)
        tau_min, tau_max = self.torque_limits(doc)
        sc = Scenario(
            name=str(doc.get("name") or (self.path.stem if self.path else "scenario")), duration=duration,
            control_period=dt, substeps=sub,
            urdf=self.base / robot["urdf"] if robot.get("urdf") else None,
            tasks=self.base / robot["tasks"] if robot.get("tasks") else None,
            **init, **ref, gains=self.gains(doc), controllers=self.controllers(doc), wrap_angles=wrap_angles,
            hold=hold, tau_min=tau_min, tau_max=tau_max, actuation=self.actuation(doc), friction=self.friction(doc),
            noise=self.noise(doc), model_error=self.model_error(doc), disturbance=self.disturbance(doc),
            emergency_stop=self.emergency_stop(doc), observer=self.observer(doc), **self.plant(doc),
            description=str(doc.get("description") or ""),
            path=self.path)
        if hold == "continuous" and (sc.noise is not None or (sc.actuation is not None and sc.actuation != Actuation())):
            self.fail(doc, "hold", "hold: continuous evaluates the law at every RK4 stage and cannot be combined "
                                   "with actuation (torque loop, delay, saturation) or sensor noise")
        return sc

    def initial(self, doc) -> dict:
        init = self.mapping(doc, "initial", {"q", "q_offset", "dq"}, "initial") or {}
        q = init.get("q")
        return {"q_init": None if q in (None, "q_d0") else self.vec(q, "initial.q", init, "q"),
                "q_offset": self.vec(init.get("q_offset"), "initial.q_offset", init, "q_offset"),
                "dq_init": self.vec(init.get("dq"), "initial.dq", init, "dq")}

    def reference(self, doc) -> dict:
        ref = doc.get("reference") or {}
        if not isinstance(ref, dict):
            self.fail(doc, "reference", "'reference' must be a mapping (q_d0, offset, terms)")
        q_d0 = ref.get("q_d0")
        q_d0 = None if q_d0 in (None, "q0") else self.vec(q_d0, "reference.q_d0", ref, "q_d0")
        key, sign = "offset", 1.0
        if "initial_error" in ref:
            if "offset" in ref:
                self.fail(ref, "initial_error", "give reference.offset or reference.initial_error, not both")
            key, sign = "initial_error", -1.0     # x~(0) = x(q_d0) - x_d  =>  x_d = x(q_d0) - x~(0)
        raw = ref.get(key)
        if raw is not None and not isinstance(raw, dict):
            self.fail(ref, key, "reference.offset / initial_error must map task names to numbers or lists")
        unknown = sorted(set(ref) - {"q_d0", "offset", "initial_error", "terms"})
        if unknown:
            self.fail(ref, unknown[0], f"unknown reference key(s) {', '.join(unknown)}")
        offset = None
        if raw is not None:
            offset = {str(k): tuple(sign * self.num(e, f"offset.{k}", raw, k) for e in (v if isinstance(v, list) else [v]))
                      for k, v in raw.items()}
        terms = ref.get("terms") or []
        if not isinstance(terms, list):
            self.fail(ref, "terms", "reference.terms must be a list")
        out = []
        for i, t in enumerate(terms):
            if not isinstance(t, dict) or "task" not in t or "a" not in t or "omega" not in t:
                self.fail(ref, "terms", f"reference.terms[{i}] needs task, a, omega (optional axis, phase)")
            axis = t.get("axis", 0)
            if isinstance(axis, bool) or not isinstance(axis, int):
                self.fail(t, "axis", f"reference.terms[{i}].axis must be an integer")
            out.append(TaskTerm(str(t["task"]), axis, self.num(t["a"], f"terms[{i}].a", t, "a"),
                                self.num(t["omega"], f"terms[{i}].omega", t, "omega"),
                                self.num(t.get("phase", 0.0), f"terms[{i}].phase", t, "phase")))
        return {"q_d0": q_d0, "offset": offset, "terms": tuple(out)}

    def gains(self, doc):
        gains = doc.get("gains")
        if gains in (None, "default"):
            return None
        if not isinstance(gains, dict):
            self.fail(doc, "gains", "gains must be 'default' or map task names to {K, D}")
        for k, v in gains.items():
            if not isinstance(v, dict) or set(v) - {"K", "D"} or not v:
                self.fail(gains, k, f"gains.{k} must be a mapping with K and/or D")
        return {str(k): dict(v) for k, v in gains.items()}

    def controllers(self, doc):
        ctrls = doc.get("controllers")
        if ctrls is None:
            return None
        ctrls = (ctrls,) if isinstance(ctrls, str) else tuple(ctrls)
        bad = [c for c in ctrls if c not in controllers.REGISTRY]
        if bad:
            self.fail(doc, "controllers", f"unknown controller(s) {', '.join(map(str, bad))} "
                                          f"(known: {', '.join(controllers.REGISTRY)})")
        return ctrls

    def plant(self, doc) -> dict:
        """`plant: pinocchio | mujoco` or `plant: {engine: mujoco, integrator: rk4 | euler | implicit | implicitfast}`."""
        p = doc.get("plant")
        if p is None:
            return {}
        p = {"engine": p} if isinstance(p, str) else self.mapping(doc, "plant", {"engine", "integrator"}, "plant")
        engine, integrator = p.get("engine", "pinocchio"), p.get("integrator", "rk4")
        where = (doc, "plant") if isinstance(doc["plant"], str) else (p, "engine")
        if engine not in PLANTS:
            self.fail(*where, f"plant must be one of {', '.join(PLANTS)}, got {engine!r}")
        if integrator not in MUJOCO_INTEGRATORS or (integrator != "rk4" and engine != "mujoco"):
            self.fail(p, "integrator", f"plant integrator must be one of {', '.join(MUJOCO_INTEGRATORS)} for MuJoCo "
                                       f"(the Pinocchio plant is RK4), got {integrator!r}")
        return {"plant": engine, "plant_integrator": integrator}

    def torque_limits(self, doc):
        lim = doc.get("torque_limits")
        if lim is None:
            return None, None
        if not isinstance(lim, dict) or not lim or set(lim) - {"min", "max"}:
            self.fail(doc, "torque_limits", "torque_limits must be a mapping with max (a list of n numbers or "
                                            "one number) and optionally min (default -max)")
        if "max" not in lim:
            self.fail(lim, "min", "torque_limits needs max (min defaults to -max)")
        tau_max = self.scalar_or_vec(lim, "max", "torque_limits.max", nonneg=False)
        tau_min = self.scalar_or_vec(lim, "min", "torque_limits.min", default=-tau_max, nonneg=False)
        return tau_min, tau_max

    def actuation(self, doc):
        a = self.mapping(doc, "actuation", {"torque_loop", "delay", "saturation"}, "actuation")
        if a is None:
            return None
        loop = self.mapping(a, "torque_loop", {"type", "bandwidth_hz", "damping"}, "actuation.torque_loop")
        tl = None
        if loop is not None:
            kind = loop.get("type", "first_order")
            if kind not in LOOP_TYPES:
                self.fail(loop, "type", f"torque_loop.type must be one of {', '.join(LOOP_TYPES)}, got {kind!r}")
            if "bandwidth_hz" not in loop:
                self.fail(loop, None, "torque_loop needs bandwidth_hz")
            bw = self.positive(loop, "bandwidth_hz", "torque_loop.bandwidth_hz")
            if kind == "first_order" and "damping" in loop:
                self.fail(loop, "damping", "torque_loop.damping is for type: second_order")
            tl = TorqueLoop(kind, bw, self.positive(loop, "damping", "torque_loop.damping", 1.0))
        sat = a.get("saturation", False)
        if isinstance(sat, bool):
            sat = 1.0 if sat else None
        elif isinstance(sat, dict):
            s = self.mapping(a, "saturation", {"scale"}, "actuation.saturation")
            sat = self.positive(s, "scale", "actuation.saturation.scale", 1.0)
        else:
            self.fail(a, "saturation", "actuation.saturation must be true, false or {scale: s} (x URDF effort)")
        return Actuation(tl, self.positive(a, "delay", "actuation.delay", 0, integer=True, allow_zero=True), sat)

    def friction(self, doc):
        f = self.mapping(doc, "friction", {"viscous", "coulomb", "velocity_scale"}, "friction")
        if f is None:
            return None
        zero = np.zeros(1)
        return Friction(self.scalar_or_vec(f, "viscous", "friction.viscous", zero),
                        self.scalar_or_vec(f, "coulomb", "friction.coulomb", zero),
                        self.positive(f, "velocity_scale", "friction.velocity_scale", 0.01))

    def noise(self, doc):
        nz = self.mapping(doc, "noise", {"q", "dq", "seed"}, "noise")
        if nz is None:
            return None
        zero = np.zeros(1)
        return Noise(self.scalar_or_vec(nz, "q", "noise.q", zero), self.scalar_or_vec(nz, "dq", "noise.dq", zero),
                     self.seed(nz))

    def model_error(self, doc):
        me = self.mapping(doc, "model_error", {"plant_urdf", "scale", "seed"}, "model_error")
        if me is None:
            return None
        urdf = me.get("plant_urdf")
        if urdf is not None and not isinstance(urdf, str):
            self.fail(me, "plant_urdf", "model_error.plant_urdf must be a path")
        if urdf is not None and "scale" in me:
            self.fail(me, "scale", "give model_error.plant_urdf or model_error.scale, not both")
        scale = self.positive(me, "scale", "model_error.scale", 0.0, allow_zero=True)
        if scale >= 1:
            self.fail(me, "scale", f"model_error.scale must be below 1 (factors in [1 - x, 1 + x]), got {scale}")
        if urdf is None and "scale" not in me:
            self.fail(me, None, "model_error needs plant_urdf or scale")
        plant = self.base / urdf if urdf else None
        if plant is not None and not plant.is_file():
            self.fail(me, "plant_urdf", f"model_error.plant_urdf {plant} not found")
        return ModelError(plant, scale, self.seed(me))

    def profile(self, doc, key, what):
        p = doc.get(key, "constant")
        if isinstance(p, str):
            p = {"type": p}
        if not isinstance(p, dict) or p.get("type", "constant") not in PROFILES:
            self.fail(doc, key, f"{what} must be one of {', '.join(PROFILES)} (or a mapping with type and its "
                                f"parameters)")
        kind = p.get("type", "constant")
        allowed = {"type", *PROFILES[kind]}
        unknown = sorted(set(p) - allowed)
        if unknown:
            self.fail(p, unknown[0], f"unknown {what} key(s) {', '.join(unknown)} for type {kind} "
                                     f"(known: {', '.join(sorted(allowed))})")
        vals = {k: self.num(p[k], f"{what}.{k}", p, k) for k in PROFILES[kind] if k in p}
        if vals.get("duration", 0.0) < 0 or vals.get("frequency", 0.0) < 0:
            self.fail(p, None, f"{what}: duration and frequency must not be negative")
        return Profile(kind, **vals)

    def disturbance(self, doc):
        d = self.mapping(doc, "disturbance", {"wrenches", "joint_torques"}, "disturbance")
        if d is None:
            return None
        wrenches, joints = [], []
        for i, w in enumerate(d.get("wrenches") or []):
            what = f"disturbance.wrenches[{i}]"
            if not isinstance(w, dict) or "frame" not in w:
                self.fail(d, "wrenches", f"{what} must be a mapping with frame, force and/or torque, profile")
            unknown = sorted(set(w) - {"frame", "force", "torque", "profile"})
            if unknown:
                self.fail(w, unknown[0], f"unknown {what} key(s) {', '.join(unknown)}")
            vecs = []
            for key in ("force", "torque"):
                v = self.vec(w.get(key, [0.0, 0.0, 0.0]), f"{what}.{key}", w, key)
                if v.shape != (3,):
                    self.fail(w, key, f"{what}.{key} must have 3 entries (world axes)")
                vecs.append(v)
            wrenches.append(Wrench(str(w["frame"]), *vecs, self.profile(w, "profile", f"{what}.profile")))
        for i, j in enumerate(d.get("joint_torques") or []):
            what = f"disturbance.joint_torques[{i}]"
            if not isinstance(j, dict) or "joint" not in j or "torque" not in j or set(j) - {"joint", "torque", "profile"}:
                self.fail(j if isinstance(j, dict) else d, None, f"{what} must be a mapping with joint, torque and "
                                                                 f"optionally profile")
            joints.append(JointTorque(str(j["joint"]), self.num(j["torque"], f"{what}.torque", j, "torque"),
                                      self.profile(j, "profile", f"{what}.profile")))
        return Disturbance(tuple(wrenches), tuple(joints))

    def observer(self, doc):
        o = self.mapping(doc, "observer", {"K_O"}, "observer")
        if o is None:
            return None
        if "K_O" not in o:
            self.fail(doc, "observer", "observer needs K_O (1/s, one number or one per joint)")
        K_O = self.scalar_or_vec(o, "K_O", "observer.K_O")
        if not np.all(K_O > 0):
            self.fail(o, "K_O", "observer.K_O must be positive")
        return ObserverSpec(K_O)

    def emergency_stop(self, doc):
        e = doc.get("emergency_stop")
        if e is None or e is False:
            return None
        if e is True:
            return EStop()
        e = self.mapping(doc, "emergency_stop", {"velocity", "torque", "velocity_scale", "torque_scale"},
                         "emergency_stop")
        return EStop(self.scalar_or_vec(e, "velocity", "emergency_stop.velocity"),
                     self.scalar_or_vec(e, "torque", "emergency_stop.torque"),
                     self.positive(e, "velocity_scale", "emergency_stop.velocity_scale", 1.0),
                     self.positive(e, "torque_scale", "emergency_stop.torque_scale", 1.0))


# ============================================================================ resolve
@dataclass
class Setup:
    """A scenario resolved against a build: numeric initial state, gains, the reference and per-joint
    vectors of the actuation, noise and emergency-stop bounds."""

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
    effort: np.ndarray | None = None          # URDF effort limits (inf: none)
    noise_q: np.ndarray | None = None         # sigma per joint (None: no noise)
    noise_dq: np.ndarray | None = None
    dq_stop: np.ndarray | None = None         # emergency-stop bounds per joint (None: no e-stop)
    tau_stop: np.ndarray | None = None
    friction_viscous: np.ndarray | None = None
    friction_coulomb: np.ndarray | None = None
    observer_gain: np.ndarray | None = None   # K_O per joint (None: F_ext feedback gets the true forces)

    def reference(self, t: float):
        """x_d, dx_d, ddx_d at time t, analytic."""
        x, dx, ddx = self.x_origin + self.offset, np.zeros_like(self.offset), np.zeros_like(self.offset)
        for term in self.terms:
            ph = term.omega * t + term.phase
            x[term.index] += term.a * (1.0 - math.cos(ph))
            dx[term.index] += term.a * term.omega * math.sin(ph)
            ddx[term.index] += term.a * term.omega ** 2 * math.cos(ph)
        return x, dx, ddx


def joint_limits(manifest: Manifest, key: str) -> np.ndarray:
    """Per-joint URDF `velocity` or `effort` limits; missing, non-finite or <= 0 means none (inf)."""
    v = manifest.joint_limits(key, math.inf)
    return np.where(np.isfinite(v) & (v > 0), v, math.inf)


def resolve(ctrl, sc: Scenario) -> Setup:
    """Turn the scenario's task- and joint-keyed entries into vectors for build `ctrl`."""
    n = ctrl.n
    where = sc.where
    names = ctrl.task_names
    slices = dict(zip(names, ctrl.task_slices))

    def task(name):
        if name not in slices:
            raise FndgenError(f"{where}: unknown task {name!r} (build tasks: {', '.join(names)})")
        return slices[name]

    def nvec(v, what, default):
        if v is None:
            return default.copy()
        v = np.asarray(v, float)
        if v.shape != (n,):
            raise FndgenError(f"{where}: {what} must have {n} entries, got {v.size}")
        return v

    def per_joint(v, what):
        if v is None:
            return None
        v = np.asarray(v, float)
        if v.shape == (1,):
            return np.full(n, v[0])
        if v.shape != (n,):
            raise FndgenError(f"{where}: {what} must have {n} entries (or be one number), got {v.size}")
        return v

    q0 = np.array(ctrl.manifest.q0, float)
    q_d0 = nvec(sc.q_d0, "reference.q_d0", q0)
    q_init = nvec(sc.q_init, "initial.q", q_d0)
    if sc.q_offset is not None:
        q_init = q_init + nvec(sc.q_offset, "initial.q_offset", q0)
    dq_init = nvec(sc.dq_init, "initial.dq", np.zeros(n))

    offset = np.zeros(n)
    for name, vals in (sc.offset or {}).items():
        s = task(name)
        if len(vals) != s.stop - s.start:
            raise FndgenError(f"{where}: reference.offset.{name} needs {s.stop - s.start} value(s), got {len(vals)}")
        offset[s] = vals
    terms = []
    for t in sc.terms:
        s = task(t.task)
        if not 0 <= t.axis < s.stop - s.start:
            raise FndgenError(f"{where}: task {t.task} has no axis {t.axis}")
        terms.append(Term(s.start + t.axis, t.a, t.omega, t.phase))

    K, D = ctrl.K0.copy(), ctrl.D0.copy()
    for name, g in (sc.gains or {}).items():
        s = task(name)
        m = s.stop - s.start
        for G, key in ((K, "K"), (D, "D")):
            if key not in g:
                continue
            block = gain_block(np.asarray(g[key], float), m)
            if block is None:
                raise FndgenError(f"{where}: gains.{name}.{key} must be a scalar, {m} diagonal values or {m}x{m}")
            G[s, s] = block
    x_origin = ctrl.tasks(q_d0, np.zeros(n))[0].copy()
    tau_min = tau_max = None
    if sc.tau_max is not None:
        tau_min, tau_max = per_joint(sc.tau_min, "torque_limits.min"), per_joint(sc.tau_max, "torque_limits.max")
        if np.any(tau_min > tau_max):
            raise FndgenError(f"{where}: torque_limits.min > torque_limits.max for some joint")
    st = Setup(q_init, dq_init, q_d0, x_origin, offset, terms, K, D, tau_min, tau_max,
               effort=joint_limits(ctrl.manifest, "effort"))
    if sc.noise is not None:
        st.noise_q, st.noise_dq = per_joint(sc.noise.q, "noise.q"), per_joint(sc.noise.dq, "noise.dq")
    if sc.friction is not None:
        st.friction_viscous = per_joint(sc.friction.viscous, "friction.viscous")
        st.friction_coulomb = per_joint(sc.friction.coulomb, "friction.coulomb")
    if sc.observer is not None:
        st.observer_gain = per_joint(sc.observer.K_O, "observer.K_O")
    if sc.emergency_stop is not None:
        e = sc.emergency_stop
        st.dq_stop = (per_joint(e.velocity, "emergency_stop.velocity") if e.velocity is not None
                      else e.velocity_scale * joint_limits(ctrl.manifest, "velocity"))
        st.tau_stop = (per_joint(e.torque, "emergency_stop.torque") if e.torque is not None
                       else e.torque_scale * st.effort)
    return st
