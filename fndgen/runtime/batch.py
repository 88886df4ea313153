"""Closed loops in C, many at once: the loop of `fndgen.sim` without Python in it.

`templates/closed_loop_batch.c.in` is rendered for a build and compiled with the build's generated
sources (manifest.sources) into a cached shared library. Each run is a Table I law (alpha = 0, ZOH
at the scenario's control period) on the build's own `forward_dynamics` (Pinocchio's aba, generated),
RK4 with the scenario's substeps, and the actuation chain of `fndgen.plant` (delay, saturation, first or
second order torque loop, viscous + Coulomb friction); measurement noise is drawn in Python exactly as
`sim.simulate` draws it (numpy default_rng(noise.seed), q then dq each step) and passed in as arrays.

Model error (`model_error.scale`) is the build's `forward_dynamics_scaled`: aba with each body's mass,
centre of mass and I_com scaled by the factors `plant.perturbed` draws (`plant.model_error_factors`),
passed per run. Not in the C path (`encode` refuses such scenarios): a `model_error.plant_urdf`,
external disturbances, the observer and F_ext feedback, torque-limited controllers and
`hold: continuous` and `plant: mujoco`.

`ClosedLoop(build).run(params)` runs rows of `encode(...)` and returns one `Summary` per run;
`run_parallel` spreads rows over local worker processes or a Dask cluster (`scheduler=`).
"""

from __future__ import annotations

import ctypes
import hashlib
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import codegen, controllers, templating, toolchain
from . import plant as plants
from .bridge_build import cache_root
from .errors import FndgenError
from .progress import Progress
from .scenario import Scenario, Setup, resolve
from .sim import DQ_LIMIT, ERROR_LIMIT

#: The kernels the loop calls are compiled at -O1 up to this size (the controller library compiles
#: sources above codegen.LARGE_SOURCE_BYTES at -O0; -O1 takes about 10 s for upper17's 0.7 MB `fnd`).
HOT_SOURCE_BYTES = 3_000_000
HOT_FLAGS = ["-O1"]
LOOP_FLAGS = [*codegen.C_FLAGS, "-O2"]
MAX_DELAY = 16
MAX_TERMS = 32
TEMPLATE = "closed_loop_batch.c.in"
#: Law codes of the C switch, for the controllers the C path runs.
LAWS = {"fnd": 0, "id1": 1, "id2": 2, "pdplus": 3, "nullspace": 4}
LOOPS = {None: 0, "first_order": 1, "second_order": 2}
STATES = ("ok", "estop", "diverged")
#: Stop reasons: the C constant R_<NAME> = code, and the text of the ones `decode` does not spell out.
REASONS = {code: (name, text) for code, (name, text) in enumerate((
    ("ESTOP_DQ", "estop_dq"), ("ESTOP_TAU", "estop_tau"), ("NONFINITE_STATE", "non-finite state"),
    ("NONFINITE_TORQUE", "non-finite torque"), ("DQ_LIMIT", f"|dq| > {DQ_LIMIT:g}"),
    ("ERROR_LIMIT", f"|x error| > {ERROR_LIMIT:g}"), ("CONTROLLER", "controller status")), start=1)}


def _layout(n: int, nt: int):
    """Offsets (in doubles) of one run's parameter row (P_*) and summary row (S_*)."""
    params = [("LAW", 1), ("STEPS", 1), ("SUBSTEPS", 1), ("DT", 1), ("LOOP", 1), ("OMEGA", 1), ("ZETA", 1),
              ("DELAY", 1), ("ESTOP", 1), ("WRAP", 1), ("NTERMS", 1), ("INV_VS", 1), ("SCALED", 1),
              ("Q_INIT", n), ("DQ_INIT", n), ("X_ORIGIN", n), ("OFFSET", n), ("SAT_LO", n), ("SAT_HI", n),
              ("VISCOUS", n), ("COULOMB", n), ("DQ_STOP", n), ("TAU_STOP", n), ("NOISE_Q", n), ("NOISE_DQ", n),
              ("K", n * n), ("D", n * n), ("OMEGA_D_REF", n * n), ("TERMS", 4 * MAX_TERMS), ("FACTORS", 3 * n)]
    summary = [("STATE", 1), ("REASON", 1), ("INDEX", 1), ("VALUE", 1), ("BOUND", 1), ("T_END", 1), ("ROWS", 1),
               ("TAU_MAX", n), ("ERR_MAX", nt), ("V_FINAL", nt), ("E_FINAL", n), ("Q_FINAL", n), ("DQ_FINAL", n)]
    out = {}
    for prefix, fields in (("P", params), ("S", summary)):
        off = 0
        for name, size in fields:
            out[f"{prefix}_{name}"] = (off, size)
            off += size
        out[f"{prefix}_SIZE"] = (off, 0)
    return out


