"""The chart velocity of fixed-step integration on the configuration manifold.

The configuration of a floating root lives on a Lie group (SE(2) or SE(3)
for the base, circles for unbounded joints), so RK4 is run in the local
chart ``q = integrate(q_n, xi)`` around the step's start (Runge-Kutta-Munthe-
Kaas). The chart's velocity is ``xi_dot = dexp_xi^-1 nu``, with ``dexp`` the
derivative of ``integrate`` in its second argument; ignoring that correction
(adding stage velocities as if they lived in one frame) makes the base
position only second-order accurate.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

__all__ = ["chart_velocity"]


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


# The Lie-group RK4 itself is rk4_stage_into / rk4_combine_into (dffsm.numerics.rk4), which the
# plants share; tests/oracles.py keeps a textbook version through pin.integrate as the oracle.
