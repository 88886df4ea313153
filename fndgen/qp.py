"""Torque-limited FND (issue 4, docs/qp.md): an embedded OSQP solver emitted as C, and Python front ends.

* `emit_solver` writes `<outdir>/qp/`: OSQP's own generated embedded code (osqp 1.x `codegen`, mode
  "matrices": P and A are replaced every control step with `osqp_update_data_mat`), plus
  `<name>_qp.c/.h` with `int <name>_fnd_qp(...)` / `int <name>_identity_qp(...)` that evaluate the
  QP-data kernels of `fndgen.laws.qp`, update the workspace, solve, verify/polish the active set and
  return τ and a status. The OSQP workspace is static data: one solver instance per build, not re-entrant.
* `compile_qp_library` compiles that folder (with the QP-data kernels) into `lib<name>_qp.so`.
* `fnd_qp(ctrl, ...)` solves the same QP with the `osqp` Python package on the data of the compiled
  `qp_fnd_data` / `qp_identity_data` entry points; `EmbeddedQP` runs the emitted C through ctypes.

Status codes (C and Python alike), with the torque returned in each case:
  0 SOLVED            the QP optimum (clipped to [τ_min, τ_max] against solver round-off)
  1 SOLVED_INACCURATE OSQP's inaccurate solution, clipped to the bounds
  2 MAX_ITER          the last ADMM iterate, clipped to the bounds
  3 INFEASIBLE        safe output (acceleration bounds incompatible with the torque bounds)
  4 INVALID_BOUNDS    safe output (τ_min > τ_max or NaN in a bound)
  5 NONFINITE         safe output (NaN/inf in an input, or non-finite QP data, e.g. singular J)
  6 SOLVER_ERROR      safe output (OSQP rejected the update)
Safe output: gravity compensation g(q) clipped to [τ_min, τ_max]; a joint whose g is not finite gets 0
clipped to its bounds; a joint with an invalid bound pair gets 0.
"""

from __future__ import annotations

import ctypes
import json
import os
import re
import shutil
import weakref
from pathlib import Path

import numpy as np

from . import toolchain
from .errors import FndgenError
from .laws.qp import METRICS, OSQP_INFTY, dense as laws_dense, patterns as qp_pattern, qp_patterns

SOLVED, SOLVED_INACCURATE, MAX_ITER, INFEASIBLE, INVALID_BOUNDS, NONFINITE, SOLVER_ERROR = range(7)
STATUS_NAMES = ("solved", "solved_inaccurate", "max_iter", "infeasible", "invalid_bounds", "nonfinite",
                "solver_error")
QP_DIR = "qp"
QP_INFO = "qp.json"

#: OSQP settings of the emitted solver (the Python path uses PYTHON_SETTINGS). Tight: the result should
#: be the FND law when no bound is active; the C active-set polish (docs/qp.md) makes it exact.
EMBEDDED_SETTINGS = dict(rho=0.1, eps_abs=1e-7, eps_rel=1e-7, max_iter=4000, check_termination=10, adaptive_rho=1,
                         adaptive_rho_interval=25, warm_starting=True, scaling=10, verbose=False)
#: OSQP's own polish is replaced by `polish` below (same active-set rule, KKT-verified): OSQP skips it
#: after max_iter and prints "Polishing not needed" on stderr for every solve without an active bound.
PYTHON_SETTINGS = dict(rho=0.1, eps_abs=1e-7, eps_rel=1e-7, max_iter=20000, polishing=False,
                       adaptive_rho_interval=25, warm_starting=True, verbose=False)


# --------------------------------------------------------------------------------------- shared rules
def default_tau_limits(manifest: dict) -> tuple[np.ndarray, np.ndarray]:
    """±effort of the URDF (manifest joints); effort ≤ 0 or non-finite means no limit."""
    if "qp" in manifest and "tau_min" in manifest["qp"]:
        return np.array(manifest["qp"]["tau_min"], float), np.array(manifest["qp"]["tau_max"], float)
    eff = np.array([j["effort"] for j in manifest["joints"]], float)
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


_python_solvers: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _pattern_of(ctrl) -> dict:
    return ctrl.manifest.get("qp", {}).get("pattern") or qp_pattern(ctrl.n)


def _vec(v, n, name):
    a = np.asarray(v, float).reshape(-1)
    if a.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {np.shape(v)}")
    return a