def render(manifest) -> str:
    """The batch loop's C for a build (templates/closed_loop_batch.c.in)."""
    n, tasks = manifest.dof, manifest.tasks
    layout = [(k, off) for k, (off, _) in _layout(n, len(tasks)).items()]
    layout += [(f"STATE_{s.upper()}", i) for i, s in enumerate(STATES)]
    layout += [(f"R_{name}", code) for code, (name, _) in REASONS.items()]
    return templating.render(TEMPLATE, {
        "robot": manifest.name, "ROBOT": manifest.name.upper(), "layout": layout, "max_delay": MAX_DELAY,
        "max_terms": MAX_TERMS, "dq_limit": repr(float(DQ_LIMIT)), "error_limit": repr(float(ERROR_LIMIT)),
        "task_stop": [t["stop"] for t in tasks], "angular": [int(a) for t in tasks for a in t["angular"]],
        "scaled": any(e.name == "forward_dynamics_scaled" for e in manifest.entry_points)})


def library(folder: Path, manifest) -> Path:
    """The cached shared library of the build's sources plus the rendered batch loop (compiled once per
    sources digest, template and flags)."""
    text, name = render(manifest), manifest.name
    hot = {f"{name}_{e}.c" for e in (*LAWS, "tasks", "storage", "forward_dynamics", "forward_dynamics_scaled")}
    hot |= {f"{name}.c"}

    def flag(s):
        size = (folder / s).stat().st_size
        return HOT_FLAGS if s in hot and size < HOT_SOURCE_BYTES else [codegen.optimisation_flag(folder / s)]

    flags = [(s, [*codegen.C_FLAGS, *flag(s)]) for s in manifest.sources]
    key = codegen.sources_digest(folder, manifest.sources) + text + repr(flags) + repr(LOOP_FLAGS)
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    target = cache_root() / "libs" / f"{name}-closed-loop-{digest}" / f"lib{name}_closed_loop.so"
    if target.exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    source = target.parent / f"{name}_closed_loop_batch.c"
    source.write_text(text)
    cc = toolchain.compiler("c")
    commands = [([cc, *f, "-I", str(folder)], folder / s) for s, f in flags]
    commands.append(([cc, *LOOP_FLAGS, "-I", str(folder)], source))
    return toolchain.build_shared_library(commands, target, "the closed-loop library")


