"""Adaptive laws of the ADSC's kinematic estimate ``theta_hat`` (docs/math.md section 6).

Every law moves ``theta_hat`` by the regressor term ``Y_k' z_1`` and differs
in what keeps the estimate bounded when the task does not excite every
direction of ``theta_k``:

- ``sigma`` (the paper): ``theta_dot = gamma_k (Y_k' z_1 - mu_k theta)``,
  leakage toward zero;
- ``e-modification``: ``theta_dot = gamma_k (Y_k' z_1 - mu_k ||z_1|| (theta - theta_0))``,
  leakage toward the prior ``theta_0 = theta_hat(0)`` that fades as the error does;
- ``projection``: ``theta_dot = gamma_k Y_k' z_1``, each Euler step then
  clipped to the box ``|theta - theta_0| <= bound``.

The three built-ins are one compiled function, :func:`adaptive_law_into`,
selected by a code; the fused loop and :class:`AdaptiveLaw.update` both call
it. A law of one's own subclasses :class:`AdaptiveLaw` and implements
:meth:`~AdaptiveLaw.update` in NumPy; the ADSC then runs on the object loop.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from numba import njit

from ..exceptions import InvalidParameterError

__all__ = [
    "E_MODIFICATION",
    "PROJECTION",
    "SIGMA",
    "AdaptiveLaw",
    "BoxProjection",
    "EModification",
    "SigmaModification",
    "adaptive_law_into",
]

#: Codes of the compiled built-in laws.
SIGMA, E_MODIFICATION, PROJECTION = 0, 1, 2


@njit(cache=True, inline="always")
def adaptive_law_into(
    law: int,
    theta: np.ndarray,
    theta0: np.ndarray,
    ytz: np.ndarray,
    z1: np.ndarray,
    gamma_k: float,
    mu_k: float,
    bound: float,
    h: float,
    sizes: tuple[int, int],
) -> None:
    """One forward-Euler step of a built-in law, in place.

    Args:
        law: :data:`SIGMA`, :data:`E_MODIFICATION` or :data:`PROJECTION`.
        theta: The estimate ``theta_hat`` (np) [m], updated.
        theta0: The prior ``theta_hat(0)`` (np) [m].
        ytz: The regressor term ``Y_k' z_1`` (np) [m/s].
        z1: The task error ``z_1`` (m) [m].
        gamma_k: Adaptation rate [1/s per (m/s)].
        mu_k: Leakage gain [-] (``sigma``, ``e-modification``).
        bound: Half-width of the box around ``theta0`` [m] (``projection``).
        h: Control period [s].
        sizes: ``(np, m)``: parameters and task rows.
    """
    npar, m = sizes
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
        adaptive_law_into(
            self._code, out, self.theta0, ytz, z1, self.gamma_k, self.mu_k, self.bound, h,
            (out.size, z1.size),
        )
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
