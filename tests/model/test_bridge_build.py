"""The bridge rebuilds the model it is given on its own joint collection: every joint type of that collection,
on and off the coordinate axes, gives numeric Pinocchio's M, C, g, aba, kinetic energy and frame placement."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from fndgen.errors import FndgenError
from fndgen.model import bridge_build

#: (URDF joint type, axis) giving each of the collection's 12 joint types, as Pinocchio's URDF parser maps them
JOINTS = [(kind, axis) for kind in ("revolute", "continuous", "prismatic")
          for axis in ("1 0 0", "0 1 0", "0 0 1", "0 0.6 -0.8")]
TYPES = {f"JointModel{s}" for s in ("RX", "RY", "RZ", "RevoluteUnaligned", "RUBX", "RUBY", "RUBZ",
                                    "RevoluteUnboundedUnaligned", "PX", "PY", "PZ", "PrismaticUnaligned")}


def _chain(joints, seed=3):
    """A serial chain of URDF `joints` with random origins and bodies, rotor inertia, and a fixed tool link."""
    rng = np.random.default_rng(seed)
    origin = lambda: (f'<origin xyz="{" ".join(str(float(v)) for v in rng.normal(scale=0.2, size=3))}" '  # noqa: E731
                      f'rpy="{" ".join(str(float(v)) for v in rng.uniform(-1.5, 1.5, 3))}"/>')
    links, chain = ['<link name="l0"/>'], []
    for k, (kind, axis) in enumerate(joints):
        I = rng.uniform(0.01, 0.1, 3)
        links.append(f'<link name="l{k + 1}"><inertial>{origin()}<mass value="{float(rng.uniform(0.5, 3.0))}"/>'
                     f'<inertia ixx="{float(I[0])}" iyy="{float(I[1])}" izz="{float(I[2])}" ixy="0.001" ixz="-0.002" iyz="0.0015"/>'
                     '</inertial></link>')
        limit = '' if kind == "continuous" else '<limit lower="-3" upper="3" effort="10" velocity="2"/>'
        chain.append(f'<joint name="j{k}" type="{kind}"><parent link="l{k}"/><child link="l{k + 1}"/>{origin()}'
                     f'<axis xyz="{axis}"/>{limit}</joint>')
    chain.append(f'<joint name="tool_joint" type="fixed"><parent link="l{len(joints)}"/><child link="tool"/>'
                 f'{origin()}</joint>')
    model = pin.buildModelFromXML(f'<robot name="chain">{"".join(links)}<link name="tool"/>{"".join(chain)}</robot>')
    model.armature = rng.uniform(0.0, 0.3, model.nv)
    return model


def _configuration(model, rng):
    q = []
    for jm in model.joints[1:]:
        a = rng.uniform(-2.0, 2.0)
        q += [np.cos(a), np.sin(a)] if jm.nq == 2 else [a]
    return np.array(q)


@pytest.fixture(scope="module")
def bridged(tmp_path_factory):
    model = _chain(JOINTS)
    outdir = tmp_path_factory.mktemp("bridge")
    gravity = np.array([0.3, -0.2, -9.81])
    bridge_build.run(model, gravity, ["tool"], outdir)
    model.gravity.linear = gravity
    return model, {n: ca.Function.load(str(outdir / f"{n}.casadi")) for n in
                   ("crba", "coriolis", "gravity", "aba", "energy", "kinematics")}


def test_every_joint_type_of_the_collection_gives_numeric_pinocchio(bridged):
    model, f = bridged
    data, rng = model.createData(), np.random.default_rng(0)
    assert {jm.shortname() for jm in model.joints[1:]} == TYPES
    for _ in range(10):
        q, v, tau = _configuration(model, rng), rng.normal(size=model.nv), rng.normal(size=model.nv)
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        checks = {
            "crba": (f["crba"](q), M),
            "coriolis": (f["coriolis"](q, v), pin.computeCoriolisMatrix(model, data, q, v)),
            "gravity": (f["gravity"](q), pin.computeGeneralizedGravity(model, data, q)),
            "aba": (f["aba"](q, v, tau), pin.aba(model, data, q, v, tau)),
            "energy": (f["energy"](q, v), pin.computeKineticEnergy(model, data, q, v)),
        }
        pin.framesForwardKinematics(model, data, q)
        p, R = f["kinematics"](q)
        checks["frame position"] = (p, data.oMf[model.getFrameId("tool")].translation)
        checks["frame rotation"] = (R, data.oMf[model.getFrameId("tool")].rotation)
        for name, (got, want) in checks.items():
            got, want = np.asarray(got, float).reshape(np.shape(want)), np.asarray(want, float)
            assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(want).max())), name


def test_a_joint_outside_the_collection_is_named(tmp_path):
    model = _chain([("revolute", "1 0 0"), ("floating", "1 0 0")])
    with pytest.raises(FndgenError, match="JointModelFreeFlyer is not one of the bridge's"):
        bridge_build.run(model, np.zeros(3), ["tool"], tmp_path)


def test_a_name_the_text_format_cannot_carry_is_refused(tmp_path):
    model = _chain([("revolute", "1 0 0")])
    model.names[1] = "j0\nframes 0"
    with pytest.raises(FndgenError, match="line break"):
        bridge_build.run(model, np.zeros(3), ["tool"], tmp_path)
    assert not (tmp_path / "model.txt").exists()