# ============================================================================ encode
def encode(ctrl, sc: Scenario, controller: str = "fnd", setup: Setup | None = None,
           model_error_seed: int | None = None) -> np.ndarray:
    """One parameter row for the C loop: scenario `sc` (resolved as `setup`, default resolve(ctrl, sc))
    with controller `controller`; FndgenError for what the C path does not model. With
    model_error.scale the plant's body factors are plant.perturbed's draw for model_error.seed (or
    `model_error_seed`)."""
    where = sc.where
    if controller not in LAWS:
        info = controllers.get(controller, where)
        raise FndgenError(f"{where}: the C closed loop runs the Table I laws ({', '.join(LAWS)}), not {info.name}")
    unsupported = [what for what, present in (
        ("model_error.plant_urdf", sc.model_error is not None and sc.model_error.plant_urdf is not None),
        ("disturbance", sc.disturbance is not None and (sc.disturbance.wrenches or sc.disturbance.joint_torques)),
        ("observer", sc.observer is not None), ("hold: continuous", sc.hold == "continuous"),
        (f"plant: {sc.plant}", sc.plant != "pinocchio")) if present]
    if unsupported:
        raise FndgenError(f"{where}: the C closed loop does not model {', '.join(unsupported)} (its plant is the "
                          f"build's own aba); remove it or use fndgen simulate")
    st = setup or resolve(ctrl, sc)
    n = ctrl.n
    lay = _layout(n, len(ctrl.task_names))
    p = np.zeros(lay["P_SIZE"][0])

    def put(key, value):
        off, size = lay[f"P_{key}"]
        p[off:off + size] = np.ravel(np.asarray(value, float), order="F") if size > 1 else value

    act, fric = sc.actuation, sc.friction
    loop = act.torque_loop if act is not None else None
    delay = act.delay if act is not None else 0
    if delay > MAX_DELAY:
        raise FndgenError(f"{where}: actuation.delay {delay} exceeds the C loop's {MAX_DELAY} samples")
    if len(st.terms) > MAX_TERMS:
        raise FndgenError(f"{where}: {len(st.terms)} reference terms exceed the C loop's {MAX_TERMS}")
    dt = sc.control_period
    put("LAW", LAWS[controller])
    put("STEPS", int(round(sc.duration / dt)))
    put("SUBSTEPS", sc.substeps)
    put("DT", dt)
    put("LOOP", LOOPS[loop.kind if loop is not None else None])
    put("OMEGA", loop.omega if loop is not None else 0.0)
    put("ZETA", loop.damping if loop is not None else 0.0)
    put("DELAY", delay)
    put("ESTOP", 1.0 if st.dq_stop is not None else 0.0)
    put("WRAP", 1.0 if sc.wrap_angles else 0.0)
    put("NTERMS", len(st.terms))
    put("INV_VS", 1.0 / (fric.velocity_scale if fric is not None else 0.01))
    put("Q_INIT", st.q_init)
    put("DQ_INIT", st.dq_init)
    put("X_ORIGIN", st.x_origin)
    put("OFFSET", st.offset)
    lim = np.full(n, math.inf) if act is None or act.saturation is None else act.saturation * st.effort
    put("SAT_LO", -lim)
    put("SAT_HI", lim)
    zero = np.zeros(n)
    put("VISCOUS", st.friction_viscous if st.friction_viscous is not None else zero)
    put("COULOMB", st.friction_coulomb if st.friction_coulomb is not None else zero)
    put("DQ_STOP", st.dq_stop if st.dq_stop is not None else np.full(n, math.inf))
    put("TAU_STOP", st.tau_stop if st.tau_stop is not None else np.full(n, math.inf))
    put("NOISE_Q", st.noise_q if st.noise_q is not None else zero)
    put("NOISE_DQ", st.noise_dq if st.noise_dq is not None else zero)
    put("K", st.K)
    put("D", st.D)
    put("OMEGA_D_REF", ctrl.omega_d_ref(q_ref=st.q_init) if controller == "id2" else np.zeros((n, n)))
    terms = np.zeros(4 * MAX_TERMS)
    for i, t in enumerate(st.terms):
        terms[4 * i:4 * i + 4] = (t.index, t.a, t.omega, t.phase)
    put("TERMS", terms)
    me = sc.model_error
    if me is not None and me.scale > 0:
        if "forward_dynamics_scaled" not in ctrl.functions:
            raise FndgenError(f"{where}: model_error.scale needs the build's forward_dynamics_scaled (rebuild "
                              f"{ctrl.path.name} with this fndgen)")
        seed = me.seed if model_error_seed is None else model_error_seed
        put("SCALED", 1.0)
        put("FACTORS", plants.model_error_factors(me.scale, seed, n).ravel())
    return p


def noise_draws(sc: Scenario, n: int, seed: int | None = None) -> np.ndarray | None:
    """(steps + 1, 2, n) standard normal draws in the order sim.simulate makes them (None: no noise)."""
    if sc.noise is None:
        return None
    rows = int(round(sc.duration / sc.control_period)) + 1
    return np.random.default_rng(sc.noise.seed if seed is None else seed).standard_normal((rows, 2, n))


