"""A user's own robot: root choice, tool frames, locked joints, URDF limits, arms and reach.

The spatial robot is two Franka Panda arms from example-robot-data on a cube,
composed here; its fingers are prismatic, so it needs ``locked_joints``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest
from conftest import get_robot

import dffsm
from dffsm.cli import main
from dffsm.exceptions import DffsmWarning, EndEffectorError, UnsupportedJointError
from dffsm.model.description import (
    ArmMount,
    compose_robot,
    example_robot_data_dir,
    read_description,
    robots_dir,
)
from dffsm.model.kinematics import arm_joints
from dffsm.model.limits import torque_limits, warn_start_limits
from dffsm.model.locking import OFF_PATH
from dffsm.model.root import out_of_plane_joints
from dffsm.model.tools import tool_frame_candidates

FINGERS = [f"{s}_panda_finger_joint{i}" for s in "ab" for i in (1, 2)]
TOOLS = ("a_tool", "b_tool")


@pytest.fixture(scope="module")
def dual_panda() -> str:
    panda = example_robot_data_dir() / "robots/panda_description/urdf/panda.urdf"
    arms = [
        ArmMount(panda, prefix=f"{s}_", tip="panda_hand", ee=f"{s}_tool", xyz=(x, 0.5, 0.0),
                 rpy=(-np.pi / 2, 0.0, 0.0))
        for s, x in (("a", 0.3), ("b", -0.3))
    ]  # fmt: skip
    return compose_robot(arms, name="dual_panda")


@pytest.fixture(scope="module")
def locked_panda(dual_panda: str) -> dffsm.FreeFloatingRobot:
    return dffsm.robot_from_urdf(
        dual_panda, root="free-flyer", end_effectors=TOOLS, locked_joints=FINGERS
    )


# ---------------------------------------------------------------- root
def test_planar_root_refused_on_a_spatial_robot(dual_panda):
    with pytest.raises(UnsupportedJointError) as err:
        dffsm.robot_from_urdf(dual_panda, end_effectors=TOOLS, locked_joints=FINGERS)
    assert 'root = "free-flyer"' in str(err.value)
    # joint1 of each arm turns about the base's y (the arms are mounted rolled by -pi/2)
    assert "a_panda_joint1" in err.value.joints and "a_panda_joint2" not in err.value.joints
    with pytest.raises(UnsupportedJointError, match="free-flyer"):
        dffsm.load_robot("dual-ur5", root="planar")


def test_plane_test_on_the_shipped_robots():
    assert out_of_plane_joints(get_robot("paper").model) == []
    # the free-flyer paper robot's arms still move in the plane; the UR5s do not
    assert out_of_plane_joints(get_robot("paper-free-flyer").model) == []
    # a UR5's lift, elbow and wrist-1 axes are parallel, along the base's z as mounted
    assert out_of_plane_joints(get_robot("dual-ur5").model) == [
        f"{s}_{j}_joint" for s in "ab" for j in ("shoulder_pan", "wrist_2")
    ]


# ---------------------------------------------------------------- end effectors
def test_no_end_effectors_lists_each_arms_leaf_frames(dual_panda, capsys):
    with pytest.raises(EndEffectorError) as err:
        dffsm.robot_from_urdf(dual_panda, root="free-flyer")
    exc = err.value
    assert set(exc.candidates) == {"a_panda_joint1", "b_panda_joint1"}
    assert "a_tool" in exc.candidates["a_panda_joint1"]
    assert "a_panda_leftfinger" in exc.candidates["a_panda_joint1"]
    assert exc.suggestion is None and not exc.given  # two fingers and a tool: no guess
    assert "panda_link3" not in str(exc) and "a_panda_link3" in exc.available
    assert main(["info", "dual-ur5", "--end-effectors", "x,y"]) == 2
    assert "candidate tool frames" in capsys.readouterr().err


def test_leaf_frames_of_the_paper_robot():
    assert tool_frame_candidates(get_robot("paper").model) == {
        "a_joint1": ("a_ee",),
        "b_joint1": ("b_ee",),
    }


# ---------------------------------------------------------------- locked joints
def test_fingers_are_locked_by_default_and_kept_fingers_point_to_locked_joints(dual_panda):
    robot = dffsm.robot_from_urdf(dual_panda, root="free-flyer", end_effectors=TOOLS)
    assert {j.name for j in robot.locked} == set(FINGERS) and robot.n == 14
    assert all(j.reason == OFF_PATH and j.value == 0.0 for j in robot.locked)
    robot = dffsm.robot_from_urdf(
        dual_panda, root="free-flyer", end_effectors=TOOLS, keep_joints=["*finger*"]
    )
    assert robot.n == 18 and not robot.locked
    with pytest.raises(UnsupportedJointError, match=r"locked_joints = \[") as err:
        robot.kinematic_parameters()
    assert set(err.value.joints) == set(FINGERS)


def test_locked_fingers_give_a_revolute_robot(locked_panda):
    robot = locked_panda
    assert robot.n == 14 and not set(FINGERS) & set(robot.joint_names)
    theta = robot.kinematic_parameters()
    q = robot.random_configuration(np.random.default_rng(3))
    J = robot.reduced_dynamics(q, np.zeros(robot.n)).J
    np.testing.assert_allclose(robot.J_hat(q, theta), J, rtol=0, atol=1e-10)


def test_locked_value_places_the_finger(dual_panda):
    def finger(locked):
        robot = dffsm.robot_from_urdf(
            dual_panda, root="free-flyer", end_effectors=TOOLS, locked_joints=locked
        )
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.neutral())
        return data.oMf[robot.model.getFrameId("a_panda_leftfinger")].translation

    closed = finger(FINGERS)
    opened = finger({**dict.fromkeys(FINGERS, 0.0), "a_panda_finger_joint1": 0.03})
    assert np.linalg.norm(opened - closed) == pytest.approx(0.03, abs=1e-12)
    with pytest.raises(
        dffsm.UnknownNameError, match=r"no joint named .a_panda_joint9. \(in locked_joints\)"
    ):
        finger(["a_panda_joint9"])
    for bad in (True, float("nan")):  # True is not 1.0 m
        with pytest.raises(dffsm.InvalidParameterError, match="finite number"):
            finger({**dict.fromkeys(FINGERS, 0.0), "a_panda_finger_joint1": bad})


# ---------------------------------------------------------------- limits
def test_torque_limits_from_the_urdf_and_per_joint(locked_panda, paper):
    per_arm = [87.0] * 4 + [12.0] * 3
    np.testing.assert_array_equal(torque_limits("urdf", locked_panda), per_arm * 2)
    assert torque_limits(0.0, paper) is None
    np.testing.assert_array_equal(torque_limits(2.0, paper), [2.0] * 6)
    np.testing.assert_array_equal(torque_limits([1, 0, 0, 1, 0, 0], paper), [1, np.inf, np.inf] * 2)
    with pytest.raises(dffsm.InvalidParameterError, match="2 limits for 6 arm joints"):
        torque_limits([1.0, 2.0], paper)


def test_start_outside_the_urdf_limits_warns(locked_panda, paper):
    # a Panda's joint 4 lies in [-3.07, -0.07] rad: its neutral 0 is outside
    with pytest.warns(DffsmWarning, match=r"a_panda_joint4 = 0 not in \[-3.072, -0.0698\]"):
        warn_start_limits(locked_panda, locked_panda.neutral())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_start_limits(paper, paper.neutral())  # +-2 pi: no warning


# ---------------------------------------------------------------- arms and their reach
def _link(name: str, length: float) -> str:
    return f"""
  <link name="{name}">
    <inertial><origin xyz="{length / 2} 0 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>"""


