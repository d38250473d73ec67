"""What every figure shares: matplotlib on demand, file formats, decimated series, labels.

matplotlib is imported only when a figure is drawn; the figures are
:class:`matplotlib.figure.Figure` objects of their own (:func:`new_figure`),
outside pyplot, so no backend is switched and none stays open. A figure is
written atomically (through a temporary file in the destination folder,
renamed into place) in the format its suffix names (:data:`FORMATS`).

Their panels sit at fixed distances from the edges and from each other, in
inches (:data:`MARGINS_IN`, :data:`GAPS_IN`), instead of where
``tight_layout`` would measure them to fit: measuring draws every tick label
once more, a third of a figure's time. :func:`panel_title` likewise pins a
panel's title above it, where matplotlib would measure the ticks again to
move it clear of them. Rows over a shared time axis close up (no tick labels
between them), and a short panel keeps the y ticks its height holds apart, so
that ``--size`` can make a figure shorter. Measured, once the panels are placed,
are only what cannot be read off text: whether a legend (:func:`legend`) fits its
panel, and where a 3-D panel's projection puts its labels
(:mod:`~dffsm.playback.panels3d`).

A run logs every control tick (60 000 points for the paper's 60 s), far more
than a figure has pixels across. :func:`envelope` keeps, in each of
:data:`ENVELOPE_BUCKETS` equal slices of a series, its smallest and largest
sample, in time order: the drawn band is the one all the samples would draw,
chattering included, at a fraction of the drawing time.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from ..exceptions import DffsmError, InvalidOptionError, InvalidParameterError
from ..files import make_folder, write_atomic
from ..results import Result
from . import DPI, FORMATS

__all__ = [
    "DPI",
    "ENVELOPE_BUCKETS",
    "FORMATS",
    "GAPS_IN",
    "LOG_FLOOR",
    "MARGINS_IN",
    "PNG_COMPRESSION",
    "check_dpi",
    "check_format",
    "envelope",
    "group_label",
    "joint_groups",
    "joint_names",
    "legend",
    "mark_transient",
    "names",
    "new_figure",
    "panel_title",
    "pyplot",
    "save_figure",
    "transient",
]

#: Slices per series in :func:`envelope` (two samples each: a 9 in figure is ~1100 px wide).
ENVELOPE_BUCKETS = 2000
#: Floor of error curves on a log axis [m] (an exact zero has no logarithm).
LOG_FLOOR = 1e-12
#: Room between the panels and the figure's edges [in]: tick labels and an axis
#: label on the left and at the bottom, a panel title at the top, and a line
#: more at the top for a figure title (``suptitle``).
MARGINS_IN = {"left": 0.9, "right": 0.25, "bottom": 0.55, "top": 0.35, "suptitle": 0.35}
#: Room between neighbouring panels [in]: across, the right one's tick labels and
#: axis label; down, the upper one's tick labels and the lower one's title, or where
#: the upper ones show no x tick labels (a shared time axis, labelled at the bottom)
#: the lower one's title only ("titled"), or nothing ("bare").
GAPS_IN = {"across": 0.85, "down": 0.7, "titled": 0.35, "bare": 0.15}
#: zlib level of PNG files: 1 writes them 3x faster than the default 6, 12 % larger.
PNG_COMPRESSION = 1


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
    stays as it is); saving draws it with Agg, or as PDF or SVG, and places
    its panels (:func:`save_figure`).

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


def _place_panels(fig: Any) -> None:
    """Set every grid of panels of ``fig`` to the margins and gaps, widened for long labels.

    The room the y tick labels need is read off their text (the formatter's
    strings, no drawing), so that millimetres about a metre (``0.9875``) do not
    run into the panel to the left; an offset text (``1e-5``) gets a line.
    """
    import matplotlib as mpl
    from matplotlib.gridspec import GridSpec

    # the margins are for 10 pt text: a paper style's smaller fonts need less room, though
    # not in proportion (tick marks and pads keep their length)
    scale = (float(mpl.rcParams["font.size"]) / 10.0) ** 0.5
    margins = {k: v * scale for k, v in MARGINS_IN.items()}
    gaps = {k: v * scale for k, v in GAPS_IN.items()}
    grids = {id(grid): grid for grid in map(_grid_of, fig.axes) if grid is not None}
    if not all(isinstance(grid, GridSpec) for grid in grids.values()):
        fig.tight_layout()  # a grid inside a panel: measured instead (none of dffsm's figures)
        return
    width, height = fig.get_size_inches()
    for grid in grids.values():
        rows, cols = grid.get_geometry()
        ticks, above, below = [0.0] * cols, [False] * rows, [False] * rows
        labelled, titled = [False] * rows, [False] * rows
        panels = [ax for ax in fig.axes if _grid_of(ax) is grid]
        for ax in panels:
            spec = ax.get_subplotspec()
            tick_width, y_offset, x_offset = _label_room(ax)
            ticks[spec.colspan.start] = max(ticks[spec.colspan.start], tick_width)
            above[spec.rowspan.start] |= y_offset
            below[spec.rowspan.stop - 1] |= x_offset
            shows = ax.xaxis.get_tick_params().get("labelbottom", True) or ax.get_xlabel()
            labelled[spec.rowspan.stop - 1] |= bool(shows)
            titled[spec.rowspan.start] |= bool(ax.get_title())
        label, line = _AXIS_LABEL_IN * scale, _OFFSET_IN * scale
        left = max(margins["left"], ticks[0] + label)
        across = max([gaps["across"]] + [w + label + 0.1 * scale for w in ticks[1:]])
        lines = fig.get_suptitle().count("\n") + 1 if fig.get_suptitle() else 0
        top = margins["top"] + margins["suptitle"] * lines
        top += line * above[0]
        bottom = margins["bottom"] + line * below[-1]
        # panels over a shared time axis need no room for tick labels between them: a
        # 7-joint arm's rows keep their height in a short figure
        kind = "down" if any(labelled[:-1]) else "titled" if any(titled[1:]) else "bare"
        down = gaps[kind] + line * (any(above[1:]) + any(below[:-1]))
        right = margins["right"]
        grid.update(
            left=left / width,
            right=1.0 - right / width,
            bottom=bottom / height,
            top=1.0 - top / height,
            wspace=_relative_gap(across, width - left - right, cols),
            hspace=_relative_gap(down, height - top - bottom, rows),
        )
        for ax in panels:  # a grid moves the panels of pyplot's figures only
            ax.set_position(ax.get_subplotspec().get_position(fig))
            _fit_y_ticks(ax, height)


def _fit_y_ticks(ax: Any, height: float) -> None:
    """Give a short panel's y axis no more ticks than its height holds apart.

    matplotlib's own count (a tick per two label heights) still asks for two ticks in
    view, and to get them takes a step so small that the labels of a 0.3 in panel (a
    joint's row in a short figure) run into each other; here a tick has 1.6 label
    heights to itself, and a view that would hold one tick only is widened to the
    ticks about it (two labels at its ends say its scale). Panels taller than 8 label
    heights, log axes and locators chosen by hand keep matplotlib's.

    Args:
        ax: The panel, placed.
        height: The figure's height [in].
    """
    import matplotlib as mpl
    from matplotlib.font_manager import FontProperties
    from matplotlib.ticker import AutoLocator, MaxNLocator

    if hasattr(ax, "zaxis") or ax.get_yscale() != "linear":
        return
    if type(ax.yaxis.get_major_locator()) is not AutoLocator:
        return
    size = FontProperties(size=mpl.rcParams["ytick.labelsize"]).get_size_in_points()
    room = ax.get_position().height * height * 72.0  # [pt]
    if room >= 8 * size:
        return
    locator = MaxNLocator(nbins=max(1, int(room // (1.6 * size))), steps=[1, 2, 2.5, 5, 10],
                          min_n_ticks=1)  # fmt: skip
    lo, hi = sorted(ax.get_ylim())
    ticks = locator.tick_values(lo, hi)  # multiples of its step, one beyond each end
    if np.count_nonzero((ticks >= lo) & (ticks <= hi)) < 2 and len(ticks) >= 2:
        below, above = ticks[ticks <= lo], ticks[ticks >= hi]
        if below.size and above.size:
            ax.set_ylim(below.max(), above.min())
    ax.yaxis.set_major_locator(locator)


def _grid_of(ax: Any) -> Any:
    """The grid a panel was made in (None for an axes placed by hand)."""
    spec = ax.get_subplotspec()
    return None if spec is None else spec.get_gridspec()


#: Room for a y axis's label beside its tick labels [in] (10 pt text, its pad, a margin).
_AXIS_LABEL_IN = 0.3
#: A line for an axis's offset text (``1e-5``, ``+1.234``) [in].
_OFFSET_IN = 0.22
#: Widths of characters in tick labels [em] (DejaVu Sans, matplotlib's default font).
_EM = {".": 0.32, ",": 0.32, "-": 0.84, "\u2212": 0.84, " ": 0.32}


def _label_room(ax: Any) -> tuple[float, bool, bool]:
    """``(width [in], y offset, x offset)``: a panel's y tick labels' room, from their text."""
    import matplotlib as mpl
    from matplotlib.font_manager import FontProperties

    labels, offsets = [], []
    for axis in (ax.yaxis, ax.xaxis):
        lo, hi = sorted(axis.get_view_interval())
        locs = [v for v in axis.get_majorticklocs() if lo <= v <= hi]
        formatter = axis.get_major_formatter()
        shown = formatter.format_ticks(locs) if locs else []
        labels.append(shown)
        offsets.append(bool(getattr(formatter, "get_offset", str)()))
    size = FontProperties(size=mpl.rcParams["ytick.labelsize"]).get_size_in_points()
    ems = max((_ems(text) for text in labels[0]), default=0.0)
    pads = mpl.rcParams["ytick.major.size"] + mpl.rcParams["ytick.major.pad"]
    return (ems * size + pads) / 72.0, offsets[0], offsets[1]


def _ems(text: str) -> float:
    """The width of a tick label [em], mathtext (``$10^{-2}$``) read as its characters."""
    plain = re.sub(r"\\mathdefault|[${}^]", "", text)
    return sum(_EM.get(c, 0.64) for c in plain)


def _wrapped(title: str, width: float) -> str:
    """A figure's title broken into lines that fit its width [in] (a narrow ``--size``).

    Widths are read off the text, as the tick labels' are (:func:`_ems`).
    """
    import matplotlib as mpl
    from matplotlib.font_manager import FontProperties

    size = FontProperties(size=mpl.rcParams["figure.titlesize"]).get_size_in_points()
    room = 0.9 * width * 72.0 / size  # [em]
    lines: list[str] = []
    for word in title.split(" "):
        if lines and _ems(f"{lines[-1]} {word}") <= room:
            lines[-1] = f"{lines[-1]} {word}"
        else:
            lines.append(word)
    return "\n".join(lines)


def _relative_gap(gap: float, span: float, count: int) -> float:
    """A gap between panels as matplotlib takes it: a fraction of the mean panel size.

    ``gap`` inches between ``count`` panels that share ``span`` inches.
    """
    if count < 2:
        return 0.0
    panel = max((span - (count - 1) * gap) / count, 0.1 * span / count)
    return gap / panel


#: The attribute a legend of :func:`legend` keeps its entries and options in: what
#: :func:`_fit_legends` needs to make it again (on the legend, not in a table here: its
#: entries hold their figure, which a table would keep alive).
_REMAKE = "_dffsm_remake"
#: Smaller legend fonts :func:`save_figure` tries when a legend does not fit its panel.
_LEGEND_FONTS = ("x-small", "xx-small")


def legend(ax: Any, handles: Any = None, labels: Any = None, **kwargs: Any) -> Any:
    """A panel's legend that :func:`save_figure` keeps within the panel.

    A legend wider or taller than its panel (long joint names in a column's width,
    an overlay's runs times arms) covers the tick labels beside it; once the panels
    are placed, one that does not fit is made again in other columns, then smaller.

    Args:
        ax: The panel.
        handles: The entries' artists (default: the panel's labelled ones).
        labels: Their labels (default: theirs).
        **kwargs: For :meth:`matplotlib.axes.Axes.legend` (``loc``, ``ncol``, ``fontsize``).

    Returns:
        The legend.
    """
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    elif labels is None:
        labels = [h.get_label() for h in handles]
    made = ax.legend(list(handles), list(labels), **kwargs)
    setattr(made, _REMAKE, (list(handles), list(labels), dict(kwargs)))
    return made


def _fit_legends(fig: Any, renderer: Any) -> None:
    """Make each legend of :func:`legend` that leaves its panel again, so that it fits.

    Tried in turn: the other column counts (1 to 4) at its own font, then at each of
    :data:`_LEGEND_FONTS`; the first that fits is kept, else the one that reaches out
    least (a panel too small for any).
    """
    for ax in fig.axes:
        made = ax.get_legend()
        remake = getattr(made, _REMAKE, None)
        if remake is None or hasattr(ax, "zaxis"):
            continue
        panel = ax.get_window_extent(renderer)
        if _beyond(made.get_window_extent(renderer), panel) == 0:
            continue
        handles, labels, kwargs = remake
        own = int(kwargs.get("ncol", 1))
        counts = [own] + [n for n in range(1, min(len(labels), 4) + 1) if n != own]
        fonts = [kwargs.get("fontsize")] + list(_LEGEND_FONTS)
        best: tuple[float, dict[str, Any]] | None = None
        for font in fonts:
            for ncol in counts:
                tried = {**kwargs, "ncol": ncol, "fontsize": font}
                if font is None:
                    del tried["fontsize"]
                reach = _beyond(ax.legend(handles, labels, **tried).get_window_extent(renderer),
                                panel)  # fmt: skip
                if best is None or reach < best[0]:
                    best = (reach, tried)
                if reach == 0:
                    break
            if best is not None and best[0] == 0:
                break
        if best is not None:
            legend(ax, handles, labels, **best[1])


def _beyond(box: Any, panel: Any) -> float:
    """How far a drawn box reaches beyond a panel [px], summed over its four sides."""
    return float(
        max(0.0, panel.x0 - box.x0 - 1) + max(0.0, box.x1 - panel.x1 - 1)
        + max(0.0, panel.y0 - box.y0 - 1) + max(0.0, box.y1 - panel.y1 - 1)
    )  # fmt: skip


def panel_title(ax: Any, text: str, **kwargs: Any) -> None:
    """Title a panel, pinned just above it.

    Left to itself, matplotlib measures the panel's tick labels at every draw
    to move the title clear of them (a fifth of a figure's time); a panel here
    has its tick labels below and left, so the title never needs to move.

    Args:
        ax: The panel.
        text: The title.
        **kwargs: For :meth:`matplotlib.axes.Axes.set_title` (``fontsize``, ...).
    """
    ax.set_title(text, y=1.0, **kwargs)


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
    """Title ``fig``, write it at ``path`` atomically, and close it.

    A figure without a layout engine (:func:`new_figure`'s) has its panels
    placed :data:`MARGINS_IN` from the edges and :data:`GAPS_IN` apart, then its
    legends fitted to their panels and its 3-D panels settled; one with an
    engine, or laid out already (``fig.tight_layout()``), keeps its layout. (An
    engine makes matplotlib draw the figure twice to save it.) A title wider than
    the figure is broken into lines.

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
            fig.suptitle(_wrapped(title, fig.get_size_inches()[0]))
        if fig.get_layout_engine() is None:
            _place_panels(fig)
            _fit_legends(fig, _renderer(fig))
            if any(hasattr(ax, "zaxis") for ax in fig.axes):  # labels where projected: measured
                from .panels3d import settle

                settle(fig, _renderer(fig))
        options: dict[str, Any] = {"format": fmt, "dpi": dpi}
        if fmt == "png":
            options["pil_kwargs"] = {"compress_level": PNG_COMPRESSION}
        make_folder(path.parent)
        write_atomic(path, lambda fh: fig.savefig(fh, **options), binary=True)
    finally:
        if getattr(fig.canvas, "manager", None) is not None:  # one of pyplot's: let go of it
            pyplot().close(fig)
    return path


def _renderer(fig: Any) -> Any:
    """A renderer to measure ``fig``'s text with: its canvas's, or an Agg canvas's.

    A figure of :func:`new_figure` has a plain canvas, which draws nothing; an Agg
    canvas is given to it (saving as PDF or SVG still switches to that format's).
    """
    get = getattr(fig.canvas, "get_renderer", None)
    if get is None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        get = FigureCanvasAgg(fig).get_renderer
    return get()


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
    t = result.t
    # within the samples only: a short run's (or a window's) axis keeps its own span
    if end is not None and end > 0 and len(t) and t[0] <= end <= t[-1]:
        ax.axvline(end, color="0.4", linestyle=":", linewidth=1.2, label="transient")

