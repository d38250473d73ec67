"""Bad input: every case raises a DffsmError subclass whose message says what to fix."""

from __future__ import annotations

import numpy as np
import pytest

import dffsm
from dffsm.model.description import read_description, robots_dir

XACRO = robots_dir() / "dffsm.urdf.xacro"


def test_missing_end_effector_lists_the_tool_frames():
    # the message offers each arm's leaf frame, not every frame of the file
    with pytest.raises(dffsm.UnknownNameError) as err:
        dffsm.load_robot("paper", end_effectors=("a_ee", "c_ee"))
    msg = str(err.value)
    assert "'c_ee'" in msg and "arm from a_joint1: a_ee" in msg and "arm from b_joint1: b_ee" in msg
    assert "a_link2" not in msg
    assert err.value.name == "c_ee"
    assert "b_ee" in err.value.available and "a_link2" in err.value.available


def test_fewer_than_two_end_effectors():
    with pytest.raises(dffsm.InvalidParameterError, match="at least two end-effector"):
        dffsm.load_robot("paper", end_effectors=("a_ee",))


def test_wrong_shapes_state_both(paper):
    q, dq = paper.neutral(), np.zeros(paper.n)
    with pytest.raises(dffsm.ShapeError, match=r"q has shape \(9,\), expected \(10,\)"):
        paper.reduced_dynamics(q[:-1], dq)
    with pytest.raises(dffsm.ShapeError, match=r"dq has shape \(2, 3\), expected \(6,\)"):
        paper.reduced_dynamics(q, dq.reshape(2, 3))
    with pytest.raises(dffsm.ShapeError, match=r"expected \(28,\)"):
        paper.J_hat(q, np.zeros(3))


@pytest.mark.parametrize(
    "kwargs, option",
    [(dict(root="fixed"), "root"), (dict(task="velocity"), "task")],
)
def test_unsupported_root_or_task(kwargs, option):
    with pytest.raises(dffsm.InvalidOptionError) as err:
        dffsm.load_robot("paper", **kwargs)
    assert err.value.option == option
    assert "choose one of" in str(err.value)


@pytest.mark.parametrize(
    "args, why",
    [
        ({"a_masses": "5 -1 10"}, "negative"),
        ({"a_masses": "5 0 10"}, "zero mass with a non-zero inertia"),
        ({"b_inertias": "0.05 -0.1 0.1"}, "not positive definite"),
        ({"base_izz": "30", "base_ixx": "10", "base_iyy": "10"}, "triangle inequality"),
    ],
)
def test_unphysical_inertia(args, why):
    with pytest.raises(dffsm.InertiaError, match=why) as err:
        dffsm.load_robot("paper", xacro_args=args)
    assert err.value.body in ("a_link2", "b_link2", "base")


def test_massless_moving_body_rejected(tmp_path):
    """The last link of an arm with no inertial: its joint moves nothing, so M is singular.

    A massless link is allowed as such (a massless link between two massive ones
    is a valid mechanism); the check is on the mass matrix, and it names the joint.
    """
    text = read_description(XACRO)
    start = text.index("<inertial>", text.index('<link name="b_link3"'))
    end = text.index("</inertial>", start) + len("</inertial>")
    path = tmp_path / "massless.urdf"
    path.write_text(text[:start] + text[end:])
    with pytest.raises(dffsm.RobotDescriptionError, match="'b_joint3' moves no mass"):
        dffsm.load_robot(path)
    start = text.index("<inertial>", text.index('<link name="b_link2"'))
    end = text.index("</inertial>", start) + len("</inertial>")
    path.write_text(text[:start] + text[end:])
    assert dffsm.load_robot(path).n == 6  # link 3 still gives joint 2 something to move


def test_perturbed_rejects_bad_factors(paper):
    with pytest.raises(dffsm.InvalidParameterError, match="positive"):
        paper.perturbed(mass_scale=0.0)
    with pytest.raises(dffsm.InvalidParameterError, match="positive"):
        paper.perturbed(length_scale={"a_link1": -1.0})
    with pytest.raises(dffsm.UnknownNameError, match="a_link1"):
        paper.perturbed(mass_scale={"a_link9": 1.1})


def test_not_a_robot_description(tmp_path):
    txt = tmp_path / "robot.txt"
    txt.write_text("hello")
    with pytest.raises(dffsm.RobotDescriptionError, match=r"\.urdf, \.xacro"):
        dffsm.load_robot(txt)
    html = tmp_path / "robot.urdf"
    html.write_text("<html><body/></html>")
    with pytest.raises(dffsm.RobotDescriptionError, match="root element is <html>"):
        dffsm.load_robot(html)
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot><link></robot>")
    with pytest.raises(dffsm.RobotDescriptionError, match="not well-formed"):
        dffsm.load_robot(broken)
    with pytest.raises(dffsm.RobotDescriptionError, match="does not exist"):
        dffsm.load_robot(tmp_path / "nothing.urdf")
    with pytest.raises(dffsm.RobotDescriptionError, match="shipped robots: paper"):
        dffsm.load_robot("papr")


def test_unknown_xacro_argument():
    with pytest.raises(dffsm.XacroArgumentError) as err:
        dffsm.load_robot("paper", xacro_args={"a_lenghts": "0.2 0.7"})
    assert err.value.name == "a_lenghts"
    assert "a_lengths" in str(err.value)


def test_xacro_args_on_plain_urdf(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_text(read_description(XACRO))
    with pytest.raises(dffsm.RobotDescriptionError, match="plain URDF"):
        dffsm.load_robot(path, xacro_args={"a_lengths": "1 1 1"})


def test_mismatched_link_lists_reported_by_xacro():
    with pytest.raises(dffsm.RobotDescriptionError, match="xacro failed"):
        dffsm.load_robot("paper", xacro_args={"a_lengths": "0.2 0.75 0.75 0.5"})
    # a shorter list must not silently drop the extra masses and inertias
    with pytest.raises(dffsm.RobotDescriptionError, match="they have 2, 3 and 3"):
        dffsm.load_robot("paper", xacro_args={"b_lengths": "0.3 0.5"})


def test_a_robot_beyond_the_kernels_sizes_is_refused_before_anything_grows():
    from dffsm.model.robot import MAX_ARM_JOINTS

    per_arm = MAX_ARM_JOINTS // 2 + 1
    args = {
        f"{arm}_{key}": " ".join([value] * per_arm)
        for arm in "ab"
        for key, value in (("lengths", "0.01"), ("masses", "1"), ("inertias", "0.01"))
    }
    with pytest.raises(dffsm.RobotDescriptionError, match=rf"{2 * per_arm} arm joints, more than"):
        dffsm.load_robot("paper", xacro_args=args)
