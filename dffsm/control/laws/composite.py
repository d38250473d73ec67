"""The composite law: the tracking term plus a pull toward a least-squares fit of the kinematics.

``theta_dot = gamma_k Y_k' z_1 + gamma_p (theta_ls - theta_hat)``, toward the
regularised least-squares fit ``theta_ls`` of the end-effector displacements
since the first tick, which are linear in ``theta_k`` at zero momentum; the
prior ``theta_hat(0)`` weighs in as ``prior`` seconds of data, a leakage toward
it that fades as data comes in (docs/math.md section 6 (d)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..._jit import njit
from ...exceptions import ScenarioError
from ...numerics.linalg import cholesky_into, cholesky_solve_into
from ...params import Params, param
from ..forms import Scratch
from .base import CompiledLaw, LawForm, LawSizes, LawTick, Nothing
from .sigma import sigma_step

if TYPE_CHECKING:
    from ...scenario import Scenario

__all__ = [
    "CompositeGains",
    "CompositeLaw",
    "CompositeParams",
    "CompositeState",
    "CompositeWork",
    "composite_memo_size",
    "composite_step",
    "least_squares_target_into",
]


@njit(cache=True, inline="always")
def least_squares_target_into(
    x: np.ndarray,
    R: np.ndarray,
    theta0: np.ndarray,
    index: np.ndarray,
    started: bool,
    memo: np.ndarray,
    prior: float,
    h: float,
    sizes: tuple[int, int, int, int],
    L: np.ndarray,
    out: np.ndarray,
) -> bool:
    """The composite law's target: ``theta_hat`` that best predicts the displacements so far.

    At zero linear momentum ``x_e - p_G = sum_b R_b w_b^e`` with ``p_G`` fixed,
    so the displacement since the first tick is linear in ``theta_k``:
    ``x - x(0) = Phi~ theta_k``, ``Phi~ = Phi(q) - Phi(q(0))``, whose entry (row
    ``r`` of end effector ``e``, parameter ``(e, b, axis)``) is
    ``R_b[r, axis] - R_b(0)[r, axis]`` (docs/math.md section 6 (d)). The target
    minimises ``prior ||theta - theta0||^2 + int ||x - x(0) - Phi~ theta||^2 dt``:
    ``(prior I + Gamma) target = prior theta0 + g`` with the running sums
    ``Gamma = int Phi~' Phi~ dt`` and ``g = int Phi~' (x - x(0)) dt`` kept in ``memo``.

    Args:
        x: Measured task positions (m) [m].
        R: Body rotations at the tick, flat (nbod x 9).
        theta0: The prior ``theta_hat(0)`` (np) [m].
        index: (np x 3) flat: end effector, body, axis of each parameter.
        started: False on the first tick, which stores ``x(0)`` and ``R(0)``.
        memo: ``x(0)`` (m), ``R(0)`` (nbod x 9), ``Gamma`` (np x np) [s], ``g`` (np)
            [m s]; zero before the first tick.
        prior: Weight of the prior [s], positive.
        h: Control period [s].
        sizes: ``(np, m, pe, nbod)``.
        L: Scratch (np x np; the parameters are grouped by end effector).
        out: Output: the target (np) [m].

    Returns:
        False if the normal equations are not positive definite (a non-finite input).
    """
    npar, m, pe, nbod = sizes
    o_g = m + 9 * nbod + npar * npar
    if not started:
        for r in range(m):
            memo[r] = x[r]
        for k in range(9 * nbod):
            memo[m + k] = R[k]
    gam = memo[m + 9 * nbod : o_g]
    for i in range(npar):
        e, b, ax = index[3 * i], index[3 * i + 1], index[3 * i + 2]
        s = 0.0
        for r in range(pe):
            k = 9 * b + 3 * r + ax
            s += (R[k] - memo[m + k]) * (x[e * pe + r] - memo[e * pe + r])
        memo[o_g + i] += h * s
        for j in range(i + 1):
            if index[3 * j] != e:
                continue  # the end effectors' parameters do not mix
            bj, axj = index[3 * j + 1], index[3 * j + 2]
            s = 0.0
            for r in range(pe):
                k, kj = 9 * b + 3 * r + ax, 9 * bj + 3 * r + axj
                s += (R[k] - memo[m + k]) * (R[kj] - memo[m + kj])
            gam[i * npar + j] += h * s
    for i in range(npar):
        out[i] = prior * theta0[i] + memo[o_g + i]
    # one system per end effector (its parameters are contiguous): a quarter of the work
    lo = 0
    while lo < npar:
        hi = lo
        while hi < npar and index[3 * hi] == index[3 * lo]:
            hi += 1
        nb = hi - lo
        for i in range(nb):
            for j in range(i + 1):
                L[i * nb + j] = gam[(lo + i) * npar + lo + j]
            L[i * nb + i] += prior
        if not cholesky_into(L, L, nb):  # in place: each entry is read before it is written
            return False
        cholesky_solve_into(L, out[lo:hi], nb, 1)
        lo = hi
    return True


@njit(cache=True, inline="always")
def composite_memo_size(npar: int, m: int, nbod: int) -> int:
    """Entries of the composite law's ``memo`` (see :func:`least_squares_target_into`).

    Args:
        npar: Parameters.
        m: Task rows.
        nbod: Bodies.

    Returns:
        The size.
    """
    return m + 9 * nbod + npar * npar + npar


@dataclass(frozen=True)
class CompositeParams(Params):
    """Parameters of the composite law (``[adaptive_law_params]``).

    Attributes:
        gamma_p: Rate toward the least-squares target [1/s], in (0, 1000]: forward
            Euler at the control rate is stable for ``gamma_p h < 2``, which 1000 1/s
            keeps at 1 kHz with a margin.
        prior: Weight of ``theta_hat(0)`` in the fit [s] (seconds of data it is worth).
    """

    table = "adaptive_law_params"

    gamma_p: float = param(5.0, unit="1/s", low=0.0, high=1000.0, above=True,
                           rule="must be a positive number <= 1000 [1/s]")  # fmt: skip
    prior: float = param(1e-6, unit="s", low=0.0, above=True,
                         rule="must be a positive number [s]")  # fmt: skip


class CompositeGains(NamedTuple):
    """The numbers of :class:`CompositeParams`, as :func:`composite_step` reads them."""

    #: Rate toward the target [1/s].
    gamma_p: float
    #: Weight of the prior [s].
    prior: float


class CompositeState(NamedTuple):
    """The running sums of the fit (:func:`least_squares_target_into`)."""

    #: ``x(0)``, ``R(0)``, ``Gamma``, ``g``, end to end.
    memo: np.ndarray


class CompositeWork(NamedTuple):
    """Scratch of one tick."""

    #: The normal equations' factor (np x np).
    Lp: Scratch
    #: The target (np) [m].
    pg: Scratch


@njit(cache=True, inline="always")
def composite_step(
    law: LawTick, gains: CompositeGains, state: CompositeState, work: CompositeWork
) -> bool:
    """One step of the law, in place on ``law.theta``; False if the fit is singular."""
    if not least_squares_target_into(
        law.x, law.R, law.theta0, law.slots, law.started, state.memo, gains.prior, law.h,
        law.sizes, work.Lp, work.pg,
    ):  # fmt: skip
        return False
    theta, ytz, pg = law.theta, law.ytz, work.pg
    h, gamma_k, gamma_p = law.h, law.gamma_k, gains.gamma_p
    for i in range(law.sizes.npar):
        theta[i] = theta[i] + h * (gamma_k * ytz[i] + gamma_p * (pg[i] - theta[i]))
    return True


class CompositeLaw(CompiledLaw):
    """The tracking term plus a pull toward the least-squares fit of the kinematics.

    ``theta_dot = gamma_k Y_k' z_1 + gamma_p (theta_ls - theta_hat)`` where
    ``theta_ls`` minimises ``prior ||theta - theta_hat(0)||^2 + int ||eps(theta)||^2 dt``
    and ``eps`` is the error of the end-effector displacement since the first
    tick predicted from ``theta`` (:func:`least_squares_target_into`). The
    prediction error is zero at the true parameters whatever the tracking
    error, so the start transient cannot push the estimate away (the tracking
    term ``Y_k' z_1`` can: keep ``gamma_k`` small); and the normal equations
    weigh every excited direction alike, where a gradient on ``eps`` would crawl
    along the weakly excited ones. The prior is a leakage toward
    ``theta_hat(0)`` that fades as data accumulates. :meth:`update` alone has no
    positions to fit: it moves by the tracking term only; a run computes the
    target in the ADSC's tick.

    Args:
        gamma_k: Rate of the tracking term [1/s per (m/s)] (``[adsc] gamma_k``).
        mu_k: Unused (the prior is the leakage); kept for the common signature.
        theta0: As :class:`AdaptiveLaw`.
        gamma_p: Rate toward the least-squares target [1/s], in (0, 1000].
        prior: Weight of ``theta_hat(0)`` [s] (seconds of data it is worth), positive.

    Raises:
        InvalidParameterError: If ``gamma_p`` or ``prior`` is out of range.
    """

    Params = CompositeParams

    def __init__(
        self,
        gamma_k: float,
        mu_k: float,
        theta0: np.ndarray,
        gamma_p: float = 5.0,
        prior: float = 1e-6,
    ) -> None:
        """Check ``gamma_p`` and ``prior`` as :class:`CompositeParams`, as a scenario's are."""
        super().__init__(gamma_k, mu_k, theta0)
        params = CompositeParams(gamma_p, prior)
        self.gamma_p, self.prior = float(params.gamma_p), float(params.prior)

    @classmethod
    def check_scenario(cls, scenario: Scenario, where: str) -> None:
        """Refuse a moving start: the fit assumes a fixed centre of mass (docs/math.md 6 (d)).

        Raises:
            ScenarioError: If ``[initial]`` sets a momentum or a base velocity.
        """
        init = scenario.initial
        if any(float(x) != 0.0 for x in (*init.momentum, *init.base_velocity)):
            raise ScenarioError(
                where,
                "the composite law assumes zero momentum, but [initial] sets a momentum or base "
                "velocity; use sigma, e-modification or projection, or start at rest",
            )

    def moves(self) -> bool:
        """Whether either rate is positive."""
        return self.gamma_k > 0 or self.gamma_p > 0

    def form(self, sizes: LawSizes) -> LawForm:
        """:func:`composite_step`, its running sums and scratch."""
        npar = sizes.npar
        return LawForm(
            composite_step,
            gains=CompositeGains(self.gamma_p, self.prior),
            state=CompositeState(np.zeros(composite_memo_size(npar, sizes.m, sizes.nbod))),
            work=CompositeWork((npar * npar,), (npar,)),
        )

    def update(self, theta: np.ndarray, ytz: np.ndarray, z1: np.ndarray, h: float) -> np.ndarray:
        """The tracking term alone: without a tick's positions there is nothing to fit."""
        out = np.array(theta, dtype=float)
        law = LawTick(out, self.theta0, np.ascontiguousarray(ytz, dtype=float),
                      np.ascontiguousarray(z1, dtype=float), np.zeros(0), np.zeros(0),
                      np.zeros(0, dtype=np.int64), False, float(h), self.gamma_k, 0.0,
                      LawSizes(out.size, len(z1), 1, 1))  # fmt: skip
        sigma_step(law, Nothing(), Nothing(), Nothing())
        return out

    def describe(self) -> dict[str, Any]:
        """See :meth:`AdaptiveLaw.describe`; adds the rate and the prior's weight."""
        return {**super().describe(), "gamma_p": self.gamma_p, "prior": self.prior}
