"""Figures and tables of simulation results (PNG files, markdown and CSV text).

matplotlib is an optional dependency (``pip install 'dffsm[plots]'``); it is
imported only when a figure is drawn, with the non-interactive ``Agg``
backend. Every figure function writes one PNG atomically (through a temporary
file in the destination folder, renamed into place), closes its figure and
returns the path written.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import DffsmError
from ..results import Result, make_folder, write_atomic

__all__ = [
    "compare_errors",
    "comparison_table",
    "errors",
    "observer",
    "save_all",
    "torques",
    "tracking",
]

#: Resolution of every PNG [dots per inch].
DPI = 120
#: Floor of error curves on a log axis [m] (an exact zero has no logarithm).
_LOG_FLOOR = 1e-12
_AXES = ("x", "y", "z")


def pyplot() -> Any:
    """Import ``matplotlib.pyplot`` with the non-interactive Agg backend.

    Returns:
        The ``matplotlib.pyplot`` module.

    Raises:
        DffsmError: If matplotlib is not installed.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise DffsmError(
            "plots need matplotlib: pip install matplotlib (or pip install 'dffsm[plots]')"
        ) from exc
    return plt


def _names(result: Result) -> list[str]:
    """End-effector names, ``ee0``, ``ee1``, ... when the info has none."""
    names = list(result.info.get("end_effectors", ()))
    return names or [f"ee{i}" for i in range(result.n_ee)]


def _joint_groups(result: Result) -> list[np.ndarray]:
    """Joint indices per arm: the n joints split evenly between the end effectors."""
    n = result.tau.shape[1]
    return [np.asarray(g) for g in np.array_split(np.arange(n), result.n_ee)]


def _joint_names(result: Result) -> list[str]:
    """Joint names from the info, or ``q0``, ``q1``, ... when it has none (or too few)."""
    n = result.tau.shape[1]
    names = [str(s) for s in result.info.get("joint_names", ())]
    return names if len(names) == n else [f"q{j}" for j in range(n)]


def _transient(result: Result) -> float | None:
    """The transient duration [s], or None when the info has none."""
    value = result.info.get("transient")
    return None if value is None else float(value)


def _mark_transient(ax: Any, transient: float | None) -> None:
    """Draw the end of the transient as a vertical dotted line."""
    if transient is not None and transient > 0:
        ax.axvline(transient, color="0.4", linestyle=":", linewidth=1.2, label="transient")


def save_figure(fig: Any, path: str | Path, title: str | None = None) -> Path:
    """Title and lay out ``fig``, write it as a PNG at ``path`` atomically, and close it.

    Args:
        fig: The matplotlib figure.
        path: Destination file (its folder is created if missing).
        title: The figure's title above its panels, if any.

    Returns:
        The path written.
    """
    if title is not None:
        fig.suptitle(title)
    fig.tight_layout()
    plt = pyplot()
    path = Path(path)
    make_folder(path.parent)
    try:
        write_atomic(path, lambda fh: fig.savefig(fh, format="png", dpi=DPI), binary=True)
    finally:
        plt.close(fig)
    return path


def tracking(result: Result, path: str | Path) -> Path:
    """Plot desired (dashed) against actual (solid) end-effector paths.

    The left panel shows the paths in the x-y plane (for spatial tasks, the
    projection on the first two coordinates); the right panels show each
    coordinate over time.

    Args:
        result: The run.
        path: PNG file to write.

    Returns:
        The path written.
    """
    plt = pyplot()
    names = _names(result)
    n_ee, dim = result.n_ee, result.ee_dim
    n_coord = min(dim, len(_AXES))
    fig = plt.figure(figsize=(11, 2.4 * max(n_coord, 2) + 0.6))
    gs = fig.add_gridspec(n_coord, 2, width_ratios=(1.1, 1.0))
    ax_plane = fig.add_subplot(gs[:, 0])
    t = result.t
    for i, name in enumerate(names[:n_ee]):
        color = f"C{i}"
        rows = slice(i * dim, i * dim + 2)
        xd, xa = result.x_des[:, rows], result.x[:, rows]
        ax_plane.plot(xd[:, 0], xd[:, 1], "--", color=color, label=f"{name} desired")
        ax_plane.plot(xa[:, 0], xa[:, 1], "-", color=color, alpha=0.85, label=f"{name} actual")
        ax_plane.plot(xa[:1, 0], xa[:1, 1], "o", color=color, markersize=4)
    ax_plane.set_xlabel("x [m]")
    ax_plane.set_ylabel("y [m]")
    ax_plane.set_title("paths (x-y projection)" if dim > 2 else "paths")
    ax_plane.set_aspect("equal", adjustable="datalim")
    ax_plane.grid(True, alpha=0.4)
    ax_plane.legend(fontsize="small")
    for k in range(n_coord):
        ax = fig.add_subplot(gs[k, 1])
        for i, name in enumerate(names[:n_ee]):
            color = f"C{i}"
            col = i * dim + k
            ax.plot(t, result.x_des[:, col], "--", color=color, label=f"{name} desired")
            ax.plot(t, result.x[:, col], "-", color=color, alpha=0.85, label=f"{name} actual")
        ax.set_ylabel(f"{_AXES[k]} [m]")
        ax.grid(True, alpha=0.4)
        if k == 0:
            ax.set_title("coordinates over time")
            ax.legend(fontsize="x-small", ncol=2)
        if k == n_coord - 1:
            ax.set_xlabel("t [s]")
    return save_figure(fig, path, _title(result, "end-effector tracking"))