def fnd_qp(ctrl, q, dq, x_d, dx_d, ddx_d, tau_min=None, tau_max=None, metric="fnd", F_ext=None,
           tau_ext=None, alpha=0, K=None, D=None, warm_start=True, joint_limits=None, settings=None,
           return_info=False):
    """Torque-limited FND (metric "fnd", W = Ω_d) or inverse dynamics #1 (metric "identity", W = I) by OSQP.

    τ bounds default to ±effort (URDF). `joint_limits` = dict(horizon=h, q_min=, q_max=, dq_max=) (missing
    limits from the URDF) turns joint position/velocity limits into q̈ bounds (docs/qp.md); off by default.
    `settings` override PYTHON_SETTINGS (a new OSQP instance is made per distinct settings); the extra key
    `fndgen_polish` (default True) switches the active-set polish.
    Returns (τ, status) (and OSQP's result if return_info); never raises on bad numbers, see the module doc."""
    if metric not in METRICS:
        raise ValueError(f"unknown QP metric {metric!r} (known: {', '.join(METRICS)})")
    if alpha not in (0, 1):
        raise ValueError(f"alpha must be 0 or 1 (25), got {alpha!r}")
    n = ctrl.n
    lo0, hi0 = default_tau_limits(ctrl.manifest)
    tau_min = lo0 if tau_min is None else _vec(tau_min, n, "tau_min")
    tau_max = hi0 if tau_max is None else _vec(tau_max, n, "tau_max")
    q, dq = _vec(q, n, "q"), _vec(dq, n, "dq")
    K, D = ctrl._gains(K, D)
    args = [q, dq, _vec(x_d, n, "x_d"), _vec(dx_d, n, "dx_d"), _vec(ddx_d, n, "ddx_d"),
            ctrl._zeros(F_ext), ctrl._zeros(tau_ext), float(alpha), K, D]

    def fail(status, res=None):
        g = ctrl.functions["gravity"](q) if np.all(np.isfinite(q)) else np.zeros(n)
        out = safe_torque(g, tau_min, tau_max)
        return (out, status, res) if return_info else (out, status)

    if not all(np.all(np.isfinite(a)) for a in args):
        return fail(NONFINITE)
    if np.any(np.isnan(tau_min)) or np.any(np.isnan(tau_max)) or np.any(tau_min > tau_max):
        return fail(INVALID_BOUNDS)
    Px, qv, Ax, l, u, h = ctrl.functions[f"qp_{metric}_data"](*args, tau_min, tau_max)
    if not all(np.all(np.isfinite(v)) for v in (Px, qv, Ax, l, u, h)):
        return fail(NONFINITE)
    if joint_limits:
        js = ctrl.manifest["joints"]
        jl = dict(joint_limits)
        lo, hi = acceleration_bounds(q, dq, jl.get("horizon"),
                                     jl.get("q_min", [-np.inf if j["lower"] is None else j["lower"] for j in js]),
                                     jl.get("q_max", [np.inf if j["upper"] is None else j["upper"] for j in js]),
                                     jl.get("dq_max", [j["velocity"] for j in js]))
        l, u = l.copy(), u.copy()
        l[n:], u[n:] = lo, hi
    opts = {**PYTHON_SETTINGS, **(settings or {})}
    key = (metric, tuple(sorted(opts.items())))
    cache = _python_solvers.setdefault(ctrl, {})
    if key not in cache:
        cache[key] = _PySolver(_pattern_of(ctrl), {k: v for k, v in opts.items() if k != "fndgen_polish"})
    try:
        res = cache[key].solve(Px, qv, Ax, l, u, warm_start)
    except Exception:  # OSQP rejected the data (e.g. non-quasidefinite KKT)
        cache.pop(key, None)
        return fail(SOLVER_ERROR)
    status = {1: SOLVED, 2: SOLVED_INACCURATE, 7: MAX_ITER, 8: MAX_ITER}.get(res.info.status_val, INFEASIBLE)
    if res.info.status_val not in (1, 2, 3, 4, 5, 6, 7, 8):
        status = SOLVER_ERROR
    if status in (INFEASIBLE, SOLVER_ERROR) or not np.all(np.isfinite(res.x)):
        return fail(status if status != SOLVED else SOLVER_ERROR, res)
    pattern = _pattern_of(ctrl)
    A = laws_dense(pattern["A"], Ax)
    x = res.x
    if opts.get("fndgen_polish", True):
        P = laws_dense(pattern["P"], Px)
        xs = polish(P + np.triu(P, 1).T, qv, A, l, u, res.x, res.y)
        if xs is not None:
            x, status = xs, SOLVED
        res.fndgen_polished = xs is not None
    tau = np.clip(A[:n] @ x + h, tau_min, tau_max)   # τ = Mq̈ + h (1), clipped against round-off
    return (tau, status, res) if return_info else (tau, status)


# --------------------------------------------------------------------------------------- C emission
def _c_ints(v) -> str:
    return "{" + ", ".join(str(int(x)) for x in v) + "}"


def _c_doubles(v) -> str:
    return "{" + ", ".join(repr(float(x)) for x in v) + "}"


def _osqp_setup(pattern: dict, settings: dict):
    return _PySolver(pattern, {**settings, "polishing": False}).solver


def _entry(manifest: dict, name: str) -> dict:
    for e in manifest["entry_points"]:
        if e["name"] == name:
            return e
    raise FndgenError(f"the build has no entry point '{name}' (add fndgen.laws.qp.entry_points to the laws)")


_DATE = re.compile(r"^( \* This file was autogenerated by OSQP)[^\n]*$", re.M)


