"""Closed-loop simulation of the generated controllers (paper Sec. V, and the actuation of Sec. VI).

The controller (compiled C through `fndgen.runtime.Controller`) is sampled every `control_period`
(default 1 ms) and its torque held constant (zero-order hold). The plant (`fndgen.plant`) is numeric
Pinocchio, integrated by fixed-step RK4 with `substeps` steps per control period (default 4); nothing of
it goes through casadi or the generated code. By default the plant is ideal (the torque source and
model of Sec. V); a scenario may add a torque loop, delay, saturation, friction, sensor noise, model
error, external disturbances and an emergency stop (docs/scenarios.md).

Per control step k (t_k = k * control_period, k = 0..N) the run records the true state, the torque
commanded at the (measured) state, the torque applied at t_k, the true external torque, task
coordinates x, references x_d, the errors x~ = x - x_d and x~dot = J dq - dx_d, the per-task storage V_i
of (30) and max |S_jk| of the controller's feedback scaling matrix (Table I; for id2 with Omega_d frozen
at q(0)).

A run that diverges (non-finite state or torque, |dq| > 1e3, |x~| > 1e3, or a controller error) stops
early with `diverged = True`; one whose emergency stop fires stops with `estop = True`. Neither is an
exception.

Torque-limited controllers (docs/qp.md, kind "limited" in fndgen.controllers) run on the build's
embedded C solver (a `--qp` build) or else Python OSQP, with the scenario's `torque_limits` (default
+-effort); their result also holds tau_min, tau_max, the solver status per step and `solver`.

External forces: controllers with `ext_feedback` (fndgen.controllers) get F_ext, tau_ext and alpha = 1.
By default they are the true disturbance (tau_ext, and F_ext = J^-T tau_ext); `simulate(...,
estimator=obs)` feeds instead obs.step(q, dq, tau_applied) -> (tau_ext_hat, F_ext_hat), called once per
control step with the measured state and the torque applied at the previous sample (zero at t = 0),
after obs.reset(q, dq) with the first measured state.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from fndgen import controllers
from fndgen.sim import plants
from fndgen.errors import FndgenError
from fndgen.sim.plants import actuation_chain, scenario_plant
from fndgen.progress import Progress
from fndgen.status import DQ_LIMIT, ERROR_LIMIT, LOOP_REASONS
from fndgen.sim.scenario import HOLDS, Scenario, Setup, resolve
from fndgen.sim.control import HeldObserver, controller_law, law_at
from fndgen.sim.result import SimResult, _coord_names


RECORDS = ("full", "lean")
_REASON_TEXT = dict(LOOP_REASONS.values())


def simulate(ctrl, sc: Scenario, controller: str = "fnd", urdf=None, plant: plants.Plant | None = None,
             substeps: int | None = None, control_period: float | None = None, progress: bool | None = None,
             setup: Setup | None = None, hold: str | None = None, estimator=None, record: str = "full") -> SimResult:
    """Run controller `controller` of build `ctrl` through scenario `sc`; see the module docstring.

    plant: the rigid plant (default `scenario_plant(ctrl, sc, urdf)`, which applies the scenario's
    model error); the scenario's actuation, friction and disturbance are added around it.
    hold: "zoh" (default; torque computed once per control period and held) or "continuous"
    (the law is evaluated at every RK4 stage: the ideal continuous-time closed loop, used to check
    properties of the law itself, e.g. decoupling, free of sampling effects).
    estimator: for ext_feedback controllers, an object with reset(q, dq) and step(q, dq, tau_applied)
    -> (tau_ext_hat, F_ext_hat); None: the build's momentum observer if the scenario has an `observer`
    section, else the true external forces.
    record: "full" (default) or "lean" (V, S_max and the dissipation are not computed; NaN).
    """
    hold = hold or sc.hold
    if hold not in HOLDS:
        raise FndgenError(f"unknown hold {hold!r} (known: {', '.join(HOLDS)})")
    if record not in RECORDS:
        raise FndgenError(f"unknown record {record!r} (known: {', '.join(RECORDS)})")
    continuous = hold == "continuous"
    info = controllers.get(controller)
    rigid = plant or scenario_plant(ctrl, sc, urdf)
    st = setup or resolve(ctrl, sc)
    dt = control_period or sc.control_period
    sub = substeps or sc.substeps
    steps = int(round(sc.duration / dt))
    n = ctrl.n
    K, D = st.K, st.D
    Omd_ref = ctrl.omega_d_ref(q_ref=st.q_init) if info.law == "id2" else None
    law, solver, tau_lo, tau_hi, statuses = controller_law(ctrl, info, st, Omd_ref)
    # the recorded quantities, with their fixed inputs converted once (K is checked by the law)
    tasks = ctrl.functions["tasks"].bind({})
    storage = ctrl.functions["storage"].bind({"K": K})
    scaling = ctrl.functions[f"scaling_{info.scaling}"].bind({} if Omd_ref is None else {"Omega_d_ref": Omd_ref})
    chain = actuation_chain(rigid, sc, st)
    if estimator is None and info.ext_feedback and st.observer_gain is not None:
        estimator = HeldObserver(ctrl.observer(K_O=st.observer_gain, dt=dt))
    rng = np.random.default_rng(sc.noise.seed) if st.noise_q is not None else None
    estop = st.dq_stop is not None
    lean = record == "lean"

    wrap = _angle_coordinates(ctrl) if sc.wrap_angles else None
    rows = steps + 1
    keys = ["q", "dq", "tau", "x", "x_d", "dx_d", "e", "de", "tau_applied", "tau_ext"]
    keys += ["q_meas", "dq_meas"] if rng is not None else []
    keys += ["tau_ext_fed", "F_ext_fed"] if info.ext_feedback else []
    rec = {k: np.full((rows, n), np.nan) for k in keys}
    V = np.full((rows, len(ctrl.task_names)), np.nan)
    S_max, diss = np.full(rows, np.nan), np.full(rows, np.nan)
    t_arr = np.arange(rows) * dt
    rec_status = np.full(rows, -2, dtype=int)
    q, dq = st.q_init.astype(float).copy(), st.dq_init.astype(float).copy()
    tau_applied = np.zeros(n)
    bar = Progress(f"{sc.name} {controller}", sys.stderr.isatty() if progress is None else progress)
    diverged, t_div, reason, k_end = False, math.nan, "", rows
    stopped, t_stop, stop_reason = False, math.nan, ""
    for k in range(rows):
        t = k * dt
        x_d, dx_d, ddx_d = st.reference(t)
        qm, dqm = q, dq
        if rng is not None:
            qm = q + st.noise_q * rng.standard_normal(n)
            dqm = dq + st.noise_dq * rng.standard_normal(n)
        tau_ext = chain.external(t, q)
        try:
            x, J, _ = tasks(q, dq)
            if wrap is not None:
                # The generated orientation coordinates are atan2 angles in (-pi, pi]: shift x_d by a
                # multiple of 2 pi so that the recorded error x - x_d is the wrapped one (the laws
                # wrap their errors themselves).
                x_d[wrap] += 2 * np.pi * np.round((x[wrap] - x_d[wrap]) / (2 * np.pi))
            ext = {}
            if info.ext_feedback:
                if estimator is None:
                    fed_tau, fed_F = tau_ext, np.linalg.solve(J.T, tau_ext)
                else:
                    if k == 0:
                        estimator.reset(qm, dqm)
                    fed_tau, fed_F = estimator.step(qm, dqm, tau_applied)
                ext = {"F_ext": fed_F, "tau_ext": fed_tau, "alpha": 1}
                rec["tau_ext_fed"][k], rec["F_ext_fed"][k] = fed_tau, fed_F
            tau = law(qm, dqm, x_d, dx_d, ddx_d, **ext)
            if statuses is not None:
                rec_status[k] = statuses[-1]
                del statuses[:]           # only the latest is needed (continuous hold calls it per stage)
            if not lean:
                Vk = storage(q, dq, x_d, dx_d)
                S = scaling(q)
        except FndgenError as err:
            diverged, t_div, reason, k_end = True, t, f"controller error: {err}", k
            break
        tau_applied = chain.command(tau)
        e, de = x - x_d, J @ dq - dx_d
        rec["q"][k], rec["dq"][k], rec["tau"][k], rec["x"][k], rec["x_d"][k] = q, dq, tau, x, x_d
        rec["dx_d"][k], rec["e"][k], rec["de"][k], rec["tau_applied"][k], rec["tau_ext"][k] = dx_d, e, de, tau_applied, tau_ext
        if rng is not None:
            rec["q_meas"][k], rec["dq_meas"][k] = qm, dqm
        if not lean:
            V[k], S_max[k], diss[k] = Vk, np.max(np.abs(S)), de @ D @ de
        bad = _divergence(q, dq, e, tau)
        if estop and not bad:
            why = _estop(dq, tau, st, ctrl)
            if why:
                stopped, t_stop, stop_reason, k_end = True, t, why, k + 1
                break
        if bad:
            diverged, t_div, reason, k_end = True, t, bad, k + 1
            break
        if k == rows - 1:
            break
        q, dq = chain.advance(t, q, dq, dt / sub, sub, law_at(law, t, dt, sub, st, ext) if continuous else None)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq))):
            diverged, t_div, reason, k_end = True, t + dt, "non-finite state", k + 1
            break
        bar.update((k + 1) / rows)
    if estop and diverged:
        stopped, t_stop, stop_reason = True, t_div, reason
    bar.done(f"e-stop at t = {t_stop:.3f} s ({stop_reason})" if stopped else
             f"diverged at t = {t_div:.3f} s ({reason})" if diverged else "")
    cut = slice(0, k_end)
    return SimResult(controller=controller, scenario=sc.name, task_names=list(ctrl.task_names),
                     coord_names=_coord_names(ctrl), joint_names=[j["name"] for j in ctrl.manifest.joints],
                     t=t_arr[cut], **{k: v[cut] for k, v in rec.items()}, V=V[cut], S_max=S_max[cut],
                     dissipation=diss[cut], diverged=diverged, t_diverged=t_div, reason=reason,
                     estop=stopped, t_estop=t_stop, estop_reason=stop_reason,
                     control_period=dt, substeps=sub, hold=hold, tau_min=tau_lo, tau_max=tau_hi,
                     qp_status=rec_status[cut].copy() if statuses is not None else None, solver=solver)


def peak_torques(ctrl, sc: Scenario, controller: str = "fnd", urdf=None, plant=None) -> np.ndarray:
    """max over the run of |tau_j| per joint for the (unconstrained) `controller` through `sc`: the rule
    behind robots/planar6/scenarios/qp_step.yaml's torque_limits (0.6 x this for FND)."""
    r = simulate(ctrl, sc, controller, urdf=urdf, plant=plant, progress=False)
    if r.diverged:
        raise FndgenError(f"{sc.name}: {controller} diverged ({r.reason}); no peak torques")
    return r.max_abs_tau()


