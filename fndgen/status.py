"""Every status and stop code of fndgen, one table: read by the C templates (through the emitters'
contexts) and by Python (the runtime's errors, the batch loop's summaries, the simulation's stops)."""

from __future__ import annotations

#: The controller's entry points, `<ROBOT>_<CODE>` in the header: code -> (value, meaning). The control laws
#: return any of them; every other entry point OK or NONFINITE_INPUT.
CONTROLLER = {
    "OK": (0, "torque computed"),
    "NONFINITE_INPUT": (1, "an input is NaN or Inf; output: gravity compensation g(q) if q is finite, else zero "
                           "(the other entry points: every output NaN)"),
    "SINGULAR": (2, "augmented Jacobian numerically singular (1/||J^-1||_F < <ROBOT>_SIGMA_MIN); output: g(q)"),
    "NUMERICAL": (3, "the law produced NaN/Inf; output: g(q)"),
}

#: `<robot>_observer_step`: the values of CONTROLLER, and BAD_ARGUMENT.
OBSERVER = {
    "OK": (0, "estimate updated"),
    "NONFINITE_INPUT": (1, "an input is NaN or Inf; output: the last estimate, the state is unchanged"),
    "SINGULAR": (2, "J numerically singular; tau_ext_hat updated, F_ext_hat holds its last value"),
    "NUMERICAL": (3, "the update produced NaN/Inf; output: the last estimate, the state is unchanged"),
    "BAD_ARGUMENT": (4, "dt not positive or a gain K_O negative; output: the last estimate, the state is unchanged"),
}

#: `<robot>_fnd_qp` / `_identity_qp` (docs/qp.md), `<ROBOT>_QP_<NAME>` in the header; the value is the index.
QP = ("solved", "solved_inaccurate", "max_iter", "infeasible", "invalid_bounds", "nonfinite", "solver_error",
      "budget")
SOLVED, SOLVED_INACCURATE, MAX_ITER, INFEASIBLE, INVALID_BOUNDS, NONFINITE, SOLVER_ERROR, BUDGET = range(len(QP))

#: A closed loop's end state (the Python loop's SimResult and the C batch loop's Summary alike).
LOOP_STATES = ("ok", "estop", "diverged")
#: Divergence limits of both loops: |dq| in rad/s (m/s), a task error norm.
DQ_LIMIT = 1e3
ERROR_LIMIT = 1e3
#: Stop reasons of the C batch loop: code -> (C constant R_<NAME>, the text of the ones the summary does not
#: spell out with joint and value).
LOOP_REASONS = {code: (name, text) for code, (name, text) in enumerate((
    ("ESTOP_DQ", "estop_dq"), ("ESTOP_TAU", "estop_tau"), ("NONFINITE_STATE", "non-finite state"),
    ("NONFINITE_TORQUE", "non-finite torque"), ("DQ_LIMIT", f"|dq| > {DQ_LIMIT:g}"),
    ("ERROR_LIMIT", f"|x error| > {ERROR_LIMIT:g}"), ("CONTROLLER", "controller status")), start=1)}


def names(table: dict) -> dict[int, str]:
    """value -> lower-case name of a CONTROLLER / OBSERVER table (the runtime's error texts)."""
    return {value: code.lower() for code, (value, _) in table.items()}
