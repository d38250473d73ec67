"""The figure of a post-capture run: the target's spin, the internal force, the base, the torques.

Four panels over the whole run, the grasp's closure marked on each: the
target's spin ``|omega|`` on a log axis with the 1 % line of the detumbling
time, the internal force ``|f_a - f_b| / 2`` of the two grasps
(:func:`~dffsm.detumble.metrics.internal_forces`), the base's angle from its
start orientation (:func:`~dffsm.detumble.metrics.base_angles`) and every joint
torque.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..detumble.metrics import SPIN_FRACTION, base_angles, internal_forces
from ..results import Result
from .capture import closure_time
from .figkit import LOG_FLOOR, envelope, legend, new_figure, save_figure
from .options import FigureOptions, Run, arm_color

__all__ = ["detumble", "has_hold"]


def has_hold(result: Result) -> bool:
    """Whether the run is a capture whose grasp closed (there is a hold to show)."""
    return result.target_v is not None and result.grasp_force is not None and (
        closure_time(result) is not None
    )


def detumble(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """The target's spin, the internal force, the base's attitude and the torques.

    Args:
        runs: The runs (captures that closed, :func:`has_hold`); an overlay draws
            each in its own line style.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    first = runs[0].result
    fig = new_figure(figsize=options.figsize(9, 10))
    ax_w, ax_f, ax_b, ax_t = fig.subplots(4, 1, sharex=True)
    styles = ("-", "--", ":", "-.")
    for k, run in enumerate(runs):
        r = run.result
        assert r.target_v is not None and r.grasp_force is not None
        style = styles[k % len(styles)]
        suffix = "" if len(runs) == 1 else f" ({run.label})"
        spin = np.linalg.norm(r.target_v[:, 3:6], axis=1)
        ax_w.semilogy(*envelope(r.t, np.maximum(spin, LOG_FLOOR)), style, color="C0",
                      label=f"|omega|{suffix}")  # fmt: skip
        if len(spin) and k == 0:
            ax_w.axhline(SPIN_FRACTION * spin[0], color="0.5", lw=0.8, ls=":",
                         label=f"{SPIN_FRACTION:.0%} of the start spin")  # fmt: skip
        closed = closure_time(r)
        after = r.t >= closed if closed is not None else np.zeros(len(r.t), dtype=bool)
        force = np.where(after, internal_forces(r.grasp_force), np.nan)
        ax_f.plot(*envelope(r.t, force), style, color="C3", label=f"internal force{suffix}")
        planar = r.q.shape[1] == 4 + r.tau.shape[1]
        ax_b.plot(*envelope(r.t, base_angles(r.q, planar)), style, color="C2",
                  label=f"base angle from start{suffix}")  # fmt: skip
        joints = r.tau.shape[1]
        arms = max(1, len(r.info.get("end_effectors", [])) or 2)
        for j in range(joints):
            color = arm_color(min(arms - 1, j * arms // joints))
            ax_t.plot(*envelope(r.t, r.tau[:, j]), style, color=color, lw=0.7)
        for ax in (ax_w, ax_f, ax_b, ax_t):
            if closed is not None:
                label = f"grasp closes, {closed:.3f} s{suffix}" if ax is ax_w else None
                ax.axvline(closed, color="k", lw=0.8, ls=style, label=label)
    for ax in (ax_w, ax_f, ax_b):
        ax.grid(True, alpha=0.4)
        legend(ax, fontsize="small", loc="upper right")
    ax_t.grid(True, alpha=0.4)
    ax_w.set_ylabel("target spin\n[rad/s]")
    ax_f.set_ylabel("internal force\n[N]")
    ax_b.set_ylabel("base attitude\nfrom start [rad]")
    ax_t.set_ylabel("joint torques\n[N m]")
    ax_t.set_xlabel("t [s]")
    return save_figure(fig, path, options.title(first, "after the capture: spin, internal force, "
                                                       "base, torques"), options.dpi)  # fmt: skip
