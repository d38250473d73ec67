"""The notices of a run (simulation.monitor): near a singularity, past a joint limit; once an
episode, in the summary and on the console."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from dffsm.cli import main
from dffsm.scenario import load_scenario
from dffsm.simulation import runner, simulate
from dffsm.simulation.monitor import arm_events, tracking_events

PAPER_TOML = Path(__file__).resolve().parents[2] / "sims" / "paper.toml"
PAPER = load_scenario(PAPER_TOML)


def test_singularity_notices_once_per_episode_with_the_smallest_singular_value():
    robot = runner.build(PAPER)[0]
    t = np.arange(0, 200) * 1e-3
    q = np.tile(pin.neutral(robot.model), (len(t), 1))
    # arm a straight (singular) from 50 to 120 ms, bent elsewhere; arm b always bent
    q[:, 5] = q[:, 8] = 0.8
    q[50:120, 5] = 0.0
    q[50:120, 6] = 0.0
    q[:, 4] = 0.3
    events = arm_events(robot, t, q, 1e-3)
    assert [(e["arm"], e["kind"], e["t_s"], e["until_s"]) for e in events] == [
        ("a_ee", "singularity", 0.05, 0.11)  # sampled every 10 ms
    ]
    assert events[0]["value"] < 1e-12 and events[0]["limit"] == 1e-3
    # a threshold above every singular value: one event per arm, not one per tick
    events = arm_events(robot, t, q, 100.0)
    assert [(e["arm"], e["t_s"], e["until_s"]) for e in events] == [
        ("a_ee", 0.0, 0.19),
        ("b_ee", 0.0, 0.19),
    ]
    fid = robot.frame_ids[1]
    jac = pin.computeFrameJacobian(robot.model, robot.model.createData(), q[0], fid,
                                   pin.LOCAL_WORLD_ALIGNED)[:2, 6:9]  # fmt: skip
    assert events[1]["value"] == pytest.approx(np.linalg.svd(jac, compute_uv=False).min())


def test_joint_limit_notices_and_the_cli_lines(tmp_path, capsys):
    robot = runner.build(PAPER)[0]
    i = robot.model.joints[robot.model.getJointId("b_joint2")].idx_q
    t = np.arange(10) * 0.5
    q = np.tile(pin.neutral(robot.model), (len(t), 1))
    q[:, i] = [0, 6.0, 6.3, 6.4, 6.0, 6.29, 0, 0, -6.3, 0]
    events = arm_events(robot, t, q, 0.0)
    assert [(e["t_s"], e["until_s"], e["value"], e["joint"]) for e in events] == [
        (1.0, 1.5, 6.4, "b_joint2"),
        (2.5, 2.5, 6.29, "b_joint2"),
        (4.0, 4.0, -6.3, "b_joint2"),
    ]
    assert events[0]["limit"] == robot.model.upperPositionLimit[i] and events[0]["arm"] == "b_ee"
    # the run's summary and console: one line an event
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        PAPER_TOML.read_text().replace("seed = 0\n", "seed = 0\nsingular_value_limit = 100.0\n")
    )
    out = tmp_path / "out"
    assert main(["run", str(scenario), "--out", str(out), "--duration", "0.05", "--no-plots"]) == 0
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("notice:")]
    assert len(lines) == 2
    for line, arm in zip(lines, ("a_ee", "b_ee"), strict=True):
        assert line.startswith(
            f"notice: {arm} near a singularity, t = 0.000 s to 0.040 s: smallest singular value "
        )
        assert line.endswith(" m/rad (limit 100)")
    summary = json.loads((out / "summary.json").read_text())
    assert [(e["arm"], e["kind"]) for e in summary["events"]] == [
        ("a_ee", "singularity"),
        ("b_ee", "singularity"),
    ]
    assert simulate(PAPER, duration=0.05).info["events"] == []


def test_a_path_out_of_reach_at_zero_momentum_is_a_notice(tmp_path, capsys):
    """The run goes on (no drift to blame), but says which path left its arm's reach, and when."""
    from scenario_edits import base_dict

    from dffsm.scenario import scenario_from_dict

    data = base_dict()
    data["paths"][0]["center"] = [1.6, 2.2]  # arm a's circle 1.5 m further out
    data["initial"]["offsets"] = [[-1.5, -0.05], [0.0, -0.05]]  # its start where it was
    data["control"]["controller"] = "ct-pd"
    scenario = scenario_from_dict(data, str(PAPER_TOML))
    result = simulate(scenario, duration=0.3)
    far = [e for e in result.info["events"] if e["kind"] == "out_of_reach"]
    assert [e["arm"] for e in far] == ["a_ee"] and far[0]["t_s"] == 0.0
    assert far[0]["value"] > far[0]["limit"] == pytest.approx(1.7)
    # and on the console
    path = tmp_path / "far.toml"
    text = PAPER_TOML.read_text().replace("center = [0.1, 2.2]", "center = [1.6, 2.2]")
    text = text.replace("offsets = [[0.0, -0.05]", "offsets = [[-1.5, -0.05]")
    path.write_text(text.replace('controller = "adsc-smdo"', 'controller = "ct-pd"'))
    main(["run", str(path), "--duration", "0.3", "--out", str(tmp_path / "o"), "--no-plots",
          "--quiet"])  # fmt: skip
    assert "a_ee's path out of its arm's reach" in capsys.readouterr().out


