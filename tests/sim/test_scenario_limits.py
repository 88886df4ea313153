"""Scenarios that are no run, or whose name would leave the output folder, are bad input: one line, exit 2."""

import pytest
import yaml

from conftest import ROOT, expect_error, run_cli

SIM2 = ROOT / "robots" / "planar6" / "scenarios" / "sim2_regulation.yaml"
ROBOT = {"urdf": str(ROOT / "robots/planar6/planar6.urdf"), "tasks": str(ROOT / "robots/planar6/tasks.yaml")}

CASES = {
    "nan duration": ({"duration": ".nan"}, "finite and positive"),
    "infinite duration": ({"duration": ".inf"}, "finite and positive"),
    "shorter than a period": ({"duration": 0.0001}, "shorter than one control period"),
    "period longer than the run": ({"duration": 0.01, "control_period": 0.1}, "shorter than one control period"),
    "too many periods": ({"duration": 1e9}, "at most 1e+07"),
    "too many substeps": ({"substeps": 1000000000}, "[1, 1000]"),
    "name with a path": ({"name": "../../escaped"}, "name '../../escaped'"),
    "hidden name": ({"name": ".hidden"}, "name '.hidden'"),
}


@pytest.mark.parametrize("case", CASES)
def test_scenarios_that_are_no_run(case, tmp_path, built):
    change, fragment = CASES[case]
    text = SIM2.read_text()
    doc = {**yaml.safe_load(text), "robot": ROBOT}
    path = tmp_path / "sc.yaml"
    body = yaml.safe_dump({k: v for k, v in doc.items() if k not in change})
    path.write_text(body + "".join(f"{k}: {v}\n" for k, v in change.items()))
    out = tmp_path / "deep" / "out"
    expect_error(run_cli("simulate", built("planar6"), "--scenario", path, "-o", out, "-q"), str(path), fragment)
    assert not (tmp_path / "deep").exists() and not list(tmp_path.glob("escaped*"))


def test_scenario_that_is_not_utf8(tmp_path, built):
    path = tmp_path / "sc.yaml"
    path.write_bytes(b"name: x\nduration: 1.0\n# \xff\xfe\n")
    expect_error(run_cli("simulate", built("planar6"), "--scenario", path, "-q"), f"{path}:3", "not UTF-8")


def test_tasks_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "tasks.yaml"
    path.write_bytes((ROOT / "robots/planar6/tasks.yaml").read_bytes() + b"# \xe9\n")
    for command in (["check"], ["build", "-o", tmp_path / "b"]):
        expect_error(run_cli(command[0], ROOT / "robots/planar6/planar6.urdf", path, *command[1:]), str(path),
                     "not UTF-8")
