"""Torque-limited FND (docs/qp.md): an embedded OSQP solver emitted as C, and its Python front ends.

* `emit_solver` writes `<outdir>/qp/`: OSQP's own generated embedded code (osqp 1.x `codegen`, mode
  "matrices": P and A are replaced every control step with `osqp_update_data_mat`), plus
  `<name>_qp.c/.h` (templates/qp.*.in) with `int <name>_fnd_qp(...)` / `int <name>_identity_qp(...)` that
  evaluate the QP-data kernels of `fndgen.laws.qp`, update the workspace, solve, verify/polish the active
  set and return τ and a status, on a caller-owned `<name>_qp_workspace` bound to one of the build's
  generated OSQP instances (`--qp-instances N`; OSQP keeps each as static data). It returns the
  manifest's QP part; the pipeline writes the manifest.
* With backend "daqp" (`fndgen build --qp-solver daqp`) `qp/` holds the vendored DAQP core instead and the
  wrapper comes from templates/qp_daqp.*.in: the same functions on its own `<name>_qp_workspace` (all of
  DAQP's state, no generated instances); `EmbeddedDaqpQP` is its front end.
* `compile_qp_library` compiles that folder (with the QP-data kernels) into `lib<name>_qp.so`.
* `ctrl.qp(metric, solver)` (`make`) returns one front end with `solve(q, dq, x_d, dx_d, ddx_d, tau_min,
  tau_max, ...) -> (τ, status)`: `EmbeddedQP` runs the emitted C through ctypes, `OsqpQP` solves the same
  QP with the `osqp` Python package on the data of the compiled `qp_<metric>_data` entry points.

Status codes (C and Python alike), with the torque returned in each case:
  0 SOLVED            the QP optimum (clipped to [τ_min, τ_max] against solver round-off)
  1 SOLVED_INACCURATE OSQP's inaccurate solution, clipped to the bounds
  2 MAX_ITER          the last ADMM iterate, clipped to the bounds (DAQP: the unconstrained optimum, clipped)
  3 INFEASIBLE        safe output (acceleration bounds incompatible with the torque bounds)
  4 INVALID_BOUNDS    safe output (τ_min > τ_max or NaN in a bound)
  5 NONFINITE         safe output (NaN/inf in an input, or non-finite QP data, e.g. singular J)
  6 SOLVER_ERROR      safe output (OSQP rejected the update)
  7 BUDGET            the wall-time budget (embedded C, opt-in) ended ADMM: last iterate, clipped
Safe output: gravity compensation g(q) clipped to [τ_min, τ_max]; a joint whose g is not finite gets 0
clipped to its bounds; a joint with an invalid bound pair gets 0.
"""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
from pathlib import Path

import numpy as np

from . import templating, toolchain
from .errors import FndgenError
from .manifest import Manifest, QPSolver
from .laws.qp import METRICS, OSQP_INFTY, dense as laws_dense, patterns as qp_pattern, qp_patterns

SOLVED, SOLVED_INACCURATE, MAX_ITER, INFEASIBLE, INVALID_BOUNDS, NONFINITE, SOLVER_ERROR, BUDGET = range(8)
STATUS_NAMES = ("solved", "solved_inaccurate", "max_iter", "infeasible", "invalid_bounds", "nonfinite",
                "solver_error", "budget")
QP_DIR = "qp"
QP_INFO = "qp.json"
#: The embedded solvers of `fndgen build --qp --qp-solver NAME` (docs/qp.md); OSQP is the default.
BACKENDS = ("osqp", "daqp")
#: DAQP's C sources, vendored (fndgen/vendor/daqp/README.md).
DAQP_VENDOR = Path(__file__).resolve().parent / "vendor" / "daqp"
DAQP_VERSION = "0.11.0"
#: The emitted DAQP wrapper's defaults (templates/qp_daqp.c.in).
DAQP_SETTINGS = dict(max_iter=1000, warm_starting=True)

#: OSQP settings of the emitted solver (the Python path uses PYTHON_SETTINGS). Tight: the result should
#: be the FND law when no bound is active; the C active-set polish (docs/qp.md) makes it exact.
EMBEDDED_SETTINGS = dict(rho=0.1, eps_abs=1e-7, eps_rel=1e-7, max_iter=4000, check_termination=10, adaptive_rho=1,
                         adaptive_rho_interval=25, warm_starting=True, scaling=10, verbose=False)
#: OSQP's own polish is replaced by `polish` below (same active-set rule, KKT-verified): OSQP skips it
#: after max_iter and prints "Polishing not needed" on stderr for every solve without an active bound.
PYTHON_SETTINGS = dict(rho=0.1, eps_abs=1e-7, eps_rel=1e-7, max_iter=20000, polishing=False,
                       adaptive_rho_interval=25, warm_starting=True, verbose=False)


