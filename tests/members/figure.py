"""A figure: the norm of the joint rates over time."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dffsm.playback.figkit import new_figure, save_figure


def joint_speed(runs: Any, path: str | Path, options: Any) -> Path:
    fig = new_figure(figsize=options.figsize(6, 3))
    ax = fig.add_subplot(1, 1, 1)
    for run in runs:
        result = run.result
        nb = result.v.shape[1] - result.tau.shape[1]
        ax.plot(result.t, np.linalg.norm(result.v[:, nb:], axis=1), label=run.label)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||dq|| [rad/s]")
    return save_figure(fig, path, options.title(runs[0].result, "joint speed"), options.dpi)
