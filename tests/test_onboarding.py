"""A user's own robot (issue 13): root choice, tool frames, locked joints, URDF limits, portability.

The spatial robot is two Franka Panda arms from example-robot-data on a cube,
composed here; its fingers are prismatic, so it needs ``locked_joints``.
"""

from __future__ import annotations

import hashlib
import shutil
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import tomli_w
from conftest import get_robot

import dffsm
from dffsm.cli import main
from dffsm.exceptions import DffsmWarning, EndEffectorError, UnsupportedJointError
from dffsm.model.description import ArmMount, compose_robot, example_robot_data_dir
from dffsm.model.limits import torque_limits, warn_start_limits
from dffsm.model.root import out_of_plane_joints
from dffsm.model.tools import tool_frame_candidates
from dffsm.scenario import ScenarioError, scenario_from_dict
from dffsm.toml_files import read_toml

ROOT = Path(__file__).resolve().parents[1]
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


@pytest.fixture(scope="module")
def tools_urdf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper robot as a file whose tools are named left_tool and right_tool."""
    text = get_robot("paper").urdf.replace("a_ee", "left_tool").replace("b_ee", "right_tool")
    path = tmp_path_factory.mktemp("tools") / "planar_tools.urdf"
    path.write_text(text)
    return path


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


def test_info_says_how_the_root_and_tools_were_chosen(tools_urdf, capsys, tmp_path):
    assert main(["info", str(tools_urdf), "--samples", "2"]) == 0
    out = capsys.readouterr().out
    assert "planar (3 base DoF; the default for a file: every arm joint turns" in out
    assert "end effectors left_tool, right_tool (not given: the leaf frame of each arm" in out
    xml = tmp_path / "tools.xml"
    assert main(["export-mjcf", str(tools_urdf), "-o", str(xml)]) == 0
    assert 'site name="left_tool"' in xml.read_text()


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
def test_unlocked_fingers_point_to_locked_joints(dual_panda):
    robot = dffsm.robot_from_urdf(dual_panda, root="free-flyer", end_effectors=TOOLS)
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
    with pytest.raises(dffsm.UnknownNameError, match="arm joint"):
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


def _paper_tables(**changes):
    data = read_toml(ROOT / "sims/paper.toml")
    for key, value in changes.items():
        table, _, name = key.partition(".")
        data[table][name] = value
    return data


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("robot.task", "pose", "the pose task is model-only"),
        ("plant.torque_limit", "effort", 'or "urdf"'),
        ("plant.torque_limit", [1.0, -1.0], 'or "urdf"'),
        ("robot.locked_joints", 3, "list of joint names or a table"),
    ],
)
def test_scenario_refuses_bad_robot_keys(key, value, match):
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(_paper_tables(**{key: value}))


def test_per_joint_torque_limit_saturates_each_joint():
    limit = [0.02, 0.0, 0.0, 0.02, 0.0, 0.0]
    scenario = scenario_from_dict(_paper_tables(**{"plant.torque_limit": limit}))
    fused = dffsm.simulate(scenario, duration=0.3, loop="fused")
    objects = dffsm.simulate(scenario, duration=0.3, loop="objects")
    for r in (fused, objects):
        assert np.abs(r.tau[:, [0, 3]]).max() == pytest.approx(0.02)
        assert np.abs(r.tau[:, [1, 2, 4, 5]]).max() > 0.02
    np.testing.assert_allclose(fused.tau, objects.tau, rtol=0, atol=1e-9)
    # one number for all joints is the same saturation as a list of equal ones
    same = [
        scenario_from_dict(_paper_tables(**{"plant.torque_limit": v})) for v in (0.02, [0.02] * 6)
    ]
    a, b = (dffsm.simulate(s, duration=0.2, loop="fused") for s in same)
    np.testing.assert_array_equal(a.tau, b.tau)


# ---------------------------------------------------------------- portable results
def test_result_rebuilds_its_robot_from_anywhere(tmp_path, monkeypatch):
    from dffsm.playback.robot import robot_for_result

    scen = tmp_path / "scen"
    scen.mkdir()
    text = get_robot("paper").urdf
    (scen / "robot.urdf").write_text(text)
    data = _paper_tables(**{"robot.path": "robot.urdf", "control.duration": 0.05})
    (scen / "s.toml").write_bytes(tomli_w.dumps(data).encode())
    monkeypatch.chdir(tmp_path)
    assert main(["run", "scen/s.toml", "--out", "out", "--no-plots", "--quiet"]) == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    result = dffsm.load_result(tmp_path / "out")
    record = result.info["robot_file"]
    assert record == {
        "path": str((scen / "robot.urdf").resolve()),
        "sha256": hashlib.sha256(text.encode()).hexdigest(),
    }
    assert robot_for_result(result).nq == result.q.shape[1]
    # the result and its robot file moved together: found beside the result
    moved = tmp_path / "moved"
    shutil.copytree(tmp_path / "out", moved)
    shutil.move(scen / "robot.urdf", moved / "robot.urdf")
    assert robot_for_result(dffsm.load_result(moved)).source == str(moved / "robot.urdf")
    (moved / "robot.urdf").write_text(text.replace("<robot ", "<!-- edited -->\n<robot ", 1))
    with pytest.warns(DffsmWarning, match="has changed since the run"):
        robot_for_result(dffsm.load_result(moved))


# ---------------------------------------------------------------- dffsm check
def test_check_the_paper_scenario(capsys):
    assert main(["check", str(ROOT / "sims/paper.toml"), "--duration", "20"]) == 0
    out = capsys.readouterr().out
    assert "start IK     from initial.joint_guess" in out and "no problems found" in out
    assert "root joint   planar (as given)" in out
    assert "min margin [m]" in out and "min sigma [m/rad]" in out and "offset [mm]" in out


def test_arm_reach_is_the_sum_of_the_link_lengths():
    from dffsm.model.kinematics import arm_reach

    robot = get_robot("variant")
    reaches = [reach for _, reach in arm_reach(robot.model, robot.frame_ids)]
    assert reaches == pytest.approx([0.3 + 0.5 + 0.4 + 0.35, 0.6 + 0.9], abs=1e-12)


def test_check_names_the_ik_branch_and_where_a_path_leaves_the_reach():
    from dffsm.simulation.preflight import check_scenario

    data = _paper_tables(**{"control.duration": 20.0})
    del data["initial"]["joint_guess"]
    report = check_scenario(scenario_from_dict(data), samples=200)
    assert report.ik_branch.startswith("no initial.joint_guess")
    assert "signs per arm" in report.ik_branch
    assert report.problems == [] and report.unreachable_t is None
    # arm a's path runs straight up at 5 cm/s: 0.37 m of margin at the start
    data["paths"][0] = {"type": "line", "start": [0.1, 2.3], "velocity": [0.0, 0.05]}
    report = check_scenario(scenario_from_dict(data), samples=200)
    assert report.unreachable_t is not None and 5.0 < report.unreachable_t < 12.0
    assert any("cannot be followed" in p for p in report.problems)
    assert any(p.startswith("a_ee comes within") for p in report.problems)


def test_arm_reach_stops_at_the_root() -> None:
    """A tool frame on the base: its reach is its offset (the drifting-base check looped)."""
    from dffsm.model.kinematics import arm_reach
    from dffsm.simulation.reach import reach_problem

    ur5 = dffsm.load_robot("dual-ur5", end_effectors=("a_ee", "b_base"))
    (_, _), (joint, reach) = arm_reach(ur5.model, ur5.frame_ids)
    tool = ur5.model.frames[ur5.frame_ids[1]]
    assert joint == 1 and reach == pytest.approx(np.linalg.norm(tool.placement.translation))
    q = np.tile(ur5.neutral(), (2, 1))
    far = np.tile(ur5.task_position(ur5.neutral()) + 10.0, (2, 1))
    assert reach_problem(ur5, q, far) is not None
