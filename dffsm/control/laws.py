"""Adaptive laws of the ADSC's kinematic estimate ``theta_hat`` (docs/math.md section 6).

Every law moves ``theta_hat`` by the regressor term ``Y_k' z_1`` and differs
in what keeps the estimate bounded when the task does not excite every
direction of ``theta_k``:

- ``sigma`` (the paper): ``theta_dot = gamma_k (Y_k' z_1 - mu_k theta)``,
  leakage toward zero;
- ``e-modification``: ``theta_dot = gamma_k (Y_k' z_1 - mu_k ||z_1|| (theta - theta_0))``,
  leakage toward the prior ``theta_0 = theta_hat(0)`` that fades as the error does;
- ``projection``: ``theta_dot = gamma_k Y_k' z_1``, each Euler step then
  clipped to the box ``|theta - theta_0| <= bound``;
- ``composite``: ``theta_dot = gamma_k Y_k' z_1 + gamma_p (theta_ls - theta)``, toward
  the regularised least-squares fit ``theta_ls`` of the end-effector
  displacements since the first tick, which are linear in ``theta_k``; the
  prior ``theta_0`` weighs in as ``prior`` seconds of data, a leakage toward it
  that fades as data comes in (docs/math.md section 6 (d)).

The four built-ins are one compiled function, :func:`adaptive_law_into`,
selected by a code; the fused loop and :class:`AdaptiveLaw.update` both call
it (the composite law's target comes from
:func:`least_squares_target_into`, which needs the tick's positions: it runs
inside the ADSC's tick). A law of one's own subclasses :class:`AdaptiveLaw` and implements
:meth:`~AdaptiveLaw.update` in NumPy; the ADSC then runs on the object loop.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from .._jit import njit
from ..exceptions import InvalidParameterError
from ..numerics.linalg import cholesky_into, cholesky_solve_into
from ..params import is_finite_number

__all__ = [
    "COMPOSITE",
    "E_MODIFICATION",
    "PROJECTION",
    "SIGMA",
    "AdaptiveLaw",
    "BoxProjection",
    "CompositeLaw",
    "EModification",
    "SigmaModification",
    "adaptive_law_into",
    "composite_memo_size",
    "least_squares_target_into",
]

#: Codes of the compiled built-in laws.
SIGMA, E_MODIFICATION, PROJECTION, COMPOSITE = 0, 1, 2, 3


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


@njit(cache=True, inline="always")
def adaptive_law_into(
    law: int,
    theta: np.ndarray,
    theta0: np.ndarray,
    ytz: np.ndarray,
    pg: np.ndarray,
    z1: np.ndarray,
    rates: tuple[float, float, float, float],
    h: float,
    sizes: tuple[int, int],
) -> None:
    """One forward-Euler step of a built-in law, in place.

    Args:
        law: :data:`SIGMA`, :data:`E_MODIFICATION`, :data:`PROJECTION` or :data:`COMPOSITE`.
        theta: The estimate ``theta_hat`` (np) [m], updated.
        theta0: The prior ``theta_hat(0)`` (np) [m].
        ytz: The regressor term ``Y_k' z_1`` (np) [m/s].
        pg: The least-squares target (np) [m] (``composite``;
            :func:`least_squares_target_into`).
        z1: The task error ``z_1`` (m) [m].
        rates: ``(gamma_k, mu_k, bound, gamma_p)``: adaptation rate [1/s per (m/s)],
            leakage gain [-] (``sigma``, ``e-modification``), half-width of the
            box around ``theta0`` [m] (``projection``) and the rate toward the
            target [1/s] (``composite``).
        h: Control period [s].
        sizes: ``(np, m)``: parameters and task rows.
    """
    npar, m = sizes
    gamma_k, mu_k, bound, gamma_p = rates
    if law == SIGMA:
        for i in range(npar):
            theta[i] = theta[i] + h * gamma_k * (ytz[i] - mu_k * theta[i])
    elif law == E_MODIFICATION:
        s = 0.0
        for r in range(m):
            s += z1[r] * z1[r]
        leak = mu_k * math.sqrt(s)
        for i in range(npar):
            theta[i] = theta[i] + h * gamma_k * (ytz[i] - leak * (theta[i] - theta0[i]))
    elif law == COMPOSITE:
        for i in range(npar):
            theta[i] = theta[i] + h * (gamma_k * ytz[i] + gamma_p * (pg[i] - theta[i]))
    else:
        for i in range(npar):
            t = theta[i] + h * gamma_k * ytz[i]
            theta[i] = min(max(t, theta0[i] - bound), theta0[i] + bound)


class AdaptiveLaw(ABC):
    """How ``theta_hat`` moves, given the regressor term ``Y_k' z_1`` of each tick.

    A law is made as ``Class(gamma_k, mu_k, theta0, **params)``: the ADSC's
    rate and leakage gains (``[adsc]``), the prior, and the scenario's
    ``[adaptive_law_params]`` as keywords. The compiled built-ins read the
    gains and the prior the ADSC holds, which are the same numbers.

    Args:
        gamma_k: Adaptation rate [1/s per (m/s)].
        mu_k: Leakage gain [-].
        theta0: The prior ``theta_hat(0)`` [m].
    """

    #: The compiled law's code for the fused loop; None for a law in NumPy only.
    code: ClassVar[int | None] = None

    def __init__(self, gamma_k: float, mu_k: float, theta0: np.ndarray) -> None:
        """Keep the gains and the prior."""
        self.gamma_k = float(gamma_k)
        self.mu_k = float(mu_k)
        self.theta0 = np.array(theta0, dtype=float)

    #: Half-width of the projection box [m] (read by the compiled laws; inf: no box).
    bound: float = math.inf
    #: Rate toward the least-squares target [1/s] (read by the compiled laws; 0: none).
    gamma_p: float = 0.0
    #: Weight of the prior in the least-squares target [s] (read by the compiled laws).
    prior: float = 0.0

    @abstractmethod
    def update(self, theta: np.ndarray, ytz: np.ndarray, z1: np.ndarray, h: float) -> np.ndarray:
        """``theta_hat`` after one control period.

        Args:
            theta: The estimate now (np) [m]; may be updated in place.
            ytz: ``Y_k' z_1`` (np) [m/s].
            z1: The task error (m) [m].
            h: Control period [s].

        Returns:
            The next estimate (np) [m].
        """

    @property
    def compiled_code(self) -> int | None:
        """The code of the compiled law the loops may run instead of :meth:`update`, or None.

        None for a law in NumPy, and for a subclass of a built-in that overrides
        ``update``: the compiled law would silently skip the override.
        """
        if self.code is None or type(self).update is not _Compiled.update:
            return None
        return self.code

    def describe(self) -> dict[str, Any]:
        """The law's settings for ``summary.json``.

        Returns:
            Plain data.
        """
        return {"law": type(self).__name__, "gamma_k": self.gamma_k, "mu_k": self.mu_k}


class _Compiled(AdaptiveLaw):
    """A built-in: :meth:`update` is :func:`adaptive_law_into` with the class's code."""

    _code: ClassVar[int]

    def update(self, theta: np.ndarray, ytz: np.ndarray, z1: np.ndarray, h: float) -> np.ndarray:
        """One step of the compiled law (see :meth:`AdaptiveLaw.update`)."""
        out = np.array(theta, dtype=float)
        # no positions here: the composite law's target is the estimate itself (no pull)
        adaptive_law_into(
            self._code, out, self.theta0, ytz, out.copy(), z1,
            (self.gamma_k, self.mu_k, self.bound, self.gamma_p), h, (out.size, z1.size),
        )  # fmt: skip
        return out


