"""Thin ctypes wrapper that runs the compiled C of a build folder.

`Controller(path)` reads `manifest.json`, loads `lib<name>.so` (compiling it from the C sources
into a cache folder when the build folder has none, e.g. the committed `generated/`), and
exposes every entry point with shape-checked numpy arguments.
"""

from __future__ import annotations

import ctypes
import os
from pathlib import Path

import numpy as np

from . import codegen, controllers
from .bridge_build import cache_root
from .errors import ControllerStatusError, FndgenError
from .manifest import EntryPointInfo, Manifest

_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


def _library_path(folder: Path, manifest: Manifest) -> Path:
    lib = folder / manifest.library
    sources = [folder / s for s in manifest.sources]
    if lib.exists() and all(not s.exists() or lib.stat().st_mtime >= s.stat().st_mtime for s in sources):
        return lib
    digest = codegen.sources_digest(folder, manifest.sources)
    cached = cache_root() / "libs" / f"{manifest.name}-{digest}" / manifest.library
    if not cached.exists():
        cached.parent.mkdir(parents=True, exist_ok=True)
        codegen.compile_library(folder, manifest, target=cached)
    return cached


def raise_for_status(status: int, what: str, status_names: dict, outs=None) -> None:
    """ControllerStatusError naming `what` and the meaning of a non-zero `status` (the safe output in `outs`)."""
    if status != 0:
        raise ControllerStatusError(f"{what} returned status {status} ({status_names.get(status, 'error')})",
                                    status, outs)


