"""Orientations through waypoints: slerp with minimum-jerk timing, at rest at each waypoint."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameterError
from ..params import MAX_RATE, MAX_TIME, MIN_DURATION, param
from .base import Orientation, rotation

__all__ = ["WaypointOrientation"]


@dataclass(frozen=True)
class WaypointOrientation(Orientation):
    """Through waypoints ``R_0, R_1, ...`` reached at ``times``, at rest at each.

    Between waypoints ``i`` and ``i + 1`` the orientation turns about one
    axis, ``R_i exp(s phi_i^)`` with ``phi_i = log(R_i' R_(i+1))`` (the
    shortest turn, slerp), and ``s`` follows the minimum-jerk timing of the
    position paths (``10 s^3 - 15 s^4 + 6 s^5`` of the interval's fraction).
    Before the first time the first waypoint is held, after the last the last.
    A planar yaw goes the way the numbers say (0 to 7 rad is more than a full turn).

    Give the waypoints in one of the three forms.

    Attributes:
        times: When each waypoint is reached [s], increasing.
        rpy: Waypoints as roll, pitch, yaw triples [rad].
        quaternions: Waypoints as unit quaternions ``(w, x, y, z)`` [-].
        yaw: Waypoints as yaws [rad], planar.
    """

    times: tuple[float, ...] = param(unit="s", low=0.0, high=MAX_TIME)
    rpy: tuple[tuple[float, ...], ...] | None = param(None, unit="rad", bound=MAX_RATE)
    quaternions: tuple[tuple[float, ...], ...] | None = param(None, unit="-", bound=2.0)
    yaw: tuple[float, ...] | None = param(None, unit="rad", bound=MAX_RATE)

    def __post_init__(self) -> None:
        """Check the waypoints (one form, well formed) against the times (increasing)."""
        super().__post_init__()
        forms = [(k, v) for k, v in (("rpy", self.rpy), ("quaternions", self.quaternions),
                                      ("yaw", self.yaw)) if v is not None]  # fmt: skip
        if len(forms) != 1:
            raise InvalidParameterError(
                "rpy", tuple(k for k, _ in forms) or None,
                "give the waypoints in exactly one of rpy, quaternions, yaw (planar)",
            )  # fmt: skip
        name, values = forms[0][0], tuple(forms[0][1])
        if len(values) < 2 or len(values) != len(self.times):
            raise InvalidParameterError(
                "times", self.times,
                f"give one time per waypoint ({len(values)} {name} waypoints, "
                f"{len(self.times)} times; at least 2)",
            )  # fmt: skip
        gaps = np.diff(np.asarray(self.times, dtype=float))
        if not np.all(gaps >= MIN_DURATION):
            raise InvalidParameterError(
                "times", self.times, f"must increase by at least {MIN_DURATION:g} s a waypoint"
            )
        if name == "yaw":
            object.__setattr__(self, "_way", (np.asarray(values, dtype=float), None))
            return
        mats = []
        for i, v in enumerate(values):
            way = tuple(v) if isinstance(v, (tuple, list)) else (v,)
            names = (f"rpy[{i}]", f"quaternions[{i}]", "yaw")
            mats.append(rotation(names, way if name == "rpy" else None,
                                 way if name == "quaternions" else None, None))  # fmt: skip
        from ..numerics.so3 import rotation_vectors

        R = np.array(mats)
        rel = np.ascontiguousarray((R[:-1].transpose(0, 2, 1) @ R[1:]).reshape(-1, 9))
        phi = rotation_vectors(rel)
        # the world axis of each turn, R_i phi_i: the angular velocity's direction
        axis = np.einsum("kij,kj->ki", R[:-1], phi)
        object.__setattr__(self, "_way", (R, (phi, axis)))

    @property
    def rows(self) -> int:
        """3 (spatial) or 1 (a yaw)."""
        return 1 if self.yaw is not None else 3

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each time's interval, its minimum-jerk fraction, then the slerp and its rates."""
        from ..numerics.so3 import rotation_matrices, rotation_vectors

        way, turns = self._way  # type: ignore[attr-defined]
        times = np.asarray(self.times, dtype=float)
        t = np.asarray(t, dtype=float)
        i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
        span = times[i + 1] - times[i]
        s = np.clip((t - times[i]) / span, 0.0, 1.0)
        inside = (s > 0.0) & (s < 1.0)
        p = 10 * s**3 - 15 * s**4 + 6 * s**5
        dp = np.where(inside, (30 * s**2 - 60 * s**3 + 30 * s**4) / span, 0.0)
        ddp = np.where(inside, (60 * s - 180 * s**2 + 120 * s**3) / span**2, 0.0)
        if turns is None:
            step = way[i + 1] - way[i]
            return (way[i] + p * step)[:, None], (dp * step)[:, None], (ddp * step)[:, None]
        phi, axis = turns
        R = way[i] @ rotation_matrices(np.ascontiguousarray(p[:, None] * phi[i])).reshape(-1, 3, 3)
        o = rotation_vectors(np.ascontiguousarray(R.reshape(-1, 9)))
        return o, dp[:, None] * axis[i], ddp[:, None] * axis[i]
