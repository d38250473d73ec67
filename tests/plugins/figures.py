"""A figure of the tests' own: one function, one ``applies`` test, one registry entry.

tests/playback/test_figures.py registers it as ``plugins.figures:estimate`` (pytest puts
``tests/`` on the path) and checks that ``save_all``, ``dffsm run`` and
``dffsm plot`` draw it with no other edit. ``DRAWN`` records the calls made in
this process (a figure process's are its own).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dffsm.playback.figkit import envelope, new_figure, panel_title, save_figure

#: ``(path, columns)`` of each figure drawn in this process.
DRAWN: list[tuple[Path, int]] = []


def has_estimate(result: Any) -> bool:
    """Whether the controller estimated ``theta_k`` (the figure has something to show)."""
    return "theta_hat" in result.outputs and result.theta_hat.shape[1] > 0


def estimate(runs: Any, path: str | Path, options: Any) -> Path:
    """Plot each kinematic parameter's estimate ``theta_hat`` over time (the first run's)."""
    result = runs[0].result
    fig = new_figure(figsize=options.figsize(9, 4))
    ax = fig.subplots()
    for k in range(result.theta_hat.shape[1]):
        ax.plot(*envelope(result.t, result.theta_hat[:, k]), label=f"theta_{k}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("theta_hat [m]")
    ax.grid(True, alpha=0.4)
    ax.legend(fontsize="small")
    panel_title(ax, "kinematic estimate")
    written = save_figure(fig, path, dpi=options.dpi)
    DRAWN.append((written, int(np.shape(result.theta_hat)[1])))
    return written
