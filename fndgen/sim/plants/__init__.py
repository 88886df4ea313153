"""The simulated robot, independent of the generated C: the `Plant` interface and RK4 (base), numeric
Pinocchio with model error (pinocchio), MuJoCo (mujoco), and the actuation chain around a rigid plant
(actuation). This is also the public `fndgen.plant`."""

from fndgen.sim.plants.actuation import ActuatedPlant, Actuator  # noqa: F401
from fndgen.sim.plants.base import Plant, rk4  # noqa: F401
from fndgen.sim.plants.pinocchio import PinocchioPlant, build, model_error_factors, perturbed  # noqa: F401
