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

import math
from dataclasses import asdict, dataclass
from typing import Any, NamedTuple

import numpy as np

from ..._jit import njit
from ...exceptions import DffsmError
from ...numerics.linalg import cholesky_into, cholesky_solve_into
from ...numerics.views import flat
from ...params import Params, param
from ..forms import CompiledForm, Scratch
from ..stability import StabilityFigure, StabilitySample
from ..tick import Tick
from .base import Observer

__all__ = [
    "Gains",
    "SlidingModeObserver",
    "SmdoGains",
    "State",
    "Work",
    "coriolis_bound",
    "smdo_compiled_step",
    "smdo_step",
]


class Gains(NamedTuple):
    """The gains the compiled step reads (:class:`SmdoGains`, ``c_0`` resolved)."""

    lambda_1: float
    lambda_2: float
    lambda_3: float
    lambda_4: float
    beta_d: float
    c_0: float


class State(NamedTuple):
    """The observer's state: the estimate first, then the auxiliary system's."""

    #: ``delta_hat`` (n) [N m].
    delta_hat: np.ndarray
    #: ``xi_dot`` (n) [rad/s].
    xi_dot: np.ndarray
    #: ``s_hat`` (n) [rad/s].
    s_hat: np.ndarray


class Work(NamedTuple):
    """Scratch of one step."""

    #: The Cholesky factor of ``M0`` (n x n, flat).
    L: Scratch
    #: The two right-hand sides ``M0 xi_ddot``, ``M0 s_hat_dot`` (n x 2, flat).
    rr: Scratch


