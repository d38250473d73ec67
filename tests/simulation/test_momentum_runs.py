"""Runs with nonzero momentum: the plant starts with it and keeps it, the base drifts, a path
carried out of reach stops the run."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scenario_edits import paper_with

from dffsm import simulate
from dffsm.scenario import load_scenario
from dffsm.simulation import SimulationDiverged

PAPER_TOML = Path(__file__).resolve().parents[2] / "sims" / "paper.toml"


@pytest.mark.parametrize("loop", ["fused", "objects"])
def test_the_plant_starts_with_the_momentum_and_keeps_it(loop):
    h = (3.0, -2.0, 4.0)
    result = simulate(paper_with(momentum=list(h)), duration=0.3, loop=loop)
    # the plant's own momentum, as Pinocchio computes it at the logged states
    np.testing.assert_allclose(result.momentum[0], h, rtol=1e-12)
    assert np.abs(result.momentum - result.momentum[0]).max() <= 1e-9 * np.linalg.norm(h)
    summary = result.summary()
    assert summary["momentum"]["initial"] == pytest.approx(list(h), rel=1e-12)
    assert summary["momentum"]["max_change_rel"] <= 1e-9
    # the base drifts: p / m_tot moves the CoM, and the base with it
    assert summary["base_drift"]["position_final_m"] > 1e-3
    assert summary["base_drift"]["attitude_final_rad"] > 1e-3


def test_a_base_velocity_start_reports_its_momentum():
    result = simulate(paper_with(base_velocity=[0.01, 0.0, 0.002]), duration=0.05)
    np.testing.assert_array_equal(result.v[0, :3], [0.01, 0.0, 0.002])
    assert np.abs(result.momentum[0]).max() > 0.1
    assert (
        np.abs(result.momentum - result.momentum[0]).max()
        <= 1e-9 * np.abs(result.momentum[0]).max()
    )


def test_a_free_flyer_plant_keeps_its_six_momenta():
    base = load_scenario(PAPER_TOML.parent / "spatial_ur5.toml")
    h = (1.0, -0.5, 0.3, 0.2, -0.4, 0.6)
    scenario = base.replace(initial=dataclasses.replace(base.initial, momentum=h))
    result = simulate(scenario, duration=0.2)
    np.testing.assert_allclose(result.momentum[0], h, rtol=1e-12, atol=1e-13)
    assert np.abs(result.momentum - result.momentum[0]).max() <= 1e-9 * np.linalg.norm(h)
    drift = result.summary()["base_drift"]
    assert drift["position_final_m"] > 1e-4 and drift["attitude_final_rad"] > 1e-4


def test_paths_out_of_reach_stop_the_run_with_the_time_and_quantity():
    scenario = paper_with(momentum=[0.0, -10.0, 0.0])  # the base drifts at 6 cm/s
    match = r"at t = .* s: x_des of [ab]_ee .* beyond the arm's reach"
    with pytest.raises(SimulationDiverged, match=match) as info:
        simulate(scenario, duration=10.0)
    err = info.value
    assert err.quantity == "x_des" and 0.0 < err.time < 10.0
    assert len(err.result.t) == round(err.time * 1e3) > 0  # the result up to then is kept
