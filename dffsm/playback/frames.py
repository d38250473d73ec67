"""Which ticks of a run become animation frames, at a display rate and a playback speed."""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InvalidParameterError
from ..results import ResultError

__all__ = [
    "EXPORT_FPS",
    "LIVE_FPS",
    "MAX_FRAMES",
    "MAX_SPEED",
    "MIN_SPEED",
    "check_rates",
    "frame_indices",
]

#: Default display rates [frames/s]: the HTML export (file size) and the live viewer.
EXPORT_FPS = 30.0
LIVE_FPS = 60.0

#: The playback speeds allowed: a thousand times slower than real time shows every tick of
#: a 1 kHz run for a second; slower only stretches the same frames.
MIN_SPEED = 1e-3
MAX_SPEED = 1e4

#: The most frames a playback holds (55 minutes at 30 frames/s): each frame poses every
#: body, in the viewer's memory and in an exported file.
MAX_FRAMES = 100_000


def check_rates(fps: float, speed: float) -> None:
    """Refuse a display rate or a playback speed out of range (before a result is read).

    Raises:
        InvalidParameterError: Naming the value and its range.
    """
    if not (math.isfinite(fps) and 0.0 < fps <= 240.0):
        raise InvalidParameterError("fps", fps, "the display rate must be in (0, 240] frames/s")
    if not (math.isfinite(speed) and MIN_SPEED <= speed <= MAX_SPEED):
        raise InvalidParameterError(
            "speed", speed, f"the speed factor must be in [{MIN_SPEED:g}, {MAX_SPEED:g}]"
        )


def frame_indices(t: np.ndarray, fps: float = EXPORT_FPS, speed: float = 1.0) -> np.ndarray:
    """Ticks shown as animation frames: one every ``speed / fps`` simulated seconds.

    The frame grid starts at the first tick; each grid time takes the nearest
    tick, repeats are dropped, and the last tick is always included. A grid finer
    than the ticks shows every tick (each is the nearest of some grid time), so
    the grid is not made then: its size is bounded by the run, not by the speed.

    Args:
        t: Tick times (N) [s], increasing.
        fps: Display rate [frames/s].
        speed: Playback speed (1 = real time, 2 = twice as fast).

    Returns:
        Increasing tick indices.

    Raises:
        InvalidParameterError: If ``fps`` or ``speed`` is out of range, or they would make
            more than :data:`MAX_FRAMES` frames of the run.
        ResultError: If there are no ticks.
    """
    check_rates(fps, speed)
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        raise ResultError("the result has no ticks to show", "<result>")
    step = speed / fps
    span = float(t[-1] - t[0])
    finer = t.size > 1 and step < float(np.diff(t).min())
    # counted before anything is allocated: the grid's size, or every tick
    n = t.size if finer else int(math.floor(span / step + 1e-9)) + 1
    if n > MAX_FRAMES:
        raise InvalidParameterError(
            "speed", speed,
            f"{n} frames of the run's {span:g} s at {fps:g} frames/s, more than the "
            f"{MAX_FRAMES} a playback holds; raise the speed or lower the fps",
        )  # fmt: skip
    if finer:
        return np.arange(t.size)
    targets = t[0] + step * np.arange(n)
    hi = np.clip(np.searchsorted(t, targets), 0, t.size - 1)
    lo = np.clip(hi - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[lo] - targets) <= np.abs(t[hi] - targets), lo, hi)
    return np.unique(np.append(idx, t.size - 1))
