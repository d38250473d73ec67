"""Figures and tables of simulation results (PNG, PDF or SVG files; markdown and CSV text).

Each figure function draws one figure of one run or of an overlay of several
(:class:`~dffsm.playback.options.Run`), as :class:`~dffsm.playback.options.FigureOptions`
say, and writes it at the path given, in the format its suffix names (``.png``,
``.pdf``, ``.svg``), atomically; :func:`save_all` writes every figure a result
has: the ones :data:`dffsm.registry.FIGURES` lists whose ``applies`` test
passes, each drawn by the function its entry names (a new figure is that
function and one entry). Long series are drawn through their min/max envelope
(:func:`~dffsm.playback.figkit.envelope`). The figures of the robot's motion
(base pose, momentum, joint angles, the kinematic estimate's error) are in
:mod:`~dffsm.playback.motion`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import InvalidOptionError
from ..files import make_folder
from ..registry import FIGURES, Entry, FigureEntry
from ..results import Result
from . import motion, panels3d
from .figkit import (
    DPI,
    LOG_FLOOR,
    check_format,
    envelope,
    group_label,
    joint_groups,
    joint_names,
    legend,
    mark_transient,
    names,
    new_figure,
    panel_title,
    pyplot,
    save_figure,
)
from .options import (
    FigureOptions,
    Run,
    arm_color,
    figure,
    joint_color,
    make_runs,
    run_color,
    styled,
)
from .planes import Plane, path_plane

__all__ = [
    "DPI",
    "comparison_table",
    "has_orientation",
    "orientation",
    "draw",
    "errors",
    "figure_names",
    "figures",
    "has_observer",
    "observer",
    "pyplot",
    "save_all",
    "save_figure",
    "torques",
    "tracking",
]

_AXES = ("x", "y", "z")
#: Paths whose centres are further apart than this many times their size get panels of
#: their own, each with its own scale (two 5 cm circles 0.5 m apart are not two dots).
_APART = 3.0


def _colors(runs: Sequence[Run], arm: int) -> list[str]:
    """Each run's colour for an arm's curves: the arm's own, or in an overlay the run's."""
    if len(runs) == 1:
        return [arm_color(arm)]
    return [run_color(k) for k in range(len(runs))]


def _actual_label(runs: Sequence[Run], k: int, ee: str) -> str:
    return f"{ee} actual" if len(runs) == 1 else runs[k].label


def _path_panels(result: Result, planes: list[Plane]) -> list[list[int]]:
    """Which end effectors share a path panel: all, unless their planes or places differ."""
    n_ee, dim = result.n_ee, result.ee_dim
    alone = [[i] for i in range(n_ee)]
    if n_ee < 2:
        return [list(range(n_ee))]
    if len({p.name for p in planes}) > 1 or planes[0].name == "path":
        return alone  # other planes (an oblique one is each path's own): a panel each
    boxes = []
    for i in range(n_ee):
        uv = planes[i].project(result.x_des[:, i * dim : i * dim + min(dim, 3)])
        lo, hi = np.nanmin(uv, axis=0), np.nanmax(uv, axis=0)
        boxes.append(((lo + hi) / 2, float(np.max(hi - lo))))
    size = max(max(b[1] for b in boxes), 1e-6)
    apart = max(float(np.linalg.norm(b[0] - c[0])) for b in boxes for c in boxes)
    return alone if apart > _APART * size else [list(range(n_ee))]


@figure
def tracking(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """Desired (dashed) against actual (solid) paths, each coordinate over time, and the error.

    Each end effector's path is drawn in the plane its desired path spans
    (:func:`~dffsm.playback.planes.path_plane`; ``options.plane`` chooses
    another), in a panel of its own when the paths lie in different planes or
    far apart; the coordinates over time and the error norm on a log axis fill
    the right column.

    Args:
        runs: The runs (one, or an overlay).
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    first = runs[0].result
    ees, n_ee, dim = names(first), first.n_ee, first.ee_dim
    n_coord = min(dim, len(_AXES))
    pos = [slice(i * dim, i * dim + n_coord) for i in range(n_ee)]
    three_d = options.plane == "3d"
    if three_d and n_coord < 3:
        from ..exceptions import InvalidOptionError

        raise InvalidOptionError("plane (a planar task's)", "3d", ("auto", "xy"))
    planes = [] if three_d else [path_plane(first.x_des[:, pos[i]], options.plane)
                                 for i in range(n_ee)]  # fmt: skip
    groups = [list(range(n_ee))] if three_d else _path_panels(first, planes)
    # a column's width is no room for the coordinates over time: paths and error only
    roomy = options.figsize(11.0, 8.4)[0] >= 7.0
    coords = n_coord if roomy else 0
    right = coords + 1
    if roomy:  # the paths left, the coordinates and the error right
        fig = new_figure(figsize=options.figsize(11, 1.9 * right + 0.8))
        rows = right * len(groups) if len(groups) > 1 else right
        # a 3-D box is as wide as it is high: it takes more of the width than a flat plane
        gs = fig.add_gridspec(rows, 2, width_ratios=(1.5 if three_d else 1.1, 1.0))
        span, across = rows // len(groups), rows // right
        path_cells = [gs[g * span : (g + 1) * span, 0] for g in range(len(groups))]
        time_cells = [gs[c * across : (c + 1) * across, 1] for c in range(right)]
    else:  # a column: the paths side by side, the error below them
        fig = new_figure(figsize=options.figsize(9, 7.5))
        gs = fig.add_gridspec(2, len(groups))
        path_cells = [gs[0, g] for g in range(len(groups))]
        time_cells = [gs[1, :]]
    every = max(1, len(first.t) // 4000)  # a smooth path: every k-th point draws it
    for g, members in enumerate(groups):
        cell = path_cells[g]
        ax = fig.add_subplot(cell, projection="3d") if three_d else fig.add_subplot(cell)
        for i in members:
            ee = ees[i]
            xd = first.x_des[::every, pos[i]]
            drawn = xd if three_d else planes[i].project(xd)
            desired = arm_color(i) if len(runs) == 1 else "0.35"
            ax.plot(*drawn.T, "--", color=desired, label=f"{ee} desired")
            for k, run in enumerate(runs):
                xa = run.result.x[::every, pos[i]]
                drawn = xa if three_d else planes[i].project(xa)
                color = _colors(runs, i)[k]
                ax.plot(*drawn.T, "-", color=color, alpha=0.85, label=_actual_label(runs, k, ee))
                ax.plot(*drawn[:1].T, "o", color=color, markersize=3)
        if three_d:
            points = np.vstack([first.x_des[:, pos[i]] for i in members])
            panels3d.setup(ax, points, ("x [m]", "y [m]", "z [m]"))
        else:
            ax.set_xlabel(planes[members[0]].labels[0])
            ax.set_ylabel(planes[members[0]].labels[1])
            ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.4)
        # an end effector's own panel is titled with its name; the axes say the plane
        panel_title(ax, "paths" if len(groups) == 1 else ees[members[0]], fontsize="small")
        _legend(ax, runs, members)
    _coordinates_and_error(fig, time_cells, runs, ees, pos, coords)
    return save_figure(fig, path, options.title(first, "end-effector tracking"), options.dpi)