@njit(cache=True, inline="always")
def smdo_step(
    dq: np.ndarray,
    M: np.ndarray,
    C: np.ndarray,
    tau: np.ndarray,
    h: float,
    g: Gains,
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
        g: Gains.
        state: ``(xi_dot, s_hat, delta_hat)``, updated.
        L: Scratch (>= n * n).
        rr: Scratch (2n): the two right-hand sides ``M0 xi_ddot``, ``M0 s_hat_dot``.
        n: Number of joints.

    Returns:
        False if ``M`` is not positive definite (the state is then unchanged).
    """
    xi_dot, s_hat, d_hat = state
    l1 = g.lambda_1
    nrm = 0.0
    for i in range(n):
        nrm += dq[i] * dq[i]
    lam0 = g.c_0 * math.sqrt(nrm)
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
            g.lambda_2 * s_err + g.lambda_3 * sigma + (g.beta_d + g.lambda_4) * ssig
        )
    return True


@njit(cache=True, inline="always")
def smdo_compiled_step(
    tick: Tick, gains: Gains, tables: tuple[()], state: State, work: Work, tau: np.ndarray
) -> int:
    """The observer's compiled step (:mod:`dffsm.control.compiled`): :func:`smdo_step`.

    Returns:
        0, or 1 if ``M0`` is not positive definite.
    """
    n = tick.sizes.n
    ok = smdo_step(tick.dq, flat(tick.M), flat(tick.C), tau, tick.h, gains,
                   (state.xi_dot, state.s_hat, state.delta_hat), work.L, work.rr, n)  # fmt: skip
    return 0 if ok else 1


@dataclass(frozen=True)
class SmdoGains(Params):
    """Gains of the sliding-mode observer (``[observer]``).

    Attributes:
        lambda_1: Sliding gain on ``sgn(s~)`` [N m].
        lambda_2: Proportional gain of the disturbance estimate [N m s / rad / s].
        lambda_3: Gain on the equivalent injection ``sigma`` [1/s].
        lambda_4: Extra switching gain beyond ``beta_d`` [N m/s].
        beta_d: Bound on ``||delta_dot||`` [N m/s].
        c_0: Bound ``||C0(q, dq)|| <= c_0 ||dq||`` [kg m^2]; ``lambda_0 = c_0 ||dq||``;
            0: sampled from the model (:func:`coriolis_bound`).
    """

    table = "observer"
    what = "observer gains"

    lambda_1: float = param(0.01, unit="N m", low=0.0)
    lambda_2: float = param(1.5e-3, unit="N m s/rad/s", low=0.0)
    lambda_3: float = param(1e-3, unit="1/s", low=0.0)
    lambda_4: float = param(2e-3, unit="N m/s", low=0.0)
    beta_d: float = param(5e-3, unit="N m/s", low=0.0)
    c_0: float = param(0.0, unit="kg m^2", low=0.0)


class SlidingModeObserver(Observer):
    """The SMDO with its auxiliary system; state ``xi_dot``, ``s_hat``, ``delta_hat``.

    Made as ``SlidingModeObserver(robot, reference, period, **gains)`` with the
    keys of :class:`SmdoGains`; ``c_0 = 0`` is sampled from the nominal model.

    Args:
        robot: The nominal robot.
        reference: The desired paths (unused: the observer sees joint rates only).
        period: Control period [s].
        **gains: Keys of :class:`SmdoGains`.
    """

    params_table = "observer"
    Params = SmdoGains

    def __init__(self, robot: Any, reference: Any, period: float, **gains: float) -> None:
        """Resolve ``c_0`` and allocate the state."""
        params = SmdoGains(**gains)
        if params.c_0 == 0:
            params = SmdoGains(**{**asdict(params), "c_0": coriolis_bound(robot)})
        self.n = n = int(robot.n)
        self.gains = params
        self.h = float(period)
        self.xi_dot = np.zeros(n)
        self.s_hat = np.zeros(n)
        self.delta_hat = np.zeros(n)
        self._L = np.zeros(n * n)
        self._rr = np.zeros(2 * n)
        self._g = Gains(**asdict(params))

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
        """``delta_hat`` (n) [N m], the observer's own array: :meth:`advance` moves it in place."""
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

    def stability(self, sample: StabilitySample) -> list[StabilityFigure]:
        """The auxiliary system's damping step and the sliding term's step, per tick.

        The auxiliary system ``M0 s_dot = -lambda_0 s`` is integrated by forward
        Euler, with ``lambda_0 = c_0 ||dq||``: so ``c_0 max||dq|| h / min eig M0``
        must stay below 2 at the fastest joint speed along the paths. The sliding
        term moves ``s_hat`` by ``lambda_1 h / min eig M0`` every tick: the width
        of the band it chatters in.

        Args:
            sample: Along the paths.

        Returns:
            The figures.
        """
        g, h, mu = self.gains, sample.h, sample.inertia_min
        return [
            StabilityFigure("smdo", "c_0 max|dq| h / min eig M0", g.c_0 * sample.speed_max * h / mu,
                            2.0, "auxiliary system's damping", "lower c_0"),
            StabilityFigure("smdo", "lambda_1 h / min eig M0", g.lambda_1 * h / mu, math.nan,
                            "sliding term's step in s_hat (its chattering band)", unit="rad/s"),
        ]  # fmt: skip

    def compiled(self) -> CompiledForm:
        """:func:`smdo_compiled_step` on the state as it is.

        Returns:
            The form.
        """
        n = self.n
        return CompiledForm(
            step=smdo_compiled_step,
            gains=self._g,
            state=State(self.delta_hat.copy(), self.xi_dot.copy(), self.s_hat.copy()),
            work=Work((n * n,), (2 * n,)),
            outputs={"delta_hat": "delta_hat"},
            failures={1: "M0 is not positive definite in the observer"},
        )

    def set_compiled_state(self, state: State) -> None:
        """Take back ``delta_hat``, ``xi_dot`` and ``s_hat`` (see :meth:`compiled`)."""
        self.delta_hat = np.array(state.delta_hat)
        self.xi_dot = np.array(state.xi_dot)
        self.s_hat = np.array(state.s_hat)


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