# ============================================================================ run
@dataclass
class Summary:
    """One run: state "ok" | "estop" | "diverged" (as sim.SimResult: an e-stop scenario's divergence is
    an e-stop too, see `stopped`), when and why, and per-run figures over the recorded steps."""

    state: str
    reason: str
    t_end: float           # time of the e-stop / divergence (NaN: ran to the end)
    rows: int              # recorded control steps
    tau_max: np.ndarray    # max |commanded tau_j|
    err_max: np.ndarray    # per task: max ||x~_i||
    V_final: np.ndarray    # per task: storage (30) at the last recorded step
    e_final: np.ndarray    # x~ at the last recorded step
    q_final: np.ndarray
    dq_final: np.ndarray
    estop_enabled: bool = False

    @property
    def stopped(self) -> bool:
        """The emergency stop fired (or the run diverged in a scenario with an e-stop), as SimResult.estop."""
        return self.state == "estop" or (self.estop_enabled and self.state == "diverged")

    @property
    def stable(self) -> bool:
        return self.state == "ok"


def decode(row: np.ndarray, params: np.ndarray, n: int, nt: int, joint_names: list[str]) -> Summary:
    """The `Summary` of one summary row (`params`: its parameter row)."""
    lay = _layout(n, nt)

    def vec(key):
        off, size = lay[f"S_{key}"]
        return row[off:off + size].copy()

    def num(key):
        return float(row[lay[f"S_{key}"][0]])

    state, code, idx = STATES[int(num("STATE"))], int(num("REASON")), int(num("INDEX"))
    reason = ""
    if code in (1, 2):
        reason = f"|{'dq' if code == 1 else 'tau'}| of {joint_names[idx]} = {num('VALUE'):.4g} > {num('BOUND'):.4g}"
    elif code == 7:
        reason = f"controller error: status {idx}"
    elif code:
        reason = REASONS[code][1]
    return Summary(state, reason, num("T_END"), int(num("ROWS")), vec("TAU_MAX"), vec("ERR_MAX"), vec("V_FINAL"),
                   vec("E_FINAL"), vec("Q_FINAL"), vec("DQ_FINAL"), bool(params[lay["P_ESTOP"][0]]))


_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


class ClosedLoop:
    """The compiled batch loop of one build folder."""

    def __init__(self, build):
        from .runtime import Controller

        self.ctrl = build if hasattr(build, "manifest") else Controller(build)
        m = self.ctrl.manifest
        self.n, self.nt = m.dof, len(m.tasks)
        self.joint_names = [j["name"] for j in m.joints]
        self.path = library(self.ctrl.path, m)
        self._lib = ctypes.CDLL(os.fspath(self.path))
        self._fn = getattr(self._lib, f"{m.name}_closed_loop_batch")
        self._fn.restype = ctypes.c_int
        self._fn.argtypes = [ctypes.c_int, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P, _DOUBLE_P]
        lay = _layout(self.n, self.nt)
        self.param_size, self.summary_size = lay["P_SIZE"][0], lay["S_SIZE"][0]
        for what, want in (("param", self.param_size), ("summary", self.summary_size)):
            got = getattr(self._lib, f"{m.name}_closed_loop_{what}_size")
            got.restype = ctypes.c_int
            if got() != want:
                raise FndgenError(f"{self.path}: {what} layout {got()} != {want}; stale closed-loop library")

    def raw(self, params: np.ndarray, noise: np.ndarray | None = None, trajectory: bool = False):
        """(summary rows (runs x S_SIZE), trajectories (runs x (steps + 1) x 3 x n: q, dq, tau) or None)."""
        params = np.ascontiguousarray(np.atleast_2d(params), dtype=float)
        runs = params.shape[0]
        if params.shape[1] != self.param_size:
            raise FndgenError(f"closed loop: parameter rows must have {self.param_size} values, got {params.shape[1]}")
        rows = int(params[0, _layout(self.n, self.nt)["P_STEPS"][0]]) + 1
        if noise is not None:
            noise = np.ascontiguousarray(noise, dtype=float)
            if noise.shape != (runs, rows, 2, self.n):
                raise FndgenError(f"closed loop: noise must have shape {(runs, rows, 2, self.n)}, got {noise.shape}")
        summary = np.zeros((runs, self.summary_size))
        traj = np.full((runs, rows, 3, self.n), np.nan) if trajectory else None
        ptr = lambda a: None if a is None else a.ctypes.data_as(_DOUBLE_P)  # noqa: E731
        status = self._fn(runs, ptr(params), ptr(noise), ptr(summary), ptr(traj))
        if status != 0:
            raise FndgenError(f"closed loop: run {-1 - status} has parameters out of range (steps differ between "
                              f"runs, substeps < 1, delay > {MAX_DELAY}, ...)")
        return summary, traj

    def run(self, params: np.ndarray, noise: np.ndarray | None = None) -> list[Summary]:
        params = np.atleast_2d(params)
        summary, _ = self.raw(params, noise)
        return [decode(s, p, self.n, self.nt, self.joint_names) for s, p in zip(summary, params)]