def _legend(ax: Any, runs: Sequence[Run], members: list[int]) -> None:
    """A path panel's legend, its entries unrepeated (an overlay names each run once)."""
    handles, labels = ax.get_legend_handles_labels()
    seen: dict[str, Any] = {}
    for h, label in zip(handles, labels, strict=True):
        if label not in seen and not label.startswith("_"):
            seen[label] = h
    if len(runs) > 1 or len(members) == 1:  # the panel's title or colours name the arm
        seen = {k.rsplit(" ", 1)[-1] if k.endswith((" desired", " actual")) else k: v
                for k, v in seen.items()}  # fmt: skip
    legend(ax, list(seen.values()), list(seen), fontsize="small", loc="best")


#: Line styles of the arms' errors in an overlay, where a colour is a run's.
_ARM_STYLES: tuple[Any, ...] = ("-", "--", ":", "-.")


def _coordinates_and_error(
    fig: Any, cells: list[Any], runs: Sequence[Run], ees: list[str], pos: list[slice],
    n_coord: int,
) -> None:  # fmt: skip
    """``n_coord`` coordinates over time, then the error on a log axis, in ``cells``."""
    first = runs[0].result
    axes: list[Any] = []
    for cell in cells:
        ax = fig.add_subplot(cell, sharex=axes[0] if axes else None)
        axes.append(ax)
        ax.grid(True, alpha=0.4)
    for i, ee in enumerate(ees[: first.n_ee]):
        for c in range(n_coord):
            col = pos[i].start + c
            desired = arm_color(i) if len(runs) == 1 else "0.35"
            axes[c].plot(*envelope(first.t, first.x_des[:, col]), "--", color=desired)
            for k, run in enumerate(runs):
                axes[c].plot(*envelope(run.result.t, run.result.x[:, col]), "-",
                             color=_colors(runs, i)[k], alpha=0.85)  # fmt: skip
        for k, run in enumerate(runs):
            e = np.maximum(run.result.error_norms()[:, i], LOG_FLOOR)
            label = ee if len(runs) == 1 else None  # an overlay's legend: runs, then arms
            axes[-1].semilogy(*envelope(run.result.t, e), _ARM_STYLES[i % 4] if label is None
                              else "-", color=_colors(runs, i)[k], label=label)  # fmt: skip
    for c in range(n_coord):
        axes[c].set_ylabel(f"{_AXES[c]} [m]")
        axes[c].tick_params(labelbottom=False)
    if n_coord:
        panel_title(axes[0], "coordinates over time")
    else:
        panel_title(axes[0], "tracking error")
    mark_transient(axes[-1], first)
    axes[-1].set_ylabel("||e|| [m]")
    axes[-1].set_xlabel("t [s]")
    axes[-1].grid(True, which="both", alpha=0.4)
    handles, labels = axes[-1].get_legend_handles_labels()  # the arms' (one run), transient
    if len(runs) > 1:  # a colour per run, a line style per arm: runs + arms entries, not both
        from matplotlib.lines import Line2D

        keys = [Line2D([], [], color=run_color(k), label=run.label) for k, run in enumerate(runs)]
        keys += [Line2D([], [], color="0.35", linestyle=_ARM_STYLES[i % 4], label=ee)
                 for i, ee in enumerate(ees[: first.n_ee])]  # fmt: skip
        handles, labels = keys + handles, [h.get_label() for h in keys] + labels
    legend(axes[-1], handles, labels, fontsize="small", ncol=2 if n_coord else 1, loc="best")


