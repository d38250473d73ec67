"""Other labs' robots as they are: every dual-arm robot example-robot-data ships.

Each is loaded with only its root and two tool frames named, as a new user
would. What must hold for every entry: only arm joints move (each on exactly
one tool's path, and every joint that is on one path moves; the paths are read
independently, from Pinocchio's support sets of the unlocked file), the reduced
model is sound (M* symmetric positive definite, the generalized Jacobian the
virtual manipulator rebuilds), and a file that needs the inertia repair says so
without it. Two of them (Baxter, PR2) also run the property tests of the model
layer (conftest.ROBOT_SPECS).
"""

from __future__ import annotations

import warnings

import numpy as np
import pinocchio as pin
import pytest

import dffsm
from dffsm.exceptions import DffsmWarning
from dffsm.model.description import example_robot_data_dir
from dffsm.model.locking import OFF_PATH, SHARED

TIAGO = ("arm_left_tool_link", "arm_right_tool_link")
TALOS = ("gripper_left_base_link", "gripper_right_base_link")
GRIPPERS = ("l_gripper", "r_gripper")
WRISTS = ("l_wrist", "r_wrist")

#: file under example-robot-data/robots -> (tool frames, arm joints, needs the inertia repair)
DUAL_ARM = {
    "baxter_description/urdf/baxter.urdf": (("left_gripper", "right_gripper"), 14, False),
    "tiago_description/robots/tiago_dual.urdf": (TIAGO, 14, False),
    "tiago_pro_description/robots/tiago_pro.urdf": (TIAGO, 14, False),
    **{f"talos_data/robots/talos_{v}.urdf": (TALOS, 14, False)
       for v in ("full_v2", "full_v2_box", "reduced", "reduced_box", "reduced_corrected")},
    "g1_description/urdf/g1_29dof_rev_1_0.urdf": (("left_rubber_hand", "right_rubber_hand"), 14,
                                                  False),
    "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf": (
        ("left_hand_palm_link", "right_hand_palm_link"), 14, False),
    "romeo_description/urdf/romeo.urdf": (GRIPPERS, 14, False),
    "romeo_description/urdf/romeo_small.urdf": (GRIPPERS, 14, True),
    # its grippers' joints move no mass (M would be singular): the wrists are the tools
    "romeo_description/urdf/romeo_laas_small.urdf": (WRISTS, 14, True),
    "icub_description/robots/icub.urdf": (GRIPPERS, 14, True),
    "icub_description/robots/icub_reduced.urdf": (GRIPPERS, 14, True),
    "pr2_description/urdf/pr2.urdf": (("l_gripper_tool_frame", "r_gripper_tool_frame"), 14, False),
    "centauro_description/urdf/centauro.urdf": (("arm1_8", "arm2_8"), 12, False),
    "alex_description/urdf/alex_nub_hands.urdf": (("leftNub", "rightNub"), 14, False),
    "alex_description/urdf/alex_psyonic_hands.urdf": (
        ("LeftGripperYawLink", "RightGripperYawLink"), 14, False),
    "alex_description/urdf/alex_sake_hands.urdf": (("LeftSakePalmLink", "RightSakePalmLink"), 14,
                                                   False),
    "human_description/robots/human.urdf": (("left_hand", "right_hand"), 16, False),
    "simple_humanoid_description/urdf/simple_humanoid.urdf": (WRISTS, 14, False),
    "simple_humanoid_description/urdf/simple_humanoid_classical.urdf": (WRISTS, 14, False),
}  # fmt: skip


def _path(name: str):
    path = example_robot_data_dir() / "robots" / name
    if not path.exists():  # an older example-robot-data
        pytest.skip(f"{name} is not in this example-robot-data")
    return path


def _load(name: str) -> dffsm.FreeFloatingRobot:
    tools, _, repair = DUAL_ARM[name]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DffsmWarning)  # the repairs and start limits
        return dffsm.load_robot(_path(name), root="free-flyer", end_effectors=tools,
                                repair_inertia=repair)  # fmt: skip


def _tool_paths(name: str) -> dict[str, int]:
    """Joint -> how many tool paths it is on, in the file's full model (Pinocchio's supports)."""
    tools = DUAL_ARM[name][0]
    full = pin.buildModelFromUrdf(str(_path(name)), pin.JointModelFreeFlyer())
    count = {full.names[k]: 0 for k in range(2, full.njoints)}
    for tool in tools:
        for k in full.supports[full.frames[full.getFrameId(tool)].parentJoint]:
            if k > 1:
                count[full.names[k]] += 1
    return count


@pytest.mark.parametrize("name", list(DUAL_ARM))
def test_real_robot_loads_with_only_its_arms_moving(name):
    robot = _load(name)
    _, n, repair = DUAL_ARM[name]
    assert robot.n == n and robot.nb == 6
    count = _tool_paths(name)
    assert list(robot.joint_names) == [j for j, c in count.items() if c == 1]
    assert {lock.name for lock in robot.locked} == {j for j, c in count.items() if c != 1}
    for lock in robot.locked:
        assert lock.reason.startswith(OFF_PATH if count[lock.name] == 0 else SHARED)
    assert bool(robot.repairs) == repair


@pytest.mark.parametrize("name", list(DUAL_ARM))
def test_real_robot_reduced_model_is_sound(name):
    robot = _load(name)
    rng = np.random.default_rng(7)
    q = robot.random_configuration(rng)
    red = robot.reduced_dynamics(q, rng.standard_normal(robot.n))
    M = red.M
    assert np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max()
    assert np.linalg.eigvalsh(M).min() > 0
    theta = robot.kinematic_parameters()
    np.testing.assert_allclose(robot.J_hat(q, theta), red.J, rtol=0, atol=1e-10)


@pytest.mark.parametrize("name", [k for k, v in DUAL_ARM.items() if v[2]])
def test_real_robot_that_needs_a_repair_says_so(name):
    tools = DUAL_ARM[name][0]
    with pytest.raises(dffsm.InertiaError, match="repair_inertia") as err:
        dffsm.load_robot(_path(name), root="free-flyer", end_effectors=tools)
    assert err.value.body in {r.body for r in _load(name).repairs}