# --------------------------------------------------------------------------------------- shared rules
def default_tau_limits(manifest: Manifest) -> tuple[np.ndarray, np.ndarray]:
    """±effort of the URDF (manifest joints); effort ≤ 0 or non-finite means no limit."""
    if manifest.qp is not None:
        return np.array(manifest.qp.tau_min, float), np.array(manifest.qp.tau_max, float)
    eff = manifest.joint_limits("effort", np.inf)
    eff = np.where(np.isfinite(eff) & (eff > 0), np.minimum(eff, OSQP_INFTY), OSQP_INFTY)
    return -eff, eff


def _limit_or_none(v, big=OSQP_INFTY):
    v = np.asarray(v, float)
    return np.where(np.isfinite(v) & (np.abs(v) < big), v, np.nan)


def acceleration_bounds(q, dq, horizon, q_min, q_max, dq_max):
    """q̈ bounds keeping q + hq̇ + ½h²q̈ in [q_min, q_max] and q̇ + hq̈ in [−dq_max, dq_max] (docs/qp.md).

    Absent limits (non-finite, |v| ≥ 1e30, dq_max ≤ 0) do not bound. When the two intervals do not
    intersect, the velocity interval alone is used. Returns (lo, hi) with ±1e30 for no bound."""
    n = len(q)
    lo, hi = np.full(n, -OSQP_INFTY), np.full(n, OSQP_INFTY)
    if horizon is None or not horizon > 0:
        return lo, hi
    h = float(horizon)
    q, dq = np.asarray(q, float), np.asarray(dq, float)
    qmin, qmax = _limit_or_none(q_min), _limit_or_none(q_max)
    vmax = _limit_or_none(dq_max)
    vmax = np.where(vmax > 0, vmax, np.nan)
    lo_v = np.where(np.isnan(vmax), -OSQP_INFTY, (-vmax - dq) / h)
    hi_v = np.where(np.isnan(vmax), OSQP_INFTY, (vmax - dq) / h)
    lo_p = np.where(np.isnan(qmin), -OSQP_INFTY, 2 * (qmin - q - h * dq) / h ** 2)
    hi_p = np.where(np.isnan(qmax), OSQP_INFTY, 2 * (qmax - q - h * dq) / h ** 2)
    lo, hi = np.maximum(lo_p, lo_v), np.minimum(hi_p, hi_v)
    empty = lo > hi
    lo, hi = np.where(empty, lo_v, lo), np.where(empty, hi_v, hi)
    return np.clip(lo, -OSQP_INFTY, OSQP_INFTY), np.clip(hi, -OSQP_INFTY, OSQP_INFTY)


def safe_torque(g, tau_min, tau_max):
    """g clipped to the bounds; non-finite g → 0 (clipped); invalid bound pair → 0."""
    g = np.where(np.isfinite(g), g, 0.0)
    lo, hi = np.asarray(tau_min, float), np.asarray(tau_max, float)
    valid = ~(np.isnan(lo) | np.isnan(hi)) & (lo <= hi)
    return np.where(valid, np.clip(g, np.where(valid, lo, 0), np.where(valid, hi, 0)), 0.0)


def polish(P, qv, A, l, u, x, y, infty=OSQP_INFTY):
    """Active-set polish of docs/qp.md (numpy twin of the emitted C): guess the active rows from OSQP's
    (x, y) like OSQP does, solve the equality-constrained KKT system, and return the point only if it is
    primal feasible and its multipliers have the right signs (a verified KKT point); else None."""
    z = A @ x
    eq = l == u
    upper = ~eq & (u < infty) & (u - z < y)
    lower = ~eq & ~upper & (l > -infty) & (z - l < -y)
    act = np.flatnonzero(eq | upper | lower)
    k, nz = len(act), len(x)
    KKT = np.block([[P, A[act].T], [A[act], np.zeros((k, k))]])
    rhs = np.concatenate([-qv, np.where(upper[act], u[act], l[act])])
    try:
        sol = np.linalg.solve(KKT, rhs)
    except np.linalg.LinAlgError:
        return None
    for _ in range(2):
        sol += np.linalg.solve(KKT, rhs - KKT @ sol)
    xs, nu = sol[:nz], sol[nz:]
    zs = A @ xs
    tol = 1e-9 * (1 + np.abs(np.where(l > -infty, l, 0)) + np.abs(np.where(u < infty, u, 0)) + np.abs(zs))
    if not np.all(np.isfinite(sol)) or np.any(zs < l - tol) or np.any(zs > u + tol):
        return None
    small = 1e-9 * max(1.0, np.abs(nu).max(initial=0.0))
    if np.any(nu[upper[act]] < -small) or np.any(nu[lower[act]] > small):
        return None
    return xs


