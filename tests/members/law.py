"""An adaptive law in NumPy: a scaled gradient step (``[adaptive_law_params] scale``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dffsm.control.laws.base import AdaptiveLaw
from dffsm.params import Params, param


@dataclass(frozen=True)
class ScaledParams(Params):
    """Parameters of the scaled law (``[adaptive_law_params]``).

    Attributes:
        scale: Factor on the gradient step [-].
    """

    table = "adaptive_law_params"

    scale: float = param(0.5, unit="-", low=0.0)


class ScaledLaw(AdaptiveLaw):
    """``theta_dot = scale gamma_k Y_k' z_1``."""

    Params = ScaledParams

    def __init__(self, gamma_k: float, mu_k: float, theta0: np.ndarray, scale: float = 0.5):
        super().__init__(gamma_k, mu_k, theta0)
        self.scale = ScaledParams(scale).scale

    def update(self, theta, ytz, z1, h):  # type: ignore[no-untyped-def]
        return theta + self.scale * h * self.gamma_k * ytz
