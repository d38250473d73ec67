"""Hostile robot files: unphysical numbers, bytes that are not UTF-8, paths too long, xacro
arguments that would be code; each refused at load with what to fix."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dffsm
from dffsm.model.description import read_description, robots_dir
from dffsm.model.validation import check_mass_matrix
from dffsm.simulation import simulate
from dffsm.toml_files import read_toml

SIMS = Path(__file__).resolve().parents[2] / "sims"


@pytest.fixture(scope="module")
def paper_urdf() -> str:
    return read_description(robots_dir() / "dffsm.urdf.xacro")


def _load(tmp_path: Path, text: str) -> dffsm.FreeFloatingRobot:
    path = tmp_path / "r.urdf"
    path.write_text(text)
    return dffsm.load_robot(str(path))


def _first_mass(text: str, value: str) -> str:
    return re.sub(r'<mass value="[^"]*"', f'<mass value="{value}"', text, count=1)


@pytest.mark.parametrize(
    "edit, match",
    [
        (
            lambda u: u.replace('axis xyz="0 0 1"', 'axis xyz="0 0 0"', 1),
            r"joint 'a_joint1' <axis xyz='0 0 0'> has zero length",
        ),
        (
            lambda u: u.replace('axis xyz="0 0 1"', 'axis xyz="nan 0 1"', 1),
            r"joint 'a_joint1' <axis xyz='nan 0 1'>: nan is not a finite number",
        ),
        (
            lambda u: u.replace('axis xyz="0 0 1"', 'axis xyz="0 1"', 1),
            r"joint 'a_joint1' <axis xyz='0 1'> has 2 values; give 3",
        ),
        (lambda u: _first_mass(u, "heavy"), r"link 'base' <mass value='heavy'>: 'heavy' is not a"),
        (
            lambda u: re.sub(r'izz="[^"]*"', 'izz="big"', u, count=1),
            r"link 'base' <inertia izz='big'>: 'big' is not a number \[kg m\^2\]",
        ),
        (lambda u: _first_mass(u, "nan"), r"<mass value='nan'>: nan is not a finite number \[kg\]"),
        (lambda u: _first_mass(u, "inf"), r"<mass value='inf'>: inf is not a finite number \[kg\]"),
        (lambda u: _first_mass(u, "-inf"), r"-inf is not a finite number \[kg\]"),
        (
            lambda u: u.replace('xyz="0.2 0 0"', 'xyz="0.2 nan 0"', 1),
            r"joint 'a_joint2' <origin xyz='0.2 nan 0'>: nan is not a finite number \[m\]",
        ),
        (
            lambda u: u.replace('xyz="0.2 0 0"', 'xyz="2000 0 0"', 1),
            r"joint 'a_joint2' <origin xyz='2000 0 0'> lies beyond 1000 m",
        ),
    ],
    ids=[
        "axis-zero",
        "axis-nan",
        "axis-short",
        "mass-word",
        "izz-word",
        "mass-nan",
        "mass-inf",
        "mass-minus-inf",
        "origin-nan",
        "origin-far",
    ],
)
def test_unphysical_numbers_are_named_with_their_element(tmp_path, paper_urdf, edit, match):
    text = edit(paper_urdf)
    assert text != paper_urdf
    with pytest.raises(dffsm.RobotDescriptionError, match=match) as info:
        _load(tmp_path, text)
    assert "negative" not in str(info.value)


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda u: _first_mass(u, "1e300"), r"body 'base' .*the mass exceeds 1e\+06 kg"),
        (
            lambda u: re.sub(r'izz="[^"]*"', 'izz="1e300"', u, count=1),
            r"body 'base' .*a principal inertia exceeds 1e\+09 kg m\^2",
        ),
        (lambda u: _first_mass(u, "-1"), r"body 'base' .*the mass is negative"),
    ],
    ids=["mass-huge", "inertia-huge", "mass-negative"],
)
def test_masses_and_inertias_beyond_any_spacecraft_are_refused(tmp_path, paper_urdf, edit, match):
    with pytest.raises(dffsm.InertiaError, match=match) as info:
        _load(tmp_path, edit(paper_urdf))
    assert info.value.body == "base"


def test_the_bounds_leave_the_shipped_robots_alone():
    for name in dffsm.model.BUILTIN_ROBOTS:
        robot = dffsm.load_robot(name)
        assert robot.n >= 6 and robot.total_mass > 0


def test_a_singular_mass_matrix_is_refused_naming_the_joint():
    """A joint that moves nothing (its body emptied after parsing) makes M singular."""
    model = dffsm.load_robot("paper").model.copy()
    k = model.getJointId("b_joint3")
    model.inertias[k] = pin.Inertia.Zero()
    with pytest.raises(dffsm.RobotDescriptionError, match=r"not positive definite .*'b_joint3'"):
        check_mass_matrix(model, "<test>")


def test_perturbed_copies_are_checked_too():
    robot = dffsm.load_robot("paper")
    with pytest.raises(dffsm.InertiaError, match="the mass exceeds"):
        robot.perturbed(mass_scale={"base": 1e5})
    assert np.isfinite(robot.perturbed(mass_scale=1.1).total_mass)


def test_a_urdfdom_complaint_becomes_the_message_not_stderr_noise(tmp_path, paper_urdf, capfd):
    text = paper_urdf.replace('type="revolute"', 'type="weird"', 1)
    with pytest.raises(dffsm.RobotDescriptionError, match=r"has no known type \[weird\]") as info:
        _load(tmp_path, text)
    assert "joint.cpp" in info.value.detail  # urdfdom's own lines are kept, for --verbose
    assert capfd.readouterr().err == ""


def test_a_complaint_on_a_model_that_builds_then_fails_our_checks_is_its_detail(
    tmp_path, paper_urdf, capfd
):
    """urdfdom builds a link without <inertia> (warning on fd 2); the refusal carries it."""
    last = list(re.finditer(r"<inertia\b[^>]*/>", paper_urdf))[-1]
    text = paper_urdf[: last.start()] + paper_urdf[last.end() :]
    with pytest.raises(dffsm.InertiaError, match="not positive definite") as info:
        _load(tmp_path, text)
    assert "Inertial element must have inertia element" in info.value.detail
    assert capfd.readouterr().err == ""


def test_xacro_errors_are_one_line_with_the_chain_in_the_detail():
    with pytest.raises(dffsm.RobotDescriptionError) as info:
        dffsm.load_robot("paper", xacro_args={"a_lengths": "0.2 0.75"})
    assert "\n" not in str(info.value)
    assert "must list one value per link" in str(info.value)
    assert "when evaluating expression" in info.value.detail


def test_a_robot_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_bytes(b"<robot name='r'>\xff</robot>")
    with pytest.raises(dffsm.RobotDescriptionError, match=r"not UTF-8 \(byte 0xff"):
        dffsm.load_robot(str(path))


def test_a_robot_path_too_long():
    with pytest.raises(dffsm.RobotDescriptionError, match="File name too long"):
        dffsm.load_robot("x" * 300 + ".urdf")


def test_a_scenario_robot_path_too_long(tmp_path):
    data = read_toml(SIMS / "paper.toml")
    data["robot"]["path"] = "x" * 300 + ".urdf"
    scenario = dffsm.scenario.scenario_from_dict(data, str(tmp_path / "s.toml"))
    with pytest.raises(dffsm.RobotDescriptionError, match="File name too long"):
        simulate(scenario, duration=0.01)


@pytest.mark.parametrize(
    "value",
    [
        "0.2 0.75 0.75'.split()+[open('/etc/hostname').read()]+'1",
        "${__import__('os').getcwd()}",
        "0.2 0.75 $(arg b_lengths)",
        '0.2 0.75 0.75" x="1',
    ],
)
def test_xacro_arguments_are_data_not_code(tmp_path, value):
    """A scenario cannot make xacro run Python (it pastes arguments into expressions)."""
    with pytest.raises(dffsm.RobotDescriptionError, match="only numbers, lists of numbers"):
        dffsm.load_robot("paper", xacro_args={"a_lengths": value})
    data = read_toml(SIMS / "paper.toml")
    data["robot"]["xacro_args"] = {"a_lengths": value}
    scenario = dffsm.scenario.scenario_from_dict(data, str(tmp_path / "s.toml"))
    with pytest.raises(dffsm.DffsmError, match="xacro evaluates its arguments as Python"):
        simulate(scenario, duration=0.01)


@pytest.mark.parametrize(
    "value, match",
    [
        ("nan 0.1 0.1", "nan is not a finite number"),
        ("1e400 0.1 0.1", "1e400 is not a finite number"),
        (["a", 0.1], "a list must hold numbers only"),
        ({"x": 1}, "give a number, a list of numbers or a string"),
    ],
)
def test_xacro_arguments_must_be_finite_numbers_or_words(value, match):
    with pytest.raises(dffsm.RobotDescriptionError, match=match):
        dffsm.load_robot("paper", xacro_args={"a_lengths": value})


def test_plain_xacro_arguments_still_work():
    robot = dffsm.load_robot("paper", xacro_args={"a_lengths": [0.3, 0.5, 0.4]})
    assert robot.n == 6