# --------------------------------------------------------------------------------------- Python path
class _PySolver:
    def __init__(self, pattern: dict, settings: dict):
        import osqp
        import scipy.sparse as sp

        self.pattern = pattern
        self.rho = settings.get("rho", 0.1)
        nz, m = pattern["nz"], pattern["m"]

        def csc(p, data):
            return sp.csc_matrix((data, np.array(p["indices"]), np.array(p["indptr"])), shape=tuple(p["shape"]))

        # Generic values on the fixed pattern: every update replaces all of them (and re-scales).
        Px = np.zeros(pattern["P"]["nnz"])
        Px[np.array(pattern["P"]["indptr"][1:]) - 1] = 1.0  # diagonal is the last entry of each column
        Ax = np.ones(pattern["A"]["nnz"])
        self.solver = osqp.OSQP()
        self.solver.setup(csc(pattern["P"], Px), np.zeros(nz), csc(pattern["A"], Ax),
                          -np.ones(m), np.ones(m), **settings)
        assert self.solver._derivative_cache["P"].nnz == pattern["P"]["nnz"]

    def solve(self, Px, qv, Ax, l, u, warm_start: bool):
        s = self.solver
        s.update(Px=Px, Ax=Ax)  # matrices first: the vectors are then scaled with the new scaling
        s.update(q=qv, l=l, u=u)
        s.update_settings(rho=self.rho)  # adaptive ρ of the previous problem is no guide for this one
        if not warm_start:
            s.warm_start(x=np.zeros(self.pattern["nz"]), y=np.zeros(self.pattern["m"]))
        return s.solve(raise_error=False)


def _vec(v, n, name):
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {np.shape(v)}")
    return a


def _check_metric(metric):
    if metric not in METRICS:
        raise ValueError(f"unknown QP metric {metric!r} (known: {', '.join(METRICS)})")


class OsqpQP:
    """Torque-limited FND (metric "fnd", W = Ω_d) or inverse dynamics #1 (metric "identity", W = I) solved by
    the `osqp` Python package on the data of the compiled `qp_<metric>_data` entry point; `ctrl.qp(...,
    solver="osqp")`. `settings` override PYTHON_SETTINGS; `polish` switches the active-set polish;
    `joint_limits` = dict(horizon=h, q_min=, q_max=, dq_max=) (missing limits from the URDF) turns joint
    limits into q̈ bounds (docs/qp.md), off by default. One OSQP instance per object, warm started."""

    solver = "osqp"

    def __init__(self, ctrl, metric="fnd", settings=None, warm_start=True, polish=True, joint_limits=None):
        _check_metric(metric)
        self.ctrl, self.metric, self.n = ctrl, metric, ctrl.n
        self.warm_start, self.polish = bool(warm_start), bool(polish)
        self.settings = {**PYTHON_SETTINGS, **(settings or {})}
        self.pattern = ctrl.manifest.qp.pattern if ctrl.manifest.qp else qp_pattern(ctrl.n)
        self.data = ctrl.functions[f"qp_{metric}_data"]
        self.tau_min0, self.tau_max0 = default_tau_limits(ctrl.manifest)
        self.joint_limits = None
        if joint_limits:
            self.set_joint_limits(**joint_limits)
        self._solver = None
        self.last_result = None
        self.last_polished = False

    def set_joint_limits(self, horizon, q_min=None, q_max=None, dq_max=None):
        """q̈ bounds from joint limits over `horizon` (≤ 0: off); None takes the URDF's."""
        m = self.ctrl.manifest
        self.joint_limits = (float(horizon),
                             m.joint_limits("lower", -np.inf) if q_min is None else np.asarray(q_min, float),
                             m.joint_limits("upper", np.inf) if q_max is None else np.asarray(q_max, float),
                             m.joint_limits("velocity", np.inf) if dq_max is None else np.asarray(dq_max, float))

    def last_info(self) -> dict:
        r = self.last_result
        if r is None:
            return dict(iterations=0, osqp_status=0, polished=False, prim_res=np.nan, dual_res=np.nan)
        return dict(iterations=int(r.info.iter), osqp_status=int(r.info.status_val), polished=self.last_polished,
                    prim_res=float(r.info.prim_res), dual_res=float(r.info.dual_res))

    def solve(self, q, dq, x_d, dx_d, ddx_d, tau_min=None, tau_max=None, F_ext=None, tau_ext=None, alpha=0,
              K=None, D=None):
        """(τ, status); never raises on bad numbers (see the module doc), only on bad shapes or gains."""
        ctrl, n = self.ctrl, self.n
        tau_min = self.tau_min0 if tau_min is None else _vec(tau_min, n, "tau_min")
        tau_max = self.tau_max0 if tau_max is None else _vec(tau_max, n, "tau_max")
        args = ctrl.law_inputs(q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D)
        q, dq = args[0], args[1]
        self.last_result, self.last_polished = None, False

        def fail(status):
            g = ctrl.functions["gravity"](q) if np.all(np.isfinite(q)) else np.zeros(n)
            return safe_torque(g, tau_min, tau_max), status

        if not all(np.all(np.isfinite(a)) for a in args):
            return fail(NONFINITE)
        if np.any(np.isnan(tau_min)) or np.any(np.isnan(tau_max)) or np.any(tau_min > tau_max):
            return fail(INVALID_BOUNDS)
        Px, qv, Ax, l, u, h = self.data(*args, tau_min, tau_max)
        if not all(np.all(np.isfinite(v)) for v in (Px, qv, Ax, l, u, h)):
            return fail(NONFINITE)
        if self.joint_limits and self.joint_limits[0] > 0:
            lo, hi = acceleration_bounds(q, dq, *self.joint_limits)
            l, u = l.copy(), u.copy()
            l[n:], u[n:] = lo, hi
        if self._solver is None:
            self._solver = _PySolver(self.pattern, self.settings)
        try:
            res = self._solver.solve(Px, qv, Ax, l, u, self.warm_start)
        except Exception:  # OSQP rejected the data (e.g. non-quasidefinite KKT)
            self._solver = None
            return fail(SOLVER_ERROR)
        self.last_result = res
        status = {1: SOLVED, 2: SOLVED_INACCURATE, 7: MAX_ITER, 8: MAX_ITER}.get(res.info.status_val, INFEASIBLE)
        if res.info.status_val not in (1, 2, 3, 4, 5, 6, 7, 8):
            status = SOLVER_ERROR
        if status in (INFEASIBLE, SOLVER_ERROR) or not np.all(np.isfinite(res.x)):
            return fail(status if status != SOLVED else SOLVER_ERROR)
        A = laws_dense(self.pattern["A"], Ax)
        x = res.x
        if self.polish:
            P = laws_dense(self.pattern["P"], Px)
            xs = polish(P + np.triu(P, 1).T, qv, A, l, u, res.x, res.y)
            if xs is not None:
                x, status, self.last_polished = xs, SOLVED, True
        return np.clip(A[:n] @ x + h, tau_min, tau_max), status   # τ = Mq̈ + h (1), clipped against round-off


