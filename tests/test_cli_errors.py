"""Bad input: one line naming the problem, exit code 2, no traceback, earlier output untouched."""

import hashlib
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT, robot_files

URDF, TASKS = robot_files("planar6")


def run_cli(*args, cwd=None):
    return subprocess.run([sys.executable, str(ROOT / "cli.py"), *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


def tree_digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        h.update(str(p.relative_to(folder)).encode())
        if p.is_file():
            h.update(p.read_bytes())
    return h.hexdigest()


@pytest.fixture(scope="module")
def previous_build(built, tmp_path_factory):
    """A copy of a real earlier build, used as the -o folder that must survive every failure."""
    out = tmp_path_factory.mktemp("prev") / "planar6"
    shutil.copytree(built("planar6"), out)
    return out


def tasks_text(**replace):
    text = TASKS.read_text()
    for old, new in replace.items():
        assert old in text
        text = text.replace(old, new)
    return text


def expect_error(result, *fragments):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for f in fragments:
        assert f in lines[0], lines[0]
    return lines[0]


CASES = {
    "missing urdf": (lambda d: (d / "none.urdf", TASKS), ["none.urdf", "not found"]),
    "malformed urdf": (lambda d: (_write(d / "bad.urdf", "<robot name='x'>\n<link name='a'>\n</robot>\n"), TASKS),
                       ["bad.urdf:3", "malformed URDF"]),
    "missing yaml": (lambda d: (URDF, d / "none.yaml"), ["none.yaml", "cannot read"]),
    "malformed yaml": (lambda d: (URDF, _write(d / "t.yaml", "tasks:\n  - name: T1\n    K: [1, 2\n")),
                       ["t.yaml:", "malformed YAML"]),
    "unknown frame": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(**{"frame: tcp\n    axes": "frame: hand\n    axes"}))),
                      ["t.yaml:8", "unknown frame 'hand'"]),
    "unknown joint": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(**{"joints: [j3]": "joints: [j9]"}))),
                      ["unknown joint 'j9'"]),
    "duplicate task": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(**{"name: T5": "name: T4"}))),
                       ["duplicate task name 'T4'"]),
    "dimensions": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(**{"axes: [x, y]": "axes: [x]"}))),
                   ["add up to 5", "6 DOF"]),
    "K not SPD": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(**{"K: 50.0": "K: -50.0"}))),
                  ["K of task 'T2'", "not symmetric positive definite"]),
    "D not symmetric": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(**{"D: 40.0": "D: [[40, 1], [0, 40]]"}))),
                        ["D of task 'T1'", "not symmetric"]),
    "relative to itself": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(
        **{"type: position\n    frame: tcp": "type: relative_position\n    frame: tcp\n    relative_to: tcp"}))),
                           ["t.yaml:9", "task 'T1': relative_to is the task's own frame 'tcp'"]),
    "D and damping_ratio": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(
        **{"D: 40.0": "D: 40.0\n    damping_ratio: 0.7"}))), ["t.yaml:12", "both D and damping_ratio"]),
    "damping_ratio negative": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(**{"D: 40.0": "damping_ratio: -0.5"}))),
                               ["t.yaml:11", "damping_ratio of task 'T1' must be a positive number"]),
    "singular q0": (lambda d: (URDF, _write(d / "t.yaml", tasks_text(
        **{"q0: [0.0, 0.7853981633974483, -0.7853981633974483, -0.7853981633974483, -0.7853981633974483, "
           "-0.7853981633974483]": "q0: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"}))),
                    ["singular at q0", "sigma_min", "T1"]),
}


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize("case", list(CASES))
def test_bad_input_is_one_line_exit_2_and_keeps_previous_build(case, tmp_path, previous_build):
    make, fragments = CASES[case]
    urdf, tasks = make(tmp_path)
    before = tree_digest(previous_build)
    expect_error(run_cli("build", urdf, tasks, "-o", previous_build, "-q"), *fragments)
    assert tree_digest(previous_build) == before
    assert not [p for p in previous_build.parent.iterdir() if p.name.startswith(".")], "temporary folder left behind"


def test_output_is_a_file(tmp_path):
    target = _write(tmp_path / "out", "keep me")
    expect_error(run_cli("build", URDF, TASKS, "-o", target, "-q"), "not a folder")
    assert target.read_text() == "keep me"


def test_output_folder_with_foreign_content_is_refused(tmp_path):
    folder = tmp_path / "mine"
    folder.mkdir()
    _write(folder / "notes.txt", "precious")
    expect_error(run_cli("build", URDF, TASKS, "-o", folder, "-q"), "holds no earlier fndgen build")
    assert (folder / "notes.txt").read_text() == "precious"


def test_output_not_writable(tmp_path):
    if hasattr(__import__("os"), "geteuid") and __import__("os").geteuid() == 0:
        target = Path("/proc/fndgen-out")  # not writable even for root
    else:
        ro = tmp_path / "ro"
        ro.mkdir(mode=0o500)
        target = ro / "out"
    expect_error(run_cli("build", URDF, TASKS, "-o", target, "-q"), "not writable")


def test_rebuild_replaces_an_earlier_build(tmp_path, previous_build):
    out = tmp_path / "planar6"
    shutil.copytree(previous_build, out)
    (out / "manifest.json").write_text((out / "manifest.json").read_text().replace('"dof": 6', '"dof": 6 '))
    result = run_cli("build", URDF, TASKS, "-o", out, "-q", "--no-compile")
    assert result.returncode == 0, result.stderr
    assert (out / "manifest.json").read_text() == (previous_build / "manifest.json").read_text()
