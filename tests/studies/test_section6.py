"""The report's Section VI text (fndgen.studies.section6) from small fake runs: it carries the runs' own endings
and errors."""

from types import SimpleNamespace

import numpy as np
import pytest

from conftest import ROOT
from fndgen.controllers import LABELS
from fndgen.sim import scenario
from fndgen.studies import experiments, section6


class _Run:
    def __init__(self, c, scale, t_estop=None):
        self.controller, self.label, self.task_names = c, LABELS[c], ["T1", "T2"]
        self.t = np.linspace(0.0, 1.0, 11)
        self.estop, self.t_estop, self.diverged, self.t_diverged = t_estop is not None, t_estop, False, None
        self.ended_early = self.estop
        self._e = scale * np.vstack([np.linspace(1.0, 0.0, 11), np.full(11, 0.5)])

    def task_error(self, i):
        return self._e[i]


def test_endings_side_by_side():
    plants = {"a": SimpleNamespace(title="plant A"), "b": SimpleNamespace(title="plant B")}
    found = {"a": {"exp1": {"table_iv": {"fnd": _Run("fnd", 1.0), "id1": _Run("id1", 1.0, 0.0361)}}},
             "b": {"exp1": {"table_iv": {"fnd": _Run("fnd", 1.0, 0.5), "id1": _Run("id1", 1.0)}}}}
    table = section6.endings_table(plants, found).splitlines()
    assert table[0] == "| controller | plant A | plant B |"
    assert table[2] == f"| {LABELS['fnd']} | completed | e-stop at 0.500 s |"
    assert table[3] == f"| {LABELS['id1']} | e-stop at 0.036 s | completed |"


def test_best_per_task_ranks_completed_runs_by_rms_and_keeps_ties():
    runs = {"fnd": _Run("fnd", 1.0), "id1": _Run("id1", 2.0), "pdplus": _Run("pdplus", 0.1, 0.2)}
    runs["id1"]._e[1] = runs["fnd"]._e[1]                    # T2: a tie
    text = section6.best_per_task(runs)
    rms = np.sqrt(np.mean(np.linspace(1.0, 0.0, 11) ** 2))
    assert f"Completed: {LABELS['fnd']}, {LABELS['id1']}." in text        # the stopped PD+ run is left out
    assert f"T1 {LABELS['fnd']} ({rms:.3g})" in text
    assert f"T2 {LABELS['fnd']} = {LABELS['id1']} (0.5)" in text
    assert f"{LABELS['fnd']} 2, {LABELS['id1']} 1." in text
    assert section6.best_per_task({"pdplus": runs["pdplus"]}) == "No run completed."


@pytest.mark.parametrize("name", ["exp1_elastic", "exp2_elastic"])
def test_elastic_scenarios_put_the_rotors_on_the_motors(name):
    """The elastic plants' link side has no rotor inertia, their motors the FR3 reflected inertias, and apart
    from the joints and the command path they are their rigid twins."""
    scen = ROOT / "robots/upper17/scenarios"
    sc = scenario.Scenario.load(scen / f"{name}.yaml")
    rigid = scenario.Scenario.load(scen / f"{name.replace('_elastic', '')}{'_tracking' if '1' in name else '_interaction'}.yaml")
    assert sc.model_error.armature == 0 and rigid.model_error.armature is None
    assert sc.elastic is not None and sc.command is not None and sc.actuation.torque_loop is None
    assert np.isclose(np.min(sc.elastic.motor_inertia), 0.205544064)
    assert sc.duration == rigid.duration and sc.controllers == rigid.controllers
    assert sc.model_error.scale == rigid.model_error.scale and repr(sc.terms) == repr(rigid.terms)
    assert repr(sc.disturbance) == repr(rigid.disturbance) and repr(sc.gains) == repr(rigid.gains)
    assert name in {p.exp1 for p in experiments.PLANTS.values()} | {p.exp2 for p in experiments.PLANTS.values()}


def test_every_build_of_the_plants_once_in_order():
    assert experiments.needed_builds() == [("table_iv", 1.0), ("ratio", 1.0), ("table_iv", 0.0), ("ratio", 0.0)]
    one = {"e": experiments.PLANTS["elastic"]}
    assert experiments.needed_builds(one) == [("table_iv", 1.0), ("ratio", 1.0)]