# --------------------------------------------------------------------------------------- C emission
def _osqp_setup(pattern: dict, settings: dict):
    return _PySolver(pattern, {**settings, "polishing": False}).solver


_DATE = re.compile(r"^( \* This file was autogenerated by OSQP)[^\n]*$", re.M)


def _joint_limit_defaults(manifest: Manifest) -> dict:
    """The URDF's q and dq limits as the C defaults: ±1e30 where a joint has none (continuous, absent)."""
    big = OSQP_INFTY
    finite = lambda v: v is not None and np.isfinite(v) and abs(v) < big  # noqa: E731
    js = manifest.joints
    return {"q_min": [j["lower"] if finite(j["lower"]) else -big for j in js],
            "q_max": [j["upper"] if finite(j["upper"]) else big for j in js],
            "dq_max": [j["velocity"] if np.isfinite(j["velocity"]) and 0 < j["velocity"] < big else big for j in js]}


def check_backend(name: str) -> None:
    if name not in BACKENDS:
        raise FndgenError(f"unknown QP solver {name!r} (known: {', '.join(BACKENDS)})")


def _work_sizes(manifest: Manifest, patterns: dict) -> dict:
    try:
        return {key: manifest.entry(entry).work for key, entry in patterns["entry_points"].items()}
    except FndgenError as e:
        raise FndgenError(f"{e} (add fndgen.laws.qp.entry_points to the laws)") from None


