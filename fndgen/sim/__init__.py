"""Closed loops in simulation: scenarios, plants, the Python loop, scenarios as rows of the C batch loop.
`fndgen.sim.simulate` and its companions are the loop's (fndgen.sim.loop); its runs are `SimResult`s
(fndgen.sim.result)."""

from fndgen.sim.loop import (convergence_check, limited_law, peak_torques, run_all, scenario_plant,  # noqa: F401
                             simulate)
from fndgen.sim.result import SimResult, load_result  # noqa: F401
