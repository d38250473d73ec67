"""Sliding-mode disturbance observer (paper (6)-(7), corrected: docs/math.md section 4).

Auxiliary system ``M0 xi_ddot + C0 dq = tau + lambda_0 s`` with ``s = dq - xi_dot``,
so that ``M0 s_dot = -lambda_0 s + delta``. Then, with ``s~ = s - s_hat``:

- ``M0 s_hat_dot = -lambda_0 s_hat + lambda_1 sgn(s~) + delta_hat``,
- ``sigma = lambda_1 sgn(s~)`` (equivalent output injection of ``delta~``),
- ``delta_hat_dot = lambda_2 s~ + lambda_3 sigma + (beta_d + lambda_4) sgn(sigma)``,
- ``lambda_0 = c_0 ||dq||``.

Integrated with forward Euler at the control rate.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..._jit import njit
from ...exceptions import DffsmError
from ...numerics.linalg import cholesky_into, cholesky_solve_into
from ...params import check_non_negative
from ..compiled import CompiledForm, Tick
from .base import Observer

__all__ = ["SMDO_GAINS", "SlidingModeObserver", "SmdoGains", "coriolis_bound", "smdo_step"]

#: The observer's gain vector, in order; :data:`LAMBDA_1` ... :data:`C_0` index it.
SMDO_GAINS = ("lambda_1", "lambda_2", "lambda_3", "lambda_4", "beta_d", "c_0")
LAMBDA_1, LAMBDA_2, LAMBDA_3, LAMBDA_4, BETA_D, C_0 = range(len(SMDO_GAINS))


@njit(cache=True, inline="always")
def smdo_step(
    dq: np.ndarray,
    M: np.ndarray,
    C: np.ndarray,
    tau: np.ndarray,
    h: float,
    g: np.ndarray,
    state: tuple[np.ndarray, np.ndarray, np.ndarray],
    L: np.ndarray,
    rr: np.ndarray,
    n: int,
) -> bool:
    """One forward-Euler step of the observer, in place (the module docstring's equations).

    Args:
        dq: Joint rates (n) [rad/s].
        M: Nominal reduced inertia, flat (n x n).
        C: Nominal reduced Coriolis matrix, flat (n x n).
        tau: Torque applied over the period (n) [N m].
        h: Period [s].
        g: Gains, ordered as :data:`SMDO_GAINS`.
        state: ``(xi_dot, s_hat, delta_hat)``, updated.
        L: Scratch (>= n * n).
        rr: Scratch (2n): the two right-hand sides ``M0 xi_ddot``, ``M0 s_hat_dot``.
        n: Number of joints.

    Returns:
        False if ``M`` is not positive definite (the state is then unchanged).
    """
    xi_dot, s_hat, d_hat = state
    l1 = g[LAMBDA_1]
    nrm = 0.0
    for i in range(n):
        nrm += dq[i] * dq[i]
    lam0 = g[C_0] * math.sqrt(nrm)
    if not cholesky_into(M, L, n):
        return False
    for i in range(n):
        cdq = 0.0
        for j in range(n):
            cdq += C[i * n + j] * dq[j]
        s_i = dq[i] - xi_dot[i]
        rr[i * 2 + 0] = tau[i] + lam0 * s_i - cdq
    for i in range(n):
        s_err = dq[i] - xi_dot[i] - s_hat[i]
        sgn = (s_err > 0.0) - (s_err < 0.0)
        rr[i * 2 + 1] = -lam0 * s_hat[i] + l1 * sgn + d_hat[i]
    cholesky_solve_into(L, rr, n, 2)
    for i in range(n):
        s_err = dq[i] - xi_dot[i] - s_hat[i]
        sgn = (s_err > 0.0) - (s_err < 0.0)
        sigma = l1 * sgn
        ssig = (sigma > 0.0) - (sigma < 0.0)
        xi_dot[i] = xi_dot[i] + h * rr[i * 2 + 0]
        s_hat[i] = s_hat[i] + h * rr[i * 2 + 1]
        d_hat[i] = d_hat[i] + h * (
            g[LAMBDA_2] * s_err + g[LAMBDA_3] * sigma + (g[BETA_D] + g[LAMBDA_4]) * ssig
        )
    return True


@njit(cache=True, inline="always")
def smdo_compiled_step(
    tick: Tick,
    gains: np.ndarray,
    tables: np.ndarray,
    state: np.ndarray,
    work: np.ndarray,
    tau: np.ndarray,
) -> int:
    """The observer's compiled step (:mod:`dffsm.control.compiled`): :func:`smdo_step`.

    ``state`` is ``[delta_hat, xi_dot, s_hat]`` (n each), ``work`` the
    Cholesky factor (n x n) and the two right-hand sides (2n).

    Returns:
        0, or 1 if ``M0`` is not positive definite.
    """
    n, nb = tick.sizes[2], tick.sizes[4]
    st = (state[n : 2 * n], state[2 * n : 3 * n], state[:n])
    ok = smdo_step(tick.v[nb:], tick.M, tick.C, tau, tick.h, gains, st, work[: n * n],
                   work[n * n : n * n + 2 * n], n)  # fmt: skip
    return 0 if ok else 1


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

    params_table = "observer"

    def __init__(self, n: int, gains: SmdoGains) -> None:
        """Allocate the state."""
        self.n = n
        self.gains = gains
        self.xi_dot = np.zeros(n)
        self.s_hat = np.zeros(n)
        self.delta_hat = np.zeros(n)
        self._L = np.zeros(n * n)
        self._rr = np.zeros(2 * n)
        self._g = self.gains_vector()

    @classmethod
    def from_scenario(cls, scenario: Any, robot: Any) -> SlidingModeObserver:
        """The observer a scenario's ``[observer]`` gains describe (``c_0 = 0``: from the model).

        Args:
            scenario: The :class:`~dffsm.scenario.Scenario`.
            robot: The nominal robot.

        Returns:
            The observer.
        """
        gains = scenario.observer
        if gains.c_0 == 0:
            gains = dataclasses.replace(gains, c_0=coriolis_bound(robot))
        return cls(robot.n, gains)

    def gains_vector(self) -> np.ndarray:
        """The gains :func:`smdo_step` reads, ordered as :data:`SMDO_GAINS`.

        Returns:
            The vector.
        """
        return np.array([getattr(self.gains, name) for name in SMDO_GAINS])

    def reset(self, dq: np.ndarray) -> None:
        """Start with ``s = 0``, ``s_hat = 0``, ``delta_hat = 0``.

        Args:
            dq: Joint rates at the first tick (n) [rad/s].
        """
        self.xi_dot = np.array(dq, dtype=float)
        self.s_hat = np.zeros(self.n)
        self.delta_hat = np.zeros(self.n)
        self._g = self.gains_vector()  # once a run, not a vector a tick

    @property
    def estimate(self) -> np.ndarray:
        """``delta_hat`` (n) [N m]."""
        return self.delta_hat

    def advance(
        self, dq: np.ndarray, M0: np.ndarray, C0: np.ndarray, tau: np.ndarray, h: float
    ) -> None:
        """One forward-Euler step of the observer: :func:`smdo_step` (see :meth:`Observer.advance`).

        Raises:
            DffsmError: If ``M0`` is not positive definite.
        """
        state = (self.xi_dot, self.s_hat, self.delta_hat)
        M, C = np.ascontiguousarray(M0).ravel(), np.ascontiguousarray(C0).ravel()
        dq = np.ascontiguousarray(dq, dtype=float)
        tau = np.ascontiguousarray(tau, dtype=float)
        if not smdo_step(dq, M, C, tau, h, self._g, state, self._L, self._rr, self.n):
            raise DffsmError("M0 is not positive definite in the observer")

    def compiled(self) -> CompiledForm:
        """:func:`smdo_compiled_step`.

        Returns:
            The form.
        """
        n = self.n
        return CompiledForm(
            step=smdo_compiled_step,
            gains=self.gains_vector(),
            state=np.concatenate([self.delta_hat, self.xi_dot, self.s_hat]),
            work=n * n + 2 * n,
            failures={1: "M0 is not positive definite in the observer"},
        )

    def set_compiled_state(self, state: np.ndarray) -> None:
        """Take back ``delta_hat``, ``xi_dot`` and ``s_hat`` (see :meth:`compiled`)."""
        n = self.n
        self.delta_hat = np.array(state[:n])
        self.xi_dot = np.array(state[n : 2 * n])
        self.s_hat = np.array(state[2 * n : 3 * n])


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