def emit_solver(outdir, spec, ctx: dict, manifest: Manifest, settings: dict | None = None,
                backend: str = "osqp", instances: int = 1) -> QPSolver:
    """Write the embedded solver into `<outdir>/qp/` and return the manifest's QP part. OSQP: its generated
    code with `instances` workspaces, then qp.*.in; DAQP: the vendored sources, then qp_daqp.*.in; both
    rendered from `ctx`, the controller templates' context, with the QP's part added."""
    check_backend(backend)
    check_instances(instances, backend)
    outdir = Path(outdir)
    qpdir = outdir / QP_DIR
    if qpdir.exists():
        shutil.rmtree(qpdir)
    patterns = qp_patterns(spec)
    if backend == "daqp":
        return _emit_daqp(outdir, spec, ctx, manifest, patterns)
    import osqp  # noqa: F401  (fail early with a clear import error)

    pattern = patterns["pattern"]
    opts = {**EMBEDDED_SETTINGS, **(settings or {})}
    solver = _osqp_setup(pattern, opts)
    name = spec.name
    prefixes = [instance_prefix(name, k) for k in range(instances)]
    # One codegen per instance into the same folder: the solver sources are the same each time, only the
    # workspace file <prefix>workspace.c/.h (file-scope data named by the prefix) is new.
    for prefix in prefixes:
        solver.codegen(str(qpdir / "osqp"), parameters="matrices", extension_name=None, prefix=prefix,
                       force_rewrite=True)
    for junk in ("emosqp.c", "Makefile"):
        (qpdir / "osqp" / junk).unlink(missing_ok=True)
    for f in [qpdir / "osqp" / "osqp_configure.h", *(qpdir / "osqp").glob("*_workspace.*")]:
        f.write_text(_DATE.sub(r"\1.", f.read_text()))  # reproducible output: no timestamp
    work = _work_sizes(manifest, patterns)
    fields = workspace_fields(spec.dof, patterns["pattern"], work)
    osqp_sources = sorted(str(p.relative_to(outdir)) for p in (qpdir / "osqp" / "src").glob("*.c"))
    info = QPSolver(
        **patterns,
        sources=osqp_sources + [f"{QP_DIR}/osqp/{p}workspace.c" for p in prefixes]
        + [f"{QP_DIR}/{name}_qp_instances.c", f"{QP_DIR}/{name}_qp.c"],
        kernel_sources=[f"{name}_qp_fnd_data.c", f"{name}_qp_identity_data.c", f"{name}_gravity.c"],
        includes=[f"{QP_DIR}/osqp/inc/public", f"{QP_DIR}/osqp/inc/private", f"{QP_DIR}/osqp", QP_DIR, "."],
        library=qp_library_name(name), header=f"{QP_DIR}/{name}_qp.h",
        settings={k: v for k, v in opts.items() if k != "verbose"},
        osqp_version=_osqp_version(), status_names=list(STATUS_NAMES), backend="osqp",
        solver_version=_osqp_version(), instances=instances, workspace_bytes=struct_size(fields))
    qctx = {**ctx, "qp": {**info.to_json(), **_joint_limit_defaults(manifest), "work": work,
                          "infty": OSQP_INFTY, "rho0": float(opts.get("rho", 0.1)), "prefixes": prefixes,
                          "fields": fields}}
    templating.write(qpdir / f"{name}_qp.h", "qp.h.in", qctx)
    templating.write(qpdir / f"{name}_qp.c", "qp.c.in", qctx)
    templating.write(qpdir / f"{name}_qp_instances.c", "qp_instances.c.in", qctx)
    templating.write(qpdir / "CMakeLists.txt", "qp_CMakeLists.txt.in", qctx)
    (qpdir / QP_INFO).write_text(json.dumps(info.to_json(), indent=2) + "\n")
    return info


def check_instances(instances, backend: str = "osqp") -> None:
    """`--qp-instances`: a whole number >= 1; only the OSQP backend has generated instances."""
    if isinstance(instances, bool) or not isinstance(instances, int) or instances < 1:
        raise FndgenError(f"--qp-instances must be a whole number >= 1, got {instances!r}")
    if backend != "osqp" and instances != 1:
        raise FndgenError(f"--qp-instances is for the OSQP backend; {backend} workspaces are caller-owned structs, "
                          "as many as the caller declares")


def instance_prefix(name: str, k: int) -> str:
    """The name prefix of the k-th generated OSQP workspace (`<prefix>solver`, `<prefix>workspace.c`)."""
    return f"{name}_qp{k}_"


#: Sizes and alignments of the workspace's member types on LP64 targets (x86-64, AArch64 Linux).
_C_TYPES = {"double": 8, "int": 4, "OSQPSolver*": 8}


