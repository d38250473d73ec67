"""The Pinocchio plant: a fourth-order Lie-group RK4 that keeps the momentum, its compiled
positions, its disturbance table and clock, seeded noise and saturated torques."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import paper_start
from oracles import plant_step
from scenario_edits import paper_tables as _paper_tables

import dffsm
from dffsm.disturbances import SinusoidalDisturbance
from dffsm.results import SCHEMA
from dffsm.scenario import load_scenario, scenario_from_dict
from dffsm.simulation import simulate
from dffsm.simulation.engines.pinocchio import Plant

SIMS = Path(__file__).resolve().parents[2] / "sims"
PAPER = load_scenario(SIMS / "paper.toml")


def smooth_plant(robot, substeps=1):
    d = SinusoidalDisturbance(
        amplitude=tuple(2.0 for _ in range(robot.n)),
        omega=(3.0,),
        phase=tuple(float(i) for i in range(robot.n)),
    )
    plant = Plant(robot, d, substeps=substeps)
    q = paper_start(robot) if robot.root == "planar" else robot.neutral()
    plant.reset(q, robot.zero_momentum_velocity(q, 0.5 * np.ones(robot.n)))
    return plant


def run_plant(robot, h, duration, substeps=1):
    plant = smooth_plant(robot, substeps)
    drift = 0.0
    # the input is the smooth disturbance alone, evaluated at the stages: a zero-order-held
    # torque would itself differ between step sizes at first order
    tau = np.zeros(robot.n)
    for _ in range(int(round(duration / h))):
        plant.step(tau, h)
        drift = max(drift, np.abs(plant.momentum()).max())
    return plant, drift


@pytest.mark.parametrize("name", ["paper", "dual-ur5"])
def test_plant_rk4_is_fourth_order_with_base_position(name):
    from conftest import get_robot

    robot = get_robot(name)
    ref, _ = run_plant(robot, 1e-3, 0.5, substeps=8)
    errors = []
    for h in (2e-2, 1e-2):
        p, _ = run_plant(robot, h, 0.5)
        # the configuration error in the tangent space: base position and yaw included
        errors.append(np.linalg.norm(pin.difference(robot.model, ref.q, p.q)))
        base_err = np.linalg.norm(pin.difference(robot.model, ref.q, p.q)[:3])
        assert base_err > 0
    ratio = errors[0] / errors[1]
    # fourth order gives ~16 (measured: 16 on the paper robot, 24-30 on the UR5s, whose leading
    # error term is small for this input); the frame-mixing shortcut gives 4 in the base position
    assert 12.0 < ratio < 32.0, ratio


def test_fast_plant_step_matches_reference_integrator(paper):
    a, b = smooth_plant(paper), smooth_plant(paper)
    for k in range(50):
        tau = np.sin(k * 1e-3 + np.arange(paper.n))
        a.step(tau, 1e-3)
        plant_step(b, tau, 1e-3)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    np.testing.assert_allclose(a.v, b.v, atol=1e-12)


def test_momentum_drift_shrinks_with_the_step(paper):
    _, coarse = run_plant(paper, 2e-2, 1.0)
    _, fine = run_plant(paper, 1e-2, 1.0)
    assert fine < coarse / 8


def test_paper_scenario_conserves_momentum_for_60_s():
    r = simulate(PAPER)
    assert r.t[-1] == pytest.approx(60.0 - 1e-3)
    assert np.abs(r.momentum).max() < 1e-9


def test_tabulated_plant_step_matches_direct_evaluation(paper):
    a, b = smooth_plant(paper), smooth_plant(paper)
    a.tabulate_disturbance(1e-3, 100)
    for k in range(100):
        tau = np.sin(k * 1e-3 + np.arange(paper.n))
        a.step(tau, 1e-3)
        plant_step(b, tau, 1e-3)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    np.testing.assert_allclose(a.v, b.v, atol=1e-12)


@pytest.mark.parametrize(
    "name", ["paper", "variant", "dual-ur5", "paper-free-flyer", "paper-pose", "dual-ur5-pose"]
)
def test_compiled_end_effector_positions_match_pinocchio(name):
    """Positions, and a pose task's yaw or rotation vector (Pinocchio's frame placements)."""
    from conftest import get_robot, random_state

    robot = get_robot(name)
    plant = Plant(robot)
    assert plant._ee_tables is not None
    for seed in range(5):
        q, _ = random_state(robot, seed)
        plant.reset(q, np.zeros(robot.nv))
        np.testing.assert_allclose(plant.task_positions(), robot.task_position(q), atol=1e-13)


def test_plant_clock_stays_on_the_tabulated_grid(paper):
    """20 s of 1 ms steps read the disturbance table throughout (no silent fallback)."""
    plant = smooth_plant(paper)
    steps = 20000
    plant.tabulate_disturbance(1e-3, steps)
    calls = {"n": 0}
    direct = plant.accel

    def counting(*args):
        calls["n"] += 1
        return direct(*args)

    plant.accel = counting  # only the untabulated path calls it
    tau = np.zeros(paper.n)
    for _ in range(steps):
        plant.step(tau, 1e-3)
    assert calls["n"] == 0
    assert plant.t == pytest.approx(20.0, abs=1e-12)


@pytest.mark.parametrize("loop", ["fused", "objects"])
def test_same_seed_gives_identical_runs(loop):
    noisy = PAPER.replace(
        plant=dataclasses.replace(PAPER.plant, noise_q=1e-5, noise_v=1e-4, noise_x=1e-5)
    )
    a = simulate(noisy, duration=0.5, seed=3, loop=loop)
    assert a.info["loop"].startswith("fused" if loop == "fused" else "objects")
    b = simulate(noisy, duration=0.5, seed=3, loop=loop)
    c = simulate(noisy, duration=0.5, seed=4, loop=loop)
    for name in SCHEMA:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert not np.array_equal(a.tau, c.tau)


def test_per_joint_torque_limit_saturates_each_joint():
    limit = [0.02, 0.0, 0.0, 0.02, 0.0, 0.0]
    scenario = scenario_from_dict(_paper_tables(**{"plant.torque_limit": limit}))
    fused = dffsm.simulate(scenario, duration=0.3, loop="fused")
    objects = dffsm.simulate(scenario, duration=0.3, loop="objects")
    for r in (fused, objects):
        assert np.abs(r.tau[:, [0, 3]]).max() == pytest.approx(0.02)
        assert np.abs(r.tau[:, [1, 2, 4, 5]]).max() > 0.02
    np.testing.assert_allclose(fused.tau, objects.tau, rtol=0, atol=1e-9)
    # one number for all joints is the same saturation as a list of equal ones
    same = [
        scenario_from_dict(_paper_tables(**{"plant.torque_limit": v})) for v in (0.02, [0.02] * 6)
    ]
    a, b = (dffsm.simulate(s, duration=0.2, loop="fused") for s in same)
    np.testing.assert_array_equal(a.tau, b.tau)
