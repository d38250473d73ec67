"""The Pinocchio plant with viscous friction in the arm joints (``[friction] damping``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dffsm.params import Params, param
from dffsm.simulation.engines.pinocchio import Plant


@dataclass(frozen=True)
class FrictionParams(Params):
    """The friction (``[friction]``).

    Attributes:
        damping: Viscous friction of every arm joint [N m s/rad].
    """

    table = "friction"

    damping: float = param(0.01, unit="N m s/rad", low=0.0)


class FrictionPlant(Plant):
    """``tau_joint = tau + d(t) - damping dq``, the friction held over a control period."""

    params_table = "friction"
    Params = FrictionParams

    def __init__(self, robot: Any, disturbance: Any = None, *, damping: float = 0.01,
                 **settings: Any) -> None:  # fmt: skip
        self.damping = FrictionParams(damping).damping
        super().__init__(robot, disturbance, **settings)

    def step(self, tau: np.ndarray, h: float) -> np.ndarray:
        return super().step(np.asarray(tau) - self.damping * self.v[self.nb :], h)
