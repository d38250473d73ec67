"""After the capture: what controls the robot once both arms hold the target.

The interface (:class:`~dffsm.detumble.base.PostCaptureController`), the switch
that hands a run over to one at the grasp's closure
(:class:`~dffsm.detumble.base.HandOver`), the built-in coordinated controller
(:mod:`dffsm.detumble.coordinated`) and the detumbling figures of merit
(:mod:`dffsm.detumble.metrics`). docs/detumble.md has the mathematics.
"""

from __future__ import annotations

from .base import HandOver, PostCaptureController

__all__ = ["HandOver", "PostCaptureController"]
