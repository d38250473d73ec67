"""The post-capture controller's interface, and the switch to it at the grasp's closure.

A post-capture controller is made when the grasp closes, from what is known
then: the robot and the held target as one closed chain
(:class:`~dffsm.model.closed_chain.ClosedChain`, on the controller's own nominal
robot and its estimate of the target), the target's measured state, and the
detumbling ramp's length. :class:`HandOver` is the run's controller: the
approach's until the closure, the post-capture one's from then on.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np

from .. import registry
from ..control.controllers.base import Controller
from ..exceptions import ScenarioError
from ..measurement import Measurement
from ..model.closed_chain import ClosedChain, Payload
from ..target.motion import TargetState

__all__ = ["HandOver", "PostCaptureController", "hand_over_controller"]


class PostCaptureController(ABC):
    """Maps measurements of the robot holding the target to joint torques.

    Made as ``Class(chain, closed, period, detumble_time, **params)`` with the
    keys of its own scenario table (:attr:`params_table`), read into
    :attr:`Params` when the class declares that dataclass.

    Attributes:
        chain: The closed chain of the nominal robot and the estimated target.
        closed: The target's measured state just after the closure.
        h: The control period [s].
        detumble_time: The detumbling ramp's length [s] (0: hold the free motion).
    """

    #: Registry name (``"coordinated"``).
    name: str = ""
    #: The scenario table whose keys are the constructor's keyword parameters.
    params_table: ClassVar[str] = registry.POST_CAPTURE.plugin_table
    #: The dataclass those keys are read into (None: any keywords).
    Params: ClassVar[type | None] = None

    def __init__(
        self, chain: ClosedChain, closed: TargetState, period: float, detumble_time: float
    ) -> None:
        """Keep the chain, the closure state, the period and the ramp."""
        self.chain, self.closed, self.h, self.detumble_time = chain, closed, period, detumble_time

    @classmethod
    def payload_estimate(cls, params: Any, mass: float, inertia: np.ndarray) -> Payload:
        """The target as the controller models it (by default: as the scenario writes it).

        Args:
            params: The controller's parameters (its ``Params``), or None.
            mass: The target's mass [kg].
            inertia: Its inertia about the CoM, its axes [kg m^2].

        Returns:
            The payload.
        """
        return Payload(mass, np.asarray(inertia, dtype=float))

    @abstractmethod
    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """Torques to apply over the next control period.

        Args:
            t: Time [s].
            measurement: Readings at ``t``.

        Returns:
            Joint torques (n) [N m].
        """

    def events(self) -> dict[str, Any]:
        """What ``summary.json`` should say of this controller's run (a base-rate stall, say)."""
        return {}


class HandOver(Controller):
    """The run's controller: the approach's until the grasp closes, a post-capture one after.

    Args:
        approach: The approach's controller.
        make: Builds the post-capture controller at the closure:
            ``make(points, rotations, closed) -> PostCaptureController``, with the tools'
            points and rotations in the target frame and the target's measured state.
        post_name: The post-capture controller's registry name (for the run's info).
    """

    tracks_orientation = True

    def __init__(self, approach: Controller, make: Any, post_name: str) -> None:
        """Wrap the approach's controller; nothing is handed over yet."""
        self.approach, self._make, self.post_name = approach, make, post_name
        self.robot, self.h = approach.robot, approach.h
        self.name = f"{approach.name} + {post_name}"  # what ran, in the summary and a sweep
        self.post: PostCaptureController | None = None
        self.closed_at: float | None = None

    def hand_over(self, t: float, points: np.ndarray, rotations: np.ndarray,
                  closed: TargetState) -> None:  # fmt: skip
        """The grasp has closed at ``t``: make the post-capture controller and switch to it."""
        self.post = self._make(points, rotations, closed)
        self.closed_at = t

    def reset(self, measurement: Measurement) -> None:
        """The approach's controller starts."""
        self.approach.reset(measurement)

    def step(self, t: float, measurement: Measurement) -> np.ndarray:
        """The approach's torque before the closure, the post-capture controller's after."""
        if self.post is None:
            return self.approach.step(t, measurement)
        return self.post.step(t, measurement)

    def applied(self, tau: np.ndarray) -> None:
        """The approach's controller is told, while it runs."""
        if self.post is None:
            self.approach.applied(tau)

    @property
    def delta_hat(self) -> np.ndarray | None:
        """The approach's observer's estimate (frozen at the closure)."""
        return self.approach.delta_hat

    @property
    def theta_hat(self) -> np.ndarray | None:
        """The approach's kinematic estimate (frozen at the closure)."""
        return self.approach.theta_hat


def hand_over_controller(
    scenario: Any, robot: Any, approach: Controller, period: float
) -> Controller:
    """The run's controller: ``approach`` alone, or a :class:`HandOver` to ``capture.post_capture``.

    Args:
        scenario: The scenario.
        robot: The nominal robot (the post-capture controller's chain is built on it).
        approach: The approach's controller.
        period: Control period [s].

    Returns:
        The controller to run.
    """
    capture, target = scenario.capture, scenario.target
    if target is None or capture is None or capture.post_capture == "approach":
        return approach
    tools = tuple(robot.end_effectors)
    if len(tools) != 2:
        raise ScenarioError(
            "capture.post_capture",
            f"{capture.post_capture!r} holds the target with two arms, and {robot.source} has "
            f"{len(tools)} end effectors ({', '.join(tools)}): every tool is welded at the "
            'grasp; use post_capture = "approach", or two end effectors',
        )
    from ..control.factory import member_params

    family = registry.POST_CAPTURE.key
    cls, options = registry.resolve(family, capture.post_capture, scenario.folder)
    params = {**member_params(family, capture.post_capture, cls, scenario), **options}
    payload = cls.payload_estimate(scenario.tables.get(cls.params_table), target.mass,
                                   target.inertia_matrix)  # fmt: skip
    ramp = capture.detumble_time

    def make(points: np.ndarray, rotations: np.ndarray, closed: TargetState) -> Any:
        grasps = [(points[i], rotations[i]) for i in range(2)]
        return cls(robot.with_payload(payload, grasps), closed, period, ramp, **params)

    return HandOver(approach, make, capture.post_capture)
