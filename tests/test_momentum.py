"""Nonzero centroidal momentum: the reduced model against Pinocchio (docs/math.md section 10)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import tomllib
from conftest import random_state
from hypothesis import given, settings
from hypothesis import strategies as st

from dffsm import simulate
from dffsm.control.tick import TickBuilder
from dffsm.exceptions import InvalidParameterError, ShapeError
from dffsm.model.elimination import base_elimination_into, momentum_drift_into
from dffsm.model.reduced import CENTROIDAL_ROWS
from dffsm.scenario import ScenarioError, load_scenario, scenario_from_dict
from dffsm.simulation import SimulationDiverged
from dffsm.studies import report
from dffsm.studies.report import one_swept_parameter

SEEDS = st.integers(0, 2**31 - 1)
PROPERTY = settings(max_examples=10, deadline=None)


def state_and_momentum(robot, seed):
    q, dq = random_state(robot, seed)
    rng = np.random.default_rng(seed + 7)
    # tens of kg m/s and kg m^2/s: base rates of order 0.1 m/s and rad/s on these robots
    return q, dq, 20.0 * rng.standard_normal(robot.nb)


@PROPERTY
@given(seed=SEEDS)
def test_nu_carries_the_momentum(robot, seed):
    q, dq, h = state_and_momentum(robot, seed)
    red = robot.reduced_dynamics(q, dq, momentum=h)
    np.testing.assert_array_equal(red.nu[robot.nb :], dq)
    hg = pin.computeCentroidalMomentum(robot.model, robot.data, q, red.nu).vector
    rows = list(CENTROIDAL_ROWS[robot.nb])
    np.testing.assert_allclose(hg[rows], h, rtol=0, atol=1e-11 * (1 + np.abs(h).max()))
    np.testing.assert_allclose(robot.centroidal_momentum(q, red.nu), hg[rows], rtol=0, atol=1e-14)
    if robot.nb == 3:  # the planar root cannot move the other three rows
        assert np.abs(hg[[2, 3, 4]]).max() < 1e-10


@PROPERTY
@given(seed=SEEDS)
def test_task_velocity_is_j_dq_plus_drift(robot, seed):
    q, dq, h = state_and_momentum(robot, seed)
    red = robot.reduced_dynamics(q, dq, momentum=h)
    pin.forwardKinematics(robot.model, robot.data, q, red.nu)
    rows = list(robot.task_rows)
    fk = np.concatenate(
        [
            pin.getFrameVelocity(robot.model, robot.data, f, pin.LOCAL_WORLD_ALIGNED).vector[rows]
            for f in robot.frame_ids
        ]
    )
    tol = 1e-11 * (1 + np.abs(fk).max())
    np.testing.assert_allclose(red.J @ dq + red.drift, fk, rtol=0, atol=tol)
    assert np.abs(red.drift).max() > 1e-6  # the momentum does move the end effectors


@PROPERTY
@given(seed=SEEDS)
def test_reduced_equation_with_momentum_matches_aba(robot, seed):
    q, dq, h = state_and_momentum(robot, seed)
    tau = np.random.default_rng(seed + 1).standard_normal(robot.n) * 5.0
    red = robot.reduced_dynamics(q, dq, momentum=h)
    a = pin.aba(robot.model, robot.data, q, red.nu, np.r_[np.zeros(robot.nb), tau])
    residual = red.M @ a[robot.nb :] + red.C @ dq + red.momentum_bias - tau
    assert np.abs(residual).max() < 1e-10
    # and the momentum terms are not negligible: without them the equation fails
    assert np.abs(red.M @ a[robot.nb :] + red.C @ dq - tau).max() > 1e-6


@PROPERTY
@given(seed=SEEDS)
def test_m_c_j_do_not_depend_on_the_momentum(robot, seed):
    q, dq, h = state_and_momentum(robot, seed)
    zero = robot.reduced_dynamics(q, dq)
    red = robot.reduced_dynamics(q, dq, momentum=h)
    for name in ("M", "C", "J", "x", "T"):
        np.testing.assert_array_equal(getattr(red, name), getattr(zero, name))


@pytest.mark.parametrize("momentum", [None, 0.0])
def test_zero_momentum_is_todays_result_bit_for_bit(robot, momentum):
    q, dq = random_state(robot, 11)
    before = robot.reduced_dynamics(q, dq)
    h = None if momentum is None else np.zeros(robot.nb)
    red = robot.reduced_dynamics(q, dq, momentum=h)
    for name in ("M", "C", "J", "x", "T", "nu"):
        np.testing.assert_array_equal(getattr(red, name), getattr(before, name))
    np.testing.assert_array_equal(red.nu, robot.zero_momentum_velocity(q, dq))
    assert not red.drift.any() and not red.momentum_bias.any()


def test_momentum_of_the_wrong_length_or_not_finite(paper):
    q, dq = random_state(paper, 0)
    with pytest.raises(ShapeError, match=r"\[p_x, p_y, L_z\]"):
        paper.reduced_dynamics(q, dq, momentum=np.ones(6))
    with pytest.raises(InvalidParameterError, match="finite"):
        paper.reduced_dynamics(q, dq, momentum=np.array([0.0, np.nan, 1.0]))


# ---------------------------------------------------------------- the scenario and the plant
PAPER_TOML = Path(__file__).resolve().parents[1] / "sims" / "paper.toml"


def paper_with(**initial):
    data = tomllib.loads(PAPER_TOML.read_text())
    data["initial"].update(initial)
    return scenario_from_dict(data, str(PAPER_TOML))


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


# ---------------------------------------------------------------- the momentum-aware controllers
@PROPERTY
@given(seed=SEEDS)
def test_compiled_drift_estimate_matches_the_model(position_robot, seed):
    """From readings alone (q, the full velocity, x) the loops' drift is the model's J_e s."""
    robot = position_robot
    q, dq, h = state_and_momentum(robot, seed)
    red = robot.reduced_dynamics(q, dq, momentum=h)
    builder = TickBuilder(robot, None, 1e-3, ("J",))
    data = builder.data
    H = pin.crba(robot.model, data, q)
    T, M, nu0 = np.zeros(robot.nv * robot.n), np.zeros(robot.n**2), np.zeros(robot.nv)
    T.reshape(robot.nv, robot.n)[robot.nb :] = np.eye(robot.n)
    assert base_elimination_into(H, dq, robot.nb, robot.n, T, M, nu0, np.zeros(36), np.zeros(36))
    pin.computeCoriolisMatrix(robot.model, data, q, nu0)
    s, drift = np.zeros(robot.nb), np.zeros(robot.m)
    pe = len(robot.pos_rows)
    sizes = (robot.nb, robot.n, pe, robot.m // pe)
    momentum_drift_into(red.nu, T, data.J, red.x, sizes, s, drift)
    np.testing.assert_allclose(s, red.nu[: robot.nb] - nu0[: robot.nb], atol=1e-12)
    np.testing.assert_allclose(drift, red.drift, rtol=0, atol=1e-11 * (1 + np.abs(red.drift).max()))


def test_feedforward_removes_most_of_the_momentum_error():
    """ct-pd's drift-induced error (the gravity-like steady error) shrinks with the feedforward."""
    scenario = paper_with(momentum=[0.0, 0.0, 0.3], offsets=[[0.0, 0.0], [0.0, 0.0]])
    scenario = scenario.with_control(transient=2.0)
    errors = {}
    for name in ("ct-pd", "ct-pd-momentum"):
        result = simulate(scenario, controller=name, duration=4.0)
        errors[name] = max(result.error_norms()[result.t >= 2.0].max(axis=0))
    assert errors["ct-pd-momentum"] < 0.6 * errors["ct-pd"], errors


