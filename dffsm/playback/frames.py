"""Which ticks of a run become animation frames, at a display rate and a playback speed."""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InvalidParameterError
from ..results import ResultError

__all__ = ["EXPORT_FPS", "LIVE_FPS", "frame_indices"]

#: Default display rates [frames/s]: the HTML export (file size) and the live viewer.
EXPORT_FPS = 30.0
LIVE_FPS = 60.0


def _check_rates(fps: float, speed: float) -> None:
    if not (math.isfinite(fps) and 0.0 < fps <= 240.0):
        raise InvalidParameterError("fps", fps, "the display rate must be in (0, 240] frames/s")
    if not (math.isfinite(speed) and 0.0 < speed <= 1e4):
        raise InvalidParameterError("speed", speed, "the speed factor must be in (0, 1e4]")


def frame_indices(t: np.ndarray, fps: float = EXPORT_FPS, speed: float = 1.0) -> np.ndarray:
    """Ticks shown as animation frames: one every ``speed / fps`` simulated seconds.

    The frame grid starts at the first tick; each grid time takes the nearest
    tick, repeats are dropped, and the last tick is always included.

    Args:
        t: Tick times (N) [s], increasing.
        fps: Display rate [frames/s].
        speed: Playback speed (1 = real time, 2 = twice as fast).

    Returns:
        Increasing tick indices.

    Raises:
        InvalidParameterError: If ``fps`` or ``speed`` is out of range.
        ResultError: If there are no ticks.
    """
    _check_rates(fps, speed)
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        raise ResultError("the result has no ticks to show", "<result>")
    step = speed / fps
    n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    targets = t[0] + step * np.arange(n)
    hi = np.clip(np.searchsorted(t, targets), 0, t.size - 1)
    lo = np.clip(hi - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[lo] - targets) <= np.abs(t[hi] - targets), lo, hi)
    return np.unique(np.append(idx, t.size - 1))
