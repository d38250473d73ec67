"""Sliding-mode disturbance observer (paper (6)-(7), corrected as in DESIGN.md section 3).

Auxiliary system ``M0 xi_ddot + C0 dq = tau + lambda_0 s`` with ``s = dq - xi_dot``,
so that ``M0 s_dot = -lambda_0 s + delta``. Then, with ``s~ = s - s_hat``:

- ``M0 s_hat_dot = -lambda_0 s_hat + lambda_1 sgn(s~) + delta_hat``,
- ``sigma = lambda_1 sgn(s~)`` (equivalent output injection of ``delta~``),
- ``delta_hat_dot = lambda_2 s~ + lambda_3 sigma + (beta_d + lambda_4) sgn(sigma)``,
- ``lambda_0 = c_0 ||dq||``.

Integrated with forward Euler at the control rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dposv

from ...exceptions import DffsmError, check_non_negative
from ...kernels import smdo_advance
from .base import Observer

__all__ = ["SlidingModeObserver", "SmdoGains", "coriolis_bound"]


@dataclass(frozen=True)
class SmdoGains:
    """Gains of the sliding-mode observer.

    Attributes:
        lambda_1: Sliding gain on ``sgn(s~)`` [N m].
        lambda_2: Proportional gain of the disturbance estimate [N m s / rad / s].
        lambda_3: Gain on the equivalent injection ``sigma`` [1/s].
        lambda_4: Extra switching gain beyond ``beta_d`` [N m/s].
        beta_d: Bound on ``||delta_dot||`` [N m/s].
        c_0: Bound ``||C0(q, dq)|| <= c_0 ||dq||`` [kg m^2]; ``lambda_0 = c_0 ||dq||``.
    """

    lambda_1: float = 0.01
    lambda_2: float = 1.5e-3
    lambda_3: float = 1e-3
    lambda_4: float = 2e-3
    beta_d: float = 5e-3
    c_0: float = 0.0

    def __post_init__(self) -> None:
        """Reject negative gains."""
        names = ("lambda_1", "lambda_2", "lambda_3", "lambda_4", "beta_d", "c_0")
        check_non_negative(self, "observer", names, "observer gains")


class SlidingModeObserver(Observer):
    """The SMDO with its auxiliary system; state ``xi_dot``, ``s_hat``, ``delta_hat``.

    Args:
        n: Number of joints.
        gains: The gains (with ``c_0`` resolved).
    """

    def __init__(self, n: int, gains: SmdoGains) -> None:
        """Allocate the state."""
        self.n = n
        self.gains = gains
        self.xi_dot = np.zeros(n)
        self.s_hat = np.zeros(n)
        self.delta_hat = np.zeros(n)
        self._rhs = np.zeros((n, 2))
        self._gains = np.array(
            [
                gains.lambda_1,
                gains.lambda_2,
                gains.lambda_3,
                gains.lambda_4,
                gains.beta_d,
                gains.c_0,
            ]
        )

    def reset(self, dq: np.ndarray) -> None:
        """Start with ``s = 0``, ``s_hat = 0``, ``delta_hat = 0``.

        Args:
            dq: Joint rates at the first tick (n) [rad/s].
        """
        self.xi_dot = np.array(dq, dtype=float)
        self.s_hat = np.zeros(self.n)
        self.delta_hat = np.zeros(self.n)

    @property
    def estimate(self) -> np.ndarray:
        """``delta_hat`` (n) [N m]."""
        return self.delta_hat

    def advance(
        self, dq: np.ndarray, M0: np.ndarray, C0: np.ndarray, tau: np.ndarray, h: float
    ) -> None:
        """One forward-Euler step of the observer (see :meth:`Observer.advance`).

        Runs :func:`dffsm.kernels.smdo_advance`; equal to :meth:`advance_reference`.
        """
        self.xi_dot, self.s_hat, self.delta_hat, ok = smdo_advance(
            dq, M0, C0, tau, h, self.xi_dot, self.s_hat, self.delta_hat, self._gains
        )
        if not ok:
            raise DffsmError("M0 is not positive definite in the observer")

    def advance_reference(
        self, dq: np.ndarray, M0: np.ndarray, C0: np.ndarray, tau: np.ndarray, h: float
    ) -> None:
        """The same step in plain NumPy, written as the equations read (for tests)."""
        g = self.gains
        s = dq - self.xi_dot
        s_err = s - self.s_hat
        sgn = np.sign(s_err)
        lam0 = g.c_0 * float(np.sqrt(dq @ dq))
        rhs = self._rhs
        rhs[:, 0] = tau + lam0 * s - C0 @ dq
        rhs[:, 1] = -lam0 * self.s_hat + g.lambda_1 * sgn + self.delta_hat
        _, sol, info = dposv(M0, rhs)
        if info != 0:
            raise DffsmError(f"M0 is not positive definite in the observer (dposv info={info})")
        sigma = g.lambda_1 * sgn
        ddelta = g.lambda_2 * s_err + g.lambda_3 * sigma + (g.beta_d + g.lambda_4) * np.sign(sigma)
        self.xi_dot = self.xi_dot + h * sol[:, 0]
        self.s_hat = self.s_hat + h * sol[:, 1]
        self.delta_hat = self.delta_hat + h * ddelta


def coriolis_bound(robot: object, samples: int = 200, seed: int = 0) -> float:
    """``c_0``: the largest ``||C0(q, dq)||_2 / ||dq||`` over sampled states.

    Args:
        robot: The nominal :class:`~dffsm.model.robot.FreeFloatingRobot`.
        samples: Number of random configurations and rate directions.
        seed: Sampling seed.

    Returns:
        ``c_0`` [kg m^2].
    """
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(samples):
        q = robot.random_configuration(rng)  # type: ignore[attr-defined]
        dq = rng.standard_normal(robot.n)  # type: ignore[attr-defined]
        dq /= np.linalg.norm(dq)
        C = robot.reduced_dynamics(q, dq).C  # type: ignore[attr-defined]
        worst = max(worst, float(np.linalg.norm(C, 2)))
    return worst
