"""e-modification: a leakage toward the prior that fades as the tracking error does.

``theta_dot = gamma_k (Y_k' z_1 - mu_k ||z_1|| (theta_hat - theta_hat(0)))``.
"""

from __future__ import annotations

import math

from ..._jit import njit
from .base import CompiledLaw, LawForm, LawSizes, LawTick, NoParams, Nothing

__all__ = ["EModification", "e_modification_step"]


@njit(cache=True, inline="always")
def e_modification_step(law: LawTick, gains: Nothing, state: Nothing, work: Nothing) -> bool:
    """One Euler step, in place on ``law.theta``; always True (nothing here can fail)."""
    theta, theta0, ytz, z1 = law.theta, law.theta0, law.ytz, law.z1
    h, gamma_k = law.h, law.gamma_k
    s = 0.0
    for r in range(law.sizes.m):
        s += z1[r] * z1[r]
    leak = law.mu_k * math.sqrt(s)
    for i in range(law.sizes.npar):
        theta[i] = theta[i] + h * gamma_k * (ytz[i] - leak * (theta[i] - theta0[i]))
    return True


class EModification(CompiledLaw):
    """Leakage toward the prior, scaled by ``||z_1||`` (vanishes as the error does)."""

    Params = NoParams

    def form(self, sizes: LawSizes) -> LawForm:
        """:func:`e_modification_step`, which has no data of its own."""
        return LawForm(e_modification_step)
