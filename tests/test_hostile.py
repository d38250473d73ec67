"""Hostile input: files that are not what they claim, strings that would be code, paths out."""

from __future__ import annotations

from pathlib import Path

import numpy as np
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


def _with(edit):
    data = read_toml(SIMS / "paper.toml")
    edit(data)
    return dffsm.scenario.scenario_from_dict(data, "<test>")


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda d: d["paths"][0].update(center=[2.2]), "center has 1 coordinates; give 2"),
        (lambda d: d["paths"][0].update(center=[]), "center has 0 coordinates; give 2"),
        (lambda d: d.update(paths="circle"), r"paths: 'circle': give one \[\[paths\]\] table"),
        (lambda d: d.update(paths=12345), r"paths: 12345: give one \[\[paths\]\] table"),
        (lambda d: d.update(paths=[False]), r"paths\[0\]: False is not a table"),
        (lambda d: d.update(disturbance=1.0), r"disturbance: 1.0 is not a table"),
        (lambda d: d.update(disturbance="sinusoid"), r"disturbance: 'sinusoid' is not a table"),
        (
            lambda d: d["paths"].__setitem__(
                0, {"type": "sinusoid", "center": [0.1, 2.2], "amplitude": [], "omega": []}
            ),
            "amplitude has 0 values; give one per axis of the center",
        ),
        (lambda d: d["initial"].update(base_rpy=[0.0] * 6), "base_rpy: .* must be 3 angles"),
        (lambda d: d["control"].update(rate=3.0), r"RK4 step .* = 0.333 s is outside"),
        (lambda d: d["plant"].update(substeps=2**31 - 1), r"RK4 step .* is outside .*lower"),
    ],
)
def test_wrong_shapes_and_types_name_the_key(edit, match):
    with pytest.raises(ScenarioError, match=match):
        _with(edit)


def test_a_run_that_would_not_fit_in_memory_is_refused_before_it_starts():
    scenario = load_scenario(SIMS / "paper.toml")
    with pytest.raises(dffsm.InvalidParameterError, match=r"ticks need about .* GB in memory"):
        simulate(scenario, duration=1e6)


def _band_limited(**fields):
    table = {"type": "band-limited", "rms": [0.05], "cutoff": 1.0, **fields}
    return lambda d: d.update(disturbance=table)


def _set(table, **fields):
    return lambda d: d[table].update(fields)


def _path(kind, **fields):
    return lambda d: d["paths"].__setitem__(0, {"type": kind, **fields})


_JERK = {"start": [0.1, 2.2], "goal": [0.2, 2.2]}
_RANGE = r"a scale factor must lie in \[0.001, 1000\]"