def emit_solver(outdir, name: str, patterns: dict, manifest: dict, settings: dict | None = None) -> dict:
    """Write the embedded solver into `<outdir>/qp/`; return the manifest's "qp" entry (JSON).

    `patterns` is `fndgen.laws.qp.qp_patterns(spec)`; `manifest` the build's manifest (for the work sizes
    of the QP-data kernels and the joint limits)."""
    import osqp  # noqa: F401  (fail early with a clear import error)

    outdir = Path(outdir)
    qpdir = outdir / QP_DIR
    if qpdir.exists():
        shutil.rmtree(qpdir)
    pattern = patterns["pattern"]
    opts = {**EMBEDDED_SETTINGS, **(settings or {})}
    solver = _osqp_setup(pattern, opts)
    prefix = f"{name}_qp_"
    solver.codegen(str(qpdir / "osqp"), parameters="matrices", extension_name=None, prefix=prefix,
                   force_rewrite=True)
    for junk in ("emosqp.c", "Makefile"):
        (qpdir / "osqp" / junk).unlink(missing_ok=True)
    for f in (qpdir / "osqp").glob(f"{prefix}workspace.*"):  # reproducible output: no timestamp
        f.write_text(_DATE.sub(r"\1.", f.read_text()))
    work = {m: _entry(manifest, f"qp_{m}_data")["work"] for m in METRICS}
    work["gravity"] = _entry(manifest, "gravity")["work"]
    joints = manifest["joints"]
    (qpdir / f"{name}_qp.h").write_text(_c_header(name, manifest["dof"]))
    (qpdir / f"{name}_qp.c").write_text(_c_source(name, manifest["dof"], pattern, work, patterns, joints,
                                                           opts.get("rho", 0.1)))
    osqp_sources = sorted(str(p.relative_to(outdir)) for p in (qpdir / "osqp" / "src").glob("*.c"))
    sources = osqp_sources + [f"{QP_DIR}/osqp/{prefix}workspace.c", f"{QP_DIR}/{name}_qp.c"]
    kernels = [f"{name}_qp_fnd_data.c", f"{name}_qp_identity_data.c", f"{name}_gravity.c"]
    includes = [f"{QP_DIR}/osqp/inc/public", f"{QP_DIR}/osqp/inc/private", f"{QP_DIR}/osqp", QP_DIR, "."]
    (qpdir / "CMakeLists.txt").write_text(_cmake(name, sources, kernels, includes))
    info = {**patterns, "sources": sources, "kernel_sources": kernels, "includes": includes,
            "library": qp_library_name(name), "header": f"{QP_DIR}/{name}_qp.h",
            "settings": {k: v for k, v in opts.items() if k != "verbose"},
            "osqp_version": _osqp_version(), "status_names": list(STATUS_NAMES)}
    (qpdir / QP_INFO).write_text(json.dumps(info, indent=2) + "\n")
    return info


def _osqp_version() -> str:
    import importlib.metadata
    return importlib.metadata.version("osqp")


def qp_library_name(name: str) -> str:
    return f"lib{name}_qp.so"


def _cmake(name, sources, kernels, includes) -> str:
    src = "\n".join(f"  ${{CMAKE_CURRENT_SOURCE_DIR}}/../{s}" for s in sources + kernels)
    inc = " ".join(f"${{CMAKE_CURRENT_SOURCE_DIR}}/../{i}" for i in includes)
    return f"""# Generated by fndgen: static library `{name}_qp` (torque-limited FND, embedded OSQP; C99, libm).
# One solver instance per binary (static OSQP workspace, not re-entrant). add_subdirectory(<build>/qp).
cmake_minimum_required(VERSION 3.13)
project({name}_qp C)
add_library({name}_qp STATIC
{src}
)
set_target_properties({name}_qp PROPERTIES C_STANDARD 99 POSITION_INDEPENDENT_CODE ON)
target_include_directories({name}_qp PUBLIC {inc})
find_library(M_LIBRARY m)
if(M_LIBRARY)
  target_link_libraries({name}_qp PUBLIC ${{M_LIBRARY}})
endif()
"""


def _c_header(name: str, n: int) -> str:
    N = name.upper()
    proto_args = (f"const double q[{n}], const double dq[{n}], const double x_d[{n}], const double dx_d[{n}], "
                  f"const double ddx_d[{n}], const double F_ext[{n}], const double tau_ext[{n}], double alpha, "
                  f"const double K[{n * n}], const double D[{n * n}], const double tau_min[{n}], "
                  f"const double tau_max[{n}], double tau[{n}], int* status")
    return f"""/* {name}: torque-limited FND as a QP solved by an embedded OSQP (fndgen, docs/qp.md). */
/* min 1/2 |J ddq + Jdot dq - a*|^2_W  s.t.  tau = M ddq + C dq + g - alpha tau_ext (tau eliminated), */
/* tau_min <= tau <= tau_max, optional ddq bounds from joint limits. Matrices column-major. */
/* NOT re-entrant: the OSQP workspace and the settings below are static data, one instance per build. */
#ifndef {N}_QP_H
#define {N}_QP_H

#ifdef __cplusplus
extern "C" {{
#endif

#define {N}_QP_SOLVED 0            /* tau: the QP optimum */
#define {N}_QP_SOLVED_INACCURATE 1 /* tau: OSQP's inaccurate solution, clipped to the bounds */
#define {N}_QP_MAX_ITER 2          /* tau: last iterate, clipped to the bounds */
#define {N}_QP_INFEASIBLE 3        /* tau: safe output (see below) */
#define {N}_QP_INVALID_BOUNDS 4    /* tau_min > tau_max or NaN bound: safe output */
#define {N}_QP_NONFINITE 5         /* NaN/inf input or QP data: safe output */
#define {N}_QP_SOLVER_ERROR 6      /* OSQP rejected the update: safe output */
/* Safe output: g(q) clipped to [tau_min, tau_max]; 0 where g is not finite; 0 for invalid bound pairs. */

/* W = Omega_d, a* of the FND closed loop (28)/(29): equals the FND law (25) when no bound is active. */
/* Returns *status (0 when solved); status may be NULL. */
int {name}_fnd_qp({proto_args});
/* W = I, a* = ddx_d + alpha F_ext - D dx~ - K x~: inverse dynamics #1 when no bound is active. */
int {name}_identity_qp({proto_args});

/* +-effort of the URDF (1e30 where the URDF gives none). */
void {name}_qp_default_tau_limits(double tau_min[{n}], double tau_max[{n}]);
/* Joint position/velocity limits as ddq bounds over a horizon h (docs/qp.md); h <= 0 turns them off
   (the default). NULL arrays take the URDF limits. Returns 0, or 1 for a NaN horizon. */
int {name}_qp_set_joint_limits(double horizon, const double* q_min, const double* q_max, const double* dq_max);
/* OSQP tolerances / iteration limit (values <= 0 keep the current), warm start between calls (0/1),
   active-set polish (0/1, docs/qp.md). */
void {name}_qp_set_settings(double eps_abs, double eps_rel, int max_iter, int warm_start, int polish);
/* Last solve: OSQP iterations, OSQP status_val, polish accepted (0/1), primal and dual residual. */
void {name}_qp_last_info(int* iterations, int* osqp_status, int* polished, double* prim_res, double* dual_res);

#ifdef __cplusplus
}}
#endif
#endif /* {N}_QP_H */
"""


