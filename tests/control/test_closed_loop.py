"""The controllers in closed loop: the observer converges, the ADSC tracks and adapts,
the computed torque's feedforward removes the momentum's error."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import paper_start
from scenario_edits import paper_with

import dffsm
from dffsm.control.observers import SlidingModeObserver, SmdoGains, coriolis_bound
from dffsm.disturbances import ConstantDisturbance
from dffsm.scenario import load_scenario
from dffsm.simulation import simulate
from dffsm.simulation.engines.pinocchio import Plant

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER = load_scenario(SIMS / "paper.toml")
TUNED = load_scenario(SIMS / "paper_tuned.toml")


def test_observer_alone_converges_to_known_disturbance(paper):
    """Exact model, so the lumped disturbance is the joint disturbance itself."""
    d = ConstantDisturbance((0.05, -0.06, 0.04, -0.05, 0.06, -0.04))
    plant = Plant(paper, d)
    plant.reset(paper_start(paper), np.zeros(paper.nv))
    gains = SmdoGains(
        lambda_1=0.3, lambda_2=2.0, lambda_3=2.0, lambda_4=0.3, c_0=coriolis_bound(paper)
    )
    obs = SlidingModeObserver(paper, None, 1e-3, **dataclasses.asdict(gains))
    obs.reset(np.zeros(paper.n))
    h = 1e-3
    err = []
    for k in range(4000):
        t = k * h
        dq = plant.v[paper.nb :]
        tau = 0.3 * np.sin(0.7 * t + np.arange(paper.n))
        red = paper.reduced_dynamics(plant.q, dq)
        obs.advance(dq, red.M, red.C, tau, h)
        plant.step(tau, h)
        err.append(np.linalg.norm(obs.estimate - d.evaluate(t)))
    err = np.array(err)
    d_norm = np.linalg.norm(d.value)
    assert err[0] == pytest.approx(d_norm, rel=0.05)
    # within 3 s the estimate is within 20 % of ||d|| and stays there
    assert err[3000:].max() < 0.2 * d_norm


def short(scenario, **control):
    return scenario.with_control(**control)


def test_error_decays_without_disturbance_and_exact_model():
    exact = PAPER.replace(
        plant=dataclasses.replace(PAPER.plant, mass_scale=1.0, inertia_scale=1.0),
        disturbance={"type": "none"},
    ).with_control(estimate_length_scale=1.0)
    e = simulate(exact, duration=10.0).error_norms()
    assert e[0].max() == pytest.approx(0.05, abs=1e-6)  # the 5 cm start offset
    assert e[-1].max() < 0.3 * e[0].max()
    assert e[-1].max() < e[5000].max() < e[1000].max()


def test_paper_setup_stays_bounded():
    r = simulate(PAPER, duration=10.0)
    e = r.error_norms()
    assert e.max() <= 0.05 + 1e-9
    assert e[-1].max() < 0.02
    assert np.abs(r.tau).max() < 5.0


def rms_after(result, t0):
    e = result.error_norms()[result.t >= t0]
    return float(np.sqrt(np.mean(e**2)))


def test_tuned_observer_beats_adsc_without_observer():
    with_obs = simulate(TUNED, duration=20.0)
    without = simulate(TUNED, duration=20.0, controller="adsc")
    assert rms_after(with_obs, 10.0) < rms_after(without, 10.0)
    obs_err = np.linalg.norm(with_obs.delta - with_obs.delta_hat, axis=1)[10000:].mean()
    assert obs_err < 0.2 * np.linalg.norm(with_obs.delta, axis=1)[10000:].mean()
    assert np.abs(without.delta_hat).max() == 0.0


def test_adaptation_reduces_jacobian_error_from_a_wrong_estimate():
    """Start on the path with an exact plant: the only error is kinematic.

    After one lap (20 s) the robot is back at its start configuration, so the
    Jacobian errors at t = 0 and t = 20 s compare like with like.
    """
    robot = dffsm.load_robot("paper")
    theta = robot.kinematic_parameters()
    base = PAPER.replace(
        plant=dataclasses.replace(PAPER.plant, mass_scale=1.0, inertia_scale=1.0),
        disturbance={"type": "none"},
        initial=dataclasses.replace(PAPER.initial, offsets=((0.0, 0.0), (0.0, 0.0))),
    )
    errors = {}
    for gamma in (0.0, 10.0):
        scenario = base.with_table("adsc", gamma_k=gamma, mu_k=0.0)
        r = simulate(scenario, duration=20.0)
        q, dq = r.q[-1], r.v[-1, robot.nb :]
        J = robot.reduced_dynamics(q, dq).J
        errors[gamma] = (
            np.linalg.norm(robot.J_hat(q, r.theta_hat[-1]) - J),
            np.linalg.norm(r.theta_hat[-1] - theta),
            np.linalg.norm(r.theta_hat[0] - theta),
        )
    fixed, adapted = errors[0.0], errors[10.0]
    assert fixed[1] == pytest.approx(fixed[2])  # gamma_k = 0 holds the estimate
    assert adapted[0] < 0.97 * fixed[0]
    assert adapted[1] < adapted[2]


def learned_kinematics(duration):
    """The tuned scenario (composite law) with its adaptation: ``||J_hat - J||`` along the run."""
    from dffsm.studies.adaptation import jacobian_error

    result = simulate(TUNED, duration=duration)
    _, err = jacobian_error(TUNED, result, every=50)
    return result, err


def test_composite_law_learns_the_kinematics_through_the_start_transient():
    """The fast variant of the 60 s test below: the first 10 s."""
    _, err = learned_kinematics(10.0)
    assert err.max() <= 1.05 * err[0]
    assert err[-1] <= 0.7 * err[0]


@pytest.mark.slow
def test_adaptation_through_the_start_transient_reduces_jacobian_error():
    """Issue 14 in the tuned scenario (the paper's start, plant and kinematic error).

    ``||J_hat - J||`` at the current configuration never exceeds its start by more
    than 5 %, is at least 30 % lower at 60 s, and the tracking error is no worse
    than with the adaptation off.
    """
    assert TUNED.table("adsc").adaptive_law == "composite"
    adapted, err = learned_kinematics(60.0)
    assert err.max() <= 1.05 * err[0]
    assert err[-1] <= 0.7 * err[0]
    fixed = simulate(TUNED, controller="adsc-smdo-fixed")
    on = adapted.summary()["tracking_error_m"]
    off = fixed.summary()["tracking_error_m"]
    for arm in on:
        assert on[arm]["max_after_transient"] <= off[arm]["max_after_transient"]
        assert on[arm]["rms_after_transient"] <= off[arm]["rms_after_transient"]


def test_spatial_ur5_runs_and_tracks():
    scenario = load_scenario(SIMS / "spatial_ur5.toml")
    r = simulate(scenario, duration=4.0)
    e = r.error_norms()
    assert r.x.shape[1] == 6
    assert e[-1].max() < 0.5 * e[0].max()
    assert np.abs(r.momentum).max() < 1e-9


def test_feedforward_removes_most_of_the_momentum_error():
    """ct-pd's drift-induced error (the gravity-like steady error) shrinks with the feedforward."""
    scenario = paper_with(momentum=[0.0, 0.0, 0.3], offsets=[[0.0, 0.0], [0.0, 0.0]])
    scenario = scenario.with_control(transient=2.0)
    errors = {}
    for name in ("ct-pd", "ct-pd-momentum"):
        result = simulate(scenario, controller=name, duration=4.0)
        errors[name] = max(result.error_norms()[result.t >= 2.0].max(axis=0))
    assert errors["ct-pd-momentum"] < 0.6 * errors["ct-pd"], errors