def _joint(name: str, parent: str, child: str, x: float, y: float = 0.0) -> str:
    return f"""
  <joint name="{name}" type="revolute">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{x} {y} 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>"""


def uneven_urdf() -> str:
    """Arm `l` of 4 links, arm `r` of 2, and a camera joint on the base (on no arm)."""
    parts = [_link("base", 0.0)]
    parent = "base"
    for k, length in enumerate((0.3, 0.5, 0.4, 0.35)):
        parts += [
            _link(f"l{k}", length),
            _joint(f"l_joint{k}", parent, f"l{k}", 0.5 if k == 0 else 0.3),
        ]
        parent = f"l{k}"
    parts.append(
        f'<link name="left_tool"/><joint name="l_tool" type="fixed"><parent link="{parent}"/>'
        '<child link="left_tool"/><origin xyz="0.35 0 0"/></joint>'
    )
    parts += [_link("cam", 0.1), _joint("cam_joint", "base", "cam", 0.0, 0.4)]
    parent = "base"
    for k, length in enumerate((0.6, 0.9)):
        parts += [
            _link(f"r{k}", length),
            _joint(f"r_joint{k}", parent, f"r{k}", -0.5 if k == 0 else 0.6),
        ]
        parent = f"r{k}"
    parts.append(
        f'<link name="right_tool"/><joint name="r_tool" type="fixed"><parent link="{parent}"/>'
        '<child link="right_tool"/><origin xyz="0.9 0 0"/></joint>'
    )
    return '<robot name="uneven">' + "".join(parts) + "</robot>"


