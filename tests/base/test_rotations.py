"""The compiled SO(3) exponential and logarithm (numerics.so3) and the pose-task error."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dffsm.numerics.so3 import (
    exp3_into,
    log3_into,
    rotation_vectors,
    rotations_of,
    task_error_into,
    task_errors,
    wrap_angle,
)

#: Rotation angles [rad] where the closed forms switch branches or lose digits.
ANGLES = [0.0, 1e-12, 1e-8, 9.9e-5, 1.01e-4, 0.5, 2.0, np.arccos(-0.99) - 1e-9,
          np.arccos(-0.99) + 1e-9, np.pi - 1e-6, np.pi - 1e-12, np.pi]  # fmt: skip


def _log(R):
    """The rotation vector of R: the package's own log (Pinocchio's loses ~1e-10 near pi)."""
    return rotation_vectors(np.ascontiguousarray(R).reshape(1, 9))[0]


def _axes(count, seed):
    a = np.random.default_rng(seed).standard_normal((count, 3))
    return a / np.linalg.norm(a, axis=1, keepdims=True)


@pytest.mark.parametrize("angle", ANGLES)
def test_exp3_and_log3_match_pinocchio(angle):
    for axis in _axes(30, 1):
        w = angle * axis
        R = np.empty(9)
        exp3_into(*w, R)
        np.testing.assert_allclose(R.reshape(3, 3), pin.exp3(w), rtol=0, atol=1e-15)
        out = np.empty(3)
        log3_into(pin.exp3(w).ravel(), out, 0)
        # at pi, w and -w are the same rotation: compare the rotations and the angle (to the
        # last digits: Pinocchio's own log3 round-trips only to ~4e-11 within 0.14 rad of pi)
        np.testing.assert_allclose(pin.exp3(out), pin.exp3(w), rtol=0, atol=2e-15)
        assert abs(np.linalg.norm(out) - angle) < 1e-13
        if angle < np.pi - 1e-6:
            np.testing.assert_allclose(out, w, rtol=0, atol=1e-12)


def _pose_task(w, wd, pe=3):
    """One end effector's coordinates: a position, then the rotation vector."""
    x = np.concatenate([np.arange(pe) * 0.1, w])
    xd = np.concatenate([np.arange(pe) * 0.3, wd])
    return x, xd


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=6, max_size=6))
def test_the_error_is_the_world_rotation_from_desired_to_actual(values):
    w, wd = np.array(values[:3]), np.array(values[3:])
    x, xd = _pose_task(w, wd)
    e = np.empty(6)
    task_error_into(x, xd, 3, 3, 1, np.empty(27), e)
    np.testing.assert_array_equal(e[:3], x[:3] - xd[:3])
    # exp(e) R_d = R, and the angle is in [0, pi]
    np.testing.assert_allclose(pin.exp3(e[3:]) @ pin.exp3(wd), pin.exp3(w), atol=1e-12)
    assert np.linalg.norm(e[3:]) <= np.pi + 1e-12


def _turning_error(R0, Rd0, omega, omega_d):
    """The task error at time t of R(t) = exp(t omega^) R0 against R_d(t) = exp(t omega_d^) Rd0
    (world angular velocities omega, omega_d), as a function of t."""

    def error(t):
        e = np.empty(3)
        task_error_into(_log(pin.exp3(t * omega) @ R0), _log(pin.exp3(t * omega_d) @ Rd0),
                        0, 3, 1, np.empty(27), e)  # fmt: skip
        return e

    return error


def test_the_error_rate_gives_the_lyapunov_identity_at_any_size():
    """``d/dt |e|^2 / 2 = e . (omega - omega_d)``: what the controllers' proofs use (math 11.2)."""
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(50):
        R0, Rd0 = pin.exp3(rng.uniform(-3, 3, 3)), pin.exp3(rng.uniform(-3, 3, 3))
        omega, omega_d = rng.standard_normal(3), rng.standard_normal(3)
        err = _turning_error(R0, Rd0, omega, omega_d)
        e = err(0.0)
        if np.linalg.norm(e) > np.pi - 1e-3:  # the log is not differentiable at pi
            continue
        rate = (0.5 * err(h) @ err(h) - 0.5 * err(-h) @ err(-h)) / (2 * h)
        assert rate == pytest.approx(e @ (omega - omega_d), abs=1e-7)


