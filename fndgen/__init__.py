"""fndgen: full natural decoupling (FND) controllers generated as C from a URDF and a tasks file."""

import importlib
import importlib.abc
import importlib.util
import sys

__version__ = "0.1.0"

#: Public module paths of earlier releases -> where the code lives now (the same module object).
PUBLIC_PATHS = {
    "fndgen.closed_loop": "fndgen.sim.batch",
    "fndgen.scenario": "fndgen.sim.scenario",
    "fndgen.plant": "fndgen.sim.plant",
    "fndgen.mujoco_plant": "fndgen.sim.mujoco_plant",
    "fndgen.robot_data": "fndgen.model.robot_data",
    "fndgen.manifest": "fndgen.codegen.manifest",
    "fndgen.qp": "fndgen.runtime.qp",
    "fndgen.metrics": "fndgen.studies.metrics",
    "fndgen.analysis": "fndgen.studies.analysis",
    "fndgen.robustness": "fndgen.studies.robustness",
    "fndgen.report": "fndgen.studies.report",
}


def load(path):
    """Load a build folder (`fndgen build ... -o path`) and return its compiled `Controller`."""
    from fndgen.runtime.controller import Controller

    return Controller(path)


def build(urdf, tasks, out, **kwargs):
    """Generate and compile a controller; see `fndgen.pipeline.assemble.build`."""
    from fndgen.pipeline.assemble import build as _build

    return _build(urdf, tasks, out, **kwargs)


class _PublicPath(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """`import fndgen.scenario` (and `python -m fndgen.robot_data`) find the module that now holds the code."""

    def find_spec(self, name, path=None, target=None):
        if name not in PUBLIC_PATHS:
            return None
        return importlib.util.spec_from_loader(name, self, origin=importlib.util.find_spec(PUBLIC_PATHS[name]).origin)

    def create_module(self, spec):
        return importlib.import_module(PUBLIC_PATHS[spec.name])

    def exec_module(self, module):
        pass

    def get_code(self, name):
        target = PUBLIC_PATHS[name]
        return importlib.util.find_spec(target).loader.get_code(target)


sys.meta_path.append(_PublicPath())
