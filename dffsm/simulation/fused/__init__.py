"""The fused loop: the closed loop as six Pinocchio calls and six compiled-kernel calls a tick.

The object loop of :func:`dffsm.simulation.simulate` (plant, controller and
observer objects talking through arrays) spends most of a tick in Python
glue. The fused loop runs the same compiled algorithms with the least glue
Pinocchio's public API allows:

``crba`` -> ``model_kernel`` -> ``computeCoriolisMatrix`` -> the control
kernel (composed for the run's controller and observer steps,
:mod:`~dffsm.simulation.fused.compose`) -> 3 x (``aba`` -> ``stage_kernel``)
-> ``aba`` -> ``finish_kernel`` (which also takes the next reading).

All state lives in one buffer (:mod:`~dffsm.simulation.fused.layout`); the
kernels are in :mod:`~dffsm.simulation.fused.kernels`, what runs fused and why
not in :mod:`~dffsm.simulation.fused.coverage`, the Python side in
:mod:`~dffsm.simulation.fused.loop`. The object loop stays the reference: the
tests run both on the same scenarios.
"""

from .coverage import unsupported
from .kernels import (
    BASE_NOT_PD,
    CONTROLLER_FAILED,
    OBSERVER_FAILED,
    OK,
    PAST_END,
    TAU_NOT_FINITE,
    V_BAD,
)
from .layout import shape_code, stage_code
from .loop import RAISED, FusedLoop, fused_loop

__all__ = [
    "BASE_NOT_PD",
    "CONTROLLER_FAILED",
    "OBSERVER_FAILED",
    "OK",
    "PAST_END",
    "RAISED",
    "TAU_NOT_FINITE",
    "V_BAD",
    "FusedLoop",
    "fused_loop",
    "shape_code",
    "stage_code",
    "unsupported",
]