@figure
def torques(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """The joint torques over time, one panel per arm, scaled to the part after the start.

    The start (a 5 cm offset's first push, say) can be a hundred times the steady
    torque; the main axes show the steady part and an inset the start at full scale.

    Args:
        runs: The runs (one, or an overlay: then a panel per joint).
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    return motion.per_arm(runs, "tau", "tau [N m]", "joint torques", path, options, steady=True)


@figure
def errors(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """The tracking error norm ``||z_1||`` per arm over time, on a log axis.

    One run: one panel, a colour per arm. An overlay (``dffsm compare``'s figure):
    a panel per arm, a colour per run.

    Args:
        runs: The runs.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    return _per_arm_log(runs, Result.error_norms, "||z_1|| [m]", "tracking error", path, options)


@figure
def orientation(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """A pose task's orientation error: the angle of ``R_d' R`` per arm over time, log axis.

    Laid out as :func:`errors`: one panel with a colour per arm, or for an
    overlay a panel per arm with a colour per run.

    Args:
        runs: The runs (pose tasks, :func:`has_orientation`).
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    return _per_arm_log(runs, Result.orientation_errors, "angle of R_d' R [rad]",
                        "orientation error", path, options)  # fmt: skip


def has_orientation(result: Result) -> bool:
    """Whether the run tracked orientations (a pose task: the result holds ``R``, ``R_des``)."""
    return result.R is not None and result.R_des is not None


def _per_arm_log(
    runs: Sequence[Run],
    series: Any,
    ylabel: str,
    title: str,
    path: str | Path,
    options: FigureOptions,
) -> Path:
    """``series(result)`` (N, arms) on a log axis: one panel, or a panel per arm for an overlay."""
    first = runs[0].result
    ees = names(first)
    panels = 1 if len(runs) == 1 else first.n_ee
    fig = new_figure(figsize=options.figsize(9, 3.0 * panels + 1.0))
    axes = np.atleast_1d(fig.subplots(panels, 1, sharex=True))
    for k, run in enumerate(runs):
        e = np.maximum(series(run.result), LOG_FLOOR)
        for i in range(e.shape[1]):
            ax = axes[0 if panels == 1 else i]
            label = ees[i] if len(runs) == 1 else run.label
            ax.semilogy(*envelope(run.result.t, e[:, i]), color=_colors(runs, i)[k], label=label)
    for i, ax in enumerate(axes):
        mark_transient(ax, first)
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.4)
        legend(ax, fontsize="small")
        if panels > 1:
            panel_title(ax, f"arm {ees[i] if i < len(ees) else i}")
    axes[-1].set_xlabel("t [s]")
    return save_figure(fig, path, options.title(first, title), options.dpi)


#: An arm of more joints than this has its disturbance drawn a panel per joint.
_JOINTS_IN_ONE_PANEL = 4


@figure
def observer(runs: Sequence[Run], path: str | Path, options: FigureOptions) -> Path:
    """The disturbance (solid) against its observer estimate (dashed), and the error norm.

    Up to four joints an arm, one panel per arm with a colour per joint; more, or
    an overlay, a panel per joint. A last panel has ``||delta - delta_hat||``.

    Args:
        runs: The runs.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        options: How to draw.

    Returns:
        The path written.
    """
    first = runs[0].result
    joints, groups = joint_names(first), joint_groups(first)
    widest = max((len(g) for g in groups), default=0)
    single = len(runs) == 1 and widest <= _JOINTS_IN_ONE_PANEL
    rows = 1 if single else widest
    cols = len(groups) if not single else 1
    height = 2.6 * (len(groups) + 1) if single else 1.5 * (rows + 1) + 0.6
    fig = new_figure(figsize=options.figsize(9 if single else 4.5 * cols, height))
    gs = fig.add_gridspec((len(groups) if single else rows) + 1, cols)
    t = first.t
    ax_norm = fig.add_subplot(gs[-1, :])
    for g, group in enumerate(groups):
        arm = fig.add_subplot(gs[g, 0], sharex=ax_norm) if single else None
        for c, j in enumerate(group):
            # one panel per arm (its joints in colours), or one per joint
            ax = arm if arm is not None else fig.add_subplot(gs[c, g], sharex=ax_norm)
            for k, run in enumerate(runs):
                color = joint_color(c) if len(runs) == 1 else run_color(k)
                label = joints[j] if len(runs) == 1 else run.label
                res = run.result
                ax.plot(*envelope(res.t, res.delta[:, j]), "-", color=color, label=label)
                ax.plot(*envelope(res.t, res.delta_hat[:, j]), "--", color=color)
            if single and c == len(group) - 1:
                panel_title(ax, f"{group_label(first, g)}: delta (solid), delta_hat (dashed)")
                legend(ax, fontsize="small", loc="upper right", ncol=2)
            elif not single:
                panel_title(ax, joints[j], fontsize="small")
                if c == 0 and g == 0 and len(runs) > 1:
                    legend(ax, fontsize="small", loc="upper right")
            ax.set_ylabel("[N m]")
            ax.grid(True, alpha=0.4)
            ax.tick_params(labelbottom=False)
    for k, run in enumerate(runs):
        dd = np.linalg.norm(run.result.delta - run.result.delta_hat, axis=1)
        ax_norm.plot(*envelope(run.result.t, dd), color="k" if len(runs) == 1 else run_color(k))
    mark_transient(ax_norm, first)
    if len(t):
        ax_norm.set_xlim(t[0], t[-1])
    ax_norm.set_xlabel("t [s]")
    # what it is above it, the unit beside it: a one-row panel is shorter than the name
    panel_title(ax_norm, "||delta - delta_hat||", fontsize="small")
    ax_norm.set_ylabel("[N m]")
    ax_norm.grid(True, alpha=0.4)
    title = "disturbance observer" if single else "disturbance (solid) and estimate (dashed)"
    return save_figure(fig, path, options.title(first, title), options.dpi)


def has_observer(result: Result) -> bool:
    """Whether the run had a disturbance observer (:func:`observer` has its estimate to show)."""
    return "delta_hat" in result.outputs


def figures(result: Result | Sequence[Run]) -> list[FigureEntry]:
    """The figures :func:`save_all` draws for a result or an overlay: the ones that apply.

    The figures are :data:`dffsm.registry.FIGURES`, in registry order; each
    one's ``applies`` test (none: every result) says whether the result has
    what it shows (``observer`` needs an observer, :func:`has_observer`;
    ``joints`` one angle column per arm joint,
    :func:`~dffsm.playback.motion.has_joint_angles`; ``jhat_error`` an
    estimated ``theta_k`` and a named robot,
    :func:`~dffsm.playback.motion.has_jhat_error`). An overlay has the figures
    that apply to every run in it.

    Args:
        result: The run, or the runs of an overlay.

    Returns:
        Their registry entries, in drawing order.
    """
    results = [result] if isinstance(result, Result) else [r.result for r in result]
    entries = map(_as_figure, FIGURES.values())
    return [e for e in entries if all(e.applies_to(r) for r in results)]


def figure_names(result: Result | Sequence[Run]) -> list[str]:
    """The names (file stems) of the figures :func:`save_all` draws for a result (or runs).

    Args:
        result: The run, or the runs of an overlay.

    Returns:
        The names of :func:`figures`, in drawing order.
    """
    return [entry.name for entry in figures(result)]


def draw(
    figure: str | FigureEntry,
    runs: Result | Sequence[Run],
    folder: str | Path,
    fmt: str = "png",
    options: FigureOptions | None = None,
) -> Path:
    """Draw one registered figure of a result (or an overlay) into ``folder``, as ``<name>.<fmt>``.

    The entry names its function, ``draw(runs, path, options) -> Path``; it is
    imported now, and called in the style's settings. The figure is drawn whether or
    not it applies (:func:`figures` says which do).

    Args:
        figure: The figure's entry, or its name in :data:`dffsm.registry.FIGURES`.
        runs: The result, or the runs of an overlay (:func:`~dffsm.playback.options.make_runs`).
        folder: Output folder (created if missing).
        fmt: ``"png"``, ``"pdf"`` or ``"svg"``.
        options: How to draw (default: :class:`~dffsm.playback.options.FigureOptions`'s).

    Returns:
        The path written.

    Raises:
        InvalidOptionError: If no figure has that name, or ``fmt`` is not a
            supported format.
    """
    entry = _entry(figure)
    options = options or FigureOptions()
    path = make_folder(folder) / f"{entry.name}.{check_format(fmt)}"
    chosen = make_runs(runs, window=options.window) if isinstance(runs, Result) else list(runs)
    with styled(options):
        written = entry.load()(chosen, path, options)
    return path if written is None else Path(written)


def _entry(figure: str | FigureEntry) -> FigureEntry:
    """The registry entry of a figure, or of its name."""
    if not isinstance(figure, str):
        return figure
    if figure not in FIGURES:
        raise InvalidOptionError("figure", figure, list(FIGURES))
    return _as_figure(FIGURES[figure])


def _as_figure(entry: Entry) -> FigureEntry:
    """A figure's entry (a plain :class:`~dffsm.registry.Entry`: one for every result)."""
    if isinstance(entry, FigureEntry):
        return entry
    return FigureEntry(entry.name, entry.target, entry.summary, entry.options)


def save_all(
    results: Result | Sequence[Result],
    folder: str | Path,
    fmt: str = "png",
    options: FigureOptions | None = None,
    only: Sequence[str] | None = None,
    labels: Sequence[str] | None = None,
) -> list[Path]:
    """Write every figure of :func:`figure_names` into ``folder``, as ``<name>.<fmt>``.

    Several results are overlaid on each figure (same robot layout), with
    ``labels`` in the legends.

    Args:
        results: The run, or several runs of one robot.
        folder: Output folder (created if missing).
        fmt: ``"png"``, ``"pdf"`` or ``"svg"``.
        options: How to draw (style, size, resolution, plane, time window).
        only: Draw just these of the figures (default: all).
        labels: One legend label per result (default: their controllers).

    Returns:
        The files written, in that order.

    Raises:
        InvalidOptionError: If ``fmt`` is not a supported format.
        OverlayError: If the results cannot share figures, or the window holds
            no sample of one.
    """
    fmt = check_format(fmt)
    options = options or FigureOptions()
    runs = make_runs(results, labels, options.window)
    folder = make_folder(folder)
    chosen = [e for e in figures(runs) if only is None or e.name in only]
    return [draw(entry, runs, folder, fmt, options) for entry in chosen]


def comparison_table(results: Mapping[str, Result]) -> tuple[str, str]:
    """Tabulate the summary metrics of several controllers.

    Columns: ``controller``; per end effector ``rms_<ee> [mm]`` and
    ``rms_after_<ee> [mm]`` (and for pose tasks ``rms_after_<ee> [mrad]``, the
    orientation error after the transient); ``max_tau [N m]``;
    ``obs_err_mean [N m]`` (after the transient); ``rtf`` (real-time factor).
    Numbers have 4 significant digits.

    Args:
        results: Controller label -> its run.

    Returns:
        ``(markdown, csv)`` text of the same table, one row per controller.
    """
    summaries = {label: res.summary() for label, res in results.items()}
    ees: list[str] = []
    for summary in summaries.values():
        for ee in summary["tracking_error_m"]:
            if ee not in ees:
                ees.append(ee)
    pose = any("orientation_error_rad" in s for s in summaries.values())
    header = ["controller"]
    for ee in ees:
        header += [f"rms_{ee} [mm]", f"rms_after_{ee} [mm]"]
        header += [f"rms_after_{ee} [mrad]"] if pose else []
    header += ["max_tau [N m]", "obs_err_mean [N m]", "rtf"]
    rows: list[list[str]] = []
    for label, summary in summaries.items():
        track = summary["tracking_error_m"]
        turns = summary.get("orientation_error_rad", {})
        row = [str(label)]
        for ee in ees:
            stats = track.get(ee, {})
            row += [
                _fmt(1000.0 * stats.get("rms", math.nan)),
                _fmt(1000.0 * stats.get("rms_after_transient", math.nan)),
            ]
            if pose:
                row += [_fmt(1000.0 * turns.get(ee, {}).get("rms_after_transient", math.nan))]
        row += [
            _fmt(summary["max_abs_tau_Nm"]),
            _fmt(summary["observer_error_Nm"]["mean_after_transient"]),
            _fmt(summary["real_time_factor"]),
        ]
        rows.append(row)
    return _markdown(header, rows), _csv(header, rows)


def _fmt(value: float) -> str:
    """A number with 4 significant digits."""
    return f"{float(value):.4g}"


def _markdown(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table (pipes in cells escaped)."""

    def line(cells: Sequence[str]) -> str:
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    lines = [line(header), "|" + "|".join("---" for _ in header) + "|"]
    lines += [line(r) for r in rows]
    return "\n".join(lines) + "\n"


def _csv(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """CSV text with a header row."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buf.getvalue()
