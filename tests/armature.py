"""Robots with rotor inertia for the tests: tasks-file copies with `armature:` and their builds."""

from pathlib import Path

from conftest import robot_files

#: The `armature:` of each robot's tasks-file copy: a mapping (planar6), a list (lwr7: the MuJoCo Menagerie
#: FR3's identified armature, docs/robots.md), one number (panda: Menagerie's panda.xml).
ARMATURE = {
    "planar6": "{j1: 0.2, j2: 0.01, j3: 0.02, j4: 0.03, j5: 0.015, j6: 0.005}",
    "lwr7": "[0.195, 0.195, 0.195, 0.195, 0.074, 0.074, 0.074]",
    "panda": "0.1",
}
SHIPPED = ("planar6", "lwr7")


def with_armature(tasks: Path, armature: str, to: Path) -> Path:
    """A copy of tasks file `tasks` with `armature: <armature>` before its tasks."""
    text = tasks.read_text()
    assert "\ntasks:" in text and "armature" not in text
    to.write_text(text.replace("\ntasks:", f"\narmature: {armature}\ntasks:", 1))
    return to


def armature_files(name: str, folder: Path) -> tuple[Path, Path]:
    """(robot file, tasks-file copy with ARMATURE[name] in `folder`) of a shipped or a suite robot."""
    from fndgen.model import robot_data

    urdf, tasks = robot_files(name) if name in SHIPPED else robot_data.suite_files(name)
    return urdf, with_armature(tasks, ARMATURE[name], folder / f"{name}-armature.yaml")


_built = {}


def armature_build(name: str, folder: Path):
    """The controller of robot `name` built with ARMATURE[name] into `folder` (suite robots at -O0), once."""
    import fndgen

    if name not in _built:
        out = folder / f"{name}-armature"
        fndgen.build(*armature_files(name, folder), out, quiet=True,
                     **({} if name in SHIPPED else {"optimisation": "-O0"}))
        _built[name] = fndgen.load(out)
    return _built[name]