def _c_source(name, n, pattern, work, patterns, joints, rho0) -> str:
    nz, m, nnzP, nnzA = pattern["nz"], pattern["m"], pattern["P"]["nnz"], pattern["A"]["nnz"]
    big = OSQP_INFTY
    finite = lambda v: v is not None and np.isfinite(v) and abs(v) < big  # noqa: E731  (None: continuous joint)
    q_lo = [j["lower"] if finite(j["lower"]) else -big for j in joints]
    q_hi = [j["upper"] if finite(j["upper"]) else big for j in joints]
    v_hi = [j["velocity"] if np.isfinite(j["velocity"]) and 0 < j["velocity"] < big else big for j in joints]
    kkt = nz + m  # upper bound of the polish system size
    ws = {k: {kk: max(1, int(vv)) for kk, vv in w.items()} for k, w in work.items()}
    kernels = []
    for metric in METRICS:
        w = ws[metric]
        kernels.append(f"""
static int data_{metric}(const double* in[12]) {{
  const casadi_real* arg[{w['arg']}];
  casadi_real* res[{w['res']}];
  static casadi_int iw[{w['iw']}];
  static casadi_real w[{w['w']}];
  int i;
  for (i = 0; i < 12; ++i) arg[i] = in[i];
  res[0] = Px; res[1] = qv; res[2] = Ax; res[3] = lv; res[4] = uv; res[5] = hv;
  return {name}_qp_{metric}_data_kernel(arg, res, iw, w, 0);
}}""")
    wg = ws["gravity"]
    return f"""/* Torque-limited FND with an embedded OSQP (generated by fndgen; docs/qp.md). Not re-entrant. */
#include <math.h>
#include <string.h>
#include "osqp.h"
#include "{name}_qp_workspace.h"
#include "{name}_qp.h"
#include "{name}_qp_fnd_data.h"
#include "{name}_qp_identity_data.h"
#include "{name}_gravity.h"

#if defined(__GNUC__)
#define API __attribute__((visibility("default")))
#else
#define API
#endif

#define NV {n}     /* joints */
#define NZ {nz}    /* decision variables ddq (tau = M ddq + h eliminated, docs/qp.md) */
#define NC {m}     /* constraint rows: torque (M ddq in [tau_min - h, tau_max - h]), acceleration */
#define NNZP {nnzP}
#define NNZA {nnzA}
#define NK {kkt}   /* largest polish system */
#define INFTY {big!r}
#define RHO0 {float(rho0)!r}

static const int P_indptr[NZ + 1] = {_c_ints(pattern['P']['indptr'])};
static const int P_indices[NNZP] = {_c_ints(pattern['P']['indices'])};
static const int A_indptr[NZ + 1] = {_c_ints(pattern['A']['indptr'])};
static const int A_indices[NNZA] = {_c_ints(pattern['A']['indices'])};
static const double TAU_MIN0[NV] = {_c_doubles(patterns['tau_min'])};
static const double TAU_MAX0[NV] = {_c_doubles(patterns['tau_max'])};
static const double Q_MIN0[NV] = {_c_doubles(q_lo)};
static const double Q_MAX0[NV] = {_c_doubles(q_hi)};
static const double DQ_MAX0[NV] = {_c_doubles(v_hi)};

/* Static state (one instance per build): QP data, limits, settings, last info. */
static double Px[NNZP], qv[NZ], Ax[NNZA], lv[NC], uv[NC], hv[NV];
static double horizon = 0.0, q_min[NV], q_max[NV], dq_max[NV];
static int limits_set = 0, polish_on = 1, last_iter = 0, last_osqp = 0, last_polished = 0;
static double last_prim = 0.0, last_dual = 0.0;
static double Kd[NK * NK], rhs[NK], zp[NZ];
static int piv[NK], act[NC], side[NC];
{''.join(kernels)}

static int gravity(const double q[NV], double g[NV]) {{
  const casadi_real* arg[{wg['arg']}];
  casadi_real* res[{wg['res']}];
  static casadi_int iw[{wg['iw']}];
  static casadi_real w[{wg['w']}];
  arg[0] = q; res[0] = g;
  return {name}_gravity_kernel(arg, res, iw, w, 0);
}}

static int all_finite(const double* v, int k) {{
  int i;
  for (i = 0; i < k; ++i) if (!isfinite(v[i])) return 0;
  return 1;
}}

static double clip(double v, double lo, double hi) {{ return v < lo ? lo : (v > hi ? hi : v); }}

static void safe_output(const double q[NV], const double lo[NV], const double hi[NV], double tau[NV]) {{
  double g[NV];
  int i;
  for (i = 0; i < NV; ++i) g[i] = 0.0;
  if (all_finite(q, NV)) gravity(q, g);
  for (i = 0; i < NV; ++i) {{
    double gi = isfinite(g[i]) ? g[i] : 0.0;
    int valid = !(isnan(lo[i]) || isnan(hi[i])) && lo[i] <= hi[i];
    tau[i] = valid ? clip(gi, lo[i], hi[i]) : 0.0;
  }}
}}

API void {name}_qp_default_tau_limits(double tau_min[NV], double tau_max[NV]) {{
  int i;
  for (i = 0; i < NV; ++i) {{ tau_min[i] = TAU_MIN0[i]; tau_max[i] = TAU_MAX0[i]; }}
}}

API int {name}_qp_set_joint_limits(double h, const double* qmn, const double* qmx, const double* vmx) {{
  int i;
  if (isnan(h)) return 1;
  horizon = h > 0 ? h : 0.0;
  for (i = 0; i < NV; ++i) {{
    q_min[i] = qmn ? qmn[i] : Q_MIN0[i];
    q_max[i] = qmx ? qmx[i] : Q_MAX0[i];
    dq_max[i] = vmx ? vmx[i] : DQ_MAX0[i];
  }}
  limits_set = 1;
  return 0;
}}

API void {name}_qp_set_settings(double eps_abs, double eps_rel, int max_iter, int warm_start, int polish) {{
  OSQPSettings* s = {name}_qp_solver.settings;
  if (eps_abs > 0) s->eps_abs = eps_abs;
  if (eps_rel > 0) s->eps_rel = eps_rel;
  if (max_iter > 0) s->max_iter = max_iter;
  s->warm_starting = warm_start ? 1 : 0;
  polish_on = polish ? 1 : 0;
}}

API void {name}_qp_last_info(int* iterations, int* osqp_status, int* polished, double* prim, double* dual) {{
  if (iterations) *iterations = last_iter;
  if (osqp_status) *osqp_status = last_osqp;
  if (polished) *polished = last_polished;
  if (prim) *prim = last_prim;
  if (dual) *dual = last_dual;
}}

/* ddq bounds of docs/qp.md: q + h dq + h^2/2 ddq in [q_min, q_max], dq + h ddq in [-dq_max, dq_max];
   absent limits (|v| >= 1e30, dq_max <= 0) do not bound; an empty intersection keeps the velocity rule. */
static void acceleration_bounds(const double q[NV], const double dq[NV]) {{
  int i;
  for (i = 0; i < NV; ++i) {{
    double lo = -INFTY, hi = INFTY, lov = -INFTY, hiv = INFTY, h = horizon;
    if (h > 0) {{
      if (dq_max[i] > 0 && dq_max[i] < INFTY) {{ lov = (-dq_max[i] - dq[i]) / h; hiv = (dq_max[i] - dq[i]) / h; }}
      lo = lov; hi = hiv;
      if (isfinite(q_min[i]) && fabs(q_min[i]) < INFTY) {{
        double b = 2.0 * (q_min[i] - q[i] - h * dq[i]) / (h * h); if (b > lo) lo = b; }}
      if (isfinite(q_max[i]) && fabs(q_max[i]) < INFTY) {{
        double b = 2.0 * (q_max[i] - q[i] - h * dq[i]) / (h * h); if (b < hi) hi = b; }}
      if (lo > hi) {{ lo = lov; hi = hiv; }}
    }}
    lv[NV + i] = clip(lo, -INFTY, INFTY);
    uv[NV + i] = clip(hi, -INFTY, INFTY);
  }}
}}

/* Active-set polish (docs/qp.md): guess the active rows from OSQP's (x, y) as OSQP's own polish does,
   solve the equality-constrained KKT system [P A_a'; A_a 0] densely (LU, partial pivoting, two steps of
   iterative refinement) and accept the point only if it is primal feasible and the multipliers have the
   right signs, i.e. only if it satisfies the KKT conditions of the QP. */
static double row_times(int r, const double* x) {{
  int j, k; double s = 0.0;
  for (j = 0; j < NZ; ++j)
    for (k = A_indptr[j]; k < A_indptr[j + 1]; ++k) if (A_indices[k] == r) s += Ax[k] * x[j];
  return s;
}}

static void kkt_matvec(int na, const double* v, double* out) {{  /* out = [P A_a'; A_a 0] v */
  int i, j, k, dim = NZ + na;
  for (i = 0; i < dim; ++i) out[i] = 0.0;
  for (j = 0; j < NZ; ++j)
    for (k = P_indptr[j]; k < P_indptr[j + 1]; ++k) {{
      int r = P_indices[k];
      out[r] += Px[k] * v[j];
      if (r != j) out[j] += Px[k] * v[r];
    }}
  for (i = 0; i < na; ++i)
    for (j = 0; j < NZ; ++j)
      for (k = A_indptr[j]; k < A_indptr[j + 1]; ++k)
        if (A_indices[k] == act[i]) {{ out[NZ + i] += Ax[k] * v[j]; out[j] += Ax[k] * v[NZ + i]; }}
}}

static int lu_solve(int dim, double* b) {{
  int i, j, k;
  for (i = 0; i < dim; ++i) {{
    int p = piv[i]; double t = b[p]; b[p] = b[i]; b[i] = t;
    for (j = 0; j < i; ++j) b[i] -= Kd[i + j * dim] * b[j];
  }}
  for (i = dim - 1; i >= 0; --i) {{
    for (k = i + 1; k < dim; ++k) b[i] -= Kd[i + k * dim] * b[k];
    b[i] /= Kd[i + i * dim];
  }}
  return 0;
}}

static int polish(const double* x, const double* y, double* xout) {{
  int i, j, k, na = 0, dim, it;
  double sol[NK], res[NK], scale = 0.0;
  for (i = 0; i < NC; ++i) {{
    double z = row_times(i, x);
    if (lv[i] == uv[i]) {{ side[na] = 0; act[na++] = i; }}
    else if (uv[i] < INFTY && uv[i] - z < y[i]) {{ side[na] = 1; act[na++] = i; }}
    else if (lv[i] > -INFTY && z - lv[i] < -y[i]) {{ side[na] = -1; act[na++] = i; }}
  }}
  dim = NZ + na;
  if (dim > NK) return 0;
  for (i = 0; i < dim * dim; ++i) Kd[i] = 0.0;
  for (j = 0; j < NZ; ++j)
    for (k = P_indptr[j]; k < P_indptr[j + 1]; ++k) {{
      int r = P_indices[k];
      Kd[r + j * dim] = Px[k]; Kd[j + r * dim] = Px[k];
    }}
  for (i = 0; i < na; ++i)
    for (j = 0; j < NZ; ++j)
      for (k = A_indptr[j]; k < A_indptr[j + 1]; ++k)
        if (A_indices[k] == act[i]) {{ Kd[NZ + i + j * dim] = Ax[k]; Kd[j + (NZ + i) * dim] = Ax[k]; }}
  for (i = 0; i < dim * dim; ++i) if (fabs(Kd[i]) > scale) scale = fabs(Kd[i]);
  if (!(scale > 0)) return 0;
  for (k = 0; k < dim; ++k) {{  /* LU with partial pivoting, in place (unit lower L) */
    int p = k; double best = fabs(Kd[k + k * dim]);
    for (i = k + 1; i < dim; ++i) if (fabs(Kd[i + k * dim]) > best) {{ best = fabs(Kd[i + k * dim]); p = i; }}
    if (!(best > 1e-13 * scale)) return 0;
    piv[k] = p;
    if (p != k) for (j = 0; j < dim; ++j) {{ double t = Kd[k + j * dim]; Kd[k + j * dim] = Kd[p + j * dim]; Kd[p + j * dim] = t; }}
    for (i = k + 1; i < dim; ++i) {{
      double f = Kd[i + k * dim] / Kd[k + k * dim];
      Kd[i + k * dim] = f;
      for (j = k + 1; j < dim; ++j) Kd[i + j * dim] -= f * Kd[k + j * dim];
    }}
  }}
  for (i = 0; i < NZ; ++i) rhs[i] = -qv[i];
  for (i = 0; i < na; ++i) {{
    int r = act[i];
    rhs[NZ + i] = side[i] > 0 ? uv[r] : lv[r];
  }}
  for (i = 0; i < dim; ++i) sol[i] = rhs[i];
  lu_solve(dim, sol);
  for (it = 0; it < 2; ++it) {{  /* iterative refinement */
    kkt_matvec(na, sol, res);
    for (i = 0; i < dim; ++i) res[i] = rhs[i] - res[i];
    lu_solve(dim, res);
    for (i = 0; i < dim; ++i) sol[i] += res[i];
  }}
  if (!all_finite(sol, dim)) return 0;
  for (i = 0; i < NC; ++i) {{  /* primal feasibility */
    double z = row_times(i, sol), tol = 1e-9 * (1.0 + fabs(lv[i] > -INFTY ? lv[i] : 0) + fabs(uv[i] < INFTY ? uv[i] : 0) + fabs(z));
    if (z < lv[i] - tol || z > uv[i] + tol) return 0;
  }}
  {{ double ymax = 1.0;  /* multiplier signs: upper-active >= 0, lower-active <= 0 (OSQP's convention) */
    for (i = 0; i < na; ++i) if (fabs(sol[NZ + i]) > ymax) ymax = fabs(sol[NZ + i]);
    for (i = 0; i < na; ++i) {{
      if (side[i] > 0 && sol[NZ + i] < -1e-9 * ymax) return 0;
      if (side[i] < 0 && sol[NZ + i] > 1e-9 * ymax) return 0;
    }}
  }}
  for (i = 0; i < NZ; ++i) xout[i] = sol[i];
  return 1;
}}

static int solve(int metric, const double* q, const double* dq, const double* x_d, const double* dx_d,
                 const double* ddx_d, const double* F_ext, const double* tau_ext, double alpha,
                 const double* K, const double* D, const double* tau_min, const double* tau_max,
                 double* tau, int* status) {{
  const double* in[12];
  int i, st, flag;
  OSQPSolver* s = &{name}_qp_solver;
  last_iter = 0; last_osqp = 0; last_polished = 0; last_prim = last_dual = NAN;
  in[0] = q; in[1] = dq; in[2] = x_d; in[3] = dx_d; in[4] = ddx_d; in[5] = F_ext; in[6] = tau_ext;
  in[7] = &alpha; in[8] = K; in[9] = D; in[10] = tau_min; in[11] = tau_max;
  if (!limits_set) {name}_qp_set_joint_limits(0.0, 0, 0, 0);
  st = {name.upper()}_QP_SOLVED;
  for (i = 0; i < NV; ++i)
    if (isnan(tau_min[i]) || isnan(tau_max[i]) || tau_min[i] > tau_max[i]) st = {name.upper()}_QP_INVALID_BOUNDS;
  if (!(all_finite(q, NV) && all_finite(dq, NV) && all_finite(x_d, NV) && all_finite(dx_d, NV) &&
        all_finite(ddx_d, NV) && all_finite(F_ext, NV) && all_finite(tau_ext, NV) && isfinite(alpha) &&
        all_finite(K, NV * NV) && all_finite(D, NV * NV))) st = {name.upper()}_QP_NONFINITE;
  if (st == {name.upper()}_QP_SOLVED) {{
    if (metric == 0) data_fnd(in); else data_identity(in);
    if (!(all_finite(Px, NNZP) && all_finite(qv, NZ) && all_finite(Ax, NNZA) && all_finite(lv, NC) &&
          all_finite(uv, NC) && all_finite(hv, NV))) st = {name.upper()}_QP_NONFINITE;
  }}
  if (st == {name.upper()}_QP_SOLVED) {{
    acceleration_bounds(q, dq);
    flag = osqp_update_data_mat(s, Px, OSQP_NULL, NNZP, Ax, OSQP_NULL, NNZA);
    if (!flag) flag = osqp_update_data_vec(s, qv, lv, uv);
    if (!flag) flag = osqp_update_rho(s, RHO0);  /* the previous problem's adapted rho is no guide */
    if (!flag) {{
      if (!s->settings->warm_starting) osqp_cold_start(s);
      flag = osqp_solve(s);
    }}
    if (flag) st = {name.upper()}_QP_SOLVER_ERROR;
    else {{
      int v = (int)s->info->status_val;
      const double* x = s->solution->x;
      last_iter = (int)s->info->iter; last_osqp = v; last_prim = s->info->prim_res; last_dual = s->info->dual_res;
      if (v == OSQP_SOLVED) st = {name.upper()}_QP_SOLVED;
      else if (v == OSQP_SOLVED_INACCURATE) st = {name.upper()}_QP_SOLVED_INACCURATE;
      else if (v == OSQP_MAX_ITER_REACHED || v == OSQP_TIME_LIMIT_REACHED) st = {name.upper()}_QP_MAX_ITER;
      else if (v >= OSQP_PRIMAL_INFEASIBLE && v <= OSQP_DUAL_INFEASIBLE_INACCURATE) st = {name.upper()}_QP_INFEASIBLE;
      else st = {name.upper()}_QP_SOLVER_ERROR;
      if (st <= {name.upper()}_QP_MAX_ITER && all_finite(x, NZ)) {{
        if (polish_on && polish(x, s->solution->y, zp)) {{ x = zp; last_polished = 1; st = {name.upper()}_QP_SOLVED; }}
        for (i = 0; i < NV; ++i) {{  /* tau = M ddq + h (1); M[i][j] = Ax[A_indptr[j] + i] */
          double t = hv[i];
          int j;
          for (j = 0; j < NV; ++j) t += Ax[A_indptr[j] + i] * x[j];
          tau[i] = clip(t, tau_min[i], tau_max[i]);
        }}
      }} else if (st <= {name.upper()}_QP_MAX_ITER) st = {name.upper()}_QP_SOLVER_ERROR;
    }}
  }}
  if (st > {name.upper()}_QP_MAX_ITER) {{
    safe_output(q, tau_min, tau_max, tau);
    osqp_cold_start(s);  /* do not warm start from a failed solve */
  }}
  if (status) *status = st;
  return st;
}}

API int {name}_fnd_qp(const double q[NV], const double dq[NV], const double x_d[NV], const double dx_d[NV],
    const double ddx_d[NV], const double F_ext[NV], const double tau_ext[NV], double alpha,
    const double K[NV * NV], const double D[NV * NV], const double tau_min[NV], const double tau_max[NV],
    double tau[NV], int* status) {{
  return solve(0, q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D, tau_min, tau_max, tau, status);
}}

API int {name}_identity_qp(const double q[NV], const double dq[NV], const double x_d[NV], const double dx_d[NV],
    const double ddx_d[NV], const double F_ext[NV], const double tau_ext[NV], double alpha,
    const double K[NV * NV], const double D[NV * NV], const double tau_min[NV], const double tau_max[NV],
    double tau[NV], int* status) {{
  return solve(1, q, dq, x_d, dx_d, ddx_d, F_ext, tau_ext, alpha, K, D, tau_min, tau_max, tau, status);
}}
"""