def workspace_fields(n: int, pattern: dict, work: dict) -> list[tuple[str, str, int]]:
    """The members (C type, name, array length; 0 for a scalar) of the OSQP wrapper's `<name>_qp_workspace` (templates/qp.h.in),
    largest alignment first: QP data, kernel work arrays, polish buffers, limits, options, last solve."""
    nz, m, nk = pattern["nz"], pattern["m"], pattern["nz"] + pattern["m"]
    kw = max([1] + [w["w"] for w in work.values()])
    kiw = max([1] + [w["iw"] for w in work.values()])
    return [("OSQPSolver*", "solver", 0),
            ("double", "Px", pattern["P"]["nnz"]), ("double", "qv", nz), ("double", "Ax", pattern["A"]["nnz"]),
            ("double", "lv", m), ("double", "uv", m), ("double", "hv", n), ("double", "kw", kw),
            ("double", "Kd", nk * nk), ("double", "rhs", nk), ("double", "zp", nz),
            ("double", "horizon", 0), ("double", "q_min", n), ("double", "q_max", n), ("double", "dq_max", n),
            ("double", "budget", 0), ("double", "last_prim", 0), ("double", "last_dual", 0),
            ("int", "kiw", kiw), ("int", "piv", nk), ("int", "act", m), ("int", "side", m),
            ("int", "instance", 0), ("int", "polish", 0), ("int", "last_iter", 0), ("int", "last_osqp", 0),
            ("int", "last_polished", 0)]


