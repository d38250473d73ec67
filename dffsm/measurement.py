"""What the controller sees of the plant at a control tick."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Measurement"]


@dataclass
class Measurement:
    """Sensor readings at one control tick (noise included, if any).

    Attributes:
        t: Time [s].
        q: Configuration (nq): base pose (Pinocchio layout) then joint angles [m, rad].
        v: Velocity (nv): base twist in the base frame, then joint rates [m/s, rad/s].
        x: End-effector task positions (m) [m].
    """

    t: float
    q: np.ndarray
    v: np.ndarray
    x: np.ndarray
