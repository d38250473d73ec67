"""The compiled control steps against the NumPy textbook versions of tests/oracles.py."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from oracles import AdscOracle

from dffsm.scenario import load_scenario

SIMS = Path(__file__).resolve().parents[2] / "sims"


@pytest.mark.parametrize(
    ("scenario_file", "adsc"),
    [("paper_tuned.toml", {}), ("spatial_ur5.toml", {}), ("spatial_ur5.toml", {"c_2_scaled": 5.0})],
)
def test_compiled_control_step_matches_numpy_oracle(scenario_file, adsc):
    """The compiled ADSC and SMDO the loops call give the NumPy textbook's numbers."""
    from dffsm.simulation import build

    scenario = load_scenario(SIMS / scenario_file)
    if adsc:  # the inertia-scaled damping on top of the plain one
        scenario = scenario.with_table("adsc", **adsc)
    runs = []
    for compiled in (True, False):
        robot, plant, ctrl, ref, q0, v0 = build(scenario)
        plant.reset(q0, v0)
        first = plant.measure()
        ctrl.reset(first)
        stepper = ctrl if compiled else AdscOracle(ctrl)
        if not compiled:
            stepper.observer.reset(first.v[robot.nb :])
        taus, thetas, deltas = [], [], []
        for k in range(300):
            t = k * 1e-3
            meas = plant.measure()
            tau = stepper.step(t, meas)
            stepper.applied(tau)
            plant.step(tau, 1e-3)
            taus.append(tau.copy())
            thetas.append(stepper.theta_hat.copy())
            deltas.append(stepper.observer.delta_hat.copy())
        runs.append((np.array(taus), np.array(thetas), np.array(deltas)))
    for fast_arr, ref_arr in zip(runs[0], runs[1], strict=True):
        # issue 5: the compiled path may not change results beyond 1e-12 (relative to the
        # quantity's scale: the tuned gains command ~100 N m before saturation, and the
        # composite law's early least squares amplify rounding by its conditioning)
        scale = max(1.0, float(np.abs(ref_arr).max()))
        np.testing.assert_allclose(fast_arr, ref_arr, rtol=0, atol=1e-12 * scale)
    assert np.abs(runs[0][2]).max() > 0  # the observer did move
