"""fndgen: full natural decoupling (FND) controllers generated as C from a URDF and a tasks file."""

__version__ = "0.1.0"


def load(path):
    """Load a build folder (`fndgen build ... -o path`) and return its compiled `Controller`."""
    from .runtime import Controller

    return Controller(path)


def build(urdf, tasks, out, **kwargs):
    """Generate and compile a controller; see `fndgen.pipeline.build`."""
    from .pipeline import build as _build

    return _build(urdf, tasks, out, **kwargs)
