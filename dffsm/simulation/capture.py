"""A capture run's own part of the loop: the target measurement, the grasp, its log and events.

The object loop calls a :class:`CaptureEpisode` at three points of each tick:
:meth:`~CaptureEpisode.tick` before the robot is measured (it checks the grasp
on the true state, closes it when every tool is within tolerance, and hands the
reference the target measurement, delayed and noisy as ``[capture]`` says),
:meth:`~CaptureEpisode.logged` after the plant step on a logged tick, and
:meth:`~CaptureEpisode.done` (the run ends ``capture.hold`` after the closure).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..detumble.metrics import detumble_metrics
from ..exceptions import InvalidParameterError
from ..numerics.so3 import rotation_matrices
from ..scenario.target import CaptureConfig
from ..target.motion import TargetState
from ..target.reference import ApproachReference
from .engines.capture import CapturePlant

__all__ = ["CAPTURE_LOG", "CaptureEpisode"]

#: The arrays a capture run adds to its result (:data:`dffsm.results.CAPTURE_SCHEMA`).
CAPTURE_LOG = ("target_q", "target_v", "grasp_force", "tool_distance", "tool_speed",
               "system_momentum")  # fmt: skip


class CaptureEpisode:
    """The target's side of a capture run: measurement, grasp, log and events.

    Args:
        plant: The plant with the target.
        reference: The approach reference (it gets each measurement).
        capture: The grasp and measurement settings.
        pose: A pose task: the grasp also needs the angular tolerances.
        rows: Logged rows of the run.
        h: Control period [s].
        seed: The run's seed (the target measurement noise draws from its own stream).
        switch: The run's :class:`~dffsm.detumble.base.HandOver`, told of the closure,
            or None (the approach's controller goes on).
    """

    def __init__(
        self, plant: CapturePlant, reference: ApproachReference, capture: CaptureConfig,
        pose: bool, rows: int, h: float, seed: int, switch: Any = None,
    ) -> None:  # fmt: skip
        """Allocate the log; the measurement history holds the delay's ticks."""
        self.plant, self.reference, self.capture, self.pose, self.h = (
            plant, reference, capture, pose, h)  # fmt: skip
        self.switch = switch
        touching = plant.touching()
        if touching:
            raise InvalidParameterError(
                "capture.pad_radius", capture.pad_radius,
                f"the pads of {', '.join(touching)} touch the target at the start: start the "
                "tools farther from it, or give smaller pads",
            )  # fmt: skip
        # the compiled readings load (numba's disk cache) here, not inside the first ticks
        plant.tool_errors(pose)
        reference.evaluate(0.0)
        self.delay_ticks = int(round(capture.delay / h))
        self.history: deque[TargetState] = deque(maxlen=self.delay_ticks + 1)
        self.rng = np.random.default_rng([seed, 25])  # 25: the target's stream, not the plant's
        ee = len(plant.robot.end_effectors)
        self.log: dict[str, np.ndarray] = {
            "target_q": np.zeros((rows, 7)),
            "target_v": np.zeros((rows, 6)),
            "grasp_force": np.zeros((rows, ee, 3)),
            "tool_distance": np.zeros((rows, ee)),
            "tool_speed": np.zeros((rows, ee)),
            "system_momentum": np.zeros((rows, plant.nb)),
        }
        self.closed_at: float | None = None
        self.closure: dict[str, Any] = {}
        self.end_tick: int | None = None
        self.nearest: dict[str, Any] = {}
        self._now: tuple[TargetState, np.ndarray, np.ndarray] | None = None
        c = capture
        self._tolerances = (c.position_tolerance, c.velocity_tolerance) + (
            (c.orientation_tolerance, c.angular_velocity_tolerance) if pose else ())  # fmt: skip
        self._tolerance_column = np.array(self._tolerances).reshape(-1, 1)

    def _within(self, errors: np.ndarray) -> tuple[bool, float]:
        """Whether every tool is within every tolerance, and the worst ratio to its tolerance."""
        worst = float((errors / self._tolerance_column).max())
        return worst <= 1.0, worst

    def tick(self, k: int, t: float) -> bool:
        """Check (and maybe close) the grasp, then hand the reference its measurement.

        Args:
            k: Tick.
            t: Its time [s].

        Returns:
            True if the grasp closed at this tick (the robot's state changed).
        """
        plant = self.plant
        closed_now = False
        errors = plant.tool_errors(self.pose)
        if not plant.closed and k > 0:  # from the first tick on: tick 0 is the start
            ok, worst = self._within(errors)
            if not self.nearest or worst < self.nearest["worst"]:
                self.nearest = {"worst": worst, "t": t, "errors": errors}
            if ok:
                report = plant.close_grasp()
                self.closed_at = t
                self.closure = {**self._errors_record(errors), **report}
                if self.capture.hold > 0:
                    self.end_tick = k + max(1, int(round(self.capture.hold / self.h)))
                closed_now = True
                held = plant.grasp_points()
                self.reference.grasped(*held)
                errors = plant.tool_errors(self.pose)
                # a measurement from before the impulse would carry the free target on
                self.history.clear()
        state = plant.target_state()
        self._now = (state, errors, plant.system_momentum())
        self.history.append(state)
        measured = self._noisy(self.history[0], t)
        self.reference.observe(measured)
        if closed_now and self.switch is not None:
            self.switch.hand_over(t, *held, measured)
        return closed_now

    def _errors_record(self, errors: np.ndarray) -> dict[str, Any]:
        names = ("distance_m", "relative_speed_mps", "angle_rad", "relative_rate_radps")
        count = 4 if self.pose else 2
        return {name: [float(x) for x in e] for name, e in zip(names[:count], errors, strict=False)}

    def _noisy(self, state: TargetState, t: float) -> TargetState:
        """The measurement of a state: its own time, plus the configured noise."""
        c, rng = self.capture, self.rng
        if not (c.noise_position or c.noise_angle or c.noise_velocity or c.noise_angular_velocity):
            return state
        planar = self.plant.robot.root == "planar"
        mask = np.array([1.0, 1.0, 0.0]) if planar else np.ones(3)
        spin = np.array([0.0, 0.0, 1.0]) if planar else np.ones(3)
        turn = c.noise_angle * rng.standard_normal(3) * spin
        R = rotation_matrices(np.ascontiguousarray(turn).reshape(1, 3))[0].reshape(3, 3) @ state.R
        return TargetState(
            state.t,
            state.p + c.noise_position * rng.standard_normal(3) * mask,
            R,
            state.v + c.noise_velocity * rng.standard_normal(3) * mask,
            state.w + c.noise_angular_velocity * rng.standard_normal(3) * spin,
        )

    def logged(self, row: int) -> None:
        """Write the tick's target state, forces and distances into log row ``row``."""
        assert self._now is not None
        state, errors, momentum = self._now
        packed = state.packed()
        self.log["target_q"][row] = packed[:7]
        self.log["target_v"][row] = packed[7:]
        self.log["grasp_force"][row] = self.plant.forces
        self.log["tool_distance"][row] = errors[0]
        self.log["tool_speed"][row] = errors[1]
        self.log["system_momentum"][row] = momentum

    def done(self, k: int) -> bool:
        """Whether the run ends after tick ``k`` (the grasp has been held ``capture.hold``)."""
        return self.end_tick is not None and k + 1 >= self.end_tick

    def arrays(self, log: dict[str, np.ndarray], rows: int) -> dict[str, np.ndarray]:
        """The result's capture arrays from the run's log and this episode's.

        ``momentum`` becomes the whole system's and the loop's own (the robot's)
        becomes ``robot_momentum``: the whole system's is the one that stays.

        Args:
            log: The loop's arrays, cut to the rows run.
            rows: The rows run.

        Returns:
            The arrays to add to (or replace in) the result.
        """
        out = {key: val[:rows] for key, val in self.log.items() if key != "system_momentum"}
        out["robot_momentum"] = log["momentum"]
        out["momentum"] = self.log["system_momentum"][:rows]
        return out

    def events(
        self, rows: int, times: np.ndarray, arrays: Mapping[str, Any] | None = None
    ) -> dict[str, Any]:
        """What ``summary.json`` says of the capture: closure and forces, or why it did not close.

        Args:
            rows: The logged rows of the run.
            times: Their times [s].
            arrays: The result's arrays (``q``, ``v``, ``tau``, ``momentum``), for the
                post-capture figures (:func:`~dffsm.detumble.metrics.detumble_metrics`).

        Returns:
            A JSON-ready dict.
        """
        force = np.linalg.norm(self.log["grasp_force"][:rows], axis=2)
        c = self.capture
        # a result cut short (a failed self-check) keeps only what happened in its rows
        closed_at = self.closed_at
        if closed_at is not None and (not len(times) or closed_at > times[-1]):
            closed_at = None
        out: dict[str, Any] = {"closed": closed_at is not None}
        before = times < (closed_at if closed_at is not None else math.inf)
        out["peak_contact_force_N"] = float(force[before].max()) if before.any() else 0.0
        if closed_at is not None:
            out["time_s"] = closed_at
            out.update(self.closure)
            after = ~before
            out["peak_grasp_force_N"] = float(force[after].max()) if after.any() else 0.0
            held = self.log["tool_distance"][:rows][after]
            out["max_distance_held_m"] = float(held.max()) if held.size else 0.0
            if self.switch is not None and self.switch.post is not None:
                out["post_capture"] = {"controller": self.switch.post_name,
                                       **self.switch.post.events()}  # fmt: skip
            if arrays is not None:
                planar = self.plant.robot.root == "planar"
                logged = {"t": times[:rows], "q": arrays["q"][:rows], "v": arrays["v"][:rows],
                          "tau": arrays["tau"][:rows],
                          "momentum": arrays["momentum"][:rows],
                          "target_v": self.log["target_v"][:rows],
                          "grasp_force": self.log["grasp_force"][:rows]}  # fmt: skip
                out["detumble"] = detumble_metrics(logged, closed_at, planar)
            return out
        near = self.nearest
        if near:
            errors = near["errors"]
            out["nearest_t_s"] = near["t"]
            out.update({f"nearest_{k}": v for k, v in self._errors_record(errors).items()})
            out["reason"] = (
                f"the grasp never closed: nearest at t = {near['t']:.3f} s, "
                f"tool distances {_listed(errors[0], 'm')} (tolerance "
                f"{c.position_tolerance:g} m), relative speeds {_listed(errors[1], 'm/s')} "
                f"(tolerance {c.velocity_tolerance:g} m/s)"
                + (f", angles {_listed(errors[2], 'rad')} (tolerance "
                   f"{c.orientation_tolerance:g} rad)" if self.pose else "")  # fmt: skip
            )
        return out


def _listed(values: np.ndarray, unit: str) -> str:
    return "[" + ", ".join(f"{v:.4g}" for v in values) + f"] {unit}"
