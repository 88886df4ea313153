"""Section VI of the paper in simulation: Experiment #1 (tracking, Figs. 12/13) and Experiment #2
(interaction with an observer-estimated F_ext, Fig. 14) on the upper17 humanoid upper body.

Both run the compiled C of a build through `fndgen.sim` with the scenario's actuation set (torque loop,
delay, saturation, friction, noise, model error, emergency stop). Exp. #1 is run twice: with Table IV's
gains as given, and with the TCP rotation tasks damped by ratio (tasks_ratio.yaml, remark after (27)); Exp. #2
runs on the ratio-damped build with its scenario's Exp. #2 gains.
Exp. #2's metric is the paper's: for a loaded task the deviation of its error from the quasi-static
x̃_i = K_ii⁻¹F_ext,i of (29), for an unloaded task the error itself (ideally zero).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fndgen.sim import scenario
from fndgen.sim import loop as sim
from fndgen.errors import FndgenError
from fndgen.studies.presentation import cell, ordered, pyplot, short, stacked
from fndgen.runtime.controller import Controller

EXP1, EXP2 = "exp1_tracking", "exp2_interaction"
EXP1_TASKS = {"table_iv": "tasks.yaml", "ratio": "tasks_ratio.yaml"}
EXP2_TASKS = "ratio"
EXP1_TITLES = {"table_iv": "Table IV gains", "ratio": "Table IV gains, T2/T4 damped by ratio ζ = 0.7"}
#: Fig. 14's panels below the forces: the loaded tasks T1 (right TCP translation) and T6 (right shoulder),
#: and two unloaded ones, T2 (right TCP rotation) and T5 (torso).
EXP2_PANELS = ("T1", "T6", "T2", "T5")
LOADED_FORCE = 1e-9


def _colors(names) -> dict:
    cycle = pyplot().rcParams["axes.prop_cycle"].by_key()["color"]
    return {c: cycle[i % len(cycle)] for i, c in enumerate(names)}


def ended(r) -> str:
    """How run r ended, for a table cell: 'completed' or its stop note (e-stop / divergence, when, why)."""
    return cell(r.stop_note or "completed")


# ============================================================================ Exp. #2 metric
def task_forces(ctrl, r) -> np.ndarray:
    """F_ext = J(q)⁻ᵀτ_ext (12) of the true external torques, per recorded step (steps × n)."""
    _, J, _ = ctrl.functions["tasks"].batch(r.q, np.zeros(ctrl.n))
    return np.array([np.linalg.solve(Jk.T, tk) for Jk, tk in zip(J, r.tau_ext)])


def interaction_errors(ctrl, r, K: np.ndarray, F: np.ndarray | None = None) -> tuple[np.ndarray, list[bool]]:
    """(steps × tasks, loaded flags): ‖x̃_i − K_ii⁻¹F_ext,i‖ for the tasks the true F_ext loads at some time,
    ‖x̃_i‖ for the others (Fig. 14's metric); F: run r's `task_forces`, if already computed."""
    F = task_forces(ctrl, r) if F is None else F
    out, loaded = np.zeros((len(r.t), len(ctrl.task_slices))), []
    for i, s in enumerate(ctrl.task_slices):
        load = bool(np.max(np.abs(F[:, s])) > LOADED_FORCE)
        dev = r.e[:, s] - (np.linalg.solve(K[s, s], F[:, s].T).T if load else 0.0)
        out[:, i] = np.linalg.norm(dev, axis=1)
        loaded.append(load)
    return out, loaded


# ============================================================================ figures
def plot_errors(results: dict, png, title: str) -> None:
    """Fig. 13 layout: per-task Euclidean error norms, one panel per task, one colour per controller; a cross
    marks an emergency stop."""
    names = ordered(results)[0].task_names
    stacked(results, png, lambda r, i: r.task_error(i), [f"‖x̃_{n}‖" for n in names], title, 1.35, mark_stops=True)


def plot_interaction(ctrl, results: dict, metrics: dict, png, title: str) -> None:
    """Fig. 14 layout: the external force at the right TCP and torque at the right shoulder with their
    observer estimates, then the deviation from K_i⁻¹F_ext,i (loaded tasks) or the error (unloaded tasks,
    shaded) for the tasks of EXP2_PANELS."""
    plt = pyplot()
    colors = _colors(results)
    names = ctrl.task_names
    estimated = [c for c, r in results.items() if r.F_ext_fed is not None]
    F_true = metrics["F_true"]
    s1, s6 = ctrl.task_slices[names.index("T1")], ctrl.task_slices[names.index("T6")]
    fig, axes = plt.subplots(2 + len(EXP2_PANELS), 1, figsize=(7.5, 2.0 * (2 + len(EXP2_PANELS))), sharex=True)
    for ax, s, what in ((axes[0], s1, "F_ext,T1 [N]"), (axes[1], s6, "F_ext,T6 [Nm]")):
        for j in range(s.start, s.stop):
            ax.plot(metrics["t"], F_true[:, j], "k--", lw=1.0, label="applied" if j == s.start else None)
            for c in estimated[:1]:
                r = results[c]
                ax.plot(r.t, r.F_ext_fed[:, j], color="tab:red", lw=0.9,
                        label=f"observer estimate ({r.label} run)" if j == s.start else None)
        ax.set_ylabel(what, fontsize=8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    for ax, task in zip(axes[2:], EXP2_PANELS):
        i = names.index(task)
        for c, r in results.items():
            dev, loaded = metrics["errors"][c]
            ax.plot(r.t, dev[:, i], color=colors[c], lw=1.1, label=r.label)
        if not metrics["loaded"][i]:
            ax.set_facecolor("#e8f0ff")
        ax.set_ylabel(f"‖x̃_{task} − K⁻¹F_{task}‖" if metrics["loaded"][i] else f"‖x̃_{task}‖", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[2].legend(fontsize=7, ncol=3, loc="upper right")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


# ============================================================================ tables
def exp1_table(results: dict) -> str:
    """Per controller: how the run ended and max ‖x̃_i‖ per task over the run."""
    names = next(iter(results.values())).task_names
    lines = ["| controller | run | " + " | ".join(f"max ‖x̃_{n}‖" for n in names) + " |",
             "|---|---|" + "---:|" * len(names)]
    for c, r in results.items():
        lines.append(f"| {r.label} | {ended(r)} | "
                     + " | ".join(short(np.max(r.task_error(i))) if len(r.t) else "–" for i in range(len(names))) + " |")
    return "\n".join(lines)


def exp2_table(ctrl, results: dict, metrics: dict) -> str:
    """Per controller and task: RMS (max) of Fig. 14's metric over the run."""
    names = ctrl.task_names
    head = [f"{n} {'(loaded)' if metrics['loaded'][i] else ''}".strip() for i, n in enumerate(names)]
    lines = ["| controller | run | " + " | ".join(head) + " |", "|---|---|" + "---:|" * len(names)]
    for c, r in results.items():
        dev, _ = metrics["errors"][c]
        cells = [f"{short(math.sqrt(np.mean(dev[:, i] ** 2)))} ({short(np.max(dev[:, i]))})" for i in range(len(names))]
        lines.append(f"| {r.label} | {ended(r)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def observer_table(results: dict, forces: dict) -> str:
    """Observer estimate against the applied F_ext: max and RMS error per controller run that used it."""
    lines = ["| run | max ‖F̂_ext − F_ext‖ | RMS ‖F̂_ext − F_ext‖ | max ‖F_ext‖ |", "|---|---:|---:|---:|"]
    for c, r in results.items():
        if r.F_ext_fed is None:
            continue
        err = np.linalg.norm(r.F_ext_fed - forces[c], axis=1)
        lines.append(f"| {r.label} | {short(np.max(err))} | {short(math.sqrt(np.mean(err ** 2)))} | "
                     f"{short(np.max(np.linalg.norm(forces[c], axis=1)))} |")
    return "\n".join(lines)


# ============================================================================ runs
def run_exp1(ctrl, sc: scenario.Scenario, progress=False) -> dict:
    return sim.run_all(ctrl, sc, sc.controllers, progress=progress, record="lean")


def run_exp2(ctrl, sc: scenario.Scenario, progress=False) -> tuple[dict, dict]:
    results = sim.run_all(ctrl, sc, sc.controllers, progress=progress, record="lean")
    K = scenario.resolve(ctrl, sc).K
    forces = {c: task_forces(ctrl, r) for c, r in results.items()}
    errors = {c: interaction_errors(ctrl, r, K, forces[c]) for c, r in results.items()}
    longest = max(results, key=lambda c: len(results[c].t))
    return results, {"t": results[longest].t, "F_true": forces[longest], "forces": forces, "errors": errors,
                     "loaded": errors[longest][1]}


def build_folder(out, key: str) -> Path:
    """The report's upper17 build with EXP1_TASKS[key]."""
    return Path(out) / f"build_upper17_{key}"


def section(out, robot_dir: Path, build, say=print, progress=False) -> str:
    """Build upper17 (both tasks files), run Exps. #1 and #2, write figures and NPZ/CSV into `out`;
    the Markdown section of the report."""

    out = Path(out)
    scen = robot_dir / "scenarios"
    files = [robot_dir / "upper17.urdf", scen / f"{EXP1}.yaml", scen / f"{EXP2}.yaml"]
    files += [robot_dir / t for t in EXP1_TASKS.values()]
    for p in files:
        if not p.is_file():
            raise FndgenError(f"{p}: not found (the Section VI experiments need the upper17 robot and scenarios)")
    ctrls = {}
    for key, tasks in EXP1_TASKS.items():
        say(f"Section VI: building upper17 with {tasks}")
        build(robot_dir / "upper17.urdf", robot_dir / tasks, build_folder(out, key), quiet=True)
        ctrls[key] = Controller(build_folder(out, key))
    sc1 = scenario.Scenario.load(scen / f"{EXP1}.yaml")
    exp1 = {}
    for key, ctrl in ctrls.items():
        say(f"Experiment #1 ({EXP1_TITLES[key]}): {', '.join(sc1.controllers)}")
        exp1[key] = run_exp1(ctrl, sc1, progress)
        folder = out / f"{EXP1}_{key}"
        for r in exp1[key].values():
            r.save(folder)
        plot_errors(exp1[key], folder / "errors.png", f"Experiment #1 analog, upper17, {EXP1_TITLES[key]}")
    sc2 = scenario.Scenario.load(scen / f"{EXP2}.yaml")
    say(f"Experiment #2: {', '.join(sc2.controllers)}")
    ctrl = ctrls[EXP2_TASKS]
    exp2, metrics = run_exp2(ctrl, sc2, progress)
    folder = out / EXP2
    for r in exp2.values():
        r.save(folder)
    plot_interaction(ctrl, exp2, metrics, folder / "interaction.png",
                     "Experiment #2 analog, upper17: F_ext from the momentum observer")
    return _markdown(sc1, sc2, exp1, ctrl, exp2, metrics)


def _markdown(sc1, sc2, exp1, ctrl, exp2, metrics) -> str:
    lines = ["## Section VI in simulation: the humanoid experiments on upper17", "",
             "Both experiments run the generated C on the Pinocchio plant with the scenarios' actuation set: "
             "a 40 Hz second-order joint torque loop (ζ = 0.7), one control sample of delay at 1 kHz, "
             "saturation at the URDF efforts, viscous + Coulomb friction, noise σ_q = 1e-5 rad and "
             "σ_q̇ = 1e-3 rad/s, ±10 % model error of every link, and an emergency stop at the URDF velocity "
             "and effort limits (values assumed for a joint-torque-controlled arm, not identified; "
             "`robots/upper17/scenarios/`).", "",
             f"### Experiment #1 analog (tracking): `{EXP1}.yaml`", "", sc1.description, ""]
    for key, res in exp1.items():
        lines += [f"**{EXP1_TITLES[key]}** (`robots/upper17/{EXP1_TASKS[key]}`)", "",
                  f"![Exp. #1, {EXP1_TITLES[key]}]({EXP1}_{key}/errors.png)", "", exp1_table(res), ""]
    lines += [f"### Experiment #2 analog (interaction): `{EXP2}.yaml`", "", sc2.description, "",
              f"Build: `robots/upper17/{EXP1_TASKS[EXP2_TASKS]}`.", "", f"![Exp. #2]({EXP2}/interaction.png)", "",
              "RMS (max) over the run of ‖x̃_i − K_ii⁻¹F_ext,i‖ for the loaded tasks and of ‖x̃_i‖ for the others "
              "(true F_ext = J⁻ᵀτ_ext of the applied disturbance):", "", exp2_table(ctrl, exp2, metrics), "",
              "Observer estimate (fed to the controllers with F_ext feedback) against the applied forces:", "",
              observer_table(exp2, metrics["forces"]), ""]
    return "\n".join(lines)
