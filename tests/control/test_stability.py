"""Gains that fit the robot: the per-tick figures against the sampled loop and real runs.

The figures are checked against what they predict: the growth rate of a
sampled PD loop simulated finely between ticks, and on TIAGo (light wrists) a
c_2 that the check flags diverges within milliseconds while one just inside
the bound runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import dffsm
from dffsm.control.stability import StabilityFigure, zoh_pd_radius
from dffsm.scenario import load_scenario
from dffsm.simulation.preflight import check_scenario

SIMS = Path(__file__).resolve().parents[2] / "sims"


def _sampled_growth(kp: float, kd: float, h: float, ticks: int = 600) -> float:
    """Per-tick growth of e_ddot = u, u held at -kp e - kd e_dot, integrated in 50 substeps."""
    x = np.array([1.0, 0.3])
    sub = h / 50
    for _ in range(ticks):
        u = -kp * x[0] - kd * x[1]
        for _ in range(50):  # exact for constant u: position is quadratic, speed linear
            x = np.array([x[0] + sub * x[1] + 0.5 * sub * sub * u, x[1] + sub * u])
    return float(np.linalg.norm(x) / np.linalg.norm([1.0, 0.3])) ** (1.0 / ticks)


@pytest.mark.parametrize(
    ("kp", "kd", "h"),
    [(400.0, 40.0, 1e-3), (25.0, 10.0, 1e-2), (4e5, 100.0, 1e-3), (1e6, 2500.0, 1e-3)],
)
def test_zoh_pd_radius_is_the_growth_of_the_sampled_loop(kp, kd, h):
    radius = zoh_pd_radius(kp, kd, h)
    assert _sampled_growth(kp, kd, h) == pytest.approx(radius, rel=0.02)


def test_the_pd_bound_is_where_the_sampled_loop_turns_unstable():
    # nearly a pure damper: e_dot -> (1 - kd h) e_dot, so the bound is kd h = 2
    assert zoh_pd_radius(1.0, 1.99e3, 1e-3) < 1.0 < zoh_pd_radius(1.0, 2.01e3, 1e-3)


def test_figure_at_its_bound_is_unstable_and_one_without_a_bound_never():
    assert StabilityFigure("x", "f", 2.0, 2.0, "loop").unstable
    assert not StabilityFigure("x", "f", 1.99, 2.0, "loop").unstable
    assert not StabilityFigure("x", "f", 1e9, float("nan"), "loop").unstable
    assert StabilityFigure("x", "f", float("nan"), 2.0, "loop").unstable  # NaN is no pass


def _tiago(c_2: float) -> dffsm.Scenario:
    base = load_scenario(SIMS / "tiago_dual.toml")
    return base.with_table("adsc", c_2=c_2, c_2_scaled=0.0).with_control(duration=0.15)


@pytest.mark.slow  # TIAGo's kernels are a compile of their own (~30 s on a fresh install)
def test_check_flags_a_c_2_the_wrists_cannot_take_and_the_run_agrees():
    fast, fine = _tiago(10.0), _tiago(8.0)
    report = check_scenario(fast, samples=60)
    (figure,) = [f for f in report.gains if "c_2" in f.name]
    assert figure.unstable and 2.0 < figure.value < 2.5
    assert any("c_2" in p for p in report.problems)
    with pytest.raises(dffsm.SimulationDiverged) as err:
        dffsm.simulate(fast)
    assert err.value.time < 0.1
    # the message names the joint and when the growth began; the events so far are kept
    assert "joint arm_" in str(err.value) and "it began with" in str(err.value)
    assert "events" in err.value.result.info
    fine_report = check_scenario(fine, samples=60)
    assert not [f for f in fine_report.gains if f.unstable]
    assert np.isfinite(dffsm.simulate(fine).q).all()


@pytest.mark.slow
def test_the_scaled_gain_has_its_own_bound():
    """c_2_scaled h r_max past 2: flagged, and the wrists run away as the figure says."""
    scenario = _tiago(0.0).with_table("adsc", c_2_scaled=2500.0)
    (figure,) = [f for f in check_scenario(scenario, samples=60).gains if "c_2" in f.name]
    assert figure.unstable and 2.0 < figure.value < 3.5
    with pytest.raises(dffsm.SimulationDiverged):
        dffsm.simulate(scenario)
    ok = _tiago(0.0).with_table("adsc", c_2_scaled=1500.0)
    assert not [f for f in check_scenario(ok, samples=60).gains if f.unstable]


@pytest.mark.parametrize("controller", ["adsc-smdo", "ct-pd"])
def test_figures_when_the_first_path_sample_is_out_of_reach(controller):
    """The start is measured even when no path sample can be followed: finite figures."""
    from dffsm.scenario import scenario_from_dict
    from dffsm.toml_files import read_toml

    data = read_toml(SIMS / "spatial_ur5.toml")
    data["paths"][0]["center"][0] += (
        2.0  # 2 m out of reach; the offset keeps the start where it was
    )
    data["initial"]["offsets"][0][0] -= 2.0
    data["control"]["controller"] = controller
    report = check_scenario(scenario_from_dict(data, str(SIMS / "far.toml")), samples=20)
    assert report.unreachable_t == 0.0 and report.gains
    assert all(np.isfinite(f.value) for f in report.gains)
