"""Figures and tables of simulation results (PNG, PDF or SVG files; markdown and CSV text).

Each figure function draws one figure from a :class:`~dffsm.results.Result`
and writes it at the path given, in the format its suffix names (``.png``,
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

import numpy as np

from ..exceptions import DffsmError, InvalidOptionError
from ..files import make_folder
from ..registry import FIGURES, Entry, FigureEntry
from ..results import Result
from . import motion
from .figkit import (
    DPI,
    LOG_FLOOR,
    check_format,
    envelope,
    group_label,
    joint_groups,
    joint_names,
    mark_transient,
    names,
    new_figure,
    panel_title,
    pyplot,
    save_figure,
    title,
)

__all__ = [
    "DPI",
    "compare_errors",
    "comparison_table",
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


def tracking(result: Result, path: str | Path, dpi: float = DPI) -> Path:
    """Plot desired (dashed) against actual (solid) end-effector paths.

    The left panel shows the paths in the x-y plane (for spatial tasks, the
    projection on the first two coordinates); the right panels show each
    coordinate over time.

    Args:
        result: The run.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.
    """
    ees = names(result)
    n_ee, dim = result.n_ee, result.ee_dim
    n_coord = min(dim, len(_AXES))
    fig = new_figure(figsize=(11, 2.4 * max(n_coord, 2) + 0.6))
    gs = fig.add_gridspec(n_coord, 2, width_ratios=(1.1, 1.0))
    ax_plane = fig.add_subplot(gs[:, 0])
    t = result.t
    # a path is smooth: every k-th point draws it (the envelope would zig-zag in 2-D)
    every = max(1, len(t) // 4000)
    for i, name in enumerate(ees[:n_ee]):
        color = f"C{i}"
        rows = slice(i * dim, i * dim + 2)
        xd, xa = result.x_des[::every, rows], result.x[::every, rows]
        ax_plane.plot(xd[:, 0], xd[:, 1], "--", color=color, label=f"{name} desired")
        ax_plane.plot(xa[:, 0], xa[:, 1], "-", color=color, alpha=0.85, label=f"{name} actual")
        ax_plane.plot(xa[:1, 0], xa[:1, 1], "o", color=color, markersize=4)
    ax_plane.set_xlabel("x [m]")
    ax_plane.set_ylabel("y [m]")
    panel_title(ax_plane, "paths (x-y projection)" if dim > 2 else "paths")
    ax_plane.set_aspect("equal", adjustable="datalim")
    ax_plane.grid(True, alpha=0.4)
    ax_plane.legend(fontsize="small")
    for k in range(n_coord):
        ax = fig.add_subplot(gs[k, 1])
        for i, name in enumerate(ees[:n_ee]):
            color = f"C{i}"
            col = i * dim + k
            ax.plot(*envelope(t, result.x_des[:, col]), "--", color=color, label=f"{name} desired")
            ax.plot(
                *envelope(t, result.x[:, col]), "-", color=color, alpha=0.85, label=f"{name} actual"
            )
        ax.set_ylabel(f"{_AXES[k]} [m]")
        ax.grid(True, alpha=0.4)
        if k == 0:  # the colours and dashes are the paths panel's, whose legend says them
            panel_title(ax, "coordinates over time")
        if k == n_coord - 1:
            ax.set_xlabel("t [s]")
    return save_figure(fig, path, title(result, "end-effector tracking"), dpi)


def torques(result: Result, path: str | Path, dpi: float = DPI) -> Path:
    """Plot the joint torques over time, one subplot per arm (from the kinematic tree).

    Args:
        result: The run.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.
    """
    return motion.per_arm(result, result.tau, "tau [N m]", "joint torques", path, dpi)


def errors(result: Result, path: str | Path, dpi: float = DPI) -> Path:
    """Plot the tracking error norm ``||z_1||`` per arm over time on a log axis.

    Args:
        result: The run.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.
    """
    e = np.maximum(result.error_norms(), LOG_FLOOR)
    fig = new_figure(figsize=(9, 4))
    ax = fig.subplots()
    for i, name in enumerate(names(result)[: e.shape[1]]):
        ax.semilogy(*envelope(result.t, e[:, i]), color=f"C{i}", label=name)
    mark_transient(ax, result)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||z_1|| [m]")
    ax.grid(True, which="both", alpha=0.4)
    ax.legend(fontsize="small")
    panel_title(ax, title(result, "tracking error"))
    return save_figure(fig, path, dpi=dpi)


def observer(result: Result, path: str | Path, dpi: float = DPI) -> Path:
    """Plot the disturbance against its observer estimate, one panel per arm.

    In an arm's panel each joint has a colour: the disturbance solid, its
    estimate dashed. A last panel has the estimation error norm
    ``||delta - delta_hat||``.

    Args:
        result: The run.
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.
    """
    joints = joint_names(result)
    groups = joint_groups(result)
    fig = new_figure(figsize=(9, 2.6 * (len(groups) + 1) + 0.4))
    axes = np.atleast_1d(fig.subplots(len(groups) + 1, 1, sharex=True))
    t = result.t
    for i, (ax, group) in enumerate(zip(axes, groups, strict=False)):
        for c, j in enumerate(group):
            color = f"C{c}"
            ax.plot(*envelope(t, result.delta[:, j]), "-", color=color, label=joints[j])
            ax.plot(*envelope(t, result.delta_hat[:, j]), "--", color=color)
        panel_title(ax, f"{group_label(result, i)}: delta (solid), delta_hat (dashed)")
        ax.set_ylabel("[N m]")
        ax.grid(True, alpha=0.4)
        if len(group):
            ax.legend(fontsize="small", loc="upper right")
    ax_norm = axes[-1]
    dd = np.linalg.norm(result.delta - result.delta_hat, axis=1)
    ax_norm.plot(*envelope(t, dd), color="k")
    mark_transient(ax_norm, result)
    ax_norm.set_xlabel("t [s]")
    ax_norm.set_ylabel("||delta - delta_hat|| [N m]", fontsize="small")
    ax_norm.grid(True, alpha=0.4)
    return save_figure(fig, path, title(result, "disturbance observer"), dpi)


def has_observer(result: Result) -> bool:
    """Whether the run had a disturbance observer (:func:`observer` has its estimate to show)."""
    return "delta_hat" in result.outputs


def figures(result: Result) -> list[FigureEntry]:
    """The figures :func:`save_all` draws for a result: the registered ones that apply.

    The figures are :data:`dffsm.registry.FIGURES`, in registry order; each
    one's ``applies`` test (none: every result) says whether the result has
    what it shows (``observer`` needs an observer, :func:`has_observer`;
    ``joints`` one angle column per arm joint,
    :func:`~dffsm.playback.motion.has_joint_angles`; ``jhat_error`` an
    estimated ``theta_k`` and a named robot,
    :func:`~dffsm.playback.motion.has_jhat_error`).

    Args:
        result: The run.

    Returns:
        Their registry entries, in drawing order.
    """
    return [entry for entry in map(_as_figure, FIGURES.values()) if entry.applies_to(result)]


def figure_names(result: Result) -> list[str]:
    """The names (file stems) of the figures :func:`save_all` draws for a result.

    Args:
        result: The run.

    Returns:
        The names of :func:`figures`, in drawing order.
    """
    return [entry.name for entry in figures(result)]


def draw(
    figure: str | FigureEntry,
    result: Result,
    folder: str | Path,
    fmt: str = "png",
    dpi: float = DPI,
) -> Path:
    """Draw one registered figure of a result into ``folder``, as ``<name>.<fmt>``.

    The entry names its function, ``draw(result, path, dpi) -> Path``; it is
    imported now. The figure is drawn whether or not it applies to the result
    (:func:`figures` says which do).

    Args:
        figure: The figure's entry, or its name in :data:`dffsm.registry.FIGURES`.
        result: The run.
        folder: Output folder (created if missing).
        fmt: ``"png"``, ``"pdf"`` or ``"svg"``.
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.

    Raises:
        InvalidOptionError: If no figure has that name, or ``fmt`` is not a
            supported format.
    """
    entry = _entry(figure)
    path = make_folder(folder) / f"{entry.name}.{check_format(fmt)}"
    written = entry.load()(result, path, dpi)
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
    result: Result,
    folder: str | Path,
    fmt: str = "png",
    dpi: float = DPI,
    only: Sequence[str] | None = None,
) -> list[Path]:
    """Write every figure of :func:`figure_names` into ``folder``, as ``<name>.<fmt>``.

    Args:
        result: The run.
        folder: Output folder (created if missing).
        fmt: ``"png"``, ``"pdf"`` or ``"svg"``.
        dpi: Resolution of PNGs [dots per inch].
        only: Draw just these of the figures (default: all).

    Returns:
        The files written, in that order.

    Raises:
        InvalidOptionError: If ``fmt`` is not a supported format.
    """
    fmt = check_format(fmt)
    folder = make_folder(folder)
    chosen = [e for e in figures(result) if only is None or e.name in only]
    return [draw(entry, result, folder, fmt, dpi) for entry in chosen]


def compare_errors(results: Mapping[str, Result], path: str | Path, dpi: float = DPI) -> Path:
    """Overlay the tracking error curves of several controllers on one scenario.

    Args:
        results: Controller label -> its run (all with the same end effectors).
        path: File to write (``.png``, ``.pdf`` or ``.svg``).
        dpi: Resolution of a PNG [dots per inch].

    Returns:
        The path written.

    Raises:
        DffsmError: If ``results`` is empty.
    """
    if not results:
        raise DffsmError("compare_errors needs at least one result")
    first = next(iter(results.values()))
    ees = names(first)
    n_ee = first.n_ee
    fig = new_figure(figsize=(9, 3.0 * n_ee + 0.4))
    axes = fig.subplots(n_ee, 1, sharex=True)
    axes = np.atleast_1d(axes)
    for k, (label, res) in enumerate(results.items()):
        e = np.maximum(res.error_norms(), LOG_FLOOR)
        for i, ax in enumerate(axes):
            if i < e.shape[1]:
                ax.semilogy(*envelope(res.t, e[:, i]), color=f"C{k}", label=label)
    for i, ax in enumerate(axes):
        mark_transient(ax, first)
        ax.set_ylabel("||z_1|| [m]")
        panel_title(ax, f"arm {ees[i] if i < len(ees) else i}")
        ax.grid(True, which="both", alpha=0.4)
        ax.legend(fontsize="small")
    axes[-1].set_xlabel("t [s]")
    return save_figure(fig, path, "tracking error by controller", dpi)


def comparison_table(results: Mapping[str, Result]) -> tuple[str, str]:
    """Tabulate the summary metrics of several controllers.

    Columns: ``controller``; per end effector ``rms_<ee> [mm]`` and
    ``rms_after_<ee> [mm]``; ``max_tau [N m]``; ``obs_err_mean [N m]`` (after
    the transient); ``rtf`` (real-time factor). Numbers have 4 significant
    digits.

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
    header = ["controller"]
    for ee in ees:
        header += [f"rms_{ee} [mm]", f"rms_after_{ee} [mm]"]
    header += ["max_tau [N m]", "obs_err_mean [N m]", "rtf"]
    rows: list[list[str]] = []
    for label, summary in summaries.items():
        track = summary["tracking_error_m"]
        row = [str(label)]
        for ee in ees:
            stats = track.get(ee, {})
            row += [
                _fmt(1000.0 * stats.get("rms", math.nan)),
                _fmt(1000.0 * stats.get("rms_after_transient", math.nan)),
            ]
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
