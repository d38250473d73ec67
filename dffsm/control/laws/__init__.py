"""Adaptive laws of the ADSC's kinematic estimate ``theta_hat``, one module each.

- :mod:`~dffsm.control.laws.base`: the interface (:class:`AdaptiveLaw`, :class:`CompiledLaw`);
- :mod:`~dffsm.control.laws.sigma`: the paper's, leakage toward zero;
- :mod:`~dffsm.control.laws.e_modification`: leakage toward the prior, scaled by the error;
- :mod:`~dffsm.control.laws.projection`: the gradient step clipped to a box;
- :mod:`~dffsm.control.laws.composite`: toward a least-squares fit of the kinematics.

The names are in :data:`dffsm.registry.ADAPTIVE_LAWS`.
"""

from .base import AdaptiveLaw, CompiledLaw, LawForm, LawSizes, LawTick, Nothing
from .composite import CompositeLaw
from .e_modification import EModification
from .projection import BoxProjection
from .sigma import SigmaModification

__all__ = [
    "AdaptiveLaw",
    "BoxProjection",
    "CompiledLaw",
    "CompositeLaw",
    "EModification",
    "LawForm",
    "LawSizes",
    "LawTick",
    "Nothing",
    "SigmaModification",
]
