"""The MJCF export (dffsm.model.mjcf): the Pinocchio tree and inertias, read back by MuJoCo."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import get_robot

import dffsm
from dffsm.model.mjcf import export_mjcf_command, joint_specs, to_mjcf

try:
    import mujoco
except ImportError:  # pragma: no cover - CI installs it through the test extra
    mujoco = None

needs_mujoco = pytest.mark.skipif(
    mujoco is None, reason="mujoco is not installed (pip install 'dffsm[mujoco]')"
)


@needs_mujoco
@pytest.mark.parametrize("name", ["paper", "variant", "dual-ur5", "paper-free-flyer"])
def test_mjcf_has_the_pinocchio_tree_and_inertias(name):
    robot = get_robot(name)
    xml = to_mjcf(robot)
    m = mujoco.MjModel.from_xml_string(xml)
    assert m.nv == robot.nv
    assert m.nq == robot.nq - (1 if robot.root == "planar" else 0)
    assert m.nbody - 1 == robot.model.njoints - 1
    assert np.all(m.opt.gravity == 0)
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    assert np.all(m.dof_damping == 0) and np.all(m.dof_armature == 0)
    assert np.all(m.dof_frictionloss == 0) and not np.any(m.jnt_limited)
    for k, body in enumerate(robot.bodies, start=1):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, body.name)
        assert b == k
        assert m.body_parentid[b] == robot.model.parents[k]
        assert m.body_mass[b] == pytest.approx(body.mass, rel=1e-15)
        np.testing.assert_allclose(m.body_ipos[b], body.com, atol=1e-15)
        # MuJoCo stores the principal moments: compare the eigenvalues
        eig = np.linalg.eigvalsh(np.array(body.inertia))
        np.testing.assert_allclose(np.sort(m.body_inertia[b]), eig, rtol=1e-12, atol=1e-15)
    for ee in robot.end_effectors:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, ee) >= 0
    assert m.nu == robot.n


def test_mjcf_without_visuals_or_actuators():
    xml = to_mjcf(get_robot("paper"), visual=False, actuators=False)
    assert "<geom type" not in xml and "<actuator" not in xml
    if mujoco is not None:
        m = mujoco.MjModel.from_xml_string(xml)
        assert m.ngeom == 0 and m.nu == 0 and m.nsite == 2
    assert 'gravity="0 0 0"' in xml and "fullinertia" in xml


def test_joint_specs_reject_unsupported_joints():
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.addJoint(root, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(dffsm.UnsupportedJointError, match="ball"):
        joint_specs(model)
    model = pin.Model()
    model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hinge_root")
    with pytest.raises(dffsm.UnsupportedJointError, match="JointModelPlanar"):
        joint_specs(model)


def test_export_mjcf_command(tmp_path, capsys):
    out = tmp_path / "sub" / "paper.xml"
    assert export_mjcf_command("paper", str(out), None, {}) == 0
    text = out.read_text()
    assert text.startswith("<mujoco") and "root_joint_yaw" in text
    assert "wrote" in capsys.readouterr().out
    assert not list(out.parent.glob(".*.tmp"))  # atomic write left no temporary file
    variant = tmp_path / "variant.xml"
    two_links = {"a_lengths": "0.3 0.5", "a_masses": "4 8", "a_inertias": "0.04 0.08"}
    assert export_mjcf_command("paper", str(variant), "free-flyer", two_links) == 0
    assert "<freejoint" in variant.read_text() and "a_link3" not in variant.read_text()
    with pytest.raises(dffsm.DffsmError):
        export_mjcf_command("no-such-robot", str(tmp_path / "x.xml"), None, {})
    if mujoco is not None:
        assert mujoco.MjModel.from_xml_path(str(out)).nv == 9
