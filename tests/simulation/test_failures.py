"""Runs that fail: the self-checks stop a run with its result, a divergence keeps the result up
to then, and what cannot run (out of memory, out of reach, bad settings) is refused first."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scenario_edits import base_dict

import dffsm
from dffsm.scenario import ScenarioError, load_scenario, scenario_from_dict
from dffsm.simulation import SimulationDiverged, runner, simulate
from dffsm.simulation.fused import chunked
from dffsm.simulation.monitor import SelfCheckFailed, momentum_drift

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER_TOML = SIMS / "paper.toml"
PAPER = load_scenario(PAPER_TOML)


def test_momentum_drift_beyond_the_tolerance_stops_the_run_with_its_result():
    tol = 1e-17  # absurdly small: the 1e-14 round-off drift of the paper run breaks it
    with pytest.raises(SelfCheckFailed) as err:
        simulate(PAPER.with_control(momentum_tolerance=tol), duration=0.2)
    exc = err.value
    assert isinstance(exc, SimulationDiverged) and exc.quantity == "momentum"
    result = exc.result
    drift = np.abs(result.momentum - result.momentum[0]).max(axis=1)
    # cut at the first tick beyond the tolerance, and that tick is the one reported
    assert drift[-1] > tol and (drift[:-1] <= tol).all()
    assert exc.time == result.t[-1] and exc.value == drift[-1] and exc.limit == tol
    assert str(exc) == (
        f"self-check failed at t = {exc.time:.4f} s: momentum drifted by {exc.value:.3g} "
        f"[kg m/s | kg m^2/s] from its start, beyond control.momentum_tolerance = {tol:g}"
    )
    assert result.info["diverged"].startswith(f"at t = {exc.time:.4f} s: momentum drifted")
    # the default tolerance lets the paper run through
    assert np.abs(simulate(PAPER, duration=0.2).momentum).max() < 1e-12


def test_a_long_run_stops_at_the_end_of_the_chunk_that_drifted(monkeypatch):
    monkeypatch.setattr(runner, "chunk_ticks", lambda s, e: chunked.chunk_ticks(s, e, limit=40))
    with pytest.raises(SelfCheckFailed) as err:
        simulate(PAPER.with_control(momentum_tolerance=1e-17), duration=0.5)
    # it failed within the first chunks, and did not run the 500 ticks
    assert err.value.result.info["simulated_time"] < 0.5
    assert momentum_drift(np.zeros((2, 3)), np.zeros(3), 1e-3) is None
    row, value = momentum_drift(np.array([[0.0, 0, 0], [np.nan, 0, 0]]), np.zeros(3), 1.0)
    assert row == 1 and np.isnan(value)  # a NaN momentum fails the check too


def test_a_lost_positive_definite_m_star_stops_the_run_and_says_when(monkeypatch):
    build = runner.build

    def corrupted(scenario):
        robot, *rest = build(scenario)
        # after the controller is made: the kernels' crba of the nominal model sees it
        inertia = robot.model.inertias[robot.model.getJointId("a_joint3")]
        inertia.inertia = -50.0 * np.eye(3)
        robot.model.inertias[robot.model.getJointId("a_joint3")] = inertia
        return (robot, *rest)

    monkeypatch.setattr(runner, "build", corrupted)
    with pytest.raises(SimulationDiverged) as err:
        simulate(PAPER, duration=0.05)
    assert err.value.quantity == "M*" and err.value.time == 0.0
    assert "M* is not positive definite: smallest eigenvalue -" in str(err.value)
    assert "(must be > 0)" in str(err.value)


def test_invalid_check_settings_are_refused():
    for key, value in (("log_every", 0), ("log_every", 1.5), ("momentum_tolerance", 0.0),
                       ("singular_value_limit", -1.0)):  # fmt: skip
        with pytest.raises(ScenarioError, match=f"control.{key}"):
            simulate(PAPER.with_control(**{key: value}), duration=0.01)


def test_divergence_is_reported_and_partial_result_kept(tmp_path):
    wild = PAPER.with_table("adsc", c_2=1e5)
    with pytest.raises(SimulationDiverged) as err:
        simulate(wild, duration=2.0)
    assert err.value.time < 2.0
    assert err.value.quantity in ("v", "tau")
    assert f"{err.value.time:.4f}" in str(err.value)
    assert 0 < len(err.value.result.t) < 2000


def test_unreachable_start_is_reported():
    data = base_dict()
    data["paths"][0]["center"] = [0.1, 4.0]
    scenario = scenario_from_dict(data, str(SIMS / "paper.toml"))
    with pytest.raises(ScenarioError, match="unreachable start"):
        simulate(scenario, duration=0.01)


def test_bad_scale_pattern_is_reported():
    scenario = PAPER.with_control(estimate_length_scale={"c_*": 0.9})
    with pytest.raises(ScenarioError, match="matches no body; bodies: base, a_link1"):
        simulate(scenario, duration=0.01)


def test_a_run_that_would_not_fit_in_memory_is_refused_before_it_starts():
    scenario = load_scenario(SIMS / "paper.toml")
    with pytest.raises(dffsm.InvalidParameterError, match=r"ticks need about .* GB in memory"):
        simulate(scenario, duration=1e6)
