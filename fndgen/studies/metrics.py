"""Figures of merit computed from `SimResult`s for the report: settling times and the torque-limit
comparison of docs/qp.md."""

from __future__ import annotations

import math

import numpy as np


def settled_after(r, y: np.ndarray, level: float) -> float:
    """First recorded time of run r after which y stays at or below `level` (nan: never, or the run ended
    early: diverged or emergency stop)."""
    above = np.nonzero(y > level)[0]
    k = above[-1] + 1 if len(above) else 0
    return float(r.t[k]) if k < len(r.t) and not r.ended_early else math.nan


def settling_times(r, fraction: float = 0.01) -> list[float]:
    """Per task: first time after which V_i stays below `fraction` of its maximum (nan: never)."""
    out = []
    for i in range(len(r.task_names)):
        v = r.V[:, i]
        peak = np.nanmax(v) if len(v) else 0.0
        if not peak > 0:
            out.append(0.0)
            continue
        out.append(settled_after(r, v, fraction * peak))
    return out


def qp_metrics(r, step_task: int = 0, fraction: float = 0.01) -> dict:
    """Figures of merit of a step in task `step_task` (index) for the torque-limit comparison (docs/qp.md):
    max over time of |x~_i| for every other task (and their max), the step task's time to `fraction` of its
    initial error (first time after which it stays below), its final error, max |tau_j|, and the fraction of
    control steps with each joint (and any joint) at a torque limit."""
    e0 = r.task_error(step_task)
    others = {n: float(np.max(r.task_error(i))) for i, n in enumerate(r.task_names) if i != step_task}
    t_conv = settled_after(r, e0, fraction * e0[0])
    lim = r.at_limit()
    return {"controller": r.controller, "label": r.label, "solver": r.solver, "others": others,
            "max_other": max(others.values()) if others else 0.0, "t_conv": t_conv, "final": float(e0[-1]),
            "max_tau": r.max_abs_tau(), "frac_at_limit": lim.mean(axis=0), "frac_any_limit": float(lim.any(axis=1).mean()),
            "within_limits": r.within_limits(),
            "qp_failures": int(np.sum(r.qp_status > 0)) if r.qp_status is not None else 0,
            "diverged": r.diverged}
