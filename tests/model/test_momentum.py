"""Nonzero centroidal momentum: the reduced model against Pinocchio (docs/math.md section 10)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state
from hypothesis import given, settings
from hypothesis import strategies as st

from dffsm.control.tick import TickBuilder
from dffsm.exceptions import InvalidParameterError, ShapeError
from dffsm.model.elimination import base_elimination_into, momentum_drift_into
from dffsm.model.reduced import CENTROIDAL_ROWS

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


@PROPERTY
@given(seed=SEEDS)
def test_compiled_drift_estimate_matches_the_model(robot, seed):
    """From readings alone (q, the full velocity, x) the loops' drift is the model's J_e s
    (a pose task's angular rows too)."""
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
    pe, nee = len(robot.pos_rows), len(robot.frame_ids)
    sizes = (robot.nb, robot.n, pe, len(robot.task_rows) - pe, nee)
    momentum_drift_into(red.nu, T, data.J, red.x, sizes, s, drift)
    np.testing.assert_allclose(s, red.nu[: robot.nb] - nu0[: robot.nb], atol=1e-12)
    np.testing.assert_allclose(drift, red.drift, rtol=0, atol=1e-11 * (1 + np.abs(red.drift).max()))