class EntryPoint:
    """One compiled function: inputs (arrays or scalars) -> outputs (numpy arrays)."""

    def __init__(self, lib: ctypes.CDLL, info: EntryPointInfo, status_names: dict | None = None):
        self.name, self.c_name = info.name, info.c_name
        self.status_names = status_names or {}
        self.inputs = [(p.name, tuple(p.shape)) for p in info.inputs]
        self.outputs = [(p.name, tuple(p.shape)) for p in info.outputs]
        self._fn = getattr(lib, self.c_name)
        self._fn.restype = ctypes.c_int
        self._fn.argtypes = [ctypes.c_double if shape == (1, 1) else _DOUBLE_P for _, shape in self.inputs] + \
                            [_DOUBLE_P] * len(self.outputs)
        self._batch = None
        if info.batch:
            self._batch = getattr(lib, self.c_name + "_batch")
            self._batch.restype = ctypes.c_int
            self._batch.argtypes = [ctypes.c_int] + self._fn.argtypes

    def _prepare(self, name: str, shape: tuple, value):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{self.name}: '{name}' must be numbers, got {type(value).__name__} {value!r:.60}") from None
        if shape == (1, 1):
            if arr.size != 1:
                raise ValueError(f"{self.name}: '{name}' must be a scalar, got shape {arr.shape}")
            return float(arr.reshape(-1)[0]), None
        rows, cols = shape
        want = (rows,) if cols == 1 else (rows, cols)
        if arr.shape != want and not (cols == 1 and arr.shape == (rows, 1)):
            raise ValueError(f"{self.name}: '{name}' must have shape {want}, got {arr.shape}")
        arr = np.asfortranarray(arr)
        return arr.ctypes.data_as(_DOUBLE_P), arr

    def __call__(self, *args):
        outs, status = self.call_with_status(*args)
        raise_for_status(status, self.c_name, self.status_names, outs)
        return outs

    def call_with_status(self, *args):
        """(outputs, status) without raising; guarded laws give a finite safe output on error."""
        if len(args) != len(self.inputs):
            raise TypeError(f"{self.name} takes {len(self.inputs)} inputs "
                            f"({', '.join(n for n, _ in self.inputs)}), got {len(args)}")
        c_args, keep = [], []
        for (name, shape), value in zip(self.inputs, args):
            ptr, arr = self._prepare(name, shape, value)
            c_args.append(ptr)
            keep.append(arr)
        outs = [np.zeros(shape if shape[1] != 1 else shape[0], order="F") for _, shape in self.outputs]
        status = self._fn(*c_args, *[o.ctypes.data_as(_DOUBLE_P) for o in outs])
        return (outs[0] if len(outs) == 1 else tuple(outs)), status

    def bind(self, fixed: dict):
        """fn(*others) -> outputs: this entry point with the inputs named in `fixed` checked and converted
        once; the others are given positionally in input order. Raises on a non-zero status like a call."""
        slots = [self._prepare(name, shape, fixed[name]) if name in fixed else None for name, shape in self.inputs]
        free = [(i, name, shape) for i, (name, shape) in enumerate(self.inputs) if name not in fixed]
        out_shapes = [shape if shape[1] != 1 else shape[0] for _, shape in self.outputs]
        fn, prepare, status_names, c_name = self._fn, self._prepare, self.status_names, self.c_name

        def call(*args):
            if len(args) != len(free):
                raise TypeError(f"{self.name} (bound) takes {', '.join(n for _, n, _ in free)}, got {len(args)} inputs")
            c_args = [s[0] if s is not None else None for s in slots]
            keep = []
            for (i, name, shape), value in zip(free, args):
                c_args[i], arr = prepare(name, shape, value)
                keep.append(arr)
            outs = [np.zeros(shape, order="F") for shape in out_shapes]
            status = fn(*c_args, *[o.ctypes.data_as(_DOUBLE_P) for o in outs])
            res = outs[0] if len(outs) == 1 else tuple(outs)
            raise_for_status(status, c_name, status_names, res)
            return res

        call.keep = slots
        return call

    @property
    def input_names(self) -> list[str]:
        return [name for name, _ in self.inputs]

    def batch(self, first, *shared):
        """Evaluate for every row of `first` (items x size of the first input) in one C loop; the
        other inputs are shared. Outputs get a leading item axis."""
        if self._batch is None:
            raise ValueError(f"{self.name} has no batch entry point")
        if len(shared) != len(self.inputs) - 1:
            raise TypeError(f"{self.name}.batch takes {len(self.inputs)} inputs, got {len(shared) + 1}")
        name, (rows, cols) = self.inputs[0]
        try:
            items = np.ascontiguousarray(first, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{self.name}.batch: '{name}' must be numbers, got {type(first).__name__}") from None
        if items.ndim != 2 or items.shape[1] != rows * cols:
            raise ValueError(f"{self.name}.batch: '{name}' must have shape (count, {rows * cols}), got {items.shape}")
        count = items.shape[0]
        c_args, keep = [items.ctypes.data_as(_DOUBLE_P)], [items]
        for (pname, shape), value in zip(self.inputs[1:], shared):
            ptr, arr = self._prepare(pname, shape, value)
            c_args.append(ptr)
            keep.append(arr)
        outs = [np.empty((count, c, r)) for _, (r, c) in self.outputs]
        status = self._batch(count, *c_args, *[o.ctypes.data_as(_DOUBLE_P) for o in outs])
        if status != 0:
            raise FndgenError(f"{self.c_name}_batch returned status {status}")
        outs = [o[:, 0, :] if o.shape[1] == 1 else o.transpose(0, 2, 1) for o in outs]
        return outs[0] if len(outs) == 1 else tuple(outs)


class Observer:
    """The generated momentum observer (docs/observer.md): `<robot>_observer_init/_step` on a state
    buffer owned by this object, K_O (per joint, a scalar is broadcast) and dt fixed at construction."""

    def __init__(self, lib: ctypes.CDLL, manifest: Manifest, K_O, dt: float, status_names: dict):
        info, n = manifest.observer, manifest.dof
        self.n, self.status_names = n, status_names
        self.K_O = np.ascontiguousarray(np.broadcast_to(np.asarray(K_O, dtype=float), (n,)))
        self.dt = float(dt)
        if not (np.all(np.isfinite(self.K_O)) and np.all(self.K_O >= 0)):
            raise ValueError(f"K_O must be finite and non-negative, got {K_O!r}")
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"dt must be positive, got {dt!r}")
        self._init, self._step = getattr(lib, info["init"]), getattr(lib, info["step"])
        size = getattr(lib, info["init"].replace("_init", "_state_bytes"))
        size.restype = ctypes.c_int
        if size() != info["state_bytes"]:
            raise FndgenError(f"{info['state_type']} has {size()} bytes, the manifest says {info['state_bytes']}")
        self._state = ctypes.create_string_buffer(info["state_bytes"])
        self._init.restype = self._step.restype = ctypes.c_int
        self._init.argtypes = [ctypes.c_char_p, _DOUBLE_P, _DOUBLE_P]
        self._step.argtypes = [ctypes.c_char_p, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, ctypes.c_double, _DOUBLE_P,
                               _DOUBLE_P, _DOUBLE_P]
        self.ready = False

    def _vector(self, name, value):
        arr = np.ascontiguousarray(value, dtype=float)
        if arr.shape != (self.n,):
            raise ValueError(f"observer: '{name}' must have shape ({self.n},), got {arr.shape}")
        return arr

    def _check(self, status, what, outs=None):
        raise_for_status(status, what, self.status_names, outs)

    def reset(self, q, dq):
        """Start at the sample (q, q̇) with r = 0."""
        q, dq = self._vector("q", q), self._vector("dq", dq)
        self._check(self._init(self._state, q.ctypes.data_as(_DOUBLE_P), dq.ctypes.data_as(_DOUBLE_P)),
                    "observer_init")
        self.ready = True

    def step_with_status(self, q, dq, tau):
        """((τ̂_ext, F̂_ext), status) for the new sample (q, q̇), τ applied since the previous one."""
        if not self.ready:
            raise FndgenError("observer: call reset(q, dq) before step")
        args = [self._vector(k, v) for k, v in (("q", q), ("dq", dq), ("tau", tau))]
        tau_ext, F_ext = np.zeros(self.n), np.zeros(self.n)
        p = [a.ctypes.data_as(_DOUBLE_P) for a in args]
        status = self._step(self._state, *p, self.dt, self.K_O.ctypes.data_as(_DOUBLE_P),
                            tau_ext.ctypes.data_as(_DOUBLE_P), F_ext.ctypes.data_as(_DOUBLE_P))
        return (tau_ext, F_ext), status

    def step(self, q, dq, tau):
        """(τ̂_ext, F̂_ext); a non-zero status raises ControllerStatusError holding the last estimate."""
        outs, status = self.step_with_status(q, dq, tau)
        self._check(status, "observer_step", outs)
        return outs

    @property
    def state(self) -> dict:
        """A copy of the C state: p, beta, tau_ext, F_ext (n each) and t."""
        flat = np.frombuffer(self._state.raw, dtype=np.float64)
        return {k: flat[i * self.n:(i + 1) * self.n].copy() for i, k in enumerate(codegen.OBSERVER_STATE_FIELDS)} | {
            "t": float(flat[-1])}


