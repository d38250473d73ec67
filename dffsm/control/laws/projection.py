"""Projection: the plain gradient step, clipped to a box around the prior (no leakage).

``theta_dot = gamma_k Y_k' z_1``, each Euler step then clipped to
``|theta_hat - theta_hat(0)| <= bound``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..._jit import njit
from ...params import Params, param
from .base import CompiledLaw, LawForm, LawSizes, LawTick, Nothing

__all__ = ["BoxProjection", "ProjectionGains", "ProjectionParams", "projection_step"]


@dataclass(frozen=True)
class ProjectionParams(Params):
    """Parameters of the projection law (``[adaptive_law_params]``).

    Attributes:
        bound: Half-width of the box around ``theta_hat(0)`` [m].
    """

    table = "adaptive_law_params"

    bound: float = param(0.05, unit="m", low=0.0, above=True,
                         rule="the box half-width must be a positive number [m]")  # fmt: skip


class ProjectionGains(NamedTuple):
    """``bound`` of :class:`ProjectionParams`, as :func:`projection_step` reads it."""

    #: Half-width of the box [m].
    bound: float


@njit(cache=True, inline="always")
def projection_step(law: LawTick, gains: ProjectionGains, state: Nothing, work: Nothing) -> bool:
    """The Euler step of ``gamma_k Y_k' z_1``, clipped to ``theta0 +- bound``; always True."""
    theta, theta0, ytz = law.theta, law.theta0, law.ytz
    h, gamma_k, bound = law.h, law.gamma_k, gains.bound
    for i in range(law.sizes.npar):
        t = theta[i] + h * gamma_k * ytz[i]
        theta[i] = min(max(t, theta0[i] - bound), theta0[i] + bound)
    return True


class BoxProjection(CompiledLaw):
    """The gradient step, projected onto a box around the prior (no leakage).

    Args:
        gamma_k: Adaptation rate [1/s per (m/s)].
        mu_k: Unused (there is no leakage); kept for the common signature.
        theta0: The prior ``theta_hat(0)`` [m].
        bound: Half-width of the box around ``theta0`` [m], positive.

    Raises:
        InvalidParameterError: If ``bound`` is not positive and finite.
    """

    Params = ProjectionParams

    def __init__(
        self, gamma_k: float, mu_k: float, theta0: np.ndarray, bound: float = 0.05
    ) -> None:
        """Check ``bound`` as :class:`ProjectionParams`, as a scenario's is."""
        super().__init__(gamma_k, mu_k, theta0)
        self.bound = float(ProjectionParams(bound).bound)

    def form(self, sizes: LawSizes) -> LawForm:
        """:func:`projection_step` with the box."""
        return LawForm(projection_step, gains=ProjectionGains(self.bound))

    def describe(self) -> dict[str, Any]:
        """See :meth:`AdaptiveLaw.describe`; adds the box."""
        return {**super().describe(), "bound": self.bound}
