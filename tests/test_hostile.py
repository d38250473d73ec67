"""Hostile input: files that are not what they claim, strings that would be code, paths out."""

from __future__ import annotations

from pathlib import Path

import pytest

import dffsm
from dffsm.scenario import ScenarioError, load_scenario
from dffsm.simulation import simulate
from dffsm.toml_files import read_toml

SIMS = Path(__file__).resolve().parent.parent / "sims"


def _paper_text() -> str:
    return (SIMS / "paper.toml").read_text(encoding="utf-8")


@pytest.mark.parametrize(
    "payload",
    [
        b"\xff# a comment\n",
        "# caf\u00e9\n".encode("latin-1"),
        "name = 'x'\n".encode("utf-16"),
        bytes(range(256)),
    ],
    ids=["0xff", "latin-1", "utf-16", "garbage"],
)
def test_scenario_files_that_are_not_utf8(tmp_path, payload):
    path = tmp_path / "s.toml"
    path.write_bytes(payload + _paper_text().encode())
    with pytest.raises(ScenarioError, match=r"not valid TOML: not UTF-8 \(byte 0x"):
        load_scenario(path)


def test_deeply_nested_toml_is_refused(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n" + _paper_text())
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(path)


def test_a_robot_file_that_is_not_utf8(tmp_path):
    path = tmp_path / "r.urdf"
    path.write_bytes(b"<robot name='r'>\xff</robot>")
    with pytest.raises(dffsm.RobotDescriptionError, match=r"not UTF-8 \(byte 0xff"):
        dffsm.load_robot(str(path))


def test_a_robot_path_too_long():
    with pytest.raises(dffsm.RobotDescriptionError, match="File name too long"):
        dffsm.load_robot("x" * 300 + ".urdf")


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


def test_replay_takes_only_the_sweeps_own_run_ids(tmp_path):
    from dffsm.studies.errors import SweepError
    from dffsm.studies.sweep import export_run

    (tmp_path / "sweep" / "runs").mkdir(parents=True)
    secret = tmp_path / "secret.json"
    secret.write_text('{"run_id": "x", "sample": 0, "seed": 0, "status": "ok", "scenario": {}}')
    with pytest.raises(SweepError, match=r"has no run '../../secret'"):
        export_run(tmp_path / "sweep", "../../secret", tmp_path / "out.toml")
    assert not (tmp_path / "out.toml").exists()


def test_a_scenario_robot_path_too_long(tmp_path):
    data = read_toml(SIMS / "paper.toml")
    data["robot"]["path"] = "x" * 300 + ".urdf"
    scenario = dffsm.scenario.scenario_from_dict(data, str(tmp_path / "s.toml"))
    with pytest.raises(dffsm.RobotDescriptionError, match="File name too long"):
        simulate(scenario, duration=0.01)
