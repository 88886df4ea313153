#!/usr/bin/env python3
"""The τ form of the torque-limited QP against the q̈ form that fndgen emits, both with OSQP (docs/qp.md,
"Latency", levers): OSQP iterations per solve, warm started, on the states of benchmarks/qp_latency.py.

q̈ form (emitted): min ½q̈ᵀPq̈ + qᵀq̈ s.t. [M; I] q̈ ∈ [τ_min − h, τ_max − h; ±∞]. τ form: q̈ = M⁻¹(τ − h) gives
P_τ = M⁻ᵀPM⁻¹, q_τ = M⁻ᵀq − P_τh and the box τ ∈ [τ_min, τ_max] (A = I, constant: only P and q change).
Both from the build's `qp_fnd_data`, with the Python path's settings (fndgen.runtime.qp.PYTHON_SETTINGS: eps 1e-7,
ρ 0.1 reset per solve, adaptive ρ, OSQP's scaling), no polish. "τ error" is max |τ − τ*| / (1 + |τ*|)
against the KKT-verified active-set polish of the q̈ form (fndgen.runtime.qp.polish), where it is accepted.

    python benchmarks/qp_tau_form.py [--robots lwr7 upper17] [--build-root DIR] [--states 1000]
Prints a Markdown table on stdout.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import latency  # noqa: E402
import qp_latency  # noqa: E402
import fndgen  # noqa: E402
from fndgen.codegen import qp as qp_emit  # noqa: E402
from fndgen.runtime import qp  # noqa: E402
from fndgen.laws.qp import dense  # noqa: E402


class TauForm:
    """OSQP on the τ form: P_τ (dense upper triangle) and A = I."""

    def __init__(self, n):
        import osqp
        import scipy.sparse as sp

        self.iu = np.triu_indices(n)
        self.iu = tuple(ix[np.lexsort((self.iu[0], self.iu[1]))] for ix in self.iu)   # CSC order
        self.s = osqp.OSQP()
        self.s.setup(sp.csc_matrix(np.triu(np.ones((n, n)))), np.zeros(n), sp.identity(n, format="csc"),
                     -np.ones(n), np.ones(n), **{**qp.PYTHON_SETTINGS, "polishing": False})

    def solve(self, Pt, qt, lo, hi):
        self.s.update(Px=Pt[self.iu])
        self.s.update(q=qt, l=lo, u=hi)
        self.s.update_settings(rho=0.1)
        return self.s.solve(raise_error=False)


def compare(ctrl, records, K, D):
    n, pat = ctrl.n, ctrl.manifest.qp.pattern
    data = ctrl.functions["qp_fnd_data"]
    qdd = qp_emit.OsqpSolver(pat, {**qp.PYTHON_SETTINGS, "polishing": False})
    tau = TauForm(n)
    it = {"q̈": [], "τ": []}
    err = {"q̈": 0.0, "τ": 0.0}
    for q, dq, x_d, dx_d, ddx_d, lo, hi in records:
        Px, qv, Ax, l, u, h = data(q, dq, x_d, dx_d, ddx_d, np.zeros(n), np.zeros(n), 0, K, D, lo, hi)
        Pu, A = dense(pat["P"], Px), dense(pat["A"], Ax)
        P, M = Pu + np.triu(Pu, 1).T, A[:n]
        Mi = np.linalg.inv(M)
        Pt = Mi.T @ P @ Mi
        Pt = 0.5 * (Pt + Pt.T)
        rq = qdd.solve(Px, qv, Ax, l, u, True)
        rt = tau.solve(Pt, Mi.T @ qv - Pt @ h, lo, hi)
        it["q̈"].append(rq.info.iter)
        it["τ"].append(rt.info.iter)
        x = qp.polish(P, qv, A, l, u, rq.x, rq.y)
        if x is not None:
            t_ref = M @ x + h
            for key, t in (("q̈", M @ rq.x + h), ("τ", rt.x)):
                err[key] = max(err[key], np.abs(np.clip(t, lo, hi) - t_ref).max() / (1 + np.abs(t_ref).max()))
    return {k: np.array(v) for k, v in it.items()}, err


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=["lwr7", "upper17"], metavar="ROBOT")
    ap.add_argument("--states", type=int, default=1000, help="random states (default 1000)")
    ap.add_argument("--build-root", type=Path, help="folder holding (or receiving) <robot>/ --qp builds")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="fndgen-qp-tau-") as scratch:
        for r in args.robots:
            ctrl = fndgen.load(latency.build_dir(r, args.build_root, Path(scratch), qp=True))
            rec, K, D, _, name = qp_latency.trajectory(ctrl, r)
            act, _, K0, D0 = qp_latency.random_cases(ctrl, r, args.states, 0)
            for case, recs, KK, DD in ((f"trajectory ({name})", rec, K, D), ("random, bounds active", act, K0, D0)):
                it, err = compare(ctrl, recs, KK, DD)
                rows.append((r, case, len(recs), it, err))
    print("| robot | states | solves | form | OSQP iterations median / p99 / max | τ error |")
    print("|---|---|---:|---|---:|---:|")
    for r, case, k, it, err in rows:
        for form in ("q̈", "τ"):
            v = it[form]
            print(f"| {r} | {case} | {k} | {form} | {np.median(v):.0f} / {np.percentile(v, 99):.0f} / {v.max()} | "
                  f"{err[form]:.1e} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
