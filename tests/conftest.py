import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ("planar6", "lwr7", "upper17")
sys.path.insert(0, str(Path(__file__).parent))


def robot_files(name):
    return ROOT / "robots" / name / f"{name}.urdf", ROOT / "robots" / name / "tasks.yaml"


@pytest.fixture(scope="session")
def build_root(tmp_path_factory):
    return tmp_path_factory.mktemp("builds")


_built = {}


@pytest.fixture(scope="session")
def built(build_root):
    """Build folder of a shipped robot, generated and compiled once per session."""
    import fndgen

    def get(name):
        if name not in _built:
            out = build_root / name
            fndgen.build(*robot_files(name), out, quiet=True)
            _built[name] = out
        return _built[name]

    return get


@pytest.fixture(scope="session")
def controller(built):
    import fndgen

    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = fndgen.load(built(name))
        return cache[name]

    return get


@pytest.fixture(scope="session")
def reference():
    from reference import Reference

    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = Reference(*robot_files(name))
        return cache[name]

    return get
