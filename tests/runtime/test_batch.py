"""Rows that are no run are refused before the C loop starts: one line naming the run and the value."""

import numpy as np
import pytest

from fndgen.codegen import closed_loop as cl_emit
from fndgen.errors import FndgenError
from fndgen.runtime.batch import ClosedLoop


@pytest.fixture(scope="module")
def loop(controller):
    return ClosedLoop(controller("planar6"))


@pytest.fixture(scope="module")
def row(loop):
    """A valid row: 10 steps of 1 ms of FND from q0 (all gains zero but the defaults)."""
    lay = cl_emit.layout(loop.n, loop.nt)
    p = np.zeros(lay["P_SIZE"][0])
    for key, value in (("P_STEPS", 10), ("P_SUBSTEPS", 1), ("P_DT", 1e-3)):
        p[lay[key][0]] = value
    q0 = np.array(loop.ctrl.manifest.q0)
    p[slice(lay["P_Q_INIT"][0], lay["P_Q_INIT"][0] + loop.n)] = q0
    for key in ("P_SAT_HI", "P_DQ_STOP", "P_TAU_STOP"):
        p[slice(lay[key][0], lay[key][0] + loop.n)] = np.inf
    p[slice(lay["P_SAT_LO"][0], lay["P_SAT_LO"][0] + loop.n)] = -np.inf
    K, D = loop.ctrl.K0, loop.ctrl.D0
    p[slice(lay["P_K"][0], lay["P_K"][0] + K.size)] = K.ravel(order="F")
    p[slice(lay["P_D"][0], lay["P_D"][0] + D.size)] = D.ravel(order="F")
    p[slice(lay["P_X_ORIGIN"][0], lay["P_X_ORIGIN"][0] + loop.n)] = loop.ctrl.tasks(q0, np.zeros(loop.n))[0]
    return p


def test_a_valid_row_runs(loop, row):
    assert loop.run(row)[0].state == "ok"


@pytest.mark.parametrize("key, value, fragment", [
    ("P_STEPS", 1.5, "steps = 1.5"), ("P_STEPS", 0, "steps = 0 "), ("P_SUBSTEPS", np.nan, "substeps = nan"),
    ("P_SUBSTEPS", 1e9, "substeps = 1e+09"), ("P_DELAY", -1, "delay = -1"), ("P_DT", 0.0, "dt must be > 0"),
    ("P_OMEGA", np.nan, "NaN")])
def test_rows_that_are_no_run(loop, row, key, value, fragment):
    bad = row.copy()
    bad[cl_emit.layout(loop.n, loop.nt)[key][0]] = value
    with pytest.raises(FndgenError, match="run 1 has parameters out of range") as e:
        loop.raw(np.stack([row, bad]))
    assert fragment in str(e.value)


def test_trajectories_that_cannot_fit_are_refused(loop, row):
    big = row.copy()
    big[cl_emit.layout(loop.n, loop.nt)["P_STEPS"][0]] = 10_000_000
    with pytest.raises(FndgenError, match="GiB"):
        loop.raw(np.stack([big] * 200), trajectory=True)


@pytest.mark.parametrize("change, fragment", [(lambda K: np.where(K != 0, np.nan, 0.0), "finite"), (lambda K: K - 2 * np.diag(np.diag(K)),
                                               "positive semi-definite")])
def test_runtime_gains_are_checked(controller, change, fragment):
    ctrl = controller("planar6")
    q, z = np.array(ctrl.manifest.q0), np.zeros(ctrl.n)
    x = ctrl.tasks(q, z)[0]
    with pytest.raises(ValueError, match=fragment):
        ctrl.fnd(q, z, x, z, z, K=change(ctrl.K0))


def test_runtime_gains_must_be_symmetric(controller):
    ctrl = controller("planar6")
    q, z = np.array(ctrl.manifest.q0), np.zeros(ctrl.n)
    K = ctrl.K0.copy()
    K[0, 1] += 1.0
    with pytest.raises(ValueError, match="symmetric"):
        ctrl.fnd(q, z, ctrl.tasks(q, z)[0], z, z, K=K)