def test_tracking_error_notices_after_the_transient_only_once_per_episode():
    robot = runner.build(PAPER)[0]
    t = np.arange(10) * 1.0
    x_des = np.zeros((10, robot.m))
    x = np.zeros((10, robot.m))
    x[:, 0] = [0.9, 0.9, 0.0, 0.06, 0.07, 0.2, 0.0, 0.0, 0.08, np.nan]  # arm a's x error [m]
    x[:, 3] = 0.04  # arm b's y error: under the bound throughout
    events = tracking_events(robot, t, x, x_des, transient=2.0, limit=0.05)
    assert [(e["arm"], e["t_s"], e["until_s"]) for e in events] == [
        ("a_ee", 3.0, 5.0),  # the start's 0.9 m is the transient's
        ("a_ee", 8.0, 9.0),  # a NaN error is past any bound
    ]
    assert events[0]["value"] == 0.2 and events[0]["grew"] and events[0]["limit"] == 0.05
    assert tracking_events(robot, t, x, x_des, transient=2.0, limit=0.0) == []
    assert tracking_events(robot, t, x, x_des, transient=20.0, limit=0.05) == []


def test_an_arm_that_stops_tracking_is_a_notice_with_its_error(tmp_path):
    """A run that stays finite but leaves an arm 1.5 m off its path says so, for that arm only."""
    from scenario_edits import base_dict

    from dffsm.scenario import scenario_from_dict

    data = base_dict()
    data["paths"][0]["center"] = [1.6, 2.2]
    data["initial"]["offsets"] = [[-1.5, -0.05], [0.0, -0.05]]
    data["control"].update(controller="ct-pd", transient=0.2)
    result = simulate(scenario_from_dict(data, str(PAPER_TOML)), duration=0.3)
    events = [e for e in result.info["events"] if e["kind"] == "tracking_error"]
    assert [(e["arm"], e["t_s"]) for e in events] == [("a_ee", 0.2)]
    # the error is the logged one: forward kinematics of the logged q against x_des
    robot = runner.build(PAPER)[0]
    frames = robot.model.createData()
    worst = 0.0
    for k in np.flatnonzero(result.t >= 0.2):
        pin.framesForwardKinematics(robot.model, frames, result.q[k])
        pos = frames.oMf[robot.frame_ids[0]].translation[:2]
        worst = max(worst, float(np.linalg.norm(pos - result.x_des[k, :2])))
    assert events[0]["value"] == pytest.approx(worst, rel=1e-9) and worst > 1.0


def test_an_error_hovering_at_its_bound_is_one_notice():
    robot = runner.build(PAPER)[0]
    t = np.arange(0, 10, 0.01)
    x, x_des = np.zeros((len(t), robot.m)), np.zeros((len(t), robot.m))
    x[:, 0] = 0.05 + 0.001 * np.sin(40 * t)  # crosses 5 cm 120 times
    events = tracking_events(robot, t, x, x_des, transient=0.0, limit=0.05)
    assert [e["arm"] for e in events] == ["a_ee"] and events[0]["t_s"] < 0.05
    assert events[0]["until_s"] > 9.9
