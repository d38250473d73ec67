"""Which joints move: the arms by default, patterns, kept joints, values and their limits.

The robot is built here: a torso joint both arms hang from, two 2-link arms,
a head with a limited tilt joint whose range excludes 0, and a continuous
wheel; so every rule of the plan has a joint to act on.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import dffsm
from dffsm.model.locking import NAMED, OFF_PATH, SHARED

TOOLS = ("l_tool", "r_tool")
ARMS = ("l_j0", "l_j1", "r_j0", "r_j1")


def _link(name: str, mass: float = 1.0) -> str:
    i = 0.01 * mass
    return (
        f'<link name="{name}"><inertial><mass value="{mass}"/><origin xyz="0.1 0 0"/>'
        f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def _joint(name, parent, child, kind="revolute", xyz="0 0 0", axis="0 0 1", limit=(-3, 3)):
    lim = f'<limit lower="{limit[0]}" upper="{limit[1]}" effort="10" velocity="2"/>'
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>{lim if kind != "continuous" else ""}</joint>'
    )


def torso_robot() -> str:
    parts = [_link("base", 20.0), _link("torso", 5.0), _joint("torso_j", "base", "torso")]
    for s, y in (("l", 0.3), ("r", -0.3)):
        parts += [
            _link(f"{s}0"),
            _joint(f"{s}_j0", "torso", f"{s}0", xyz=f"0 {y} 0.5", axis="0 1 0"),
            _link(f"{s}1"),
            _joint(f"{s}_j1", f"{s}0", f"{s}1", xyz="0.3 0 0", axis="0 1 0"),
            f'<link name="{s}_tool"/><joint name="{s}_tool_j" type="fixed"><parent link="{s}1"/>'
            f'<child link="{s}_tool"/><origin xyz="0.3 0 0"/></joint>',
        ]
    parts += [
        _link("head", 2.0),
        _joint("head_tilt", "torso", "head", xyz="0 0 0.8", axis="0 1 0", limit=(0.2, 0.9)),
        _link("wheel", 3.0),
        _joint("wheel_j", "base", "wheel", kind="continuous", axis="1 0 0"),
    ]
    return '<robot name="torso">' + "".join(parts) + "</robot>"


def load(**kw) -> dffsm.FreeFloatingRobot:
    return dffsm.robot_from_urdf(torso_robot(), root="free-flyer", end_effectors=TOOLS, **kw)


def test_by_default_only_the_arms_move_and_each_lock_says_why():
    robot = load()
    assert robot.joint_names == ARMS
    why = {j.name: j for j in robot.locked}
    assert set(why) == {"torso_j", "head_tilt", "wheel_j"}
    assert why["torso_j"].reason == f"{SHARED} l_tool, r_tool" and why["torso_j"].value == 0.0
    assert why["wheel_j"].reason == OFF_PATH and why["wheel_j"].value == 0.0
    # 0 is outside the head's limits: it stays at the nearest one, and the reason says so
    assert (
        why["head_tilt"].value == 0.2 and "outside its limits [0.2, 0.9]" in why["head_tilt"].reason
    )
    assert "head_tilt = 0.2" in why["head_tilt"].describe()


def test_locked_bodies_are_merged_where_they_were_frozen():
    """The total mass stays, and the head's CoM sits where its joint was locked."""
    robot = load()
    assert robot.total_mass == pytest.approx(20 + 5 + 4 * 1 + 2 + 3)
    full = pin.buildModelFromXML(torso_robot(), pin.JointModelFreeFlyer())
    q = pin.neutral(full)
    q[full.idx_qs[full.getJointId("head_tilt")]] = 0.2
    com_full = pin.centerOfMass(full, full.createData(), q)
    com = pin.centerOfMass(robot.model, robot.model.createData(), robot.neutral())
    np.testing.assert_allclose(com, com_full, rtol=0, atol=1e-14)


def test_keep_patterns_and_values():
    robot = load(keep_joints=["torso_*"])
    assert robot.joint_names == ("torso_j", *ARMS)
    robot = load(locked_joints={"l_*": None, "wheel_j": 0.5}, keep_joints=["torso_j"])
    why = {j.name: j for j in robot.locked}
    assert robot.joint_names == ("torso_j", "r_j0", "r_j1")
    assert why["l_j0"].reason == NAMED and why["l_j1"].value == 0.0
    assert why["wheel_j"].value == 0.5  # a continuous joint's value is its angle [rad]


def test_a_name_beats_a_pattern_and_a_given_value_outside_the_limits_is_noted():
    robot = load(locked_joints={"*_j0": 0.1, "r_j0": 0.2, "head_tilt": 5.0})
    why = {j.name: j for j in robot.locked}
    assert (why["l_j0"].value, why["r_j0"].value) == (0.1, 0.2)
    assert (
        why["head_tilt"].value == 5.0 and "outside its limits [0.2, 0.9]" in why["head_tilt"].reason
    )


def test_continuous_joint_locked_at_an_angle_is_placed_there():
    robot = load(locked_joints={"wheel_j": math.pi / 2})
    wheel = robot.model.getFrameId("wheel")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.neutral())
    # the wheel turned a quarter about x: its y axis is the world's z
    np.testing.assert_allclose(data.oMf[wheel].rotation[:, 1], [0, 0, 1], atol=1e-15)


def test_lock_errors_name_the_options():
    with pytest.raises(dffsm.UnknownNameError, match="finger") as err:
        load(locked_joints=["*finger*"])
    assert "head_tilt" in str(err.value)
    with pytest.raises(dffsm.UnknownNameError, match="keep_joints"):
        load(keep_joints=["neck"])
    with pytest.raises(dffsm.InvalidParameterError, match="torso_j is also in locked_joints"):
        load(locked_joints=["torso_j"], keep_joints=["torso*"])
    with pytest.raises(dffsm.InvalidParameterError, match="finite number"):
        load(locked_joints={"head_tilt": "up"})
    with pytest.raises(dffsm.DffsmError, match="no joint is left to move the end effectors"):
        load(locked_joints=["l_*", "r_*"])
    # one arm locked whole: its tool moves only through the base's reaction, so refused
    with pytest.raises(dffsm.DffsmError, match="every joint on the path to end effector l_tool"):
        load(locked_joints=["l_*"])
    # one string is not a list of one-letter names; a name is a string
    with pytest.raises(
        dffsm.InvalidParameterError, match=r'list of names or patterns: \["torso_j"\]'
    ):
        load(keep_joints="torso_j")
    with pytest.raises(dffsm.InvalidParameterError, match="strings"):
        load(keep_joints=[3])
    with pytest.raises(dffsm.InvalidParameterError, match="different values; name l_j0 itself"):
        load(locked_joints={"l_j*": 0.1, "*_j0": 0.2})


def test_info_lists_the_locks(tmp_path, capsys):
    from dffsm.cli import main

    path = tmp_path / "torso.urdf"
    path.write_text(torso_robot())
    assert (
        main(["info", str(path), "--root", "free-flyer", "--end-effectors", ",".join(TOOLS)]) == 0
    )
    out = capsys.readouterr().out
    assert "head_tilt" in out and "shared by the paths of l_tool, r_tool" in out
