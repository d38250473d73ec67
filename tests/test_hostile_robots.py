"""Hostile robot files: unphysical numbers refused at load, one quiet line on the command line."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import dffsm
from dffsm.model.description import read_description, robots_dir
from dffsm.model.validation import check_mass_matrix

ROOT = Path(__file__).resolve().parent.parent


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


def test_xacro_errors_are_one_line_with_the_chain_in_the_detail():
    with pytest.raises(dffsm.RobotDescriptionError) as info:
        dffsm.load_robot("paper", xacro_args={"a_lengths": "0.2 0.75"})
    assert "\n" not in str(info.value)
    assert "must list one value per link" in str(info.value)
    assert "when evaluating expression" in info.value.detail


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "dffsm.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_a_broken_robot_run_prints_one_line_and_exits_2(tmp_path, paper_urdf):
    (tmp_path / "bad.urdf").write_text(paper_urdf.replace('type="revolute"', 'type="weird"', 1))
    scenario = (ROOT / "sims" / "paper.toml").read_text()
    (tmp_path / "s.toml").write_text(scenario.replace('path = "paper"', 'path = "bad.urdf"', 1))
    args = ("run", "s.toml", "--out", "out", "--duration", "0.01", "--no-plots", "--quiet")
    quiet = _cli(*args, cwd=tmp_path)
    assert quiet.returncode == 2
    assert quiet.stderr.count("\n") == 1, quiet.stderr
    assert quiet.stderr.startswith("dffsm: error: Pinocchio could not build")
    assert "--verbose" in quiet.stderr
    loud = _cli("--verbose", *args, cwd=tmp_path)
    assert loud.returncode == 2
    assert "Traceback" in loud.stderr and "joint.cpp" in loud.stderr


def test_cli_warnings_before_a_clean_error_wait_behind_verbose(monkeypatch, capsys, recwarn):
    import warnings

    from dffsm import cli
    from dffsm.exceptions import DffsmWarning

    def failing(args):
        warnings.warn("overflow encountered in dot", RuntimeWarning, stacklevel=1)
        raise dffsm.DffsmError("what to fix\nwhat came before")

    monkeypatch.setattr(cli, "_list", failing)
    assert cli.main(["list"]) == 2
    assert capsys.readouterr().err == "dffsm: error: what to fix (dffsm --verbose shows more)\n"
    assert not [w for w in recwarn if "overflow" in str(w.message)]
    with pytest.warns(RuntimeWarning, match="overflow encountered in dot"):
        assert cli.main(["--verbose", "list"]) == 2
    err = capsys.readouterr().err
    assert "what came before" in err and "Traceback" in err

    def working(args):
        warnings.warn("kept on success", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(cli, "_list", working)
    with pytest.warns(RuntimeWarning, match="kept on success"):
        assert cli.main(["list"]) == 0

    def own_warning(args):
        warnings.warn("joint a_joint1 past its limit", DffsmWarning, stacklevel=1)
        raise dffsm.DffsmError("what to fix")

    monkeypatch.setattr(cli, "_list", own_warning)
    capsys.readouterr()
    assert cli.main(["list"]) == 2  # dffsm's own one-line warnings are meant to be seen
    assert capsys.readouterr().err == (
        "dffsm: warning: joint a_joint1 past its limit\ndffsm: error: what to fix\n"
    )