@pytest.mark.parametrize(
    "edit, match",
    [
        (
            _set("initial", joint_guess=[1e308] + [0.0] * 5),
            r"initial.joint_guess: 1e\+308 rad is beyond \+-2 pi",
        ),
        (_set("initial", joint_guess=[90.0] + [0.0] * 5), r"degrees given as radians"),
        (_set("plant", inertia_scale={"*link*": 1e300}), r"\*link\*: 1e\+300: " + _RANGE),
        (_set("plant", mass_scale=0.0), r"plant.mass_scale: 0.0: " + _RANGE),
        (_set("plant", mass_scale=-1.0), r"plant.mass_scale: -1.0: " + _RANGE),
        (_set("plant", length_scale=1e4), r"plant.length_scale: 10000.0: " + _RANGE),
        (_set("control", estimate_length_scale={"a_*": 0.0}), r"estimate_length_scale.a_\*: 0.0"),
        (_set("plant", mass_scale=float("nan")), r"plant.mass_scale: nan must be a number"),
        (
            _path("minimum-jerk", **_JERK, duration=1e300),
            r"paths\[0\]: duration=1e\+300: give a motion time in \[0.001, 1e\+06\] s",
        ),
        (
            _path("minimum-jerk", **_JERK, duration=1e-300),
            r"paths\[0\]: duration=1e-300: give a motion time in \[0.001, 1e\+06\] s",
        ),
        (
            _path("minimum-jerk", start=[0.1, 2.2], goal=[0.2], duration=1.0),
            r"paths\[0\]: goal has 1 coordinates, start 2",
        ),
        (lambda d: d["paths"][0].update(radius=1e300), r"paths\[0\]: radius=1e\+300: .* 1000 m"),
        (lambda d: d["paths"][0].update(omega=1e300), r"paths\[0\]: omega=1e\+300: .* rad/s"),
        (_path("line", start=[0.1, 2.2], velocity=[1.0]), r"velocity has 1 coordinates"),
        (_set("disturbance", amplitude=[1e300] * 6), r"disturbance: amplitude=.* 1e\+06 N m"),
    ],
    ids=[
        "joint-guess-huge", "joint-guess-degrees", "inertia-scale-huge", "mass-scale-zero",
        "mass-scale-negative", "length-scale-huge", "estimate-scale-zero", "mass-scale-nan",
        "min-jerk-duration-huge", "min-jerk-duration-tiny", "min-jerk-dims", "circle-radius",
        "circle-omega", "line-dims", "sinusoid-disturbance",
    ],
)  # fmt: skip
def test_values_without_physical_meaning_are_refused_at_load(edit, match):
    with pytest.raises(ScenarioError, match=match):
        _with(edit)


@pytest.mark.parametrize(
    "fields, match",
    [
        ({"components": 0}, r"disturbance: components=0: give an integer in \[1, 10000\]"),
        ({"components": 10**9}, r"components=1000000000: give an integer in \[1, 10000\]"),
        ({"cutoff": 0.0}, r"cutoff=0.0: give a cutoff > 0 \[Hz\], at most 159155 Hz"),
        ({"rms": [-1.0]}, r"an RMS torque is >= 0"),
        ({"n": 10**9}, r"n=1000000000: give an integer in \[1, 1000\]"),
    ],
)
def test_band_limited_sizes_are_bounded_before_they_are_allocated(fields, match):
    with pytest.raises(ScenarioError, match=match):
        _with(_band_limited(**fields))


def test_band_limited_within_its_bounds_still_builds():
    dist = _with(_band_limited(components=10_000)).disturbance_model(6)
    assert dist is not None and np.all(np.isfinite(dist.evaluate(0.3)))


@pytest.mark.parametrize(
    "edit, match",
    [
        (_set("initial", base_position=[0.0, 1e300]), r"initial.base_position: .* within 1000 m"),
        (_set("initial", offsets=[[0.0, 2e3], [0.0, 0.0]]), r"initial.offsets: .* within 1000 m"),
        (_set("initial", base_yaw=90.0), r"initial.base_yaw: \[90.0\]: give angles within \+-2 pi"),
        (_set("control", duration=1e308), r"control.duration: 1e\+308 s is beyond 1e\+06 s"),
        (_set("control", rate=1e308), r"control.rate: 1e\+308 Hz is beyond 1e\+06 Hz"),
    ],
    ids=["base-far", "offset-far", "yaw-degrees", "duration-huge", "rate-huge"],
)
def test_the_start_and_the_run_length_are_bounded(edit, match):
    """Found by benchmarks/fuzz_inputs.py: an IK from 1e300 m overflowed, 1e308 s or Hz did too."""
    with pytest.raises(ScenarioError, match=match):
        _with(edit)


def test_a_band_limited_disturbance_takes_an_rms_per_joint():
    """The load-time check of its values must not refuse one RMS value per joint."""
    scenario = _with(_band_limited(rms=[0.01, 0.02, 0.03, 0.04, 0.05, 0.06]))
    model = scenario.disturbance_model(6)
    assert model.n == 6 and model.rms == (0.01, 0.02, 0.03, 0.04, 0.05, 0.06)
