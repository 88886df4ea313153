"""Closed loops in simulation: scenarios, plants, the Python loop, scenarios as rows of the C batch loop.
`fndgen.sim.simulate` and its companions are the loop's (fndgen.sim.loop); its runs are `SimResult`s
(fndgen.sim.result); `limited_law` is the controller side's (fndgen.sim.control), `scenario_plant` the
plant side's (fndgen.sim.plants)."""

from fndgen.sim.control import limited_law  # noqa: F401
from fndgen.sim.loop import convergence_check, peak_torques, run_all, simulate  # noqa: F401
from fndgen.sim.plants import scenario_plant  # noqa: F401
from fndgen.sim.result import SimResult, load_result  # noqa: F401
