"""A figure: the norm of the joint rates over time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dffsm.playback.figkit import new_figure, save_figure, title


def joint_speed(result: Any, path: str | Path, dpi: float = 120) -> Path:
    fig = new_figure(figsize=(6, 3))
    ax = fig.add_subplot(1, 1, 1)
    nb = result.v.shape[1] - result.tau.shape[1]
    ax.plot(result.t, np.linalg.norm(result.v[:, nb:], axis=1))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||dq|| [rad/s]")
    return save_figure(fig, path, title(result, "joint speed"), dpi)