# ============================================================================ parallel
_LOADED: dict[str, ClosedLoop] = {}


def run_chunk(build: str, params: np.ndarray, noise_sigma_seeds=None) -> np.ndarray:
    """Summary rows of `params` in this process (the library loaded once per process); noise_sigma_seeds:
    None, or per run the seed of its noise draws (shape (runs,); -1: no noise)."""
    loop = _LOADED.get(build)
    if loop is None:
        loop = _LOADED[build] = ClosedLoop(build)
    noise = None
    if noise_sigma_seeds is not None:
        rows = int(params[0, _layout(loop.n, loop.nt)["P_STEPS"][0]]) + 1
        noise = np.stack([np.random.default_rng(int(s)).standard_normal((rows, 2, loop.n)) if s >= 0
                          else np.zeros((rows, 2, loop.n)) for s in noise_sigma_seeds])
    return loop.raw(params, noise)[0]


def _dask_client(scheduler: str, timeout: float = 10):
    try:
        from dask.distributed import Client
    except ImportError:
        raise FndgenError("--scheduler needs dask.distributed: pip install 'fndgen[cluster]'") from None
    try:
        return Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as e:
        raise FndgenError(f"cannot reach the Dask scheduler {scheduler} ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None


def map_chunks(build, jobs: list, workers: int | None = None, scheduler=None, progress=None, on_result=None):
    """Run jobs [(params, noise_seeds)] as run_chunk(build, ...) in parallel: local worker processes (default
    os.cpu_count(); 1: in this process) or a Dask cluster (`scheduler`: an address, or a dask Client).
    on_result(index, summary_rows) as each finishes (any order); returns the results in job order.
    The library is compiled once here before the workers start."""
    build = str(Path(build if not hasattr(build, "path") else build.path).resolve())
    if build not in _LOADED:
        _LOADED[build] = ClosedLoop(build)      # compiled here; forked workers inherit it
    out = [None] * len(jobs)
    bar = progress if progress is not None else Progress("closed loops", False)

    def done(i, res):
        out[i] = res
        if on_result:
            on_result(i, res)
        bar.update(sum(r is not None for r in out) / max(len(jobs), 1))

    if scheduler is not None:
        client = scheduler if hasattr(scheduler, "submit") else _dask_client(scheduler)
        from dask.distributed import as_completed

        futures = {client.submit(run_chunk, build, p, s, pure=False): i for i, (p, s) in enumerate(jobs)}
        try:
            for fut in as_completed(futures):
                done(futures[fut], fut.result())
        finally:
            for fut in futures:
                fut.cancel()
            if client is not scheduler:
                client.close()
        return out
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(jobs) <= 1:
        for i, (p, s) in enumerate(jobs):
            done(i, run_chunk(build, p, s))
        return out
    import multiprocessing

    pool = multiprocessing.get_context("fork").Pool(min(workers, len(jobs)))
    try:
        for i, res in pool.imap_unordered(_indexed_chunk, [(i, build, p, s) for i, (p, s) in enumerate(jobs)]):
            done(i, res)
    except BaseException:
        pool.terminate()         # Ctrl-C or a failed job: stop the workers now, not after their queue
        pool.join()
        raise
    pool.close()
    pool.join()
    return out


def _indexed_chunk(job):
    i, build, params, seeds = job
    return i, run_chunk(build, params, seeds)


def progress_bar(label: str, enabled: bool | None = None) -> Progress:
    return Progress(label, sys.stderr.isatty() if enabled is None else enabled)