class SigmaModification(_Compiled):
    """The paper's law: leakage ``mu_k theta_hat`` toward zero."""

    code = _code = SIGMA


class EModification(_Compiled):
    """Leakage toward the prior, scaled by ``||z_1||`` (vanishes as the error does)."""

    code = _code = E_MODIFICATION


class BoxProjection(_Compiled):
    """The gradient step, projected onto a box around the prior (no leakage).

    Args:
        gamma_k: As :class:`AdaptiveLaw`.
        mu_k: Unused (there is no leakage); kept for the common signature.
        theta0: As :class:`AdaptiveLaw`.
        bound: Half-width of the box around ``theta0`` [m], positive.

    Raises:
        InvalidParameterError: If ``bound`` is not positive and finite.
    """

    code = _code = PROJECTION

    def __init__(
        self, gamma_k: float, mu_k: float, theta0: np.ndarray, bound: float = 0.05
    ) -> None:
        """Keep the box."""
        super().__init__(gamma_k, mu_k, theta0)
        if not (isinstance(bound, (int, float)) and math.isfinite(bound) and bound > 0):
            why = "the box half-width must be a positive number [m]"
            raise InvalidParameterError("adaptive_law_params.bound", bound, why)
        self.bound = float(bound)

    def describe(self) -> dict[str, Any]:
        """See :meth:`AdaptiveLaw.describe`; adds the box."""
        return {**super().describe(), "bound": self.bound}


class CompositeLaw(_Compiled):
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

    code = _code = COMPOSITE

    def __init__(
        self,
        gamma_k: float,
        mu_k: float,
        theta0: np.ndarray,
        gamma_p: float = 5.0,
        prior: float = 1e-6,
    ) -> None:
        """Keep the rate and the prior's weight."""
        super().__init__(gamma_k, mu_k, theta0)
        # forward Euler at the control rate is stable for gamma_p h < 2; 1000 1/s keeps
        # that at 1 kHz with a margin
        checks = (("gamma_p", gamma_p, 1000.0, "[1/s]"), ("prior", prior, math.inf, "[s]"))
        for key, value, top, unit in checks:
            if not (is_finite_number(value) and 0 < value <= top):
                bound = "" if top == math.inf else f" <= {top:g}"
                why = f"must be a positive number{bound} {unit}"
                raise InvalidParameterError(f"adaptive_law_params.{key}", value, why)
        self.gamma_p = float(gamma_p)
        self.prior = float(prior)

    def describe(self) -> dict[str, Any]:
        """See :meth:`AdaptiveLaw.describe`; adds the rate and the prior's weight."""
        return {**super().describe(), "gamma_p": self.gamma_p, "prior": self.prior}
