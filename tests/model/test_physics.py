"""Robots that cannot be are refused by build and check alike: one line naming the file, line and element."""

import pytest

from conftest import expect_error, robot_files, run_cli

URDF, TASKS = robot_files("planar6")
LINK6_INERTIAL = '''    <inertial>
      <origin xyz="0 0.25 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="tcp_joint"'''
J6_AXIS = '''    <child link="link6"/>
    <origin xyz="0 0.5 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>'''

CASES = {
    "no inertial on the last link": (LINK6_INERTIAL, '  </link>\n  <joint name="tcp_joint"', ["'j6'", "no inertia"]),
    "zero mass on the last link": (LINK6_INERTIAL, LINK6_INERTIAL.replace('value="1"', 'value="0"'),
                                   ["'j6'", "no inertia"]),
    "nan mass": (LINK6_INERTIAL, LINK6_INERTIAL.replace('value="1"', 'value="nan"'), ["link 'link6'", "mass"]),
    "negative mass": (LINK6_INERTIAL, LINK6_INERTIAL.replace('value="1"', 'value="-2"'), ["link 'link6'", "mass"]),
    "indefinite inertia": (LINK6_INERTIAL, LINK6_INERTIAL.replace('ixx="0"', 'ixx="1"').replace('iyy="0"', 'iyy="1"')
                           .replace('izz="0"', 'izz="-1"'), ["link 'link6'", "positive semi-definite"]),
    "triangle inequality": (LINK6_INERTIAL, LINK6_INERTIAL.replace('ixx="0"', 'ixx="1"').replace('iyy="0"', 'iyy="1"')
                            .replace('izz="0"', 'izz="3"'), ["link 'link6'", "triangle inequality"]),
    "zero axis": (J6_AXIS, J6_AXIS.replace('xyz="0 0 1"', 'xyz="0 0 0"'), ["joint 'j6'", "axis"]),
    "mimic joint": (J6_AXIS, J6_AXIS + '\n    <mimic joint="j5" multiplier="1"/>', ["joint 'j6'", "mimic"]),
}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("command", ["build", "check"])
def test_impossible_robots_are_refused(case, command, tmp_path):
    old, new, fragments = CASES[case]
    text = URDF.read_text()
    assert text.count(old) == 1
    urdf = tmp_path / "bad.urdf"
    urdf.write_text(text.replace(old, new))
    out = tmp_path / "out"
    args = [command, urdf, TASKS] + (["-o", out, "--no-compile"] if command == "build" else [])
    line = expect_error(run_cli(*args), str(urdf), *fragments)
    if case not in ("no inertial on the last link", "zero mass on the last link"):
        assert f"{urdf}:" in line and line.split(f"{urdf}:")[1].split(":")[0].isdigit(), line
    assert not out.exists()