def struct_size(fields) -> int:
    """sizeof the struct of `fields` (in order, each aligned to its type; padded to the largest alignment)."""
    size = align = 0
    for ctype, _, count in fields:
        a = _C_TYPES[ctype]
        size = -(-size // a) * a + a * max(count, 1)
        align = max(align, a)
    return -(-size // align) * align


def _emit_daqp(outdir: Path, spec, ctx: dict, manifest: Manifest, patterns: dict) -> QPSolver:
    """`<outdir>/qp/daqp/` (the vendored DAQP core) and `<name>_qp.c/.h` from qp_daqp.*.in."""
    qpdir = outdir / QP_DIR
    shutil.copytree(DAQP_VENDOR, qpdir / "daqp")
    name = spec.name
    daqp_sources = sorted(str(p.relative_to(outdir)) for p in (qpdir / "daqp" / "src").glob("*.c"))
    info = QPSolver(
        **patterns,
        sources=daqp_sources + [f"{QP_DIR}/{name}_qp.c"],
        kernel_sources=[f"{name}_qp_fnd_data.c", f"{name}_qp_identity_data.c", f"{name}_gravity.c"],
        includes=[f"{QP_DIR}/daqp/include", QP_DIR, "."],
        library=qp_library_name(name), header=f"{QP_DIR}/{name}_qp.h", settings=dict(DAQP_SETTINGS),
        osqp_version="", status_names=list(STATUS_NAMES[:BUDGET]), backend="daqp", solver_version=DAQP_VERSION)
    qctx = {**ctx, "qp": {**info.to_json(), **_joint_limit_defaults(manifest), "work": _work_sizes(manifest, patterns),
                          "infty": OSQP_INFTY}}
    templating.write(qpdir / f"{name}_qp.h", "qp_daqp.h.in", qctx)
    templating.write(qpdir / f"{name}_qp.c", "qp_daqp.c.in", qctx)
    templating.write(qpdir / "CMakeLists.txt", "qp_CMakeLists.txt.in", qctx)
    (qpdir / QP_INFO).write_text(json.dumps(info.to_json(), indent=2) + "\n")
    return info


def _osqp_version() -> str:
    import importlib.metadata
    return importlib.metadata.version("osqp")


def qp_library_name(name: str) -> str:
    return f"lib{name}_qp.so"


def compile_qp_library(outdir, manifest: Manifest, target: Path | None = None) -> Path:
    """Compile `<outdir>/qp/` and the QP-data kernels into `lib<name>_qp.so` (hidden symbols except the API)."""
    from .codegen import optimisation_flag

    outdir = Path(outdir)
    info = manifest.qp
    cc = toolchain.compiler("c")
    target = Path(target) if target else outdir / info.library
    inc = [f"-I{outdir / i}" for i in info.includes]
    base = [cc, "-std=c99", "-fPIC", "-fvisibility=hidden", *inc]
    commands = [([*base, optimisation_flag(outdir / s) if s in info.kernel_sources else "-O2"], outdir / s)
                for s in info.sources + info.kernel_sources]
    return toolchain.build_shared_library(commands, target, "the QP library")


# --------------------------------------------------------------------------------------- ctypes on the C
_D = ctypes.POINTER(ctypes.c_double)


def _c_function(lib, name, restype, argtypes):
    f = getattr(lib, name)
    f.restype, f.argtypes = restype, list(argtypes)
    return f


class _EmbeddedFrontEnd:
    """What both embedded back ends share: the library (compiled on first use), a caller-owned
    `<name>_qp_workspace`, the default torque limits, joint-limit rows and the solve call."""

    solver = "embedded"

    def _open(self, ctrl, metric, settings, allowed, what):
        _check_metric(metric)
        info = ctrl.manifest.qp
        if info is None:
            raise FndgenError(f"{ctrl.path}: the build has no QP solver (fndgen build --qp)")
        unknown = set(settings or {}) - set(allowed)
        if unknown:
            raise ValueError(f"{what} takes the settings {', '.join(allowed)}, not {sorted(unknown)}")
        self.ctrl, self.metric, self.n = ctrl, metric, ctrl.n
        lib = ctrl.path / info.library
        if not lib.exists():
            compile_qp_library(ctrl.path, ctrl.manifest)
        self._lib = ctypes.CDLL(os.fspath(lib))
        size = self._fn("_qp_workspace_size", ctypes.c_size_t)()
        self._work = (ctypes.c_double * (size // 8 + 1))()      # 8-byte aligned, caller-owned
        self._w = ctypes.cast(self._work, ctypes.c_void_p)
        return info

    def _fn(self, suffix, restype, *argtypes):
        return _c_function(self._lib, f"{self.ctrl.manifest.name}{suffix}", restype, argtypes)

    def _bind_common(self, joint_limits):
        W = ctypes.c_void_p
        self._solve = self._fn(f"_{self.metric}_qp", ctypes.c_int, W, *[_D] * 7, ctypes.c_double, *[_D] * 5,
                               ctypes.POINTER(ctypes.c_int))
        self._limits = self._fn("_qp_set_joint_limits", ctypes.c_int, W, ctypes.c_double, _D, _D, _D)
        self._reset = self._fn("_qp_reset", None, W)
        self.set_joint_limits(**(joint_limits or {"horizon": 0.0}))
        self.tau_min0, self.tau_max0 = np.zeros(self.n), np.zeros(self.n)
        self._fn("_qp_default_tau_limits", None, _D, _D)(self.tau_min0.ctypes.data_as(_D),
                                                         self.tau_max0.ctypes.data_as(_D))

    def _bound(self):
        return self._w

    def default_tau_limits(self):
        return self.tau_min0.copy(), self.tau_max0.copy()

    def set_joint_limits(self, horizon, q_min=None, q_max=None, dq_max=None):
        """q̈ bounds from joint limits over `horizon` (≤ 0: off); None takes the URDF's."""
        arrs = [None if a is None else np.ascontiguousarray(_vec(a, self.n, k))
                for k, a in (("q_min", q_min), ("q_max", q_max), ("dq_max", dq_max))]
        if np.isnan(float(horizon)):
            raise ValueError(f"joint-limit horizon must be a number, got {horizon!r}")
        ptrs = [ctypes.cast(None, _D) if a is None else a.ctypes.data_as(_D) for a in arrs]
        self._limits(self._bound(), float(horizon), *ptrs)

    def reset(self) -> None:
        """Forget the warm start of this object's workspace."""
        self._reset(self._bound())

    def solve(self, q, dq, x_d, dx_d, ddx_d, tau_min=None, tau_max=None, F_ext=None, tau_ext=None, alpha=0,
              K=None, D=None):
        """(τ, status) of `<robot>_<metric>_qp` (checked by `ctrl.law_inputs`); a finite output within the
        bounds on every status, the safe output on the failure statuses (docs/qp.md)."""
        n = self.n
        q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D = self.ctrl.law_inputs(
            q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D)
        bounds = [self.tau_min0 if tau_min is None else _vec(tau_min, n, "tau_min"),
                  self.tau_max0 if tau_max is None else _vec(tau_max, n, "tau_max")]
        keep = [np.ascontiguousarray(v) for v in (q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext)]
        keep += [np.asfortranarray(G).reshape(-1, order="F").copy() for G in (K, D)]
        keep += [np.ascontiguousarray(b) for b in bounds]
        ptrs = [a.ctypes.data_as(_D) for a in keep]
        tau, status = np.zeros(n), ctypes.c_int(-1)
        self._solve(self._bound(), *ptrs[:7], float(alpha), *ptrs[7:], tau.ctypes.data_as(_D), ctypes.byref(status))
        return tau, status.value


class EmbeddedQP(_EmbeddedFrontEnd):
    """The emitted C solver of a --qp build (lib<name>_qp.so, compiled on first use if missing) through
    ctypes; `ctrl.qp(..., solver="embedded")`. Options as OsqpQP (`settings` takes eps_abs, eps_rel,
    max_iter; defaults: those of the build). Each object owns a `<name>_qp_workspace` bound to a free one of
    the build's generated OSQP instances (`--qp-instances N`): nothing is shared between objects, and
    FndgenError names the limit when all N are bound. `close()` (or garbage collection) frees the instance."""

    def __init__(self, ctrl, metric="fnd", settings=None, warm_start=True, polish=True, joint_limits=None):
        info = self._open(ctrl, metric, settings, ("eps_abs", "eps_rel", "max_iter"), "the embedded QP")
        W = ctypes.c_void_p
        init = self._fn("_qp_init", ctypes.c_int, W, ctypes.c_int)
        self._release = self._fn("_qp_release", None, W)
        self.instance = next((k for k in range(info.instances) if init(self._w, k) == 0), None)
        if self.instance is None:
            raise FndgenError(f"{ctrl.path}: all {info.instances} embedded OSQP instances of the build are in use "
                              f"(close a front end, or build with --qp-instances {info.instances + 1} or more)")
        self._budget = self._fn("_qp_set_budget", ctypes.c_int, W, ctypes.c_double)
        self._info = self._fn("_qp_last_info", None, W, *[ctypes.POINTER(ctypes.c_int)] * 3,
                              *[ctypes.POINTER(ctypes.c_double)] * 2)
        s = {**info.settings, **(settings or {})}
        self._fn("_qp_set_settings", None, W, ctypes.c_double, ctypes.c_double, ctypes.c_int, ctypes.c_int,
                 ctypes.c_int)(self._w, float(s["eps_abs"]), float(s["eps_rel"]), int(s["max_iter"]),
                               int(bool(warm_start)), int(bool(polish)))
        self.budget = 0.0
        self._bind_common(joint_limits)

    def close(self) -> None:
        """Unbind this object's OSQP instance (another front end may then bind it); the object is then unusable."""
        if getattr(self, "instance", None) is not None:
            self._release(self._w)
            self.instance = None

    def __del__(self):
        self.close()

    def _bound(self):
        if self.instance is None:
            raise ValueError("this embedded QP front end is closed")
        return self._w

    def set_budget(self, seconds: float) -> None:
        """Wall-time budget per solve in seconds (0: none); when it ends ADMM, status BUDGET (docs/qp.md)."""
        seconds = float(seconds)
        if np.isnan(seconds) or seconds < 0:
            raise ValueError(f"QP time budget must be a number >= 0, got {seconds!r}")
        self._budget(self._bound(), seconds)
        self.budget = seconds

    def last_info(self) -> dict:
        it, st, pol = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
        pr, du = ctypes.c_double(), ctypes.c_double()
        self._info(self._bound(), ctypes.byref(it), ctypes.byref(st), ctypes.byref(pol), ctypes.byref(pr),
                   ctypes.byref(du))
        return dict(iterations=it.value, osqp_status=st.value, polished=bool(pol.value), prim_res=pr.value,
                    dual_res=du.value)


class EmbeddedDaqpQP(_EmbeddedFrontEnd):
    """The emitted DAQP solver of a `--qp-solver daqp` build through ctypes (`ctrl.qp(..., solver="embedded")`
    on such a build). Each object owns its `<name>_qp_workspace` (re-entrant C: no state is shared between
    objects). `settings` takes max_iter (DAQP's iteration limit, the hard budget); `polish` has no effect
    (DAQP returns an active-set solution). Status MAX_ITER returns the unconstrained optimum (the law)
    clipped to the bounds."""

    def __init__(self, ctrl, metric="fnd", settings=None, warm_start=True, polish=True, joint_limits=None):
        info = self._open(ctrl, metric, settings, ("max_iter",), "the embedded DAQP solver")
        W = ctypes.c_void_p
        self._fn("_qp_init", None, W)(self._w)
        self._info = self._fn("_qp_last_info", None, W, ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_int))
        self._fn("_qp_set_settings", None, W, ctypes.c_int, ctypes.c_int)(
            self._w, int({**info.settings, **(settings or {})}["max_iter"]), int(bool(warm_start)))
        self._bind_common(joint_limits)

    def set_budget(self, seconds: float) -> None:
        raise ValueError("the embedded DAQP solver has an iteration budget only (settings={'max_iter': ...})")

    def last_info(self) -> dict:
        it, flag = ctypes.c_int(), ctypes.c_int()
        self._info(self._w, ctypes.byref(it), ctypes.byref(flag))
        return dict(iterations=it.value, exitflag=flag.value, polished=False)


SOLVERS = {"embedded": EmbeddedQP, "osqp": OsqpQP}


def make(ctrl, metric="fnd", solver="auto", **options):
    """The QP front end of `ctrl.qp`: solver "embedded" (the build's C), "osqp" (Python), or "auto"
    (embedded when the build has it)."""
    if solver == "auto":
        solver = "embedded" if ctrl.manifest.qp is not None else "osqp"
    if solver not in SOLVERS:
        raise ValueError(f"unknown QP solver {solver!r} (known: auto, {', '.join(SOLVERS)})")
    if solver == "embedded" and ctrl.manifest.qp is not None and ctrl.manifest.qp.backend == "daqp":
        return EmbeddedDaqpQP(ctrl, metric, **options)
    return SOLVERS[solver](ctrl, metric, **options)
