"""The figure of a capture: the target's spin, each tool's distance to its handle, the forces.

Three panels over time, the grasp's closure marked on each (the time is in
``summary.json``'s ``capture``): the target's angular velocity (world), the
distance of each tool point to its handle on a log axis with the position
tolerance drawn, and the force of the target on each tool (pad contact before
the closure, contact and weld after).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..results import Result
from .figkit import LOG_FLOOR, envelope, legend, mark_transient, names, new_figure, save_figure
from .options import FigureOptions, Run, arm_color

__all__ = ["capture", "closure_time", "has_capture"]


def has_capture(result: Result) -> bool:
    """Whether the run had a target (its result holds ``target_v``, ``tool_distance``...)."""
    return result.target_v is not None and result.tool_distance is not None


def closure_time(result: Result) -> float | None:
    """When the run's grasp closed [s] (``info["capture"]``), or None if it did not close."""
    events = result.info.get("capture")
    if not isinstance(events, Mapping) or not events.get("closed"):
        return None
    try:
        t = float(events["time_s"])
    except (KeyError, TypeError, ValueError):
        return None
    return t if math.isfinite(t) else None


def capture(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """The target's angular velocity, the tool-to-handle distances and the forces on the tools.

    Args:
        runs: The runs (captures, :func:`has_capture`); an overlay draws each in
            its own line style.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    first = runs[0].result
    fig = new_figure(figsize=options.figsize(9, 8))
    ax_w, ax_d, ax_f = fig.subplots(3, 1, sharex=True)
    styles = ("-", "--", ":", "-.")
    for k, run in enumerate(runs):
        r = run.result
        assert r.target_v is not None and r.tool_distance is not None and r.grasp_force is not None
        style = styles[k % len(styles)]
        suffix = "" if len(runs) == 1 else f" ({run.label})"
        spatial = bool(np.any(r.target_v[:, 3:5]))
        for c, axis in enumerate("xyz"):
            if axis != "z" and not spatial:
                continue
            ax_w.plot(*envelope(r.t, r.target_v[:, 3 + c]), style, color=f"C{c}",
                      label=f"omega_{axis}{suffix}")  # fmt: skip
        force = np.linalg.norm(r.grasp_force, axis=2)
        for i, ee in enumerate(names(r)):
            color = arm_color(i)
            ax_d.semilogy(*envelope(r.t, np.maximum(r.tool_distance[:, i], LOG_FLOOR)), style,
                          color=color, label=f"{ee}{suffix}")  # fmt: skip
            ax_f.plot(*envelope(r.t, force[:, i]), style, color=color, label=f"{ee}{suffix}")
        closed = closure_time(r)
        for ax in (ax_w, ax_d, ax_f):
            if closed is not None:
                label = f"grasp closes, {closed:.3f} s{suffix}" if ax is ax_d else None
                ax.axvline(closed, color="k", lw=0.8, ls=style, label=label)
    tolerance = _tolerance(first)
    if tolerance is not None:
        ax_d.axhline(tolerance, color="0.5", lw=0.8, ls=":", label=f"tolerance {tolerance:g} m")
    for ax in (ax_w, ax_d, ax_f):
        mark_transient(ax, first)
        ax.grid(True, alpha=0.4)
        legend(ax, fontsize="small", loc="upper right")
    ax_w.set_ylabel("target angular\nvelocity [rad/s]")
    ax_d.set_ylabel("tool to handle [m]")
    ax_f.set_ylabel("force on tool [N]")
    ax_f.set_xlabel("t [s]")
    return save_figure(fig, path, options.title(first, "capture: target spin, distances, forces"),
                       options.dpi)  # fmt: skip


def _tolerance(result: Result) -> Any:
    table = result.info.get("scenario", {}).get("capture", {})
    return table.get("position_tolerance") if isinstance(table, dict) else None
