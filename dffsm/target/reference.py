"""The approach: desired tool paths that follow the handles' predicted motion.

At time ``t`` the reference takes the last target measurement (its age is the
measurement delay), carries it with the free-motion predictor
(:func:`~dffsm.target.motion.predict`) and reads each handle's pose, twist and
their rates off it (:func:`~dffsm.target.motion.handle_motion`). The scenario's
own paths give the start; over ``capture.approach_time`` a minimum-jerk weight
``s(t)`` rises from 0 to 1 and blends them into the handles (docs/capture.md):

* the handles are read at the warped time ``sigma = s t`` (:func:`warped_time`),
  which starts at rest and is ``t`` from the approach's end on: a tool starts at
  rest and is brought up to the handle's speed and spin however fast they are;
* positions: ``x_d = (1 - s) x_p + s x_h(sigma)``, differentiated exactly;
* orientations: ``R_d = R_h(sigma) exp((1 - s) psi_0)`` with ``psi_0 = log(R_h(0)' R_p(0))``
  fixed in the handle's frame (the start offset, shrinking to none), so that
  ``omega_d = sigma' omega_h - s' R_h psi_0`` in closed form. The start path's later
  orientation is not used.

When the grasp closes (:meth:`ApproachReference.grasped`) the blend ends and the
reference follows the points the tools hold: on the target's predicted free
motion, or, with ``capture.detumble_time``, on the detumbling ramp from the first
measurement after the closure (:func:`~dffsm.target.motion.detumble_time`:
the free motion slowed to rest; docs/detumble.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..numerics.so3 import rotation_matrices, rotation_vectors
from ..paths import TaskReference
from ..scenario.target import TargetConfig
from .motion import (
    TargetState,
    blend_weight,
    detumble_into,
    handle_motion,
    reference_into,
    warped_time,
)

__all__ = ["ApproachReference", "blend_weight", "warped_time"]


@dataclass(frozen=True)
class ApproachReference(TaskReference):
    """The paths of a capture: the start paths blended into the handles' predicted motion.

    Attributes:
        target: The target (its inertia and handles).
        approach_time: The blend's length [s].
        position_rows: Position rows per end effector (2 planar, 3 spatial).
        start: The target's state at t = 0 (the plan before any measurement).
        detumble_time: Once held, bring the target to rest over this time [s]
            (0: follow its free motion).
    """

    target: TargetConfig | None = None
    approach_time: float = 1.0
    position_rows: int = 3
    start: TargetState | None = None
    detumble_time: float = 0.0

    def __post_init__(self) -> None:
        """Keep the handles' frames and the start offsets ``psi_0`` the blend shrinks."""
        assert self.target is not None and self.start is not None
        planar = self.position_rows == 2
        inertia = self.target.inertia_matrix
        rows = []
        plan = TaskReference(self.paths, self.orientations)
        x0 = plan.evaluate(0.0)[0] if self.orientations else None
        for i, h in enumerate(self.target.handles):
            point = np.zeros(3)
            point[: len(h.point)] = h.point
            R_h = h.rotation(planar)
            psi0: Any = None
            if x0 is not None:
                hm = handle_motion(self.start, inertia, point, R_h, planar)
                width = self.position_rows + (1 if planar else 3)
                o = x0[i * width + self.position_rows : (i + 1) * width]
                if planar:
                    yaw_h = math.atan2(hm.R[1, 0], hm.R[0, 0])
                    psi0 = math.remainder(float(o[0]) - yaw_h, 2 * math.pi)
                else:
                    R_p = rotation_matrices(o.reshape(1, 3).copy())[0].reshape(3, 3)
                    rel = np.ascontiguousarray(hm.R.T @ R_p).reshape(1, 9)
                    psi0 = rotation_vectors(rel)[0]
            rows.append((point, R_h, psi0))
        offsets = np.zeros((len(rows), 3))
        for i, (_, _, psi0) in enumerate(rows):
            if psi0 is not None:
                offsets[i] = (0.0, 0.0, psi0) if planar else psi0
        object.__setattr__(self, "_kernel_args", (
            np.ascontiguousarray(inertia), np.linalg.inv(inertia),
            np.array([r[0] for r in rows]), np.array([r[1] for r in rows]), offsets))  # fmt: skip
        object.__setattr__(self, "_plan", plan)
        object.__setattr__(self, "_measured", self.start)

    def grasped(self, points: np.ndarray, rotations: np.ndarray) -> None:
        """The grasp has closed: from now on follow the points held, not the handles.

        The blend ends (``s = 1``), and each end effector's desired pose becomes
        the one its tool had on the target at closure, carried by the target's
        predicted motion: the controller holds the grasp instead of pulling the
        tool on towards its handle through the weld.

        Args:
            points: Each tool point in the target frame at closure (E, 3) [m].
            rotations: Each tool's rotation in the target frame (E, 3, 3).
        """
        inertia, inverse, _, _, offsets = self.__dict__["_kernel_args"]
        args = (inertia, inverse, np.ascontiguousarray(points, dtype=float),
                np.ascontiguousarray(rotations, dtype=float), np.zeros_like(offsets))  # fmt: skip
        object.__setattr__(self, "_kernel_args", args)
        object.__setattr__(self, "_held", True)
        object.__setattr__(self, "_closed", None)  # the ramp starts from the next measurement
        object.__setattr__(self, "_cache", None)

    def observe(self, state: TargetState) -> None:
        """Take a new target measurement (the state it gives, and the time it is of)."""
        if self.detumble_time > 0 and self.__dict__.get("_held") and self._closed_state is None:
            object.__setattr__(self, "_closed", state)
        object.__setattr__(self, "_measured", state)
        object.__setattr__(self, "_cache", None)

    @property
    def _closed_state(self) -> TargetState | None:
        out: TargetState | None = self.__dict__.get("_closed")
        return out

    @property
    def closed_state(self) -> TargetState | None:
        """The measurement the detumbling ramp starts from (None before the closure, or without)."""
        return self._closed_state

    @property
    def measured(self) -> TargetState:
        """The last measurement taken (the start state before any)."""
        out: TargetState = self.__dict__["_measured"]
        return out

    def tabulate(self, times: np.ndarray) -> None:
        """Tabulate the start paths (the handles' part reacts to measurements: it cannot be)."""
        plan: TaskReference = self.__dict__["_plan"]
        plan.tabulate(times)

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Stacked ``(x_d, x_d_dot, x_d_ddot)`` at ``t`` from the last measurement.

        Args:
            t: Time [s].

        Returns:
            Three arrays of length m (shared with the next call at the same ``t``).
        """
        cached = self.__dict__.get("_cache")
        if cached is not None and cached[0] == t:
            return cached[1]
        out = self._blend(t, self.measured)
        object.__setattr__(self, "_cache", (t, out))
        return out

    def evaluate_many(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference at many times from the last measurement (the plan, before a run)."""
        rows = [self._blend(float(t), self.measured) for t in np.asarray(times, dtype=float)]
        x, xd, xdd = (np.array([r[i] for r in rows]) for i in range(3))
        return x, xd, xdd

    def _blend(self, t: float, measured: TargetState) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        plan: TaskReference = self.__dict__["_plan"]
        x, xd, xdd = (np.array(a, dtype=float) for a in plan.evaluate(t))
        inertia, inverse, points, turns, psi0 = self.__dict__["_kernel_args"]
        closed = self._closed_state
        if closed is not None:
            detumble_into(closed.packed(), t - closed.t, self.detumble_time, inertia, inverse,
                          points, turns, self.position_rows,
                          len(x) // len(points) - self.position_rows, self.position_rows == 2,
                          x, xd, xdd)  # fmt: skip
            return x, xd, xdd
        reference_into(measured.packed(), measured.t, t, self.approach_time,
                       self.__dict__.get("_held", False), inertia, inverse, points, turns, psi0,
                       self.position_rows, len(x) // len(points) - self.position_rows,
                       self.position_rows == 2, x, xd, xdd)  # fmt: skip
        return x, xd, xdd