class Controller:
    """The generated controllers of one build folder, run through the compiled C."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_dir():
            raise FndgenError(f"{self.path}: no such build folder")
        self.manifest = Manifest.load(self.path)
        manifest_path = self.path / codegen.MANIFEST
        lost = [s for s in self.manifest.sources if not (self.path / s).is_file()]
        if lost and not (self.path / self.manifest.library).is_file():
            raise FndgenError(f"{self.path}: build folder is incomplete: {', '.join(lost[:3])}"
                              f"{' ...' if len(lost) > 3 else ''} missing and no {self.manifest.library}")
        self.library_path = _library_path(self.path, self.manifest)
        try:
            self._lib = ctypes.CDLL(os.fspath(self.library_path))
            names = {c["value"]: f"{k}: {c['meaning']}" for k, c in self.manifest.status_codes.items()}
            self.functions = {e.name: EntryPoint(self._lib, e, names) for e in self.manifest.entry_points}
        except (OSError, AttributeError, KeyError, TypeError) as e:
            raise FndgenError(f"{self.library_path}: does not match {manifest_path} ({e})") from None
        self.n = self.manifest.dof
        self.K0, self.D0 = self.manifest.gains()
        self.task_slices = [slice(t["start"], t["stop"]) for t in self.manifest.tasks]
        self.task_names = [t["name"] for t in self.manifest.tasks]
        self._off_block = np.ones((self.n, self.n), dtype=bool)
        for s in self.task_slices:
            self._off_block[s, s] = False

    def __repr__(self):
        return f"<fndgen.Controller {self.manifest.name}: {self.n} DOF, tasks {', '.join(self.task_names)}>"

    def gains(self, K=None, D=None) -> tuple[np.ndarray, np.ndarray]:
        """(K, D) checked as the laws take them: n x n, block-diagonal per task (26)-(27); None: the defaults."""
        gains = []
        for label, G, G0 in (("K", K, self.K0), ("D", D, self.D0)):
            try:
                G = G0 if G is None else np.asarray(G, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"{label} must be an {self.n}x{self.n} matrix of numbers, got {G!r:.60}") from None
            if G.shape != (self.n, self.n):
                raise ValueError(f"{label} must have shape ({self.n}, {self.n}), got {G.shape}")
            if np.any(G[self._off_block] != 0):
                raise ValueError(f"{label} must be block-diagonal per task (26)-(27); off-block entries are nonzero")
            gains.append(G)
        return tuple(gains)

    def _zeros(self, v):
        return np.zeros(self.n) if v is None else v

    def law_inputs(self, q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0, K=None, D=None) -> tuple:
        """(q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D) as the closed-form laws and the QP data
        take them: float vectors of length n (F_ext, tau_ext default to zero), alpha 0 or 1 (25), K and D
        checked by `gains`. Values are not checked for finiteness (the C returns a status)."""
        if alpha not in (0, 1):
            raise ValueError(f"alpha must be 0 or 1 (25), got {alpha!r}")
        vectors = []
        for label, v in (("q", q), ("dq", dq), ("x_d", x_d), ("dx_d", dx_d), ("ddx_d", ddx_d),
                         ("F_ext", self._zeros(F_ext)), ("tau_ext", self._zeros(tau_ext))):
            try:
                a = np.asarray(v, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                raise ValueError(f"{label} must be {self.n} numbers, got {v!r:.60}") from None
            if a.shape != (self.n,):
                raise ValueError(f"{label} must have shape ({self.n},), got {np.shape(v)}")
            vectors.append(a)
        return (*vectors, float(alpha), *self.gains(K, D))

    def fnd(self, q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0, K=None, D=None):
        """FND torque τ of (25)."""
        return self._law("fnd", q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D)

    def _law(self, name, q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D, extra=()):
        if alpha not in (0, 1):
            raise ValueError(f"alpha must be 0 or 1 (25), got {alpha!r}")
        K, D = self.gains(K, D)
        return self.functions[name](q, dq, x_d, dx_d, ddx_d, self._zeros(F_ext), self._zeros(tau_ext), alpha, K, D,
                                    *extra)

    def id1(self, q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0, K=None, D=None):
        """Inverse dynamics #1 (Table I, Ω_d = I)."""
        return self._law("id1", q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D)

    def omega_d_ref(self, q_ref=None, Omega_d_ref=None):
        """Ω_d(q_ref) for inverse dynamics #2: given directly, or computed at q_ref (default q0)."""
        if Omega_d_ref is not None:
            return np.asarray(Omega_d_ref, dtype=float)
        return self.inertia(self.manifest.q0 if q_ref is None else q_ref)[1]

    def id2(self, q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0, K=None, D=None, q_ref=None,
            Omega_d_ref=None):
        """Inverse dynamics #2 (Table I, Ω_d = Ω_d(q_ref) frozen; q_ref defaults to q0)."""
        return self._law("id2", q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D,
                         extra=(self.omega_d_ref(q_ref, Omega_d_ref),))

    def pdplus(self, q, dq, x_d, dx_d, ddx_d, K=None, D=None):
        """Task-space PD+ (Table I)."""
        K, D = self.gains(K, D)
        return self.functions["pdplus"](q, dq, x_d, dx_d, ddx_d, K, D)

    def nullspace(self, q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0, K=None, D=None):
        """Hierarchical nullspace control after [18], T1 highest priority (Table I); α = 1 feeds back
        α(ĴᵀF_ext − τ_ext), so each level feels only its own F_ext,i (docs/nullspace.md)."""
        return self._law("nullspace", q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D)

    def qp(self, metric="fnd", solver="auto", **options):
        """The torque-limited QP (docs/qp.md) with `solve(q, dq, x_d, dx_d, ddx_d, tau_min, tau_max, F_ext,
        tau_ext, alpha, K, D) -> (tau, status)`: metric "fnd" (W = Omega_d) or "identity" (W = I); solver
        "embedded" (the C of a --qp build), "osqp" (Python OSQP on the compiled QP data) or "auto"
        (embedded when the build has it). Options: settings, warm_start, polish, joint_limits."""
        from . import qp

        return qp.make(self, metric, solver, **options)

    def observer(self, K_O, dt):
        """A momentum observer of τ_ext and F_ext (docs/observer.md) running the generated C."""
        if self.manifest.observer is None:
            raise FndgenError(f"{self.path}: this build has no observer; rebuild it with this fndgen")
        names = {c["value"]: f"{k}: {c['meaning']}" for k, c in self.manifest.observer["status_codes"].items()}
        return Observer(self._lib, self.manifest, K_O, dt, names)

    def dynamics(self, q, dq):
        """(M, C, g) of (1)."""
        return self.functions["dynamics"](q, dq)

    def tasks(self, q, dq):
        """(x, J, J̇q̇) of (2)-(4)."""
        return self.functions["tasks"](q, dq)

    def inertia(self, q):
        """(Ω, Ω_d) of (15), (19)."""
        return self.functions["inertia"](q)

    def coriolis(self, q, dq):
        """(μ, μ_d, μ̂) of (17), (23), (21)."""
        return self.functions["coriolis"](q, dq)

    CONTROLLERS = controllers.TABLE_I

    def controller(self, name):
        """The torque callable of a closed-form controller `name` (kind "law" in fndgen.controllers;
        variants with ext_feedback return the law they call, to be given F_ext, tau_ext, alpha = 1)."""
        info = controllers.REGISTRY.get(name)
        if info is None or info.kind != "law":
            known = ", ".join(controllers.names("law"))
            raise ValueError(f"unknown controller {name!r} (known: {known})")
        return getattr(self, info.law)

    def bound(self, name, K=None, D=None, Omega_d_ref=None):
        """law(q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0) -> tau of controller `name`
        (kind "law") with the gains (and id2's Omega_d_ref) checked and converted once: the same C call as
        `controller(name)(...)`, for loops that call it every sample."""
        law = self.controller(name).__name__
        K, D = self.gains(K, D)
        ep = self.functions[law]
        fixed = {"K": K, "D": D}
        if law == "id2":
            fixed["Omega_d_ref"] = self.omega_d_ref(Omega_d_ref=Omega_d_ref)
        call = ep.bind(fixed)
        zeros = np.zeros(self.n)
        if "F_ext" in ep.input_names:
            def bound_law(q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0):
                if alpha not in (0, 1):
                    raise ValueError(f"alpha must be 0 or 1 (25), got {alpha!r}")
                return call(q, dq, x_d, dx_d, ddx_d, zeros if F_ext is None else F_ext,
                            zeros if tau_ext is None else tau_ext, alpha)
        else:
            def bound_law(q, dq, x_d, dx_d, ddx_d, F_ext=None, tau_ext=None, alpha=0):
                if F_ext is not None or tau_ext is not None or alpha:
                    raise ValueError(f"the {law} law of this build takes no F_ext, tau_ext, alpha")
                return call(q, dq, x_d, dx_d, ddx_d)
        bound_law.takes_ext = "F_ext" in ep.input_names
        return bound_law

    def scaling(self, name, q, q_ref=None, Omega_d_ref=None):
        """Feedback scaling matrix of controller `name` (Table I, third column)."""
        key = f"scaling_{name}"
        if key not in self.functions:
            known = sorted(k[len("scaling_"):] for k in self.functions if k.startswith("scaling_"))
            raise ValueError(f"no scaling matrix for controller {name!r} (known: {', '.join(known)})")
        if name == "id2":
            return self.functions[key](q, self.omega_d_ref(q_ref, Omega_d_ref))
        return self.functions[key](q)

    def storage(self, q, dq, x_d, dx_d, K=None):
        """Per-task summands of V (30)."""
        K, _ = self.gains(K, None)
        return self.functions["storage"](q, dq, x_d, dx_d, K)

    def forward_dynamics(self, q, dq, tau):
        """q̈ from Pinocchio's aba, compiled."""
        return self.functions["forward_dynamics"](q, dq, tau)

    def forward_dynamics_scaled(self, q, dq, tau, factors):
        """q̈ of aba with body b's mass, centre of mass and I_com scaled by factors[b] (bodies x 3)."""
        return self.functions["forward_dynamics_scaled"](q, dq, tau, np.ravel(factors))
