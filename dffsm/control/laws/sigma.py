"""The paper's adaptive law: sigma-modification, a leakage toward zero.

``theta_dot = gamma_k (Y_k' z_1 - mu_k theta_hat)``, forward Euler at the control rate.
"""

from __future__ import annotations

from ..._jit import njit
from .base import CompiledLaw, LawForm, LawSizes, LawTick, NoParams, Nothing

__all__ = ["SigmaModification", "sigma_step"]


@njit(cache=True, inline="always")
def sigma_step(law: LawTick, gains: Nothing, state: Nothing, work: Nothing) -> bool:
    """One Euler step, in place on ``law.theta``; always True (nothing here can fail)."""
    theta, ytz = law.theta, law.ytz
    h, gamma_k, mu_k = law.h, law.gamma_k, law.mu_k
    for i in range(law.sizes.npar):
        theta[i] = theta[i] + h * gamma_k * (ytz[i] - mu_k * theta[i])
    return True


class SigmaModification(CompiledLaw):
    """The paper's law: leakage ``mu_k theta_hat`` toward zero."""

    Params = NoParams

    def form(self, sizes: LawSizes) -> LawForm:
        """:func:`sigma_step`, which has no data of its own."""
        return LawForm(sigma_step)