def test_paths_out_of_reach_stop_the_run_with_the_time_and_quantity():
    scenario = paper_with(momentum=[0.0, -10.0, 0.0])  # the base drifts at 6 cm/s
    match = r"at t = .* s: x_des of [ab]_ee .* beyond the arm's reach"
    with pytest.raises(SimulationDiverged, match=match) as info:
        simulate(scenario, duration=10.0)
    err = info.value
    assert err.quantity == "x_des" and 0.0 < err.time < 10.0
    assert len(err.result.t) == round(err.time * 1e3) > 0  # the result up to then is kept


def test_a_sweep_of_one_parameter_tabulates_it():
    records = [
        {"controller": c, "values": {"initial.momentum.2": v}, "status": s, "diverged_at_s": at,
         "metrics": {"rms_m": e, "simulated_s": 60.0}, "scenario": {"control": {"transient": 20.0}}}
        for c, v, s, at, e in [
            ("a", 0.0, "ok", None, 1e-3), ("a", 0.5, "diverged", 31.25, 2e-2),
            ("b", 0.0, "ok", None, 2e-3), ("b", 0.5, "ok", None, 3e-3),
        ]
    ]  # fmt: skip
    assert one_swept_parameter(records) == ("initial.momentum.2", [0.0, 0.5])
    lines = report._by_parameter(records)
    assert "| 0 | 1 | 2 |" in lines
    assert "| 0.5 | stopped at 31.2 s | 3 |" in lines


def test_a_free_flyer_plant_keeps_its_six_momenta():
    base = load_scenario(PAPER_TOML.parent / "spatial_ur5.toml")
    h = (1.0, -0.5, 0.3, 0.2, -0.4, 0.6)
    scenario = base.replace(initial=dataclasses.replace(base.initial, momentum=h))
    result = simulate(scenario, duration=0.2)
    np.testing.assert_allclose(result.momentum[0], h, rtol=1e-12, atol=1e-13)
    assert np.abs(result.momentum - result.momentum[0]).max() <= 1e-9 * np.linalg.norm(h)
    drift = result.summary()["base_drift"]
    assert drift["position_final_m"] > 1e-4 and drift["attitude_final_rad"] > 1e-4
