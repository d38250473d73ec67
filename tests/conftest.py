"""Shared fixtures: the robots every model test runs on, and seeded states."""

from __future__ import annotations

import numpy as np
import pytest

import dffsm
from dffsm.model.description import example_robot_data_dir

_ERD = example_robot_data_dir() / "robots"

# The paper robot; a variant of the same xacro with other link counts and
# lengths; two real UR5 arms on a box with a free-flyer root; pose tasks; and two
# robots of example-robot-data.
VARIANT_ARGS = {
    "a_lengths": "0.3 0.5 0.4 0.35",
    "a_masses": "4 8 6 3",
    "a_inertias": "0.04 0.08 0.06 0.03",
    "b_lengths": "0.6 0.9",
    "b_masses": "9 12",
    "b_inertias": "0.09 0.15",
}

ROBOT_SPECS = {
    "paper": dict(path="paper"),
    "variant": dict(path="paper", xacro_args=VARIANT_ARGS),
    "paper-free-flyer": dict(path="paper", root="free-flyer"),
    "dual-ur5": dict(path="dual-ur5"),
    "paper-pose": dict(path="paper", task="pose"),
    "dual-ur5-pose": dict(path="dual-ur5", task="pose"),
    # other labs' files as they are: merged fixed bodies, locked joints; PR2's forearm
    # and wrist rolls are continuous joints (two coordinates of q each)
    "baxter": dict(
        path=_ERD / "baxter_description/urdf/baxter.urdf",
        root="free-flyer",
        end_effectors=("left_gripper", "right_gripper"),
    ),
    "pr2": dict(
        path=_ERD / "pr2_description/urdf/pr2.urdf",
        root="free-flyer",
        end_effectors=("l_gripper_tool_frame", "r_gripper_tool_frame"),
    ),
}

_CACHE: dict[str, dffsm.FreeFloatingRobot] = {}


def get_robot(name: str) -> dffsm.FreeFloatingRobot:
    if name not in _CACHE:
        spec = dict(ROBOT_SPECS[name])
        _CACHE[name] = dffsm.load_robot(spec.pop("path"), **spec)
    return _CACHE[name]


@pytest.fixture(params=list(ROBOT_SPECS), scope="session")
def robot(request: pytest.FixtureRequest) -> dffsm.FreeFloatingRobot:
    return get_robot(request.param)


@pytest.fixture(params=["paper", "variant", "dual-ur5"], scope="session")
def position_robot(request: pytest.FixtureRequest) -> dffsm.FreeFloatingRobot:
    return get_robot(request.param)


@pytest.fixture(scope="session")
def paper() -> dffsm.FreeFloatingRobot:
    return get_robot("paper")


def random_state(robot: dffsm.FreeFloatingRobot, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A seeded configuration and arm rates [rad/s]."""
    rng = np.random.default_rng(seed)
    return robot.random_configuration(rng), rng.standard_normal(robot.n)


#: The arm joints of the paper's start [rad].
START = np.array([0.0, -0.6, 1.2, 0.0, 0.6, -1.2])


def paper_start(robot):
    """The paper robot's start configuration: the base at (0, 0.5), the arms at START."""
    q = robot.neutral()
    q[:2] = [0.0, 0.5]
    q[4:] = START
    return q