def compile_qp_library(outdir, manifest: dict, target: Path | None = None) -> Path:
    """Compile `<outdir>/qp/` and the QP-data kernels into `lib<name>_qp.so` (hidden symbols except the API)."""
    from .codegen import optimisation_flag

    outdir = Path(outdir)
    info = manifest.get("qp") or json.loads((outdir / QP_DIR / QP_INFO).read_text())
    cc = toolchain.compiler("c")
    target = Path(target) if target else outdir / info["library"]
    inc = [f"-I{outdir / i}" for i in info["includes"]]
    base = [cc, "-std=c99", "-fPIC", "-fvisibility=hidden", *inc]
    commands = [([*base, optimisation_flag(outdir / s) if s in info["kernel_sources"] else "-O2"], outdir / s)
                for s in info["sources"] + info["kernel_sources"]]
    return toolchain.build_shared_library(commands, target, "the QP library")


def add_to_build(outdir, spec, manifest: dict, compile: bool = True, settings: dict | None = None) -> dict:
    """Emit the solver into a build folder whose manifest has the qp_* entry points, record it in
    manifest.json (key "qp") and optionally compile lib<name>_qp.so. Returns the updated manifest."""
    from .codegen import MANIFEST

    outdir = Path(outdir)
    manifest = dict(manifest)
    manifest["qp"] = emit_solver(outdir, spec.name, qp_patterns(spec), manifest, settings)
    (outdir / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
    if compile:
        compile_qp_library(outdir, manifest)
    return manifest


# --------------------------------------------------------------------------------------- ctypes on the C
_D = ctypes.POINTER(ctypes.c_double)


class EmbeddedQP:
    """The emitted C solver of a build folder (lib<name>_qp.so; compiled on first use if missing)."""

    def __init__(self, folder, manifest: dict | None = None):
        from .codegen import MANIFEST

        self.path = Path(folder)
        self.manifest = manifest or json.loads((self.path / MANIFEST).read_text())
        if "qp" not in self.manifest:
            raise FndgenError(f"{self.path}: the build has no QP solver (fndgen build --qp)")
        self.name, self.n = self.manifest["name"], self.manifest["dof"]
        lib = self.path / self.manifest["qp"]["library"]
        if not lib.exists():
            compile_qp_library(self.path, self.manifest)
        self._lib = ctypes.CDLL(os.fspath(lib))
        args = [_D] * 7 + [ctypes.c_double] + [_D] * 5 + [ctypes.POINTER(ctypes.c_int)]
        self._solve = {}
        for metric in METRICS:
            f = getattr(self._lib, f"{self.name}_{metric}_qp")
            f.restype, f.argtypes = ctypes.c_int, args
            self._solve[metric] = f
        getattr(self._lib, f"{self.name}_qp_set_joint_limits").restype = ctypes.c_int
        getattr(self._lib, f"{self.name}_qp_set_joint_limits").argtypes = [ctypes.c_double, _D, _D, _D]
        getattr(self._lib, f"{self.name}_qp_set_settings").argtypes = [ctypes.c_double, ctypes.c_double, ctypes.c_int,
                                                              ctypes.c_int, ctypes.c_int]
        self.K0 = np.array(self.manifest["default_gains"]["K"])
        self.D0 = np.array(self.manifest["default_gains"]["D"])

    def default_tau_limits(self):
        lo, hi = np.zeros(self.n), np.zeros(self.n)
        getattr(self._lib, f"{self.name}_qp_default_tau_limits")(lo.ctypes.data_as(_D), hi.ctypes.data_as(_D))
        return lo, hi

    def set_settings(self, eps_abs=0.0, eps_rel=0.0, max_iter=0, warm_start=True, polish=True):
        getattr(self._lib, f"{self.name}_qp_set_settings")(eps_abs, eps_rel, int(max_iter), int(warm_start), int(polish))

    def set_joint_limits(self, horizon, q_min=None, q_max=None, dq_max=None):
        arrs = [None if a is None else np.ascontiguousarray(a, float) for a in (q_min, q_max, dq_max)]
        ptrs = [ctypes.cast(None, _D) if a is None else a.ctypes.data_as(_D) for a in arrs]
        return getattr(self._lib, f"{self.name}_qp_set_joint_limits")(float(horizon), *ptrs)

    def last_info(self):
        it, st, pol = ctypes.c_int(), ctypes.c_int(), ctypes.c_int()
        pr, du = ctypes.c_double(), ctypes.c_double()
        getattr(self._lib, f"{self.name}_qp_last_info")(ctypes.byref(it), ctypes.byref(st), ctypes.byref(pol),
                                               ctypes.byref(pr), ctypes.byref(du))
        return dict(iterations=it.value, osqp_status=st.value, polished=bool(pol.value), prim_res=pr.value,
                    dual_res=du.value)

    def solve(self, q, dq, x_d, dx_d, ddx_d, tau_min=None, tau_max=None, metric="fnd", F_ext=None,
              tau_ext=None, alpha=0, K=None, D=None):
        n = self.n
        if tau_min is None or tau_max is None:
            lo, hi = self.default_tau_limits()
            tau_min = lo if tau_min is None else tau_min
            tau_max = hi if tau_max is None else tau_max
        z = np.zeros(n)
        vecs = [q, dq, x_d, dx_d, ddx_d, z if F_ext is None else F_ext, z if tau_ext is None else tau_ext]
        mats = [self.K0 if K is None else K, self.D0 if D is None else D]
        keep = [np.ascontiguousarray(np.reshape(np.asarray(v, float), n)) for v in vecs]
        keep += [np.asfortranarray(np.asarray(m, float)).reshape(-1, order="F").copy() for m in mats]
        keep += [np.ascontiguousarray(np.reshape(np.asarray(v, float), n)) for v in (tau_min, tau_max)]
        ptrs = [a.ctypes.data_as(_D) for a in keep]
        tau, status = np.zeros(n), ctypes.c_int(-1)
        ret = self._solve[metric](*ptrs[:7], float(alpha), *ptrs[7:], tau.ctypes.data_as(_D), ctypes.byref(status))
        assert ret == status.value
        return tau, status.value