def test_the_error_rate_is_the_inverse_left_jacobian_of_the_relative_velocity():
    """``e_dot = J_l(e)^-1 (omega - E omega_d)``, ``E = R R_d'``: the exact rate, by FD."""
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(30):
        R0, Rd0 = pin.exp3(rng.uniform(-2, 2, 3)), pin.exp3(rng.uniform(-2, 2, 3))
        omega, omega_d = rng.standard_normal(3), rng.standard_normal(3)
        err = _turning_error(R0, Rd0, omega, omega_d)
        e = err(0.0)
        if np.linalg.norm(e) > 3.0:
            continue
        E = R0 @ Rd0.T
        # Pinocchio's Jlog3 is the right Jacobian's inverse; the left one's is at -e
        jl_inv = pin.Jlog3(pin.exp3(-e))
        np.testing.assert_allclose((err(h) - err(-h)) / (2 * h), jl_inv @ (omega - E @ omega_d),
                                   atol=1e-6)  # fmt: skip


@pytest.mark.parametrize("d", [0.0, 1.0, -1.0, np.pi, -np.pi, 3 * np.pi, -3 * np.pi, 7.5, -20.0])
def test_a_yaw_error_wraps_into_minus_pi_pi(d):
    w = wrap_angle(d)
    assert -np.pi < w <= np.pi
    assert np.cos(w) == pytest.approx(np.cos(d), abs=1e-12)
    assert np.sin(w) == pytest.approx(np.sin(d), abs=1e-12)


def test_the_planar_yaw_error_is_the_spatial_error_of_turns_about_z():
    rng = np.random.default_rng(5)
    for yaw, yaw_d in rng.uniform(-10, 10, (200, 2)):
        planar = np.empty(3)
        task_error_into(np.array([0.1, 0.2, yaw]), np.array([0.0, 0.0, yaw_d]), 2, 1, 1,
                        np.empty(27), planar)  # fmt: skip
        spatial = np.empty(6)
        w, wd = _log(pin.exp3(np.array([0, 0, yaw]))), _log(pin.exp3(np.array([0, 0, yaw_d])))
        task_error_into(np.r_[0.1, 0.2, 0.0, w], np.r_[0.0, 0.0, 0.0, wd], 3, 3, 1, np.empty(27),
                        spatial)  # fmt: skip
        if abs(abs(planar[2]) - np.pi) < 1e-9:  # +-pi: the same turn either way
            continue
        np.testing.assert_allclose(spatial[3:], [0.0, 0.0, planar[2]], atol=1e-12)


def test_the_log_helpers_give_rotations_and_angles_per_end_effector():
    rng = np.random.default_rng(6)
    w = rng.uniform(-2, 2, (5, 2, 3))
    x = np.concatenate([np.zeros((5, 2, 3)), w], axis=2).reshape(5, 12)
    R = rotations_of(x, 3, 3)
    assert R.shape == (5, 2, 3, 3)
    for k in range(5):
        for e in range(2):
            np.testing.assert_allclose(R[k, e], pin.exp3(w[k, e]), atol=1e-15)
    errors = task_errors(x, np.zeros_like(x), 3, 3).reshape(5, 2, 6)[:, :, 3:]
    np.testing.assert_allclose(errors, w, atol=1e-12)
    assert np.array_equal(task_errors(x, x, 3, 3), np.zeros_like(x))
    yaw = rotations_of(np.array([[0.0, 0.0, 0.3, 1.0, 1.0, -2.0]]), 2, 1)
    np.testing.assert_allclose(yaw[0, 1], [[np.cos(2), np.sin(2)], [-np.sin(2), np.cos(2)]])
