"""Fixed-step integration of the full dynamics on the configuration manifold.

The configuration of a floating root lives on a Lie group (SE(2) or SE(3)
for the base, circles for unbounded joints), so RK4 is run in the local
chart ``q = integrate(q_n, xi)`` around the step's start (Runge-Kutta-Munthe-
Kaas). The chart's velocity is ``xi_dot = dexp_xi^-1 nu``, with ``dexp`` the
derivative of ``integrate`` in its second argument; ignoring that correction
(adding stage velocities as if they lived in one frame) makes the base
position only second-order accurate.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

__all__ = ["chart_velocity", "rk4_step"]

Accel = Callable[[np.ndarray, np.ndarray], np.ndarray]


def chart_velocity(model: pin.Model, q0: np.ndarray, xi: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The chart velocity ``xi_dot = dexp_xi^-1 v`` at ``q0 (+) xi``, through ``pin.dIntegrate``.

    Args:
        model: The Pinocchio model.
        q0: The chart's origin (nq).
        xi: The chart coordinate (nv).
        v: The velocity at ``q0 (+) xi`` (nv).

    Returns:
        ``xi_dot`` (nv).
    """
    D = pin.dIntegrate(model, q0, xi, pin.ArgumentPosition.ARG1)
    return np.asarray(np.linalg.solve(D, v))


def rk4_step(
    model: pin.Model, q: np.ndarray, v: np.ndarray, accel: Accel, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """One Lie-group RK4 step of ``(q, v)`` under ``v_dot = accel(q, v)``.

    Args:
        model: The Pinocchio model (for ``integrate`` and ``dIntegrate``).
        q: Configuration (nq).
        v: Velocity (nv), in Pinocchio's joint-local convention.
        accel: Acceleration function (nv) of ``(q, v)``.
        h: Step [s].

    Returns:
        ``(q, v)`` after the step.
    """
    a1 = accel(q, v)
    x1 = v
    xi = 0.5 * h * x1
    v2 = v + 0.5 * h * a1
    q2 = pin.integrate(model, q, xi)
    x2 = chart_velocity(model, q, xi, v2)
    a2 = accel(q2, v2)
    xi = 0.5 * h * x2
    v3 = v + 0.5 * h * a2
    q3 = pin.integrate(model, q, xi)
    x3 = chart_velocity(model, q, xi, v3)
    a3 = accel(q3, v3)
    xi = h * x3
    v4 = v + h * a3
    q4 = pin.integrate(model, q, xi)
    x4 = chart_velocity(model, q, xi, v4)
    a4 = accel(q4, v4)
    q_next = pin.integrate(model, q, (h / 6.0) * (x1 + 2.0 * x2 + 2.0 * x3 + x4))
    v_next = v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return np.asarray(q_next), v_next