def _angle_coordinates(ctrl):
    idx = [i for t, s in zip(ctrl.manifest.tasks, ctrl.task_slices)
           for i, angular in zip(range(s.start, s.stop), t["angular"]) if angular]
    return np.array(idx, dtype=int) if idx else None


def _divergence(q, dq, e, tau) -> str:
    """The text of the first divergence (fndgen.status.LOOP_REASONS, as the C batch loop), or ""."""
    for reason, hit in (("NONFINITE_STATE", lambda: not (np.all(np.isfinite(q)) and np.all(np.isfinite(dq)))),
                        ("NONFINITE_TORQUE", lambda: not np.all(np.isfinite(tau))),
                        ("DQ_LIMIT", lambda: np.max(np.abs(dq)) > DQ_LIMIT),
                        ("ERROR_LIMIT", lambda: not np.all(np.isfinite(e)) or np.max(np.abs(e)) > ERROR_LIMIT)):
        if hit():
            return _REASON_TEXT[reason]
    return ""


def _estop(dq, tau, st: Setup, ctrl) -> str:
    """The first bound exceeded: true |dq_j| > dq_stop_j, then commanded |tau_j| > tau_stop_j."""
    for val, bound, what in ((dq, st.dq_stop, "dq"), (tau, st.tau_stop, "tau")):
        over = np.nonzero(np.abs(val) > bound)[0]
        if len(over):
            j = int(over[0])
            return f"|{what}| of {ctrl.manifest.joints[j]['name']} = {abs(val[j]):.4g} > {bound[j]:.4g}"
    return ""


