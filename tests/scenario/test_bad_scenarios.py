"""Bad scenario files: not TOML, wrong shapes and types, values without physical meaning,
unknown names and keys; each refused at load, naming the key and what to give."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tomllib
from scenario_edits import base_dict, paper_with
from scenario_edits import paper_tables as _paper_tables

import dffsm
from dffsm import registry
from dffsm.scenario import ScenarioError, load_scenario, scenario_from_dict
from dffsm.simulation import simulate
from dffsm.toml_files import read_toml

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER_TOML = SIMS / "paper.toml"
PAPER = load_scenario(PAPER_TOML)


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


@pytest.mark.parametrize(
    "edit, match",
    [
        (
            lambda d: d["observer"].update(lambda_9=1.0),
            r"observer.lambda_9: unknown key; valid keys: lambda_1",
        ),
        (
            lambda d: d["observer"].update(lambda_2=-1.0),
            r"observer.lambda_2=-1.0: observer gains must be",
        ),
        (lambda d: d["adsc"].update(gamma_alpha=0.0), r"gamma_alpha=0.0: the filter time constant"),
        (lambda d: d["control"].update(rate=-5.0), r"control.rate: -5.0 must be a positive"),
        (lambda d: d["control"].update(controller="pid"), r"choose one of: 'adsc-smdo'"),
        (lambda d: d["plant"].update(substeps=0), r"plant.substeps: 0 must be an integer >= 1"),
        (lambda d: d.update(extra={}), r"extra: unknown table"),
        (lambda d: d["paths"][0].update(type="spiral"), r"paths\[0\].type: 'spiral' is not a path"),
        (lambda d: d["paths"].pop(), r"1 paths for 2 end effectors"),
        (lambda d: d["disturbance"].update(type="gust"), r"'gust' is not a disturbance"),
    ],
)
def test_invalid_scenarios_are_rejected(edit, match):
    data = base_dict()
    edit(data)
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(data, str(SIMS / "paper.toml"))


@pytest.mark.parametrize(
    "table, key, value, match",
    [
        ("control", "transient", "x", "control.transient: 'x' must be a finite number"),
        ("plant", "torque_limit", "x", "plant.torque_limit: 'x' must be a number >= 0 \\[N m\\]"),
        ("disturbance", "type", ["sinusoid"], "is not a disturbance"),
        ("initial", "base_position", "ab", "initial.base_position: 'ab' must be a list of numbers"),
        ("initial", "joint_guess", ["a"] * 6, "must be a list of numbers"),
        ("robot", "path", 5, "robot.path: 5 must be a string"),
        ("robot", "end_effectors", "a_ee", "must be a list of strings"),
        ("control", "seed", 1.5, "control.seed: 1.5 must be an integer"),
        ("control", "seed", -1, "control.seed: -1 must be an integer >= 0"),
    ],
)
def test_wrongly_typed_scenario_values_are_rejected(table, key, value, match):
    data = base_dict()
    data[table][key] = value
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(data, str(SIMS / "paper.toml"))


@pytest.mark.parametrize("duration", [-1.0, float("nan"), float("inf"), 0.0, 1e-4])
def test_bad_duration_override_is_rejected(duration):
    with pytest.raises(ScenarioError, match="control.duration"):
        simulate(PAPER, duration=duration)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("robot.task", "orientation", "'orientation' is not a task; choose one of: position, pose"),
        ("plant.torque_limit", "effort", 'or "urdf"'),
        ("plant.torque_limit", [1.0, -1.0], 'or "urdf"'),
        ("robot.locked_joints", 3, "list of joint names or a table"),
    ],
)
def test_scenario_refuses_bad_robot_keys(key, value, match):
    with pytest.raises(ScenarioError, match=match):
        scenario_from_dict(_paper_tables(**{key: value}))


@pytest.mark.parametrize(
    ("initial", "match"),
    [
        (
            {"momentum": [1.0, 2.0]},
            r"initial\.momentum.*2 entries; a planar root takes 3 entries "
            r"\[p_x, p_y, L_z\]",
        ),
        ({"momentum": [1.0, float("nan"), 0.0]}, r"initial\.momentum.*finite.*\[p_x, p_y, L_z\]"),
        ({"base_velocity": [0.1] * 6}, r"initial\.base_velocity.*\[v_x, v_y, omega_z\]"),
        ({"base_velocity": "fast"}, r"initial\.base_velocity.*list of finite numbers"),
        (
            {"momentum": [1.0, 0, 0], "base_velocity": [0.1, 0, 0]},
            r"initial: momentum and base_velocity are both given.*\[p_x, p_y, L_z\]"
            r".*\[v_x, v_y, omega_z\]",
        ),
    ],
)
def test_bad_initial_motion_is_refused_with_the_layout(initial, match):
    with pytest.raises(ScenarioError, match=match):
        paper_with(**initial)


def test_free_flyer_layout_is_named_when_the_root_is_known():
    data = tomllib.loads(PAPER_TOML.read_text())
    data["robot"]["root"] = "free-flyer"
    data["initial"]["momentum"] = [1.0, 2.0, 3.0]
    with pytest.raises(
        ScenarioError, match=r"free-flyer root takes 6 entries \[p_x, p_y, p_z, L_x"
    ):
        scenario_from_dict(data, str(PAPER_TOML))


@pytest.mark.parametrize(
    "where, value, kind",
    [
        ("control.controller", "adsc-smo", "controller"),
        ("control.observer", "kalman", "observer"),
        ("adsc.adaptive_law", "leaky", "adaptive_law"),
    ],
)
def test_unknown_names_list_the_registered_ones(where, value, kind):
    data = read_toml(SIMS / "paper.toml")
    table, key = where.split(".")
    data[table][key] = value
    with pytest.raises(ScenarioError, match=rf"{where}: {kind}='{value}' is not supported") as err:
        scenario_from_dict(data)
    family = registry.FAMILIES[kind.replace("_", " ")]
    assert all(name in str(err.value) for name in family)
    assert "path/to/file.py:Class" in str(err.value)


def test_engine_must_be_known():
    data = {
        "plant": {"engine": "bullet"},
        "paths": [
            {"type": "constant", "point": [0.1, 2.2]},
            {"type": "constant", "point": [-0.1, 2.1]},
        ],
    }
    with pytest.raises(ScenarioError, match="plant.engine.*'pinocchio', 'mujoco'"):
        scenario_from_dict(data)