def test_arm_joints_follow_the_tree() -> None:
    tools = ("left_tool", "right_tool")
    assert [j.name for j in dffsm.robot_from_urdf(uneven_urdf(), end_effectors=tools).locked] == [
        "cam_joint"
    ]
    robot = dffsm.robot_from_urdf(uneven_urdf(), end_effectors=tools, keep_joints=["cam_joint"])
    groups = arm_joints(robot.model, robot.frame_ids, robot.nb)
    names = robot.joint_names
    assert [[names[j] for j in g] for g in groups] == [
        [f"l_joint{k}" for k in range(4)],
        ["r_joint0", "r_joint1"],
        ["cam_joint"],  # kept, on neither arm's chain: a group of its own
    ]
    variant = get_robot("variant")  # the paper xacro with 4 and 2 links
    assert arm_joints(variant.model, variant.frame_ids, variant.nb) == [[0, 1, 2, 3], [4, 5]]


def test_arm_reach_is_the_sum_of_the_link_lengths():
    from dffsm.model.kinematics import arm_reach

    robot = get_robot("variant")
    reaches = [reach for _, reach in arm_reach(robot.model, robot.frame_ids)]
    assert reaches == pytest.approx([0.3 + 0.5 + 0.4 + 0.35, 0.6 + 0.9], abs=1e-12)


# ---------------------------------------------------------------- composing, package URIs
def test_compose_keeps_link_and_joint_names_apart(tmp_path):
    """z1 has a link and a joint both named gripperStator, which URDF allows."""
    z1 = example_robot_data_dir() / "robots/z1_description/urdf/z1.urdf"
    arms = [
        ArmMount(z1, prefix=f"{s}_", tip="link06", ee=f"{s}_ee", xyz=(0.0, y, 0.5))
        for s, y in (("a", 0.3), ("b", -0.3))
    ]
    robot = dffsm.robot_from_urdf(
        compose_robot(arms), root="free-flyer", end_effectors=("a_ee", "b_ee")
    )
    assert robot.n == 12 and [j.name for j in robot.locked] == ["a_jointGripper", "b_jointGripper"]
    # a real clash is still refused, naming the kind of name that clashes
    with pytest.raises(dffsm.RobotDescriptionError, match="link name 'a_world' occurs twice"):
        compose_robot([arms[0], ArmMount(z1, prefix="a_", tip="link06", ee="c_ee")])
    with pytest.raises(dffsm.RobotDescriptionError, match="link name 'a_link01' occurs twice"):
        compose_robot([ArmMount(z1, prefix="a_", tip="link06", ee="a_link01")])
    # two arms whose links differ but whose joints share a name, under one prefix
    for arm in "xy":
        (tmp_path / f"{arm}.urdf").write_text(
            f'<robot name="{arm}"><link name="{arm}0"/><link name="{arm}1"><inertial>'
            '<mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>'
            f'</inertial></link><joint name="j" type="revolute"><parent link="{arm}0"/>'
            f'<child link="{arm}1"/><axis xyz="0 0 1"/>'
            '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'
        )
    mounts = [
        ArmMount(tmp_path / f"{a}.urdf", prefix="p_", tip=f"{a}1", ee=f"{a}_ee") for a in "xy"
    ]
    with pytest.raises(dffsm.RobotDescriptionError, match="joint name 'p_j' occurs twice"):
        compose_robot(mounts)


def test_package_uris_resolve_through_example_robot_data_and_ros_package_path(
    tmp_path, monkeypatch
):
    uri = "package://example-robot-data/robots/baxter_description/urdf/baxter.urdf"
    robot = dffsm.load_robot(
        uri, root="free-flyer", end_effectors=("left_gripper", "right_gripper")
    )
    assert robot.n == 14
    own = tmp_path / "my_robot_description" / "urdf"
    own.mkdir(parents=True)
    (own / "r.urdf").write_text(read_description(robots_dir() / "dffsm.urdf.xacro"))
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(tmp_path))
    assert dffsm.load_robot("package://my_robot_description/urdf/r.urdf").n == 6
    with pytest.raises(
        dffsm.RobotDescriptionError, match=r"not found; looked in .*" + tmp_path.name
    ):
        dffsm.load_robot("package://my_robot_description/urdf/missing.urdf")
    for bad in ("package://my_robot_description/../../etc/r.urdf", "package://", "package://x"):
        with pytest.raises(dffsm.RobotDescriptionError, match="write package://NAME/path"):
            dffsm.load_robot(bad)