def run_all(ctrl, sc: Scenario, controllers=None, urdf=None, progress=None, plant=None,
            **kw) -> dict[str, SimResult]:
    """Run several controllers (default: the scenario's list, else the five of Table I) on one plant
    (default `scenario_plant`; e.g. a `fndgen.mujoco_plant.MuJoCoPlant`)."""
    names = controllers or sc.controllers or ctrl.CONTROLLERS
    rigid = plant or scenario_plant(ctrl, sc, urdf)
    setup = resolve(ctrl, sc)
    return {c: simulate(ctrl, sc, c, plant=rigid, setup=setup, progress=progress, **kw) for c in names}


def convergence_check(ctrl, sc: Scenario, controller: str = "fnd", substeps=(4, 8), urdf=None,
                      progress=False) -> dict:
    """Run with two RK4 substep counts; max |difference| of q, dq (over all recorded steps) and of tau."""
    a, b = (simulate(ctrl, sc, controller, urdf=urdf, substeps=s, progress=progress) for s in substeps)
    m = min(len(a.t), len(b.t))
    return {"substeps": tuple(substeps), "max_q_diff": float(np.max(np.abs(a.q[:m] - b.q[:m]))),
            "max_dq_diff": float(np.max(np.abs(a.dq[:m] - b.dq[:m]))),
            "max_state_diff": float(max(np.max(np.abs(a.q[:m] - b.q[:m])), np.max(np.abs(a.dq[:m] - b.dq[:m])))),
            "max_tau_diff": float(np.max(np.abs(a.tau[:m] - b.tau[:m]))), "steps": m}