def torques(result: Result, path: str | Path) -> Path:
    """Plot the joint torques over time, one subplot per arm.

    Args:
        result: The run.
        path: PNG file to write.

    Returns:
        The path written.
    """
    plt = pyplot()
    names = _names(result)
    joints = _joint_names(result)
    groups = _joint_groups(result)
    fig, axes = plt.subplots(len(groups), 1, figsize=(9, 2.8 * len(groups) + 0.4), sharex=True)
    axes = np.atleast_1d(axes)
    for i, (ax, group) in enumerate(zip(axes, groups, strict=True)):
        for j in group:
            ax.plot(result.t, result.tau[:, j], label=joints[j])
        ax.set_ylabel("tau [N m]")
        ax.set_title(f"arm {names[i] if i < len(names) else i}")
        ax.grid(True, alpha=0.4)
        if len(group):
            ax.legend(fontsize="small", loc="upper right")
    axes[-1].set_xlabel("t [s]")
    return save_figure(fig, path, _title(result, "joint torques"))


def errors(result: Result, path: str | Path) -> Path:
    """Plot the tracking error norm ``||z_1||`` per arm over time on a log axis.

    Args:
        result: The run.
        path: PNG file to write.

    Returns:
        The path written.
    """
    plt = pyplot()
    e = np.maximum(result.error_norms(), _LOG_FLOOR)
    fig, ax = plt.subplots(figsize=(9, 4))
    for i, name in enumerate(_names(result)[: e.shape[1]]):
        ax.semilogy(result.t, e[:, i], color=f"C{i}", label=name)
    _mark_transient(ax, _transient(result))
    ax.set_xlabel("t [s]")
    ax.set_ylabel("||z_1|| [m]")
    ax.grid(True, which="both", alpha=0.4)
    ax.legend(fontsize="small")
    ax.set_title(_title(result, "tracking error"))
    return save_figure(fig, path)


def observer(result: Result, path: str | Path) -> Path:
    """Plot the disturbance against its observer estimate, joint by joint.

    One row of small subplots per arm (one subplot per joint), and a last
    panel with the estimation error norm ``||delta - delta_hat||``.

    Args:
        result: The run.
        path: PNG file to write.

    Returns:
        The path written.
    """
    plt = pyplot()
    names = _names(result)
    joints = _joint_names(result)
    groups = _joint_groups(result)
    ncols = max((len(g) for g in groups), default=1) or 1
    fig = plt.figure(figsize=(max(3.0 * ncols, 8.0), 2.3 * (len(groups) + 1) + 0.6))
    gs = fig.add_gridspec(len(groups) + 1, ncols)
    t = result.t
    for i, group in enumerate(groups):
        for c, j in enumerate(group):
            ax = fig.add_subplot(gs[i, c])
            ax.plot(t, result.delta[:, j], "-", color="C0", label="delta")
            ax.plot(t, result.delta_hat[:, j], "--", color="C3", label="delta_hat")
            arm = names[i] if i < len(names) else str(i)
            ax.set_title(f"{arm}: {joints[j]}", fontsize="small")
            ax.tick_params(labelsize="x-small")
            ax.grid(True, alpha=0.4)
            if c == 0:
                ax.set_ylabel("[N m]")
            if i == 0 and c == 0:
                ax.legend(fontsize="x-small")
    ax_norm = fig.add_subplot(gs[-1, :])
    dd = np.linalg.norm(result.delta - result.delta_hat, axis=1)
    ax_norm.plot(t, dd, color="k")
    _mark_transient(ax_norm, _transient(result))
    ax_norm.set_xlabel("t [s]")
    ax_norm.set_ylabel("||delta - delta_hat|| [N m]")
    ax_norm.grid(True, alpha=0.4)
    return save_figure(fig, path, _title(result, "disturbance observer"))


def save_all(result: Result, folder: str | Path) -> list[Path]:
    """Write ``tracking.png``, ``torques.png``, ``errors.png``; ``observer.png`` with an observer.

    Args:
        result: The run.
        folder: Output folder (created if missing).

    Returns:
        The files written, in that order.
    """
    folder = make_folder(folder)
    written = [
        tracking(result, folder / "tracking.png"),
        torques(result, folder / "torques.png"),
        errors(result, folder / "errors.png"),
    ]
    if "delta_hat" in result.outputs:
        written.append(observer(result, folder / "observer.png"))
    return written


def compare_errors(results: Mapping[str, Result], path: str | Path) -> Path:
    """Overlay the tracking error curves of several controllers on one scenario.

    Args:
        results: Controller label -> its run (all with the same end effectors).
        path: PNG file to write.

    Returns:
        The path written.

    Raises:
        DffsmError: If ``results`` is empty.
    """
    if not results:
        raise DffsmError("compare_errors needs at least one result")
    plt = pyplot()
    first = next(iter(results.values()))
    names = _names(first)
    n_ee = first.n_ee
    fig, axes = plt.subplots(n_ee, 1, figsize=(9, 3.0 * n_ee + 0.4), sharex=True)
    axes = np.atleast_1d(axes)
    for k, (label, res) in enumerate(results.items()):
        e = np.maximum(res.error_norms(), _LOG_FLOOR)
        for i, ax in enumerate(axes):
            if i < e.shape[1]:
                ax.semilogy(res.t, e[:, i], color=f"C{k}", label=label)
    for i, ax in enumerate(axes):
        _mark_transient(ax, _transient(first))
        ax.set_ylabel("||z_1|| [m]")
        ax.set_title(f"arm {names[i] if i < len(names) else i}")
        ax.grid(True, which="both", alpha=0.4)
        ax.legend(fontsize="small")
    axes[-1].set_xlabel("t [s]")
    return save_figure(fig, path, "tracking error by controller")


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


def _title(result: Result, what: str) -> str:
    """A figure title naming the controller when the info has one."""
    controller = result.info.get("controller")
    return f"{what} ({controller})" if controller else what
