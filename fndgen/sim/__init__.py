"""Closed loops in simulation: scenarios, plants, the Python loop, scenarios as rows of the C batch loop.
`fndgen.sim.simulate` and its companions are the loop's (fndgen.sim.loop)."""

from fndgen.sim.loop import (SimResult, convergence_check, limited_law, load_result, peak_torques,  # noqa: F401
                             run_all, scenario_plant, simulate)
