"""What every figure shares: matplotlib on demand, file formats, decimated series, labels.

matplotlib is imported only when a figure is drawn; the figures are
:class:`matplotlib.figure.Figure` objects of their own (:func:`new_figure`),
outside pyplot, so no backend is switched and none stays open. A figure is
written atomically (through a temporary file in the destination folder,
renamed into place) in the format its suffix names (:data:`FORMATS`).

A run logs every control tick (60 000 points for the paper's 60 s), far more
than a figure has pixels across. :func:`envelope` keeps, in each of
:data:`ENVELOPE_BUCKETS` equal slices of a series, its smallest and largest
sample, in time order: the drawn band is the one all the samples would draw,
chattering included, at a fraction of the drawing time.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import DffsmError, InvalidOptionError, InvalidParameterError
from ..results import Result, make_folder, write_atomic

__all__ = [
    "DPI",
    "ENVELOPE_BUCKETS",
    "FORMATS",
    "LOG_FLOOR",
    "check_dpi",
    "check_format",
    "envelope",
    "group_label",
    "joint_groups",
    "joint_names",
    "mark_transient",
    "names",
    "new_figure",
    "pyplot",
    "save_figure",
    "title",
    "transient",
]

#: Default resolution of raster figures [dots per inch] (PDF and SVG are vector).
DPI = 120
#: The file formats a figure can be written in, named by the file's suffix.
FORMATS = ("png", "pdf", "svg")
#: Slices per series in :func:`envelope` (two samples each: a 9 in figure is ~1100 px wide).
ENVELOPE_BUCKETS = 2000
#: Floor of error curves on a log axis [m] (an exact zero has no logarithm).
LOG_FLOOR = 1e-12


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
        raise DffsmError("figures need matplotlib: pip install matplotlib") from exc
    return plt


def new_figure(**kwargs: Any) -> Any:
    """A matplotlib figure of its own, outside pyplot's registry.

    No backend is chosen and none is switched (a notebook's inline backend
    stays as it is); saving draws it with Agg, or as PDF or SVG.

    Args:
        **kwargs: For :class:`matplotlib.figure.Figure` (``figsize`` [in], ...).

    Returns:
        The figure.

    Raises:
        DffsmError: If matplotlib is not installed.
    """
    try:
        from matplotlib.figure import Figure
    except ImportError as exc:
        raise DffsmError("figures need matplotlib: pip install matplotlib") from exc
    return Figure(**kwargs)


def check_format(fmt: str) -> str:
    """A figure format, checked.

    Args:
        fmt: ``"png"``, ``"pdf"`` or ``"svg"`` (a leading dot and capitals are allowed).

    Returns:
        The format in lower case, without a dot.

    Raises:
        InvalidOptionError: If it is not one of :data:`FORMATS`.
    """
    clean = fmt.lower().lstrip(".")
    if clean not in FORMATS:
        raise InvalidOptionError("figure format", fmt, FORMATS)
    return clean


def check_dpi(dpi: float) -> float:
    """A raster resolution, checked.

    Args:
        dpi: Dots per inch.

    Returns:
        ``dpi``.

    Raises:
        InvalidParameterError: Unless 10 <= dpi <= 2400.
    """
    if not 10 <= dpi <= 2400:
        raise InvalidParameterError("dpi", dpi, "a figure's resolution is 10..2400 dots per inch")
    return float(dpi)


def save_figure(fig: Any, path: str | Path, title: str | None = None, dpi: float = DPI) -> Path:
    """Title and lay out ``fig``, write it at ``path`` atomically, and close it.

    Args:
        fig: The matplotlib figure.
        path: Destination file; its suffix (``.png``, ``.pdf``, ``.svg``) is the
            format. Its folder is created if missing.
        title: The figure's title above its panels, if any.
        dpi: Resolution of a PNG [dots per inch] (PDF and SVG keep lines as vectors).

    Returns:
        The path written.

    Raises:
        InvalidOptionError: If the suffix is not a supported format.
    """
    path = Path(path)
    try:
        fmt = check_format(path.suffix or "(none)")
        check_dpi(dpi)
        if title is not None:
            fig.suptitle(title)
        fig.tight_layout()
        make_folder(path.parent)
        write_atomic(path, lambda fh: fig.savefig(fh, format=fmt, dpi=dpi), binary=True)
    finally:
        if getattr(fig.canvas, "manager", None) is not None:  # one of pyplot's: let go of it
            pyplot().close(fig)
    return path


def envelope(t: np.ndarray, y: np.ndarray, buckets: int = ENVELOPE_BUCKETS) -> tuple[Any, Any]:
    """A long series cut to the smallest and largest sample of each of ``buckets`` slices.

    Args:
        t: Sample times (N).
        y: One series (N).
        buckets: Slices; a series of at most ``2 * buckets`` samples is kept whole.

    Returns:
        ``(t, y)`` at the kept samples, in time order (the first and last included).
    """
    n = len(y)
    if n <= 2 * buckets:
        return t, y
    k = n // buckets
    blocks = np.asarray(y[: k * buckets]).reshape(buckets, k)
    start = np.arange(buckets) * k
    lo, hi = blocks.argmin(axis=1) + start, blocks.argmax(axis=1) + start
    idx = np.unique(np.concatenate([[0, n - 1], lo, hi, np.arange(k * buckets, n)]))
    return t[idx], y[idx]


def names(result: Result) -> list[str]:
    """End-effector names, ``ee0``, ``ee1``, ... when the info has none."""
    found = list(result.info.get("end_effectors", ()))
    return found or [f"ee{i}" for i in range(result.n_ee)]


def joint_groups(result: Result) -> list[np.ndarray]:
    """Joint indices per arm, as recorded from the kinematic tree (``info["arm_joints"]``).

    Results written before that was recorded have their joints split evenly
    between the end effectors.
    """
    n = result.tau.shape[1]
    recorded = result.info.get("arm_joints")
    if isinstance(recorded, list) and sorted(j for g in recorded for j in g) == list(range(n)):
        return [np.asarray(g, dtype=int) for g in recorded]
    return [np.asarray(g) for g in np.array_split(np.arange(n), result.n_ee)]


def group_label(result: Result, i: int) -> str:
    """The arm of joint group ``i``: its end effector, or "other joints" past them."""
    ees = names(result)
    return f"arm {ees[i]}" if i < len(ees) else "other joints"


def joint_names(result: Result) -> list[str]:
    """Joint names from the info, or ``q0``, ``q1``, ... when it has none (or too few)."""
    n = result.tau.shape[1]
    found = [str(s) for s in result.info.get("joint_names", ())]
    return found if len(found) == n else [f"q{j}" for j in range(n)]


def transient(result: Result) -> float | None:
    """The transient duration [s], or None when the info has none."""
    value = result.info.get("transient")
    return None if value is None else float(value)


def mark_transient(ax: Any, result: Result) -> None:
    """Draw the end of the transient as a vertical dotted line."""
    end = transient(result)
    if end is not None and end > 0:
        ax.axvline(end, color="0.4", linestyle=":", linewidth=1.2, label="transient")


def title(result: Result, what: str) -> str:
    """A figure title naming the controller when the info has one."""
    controller = result.info.get("controller")
    return f"{what} ({controller})" if controller else what
