"""How figures are drawn (a style, a size, a plane, a time window) and which runs they overlay.

A figure function takes the runs it draws (:class:`Run`: a label and a
:class:`~dffsm.results.Result`, cut to the window already) and a
:class:`FigureOptions`; one run is the usual figure, several are an overlay
(``dffsm plot A B --labels a,b``). A style (:data:`STYLES`) fixes the width,
the fonts and whether figures have titles: ``screen`` for reading on a
monitor, ``paper`` and ``paper-wide`` for a journal's single (3.5 in) and
double (7.16 in) column, with fonts embedded in PDF (TrueType, not Type 3)
and text as outlines in SVG.

Colours say the same thing in every figure: an arm's colour (:func:`arm_color`)
in the paths and errors, a joint's (:func:`joint_color`) in torques, joint
angles and disturbances; in an overlay a colour is a run's (:func:`run_color`)
and the arms and joints get panels of their own.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import InvalidOptionError, InvalidParameterError
from ..params import is_finite_number
from ..results import Result
from . import DPI
from .errors import OverlayError

__all__ = [
    "PLANES",
    "STYLES",
    "FigureOptions",
    "Run",
    "Style",
    "arm_color",
    "check_runs",
    "figure",
    "joint_color",
    "make_runs",
    "run_color",
    "steady_limits",
    "styled",
]

#: Where ``tracking`` draws the paths: ``auto`` (the coordinate plane nearest the plane
#: each path spans, else that plane itself), a coordinate plane, the path's own plane
#: (its two principal directions), or 3-D axes.
PLANES = ("auto", "xy", "xz", "yz", "path", "3d")


@dataclass(frozen=True)
class Style:
    """A look of the figures.

    Attributes:
        width: Figure width [in]; None: each figure's own (about 9 in).
        font: Font size [pt].
        line: Line width [pt].
        titles: Whether figures carry titles (a paper's captions replace them).
    """

    width: float | None
    font: float
    line: float
    titles: bool


#: The styles by name.
STYLES: dict[str, Style] = {
    "screen": Style(width=None, font=10.0, line=1.5, titles=True),
    "paper": Style(width=3.5, font=7.0, line=0.8, titles=False),
    "paper-wide": Style(width=7.16, font=8.0, line=0.9, titles=False),
}

#: The largest figure side [in]: a poster's width, beyond it a slip of a unit.
MAX_SIZE_IN = 60.0
#: The most pixels a figure's side may have (a PNG of 20000 x 20000 is 1.6 GB in memory).
MAX_PIXELS = 20_000


@dataclass(frozen=True)
class FigureOptions:
    """What every figure of one drawing shares.

    Attributes:
        style: A name of :data:`STYLES`.
        size: ``(width, height)`` [in] for every figure, instead of the style's.
        dpi: Resolution of PNG files [dots per inch].
        plane: Where ``tracking`` draws the paths, one of :data:`PLANES`.
        window: ``(start, end)`` [s]: only this span of each run is drawn.
        spec_in_titles: Name the controller (its registry name or plug-in spec) in
            the titles.
    """

    style: str = "screen"
    size: tuple[float, float] | None = None
    dpi: float = DPI
    plane: str = "auto"
    window: tuple[float, float] | None = None
    spec_in_titles: bool = False

    def __post_init__(self) -> None:
        """Refuse an unknown style or plane, a size, resolution or window out of range."""
        if self.style not in STYLES:
            raise InvalidOptionError("style", self.style, list(STYLES))
        if self.plane not in PLANES:
            raise InvalidOptionError("plane", self.plane, PLANES)
        if not (isinstance(self.dpi, (int, float)) and 10 <= self.dpi <= 2400):
            raise InvalidParameterError("dpi", self.dpi, "a figure's resolution is 10..2400 dpi")
        if self.size is not None and not (
            _pair(self.size) and all(0.5 <= s <= MAX_SIZE_IN for s in self.size)
        ):
            raise InvalidParameterError(
                "size", self.size, f"give a width and a height, each 0.5 to {MAX_SIZE_IN:g} [in]"
            )
        if self.window is not None and not (_pair(self.window) and self.window[0] < self.window[1]):
            raise InvalidParameterError(
                "window", self.window, "give a start and a later end, in seconds (20:60)"
            )
        # the longest side a figure of the style may have [in] (a screen observer of 7-joint
        # arms is 12 in tall; a column's figures are at most about 5 in)
        width = STYLES[self.style].width
        side = max(self.size) if self.size is not None else max(width or 12.0, 5.0)
        if side * self.dpi > MAX_PIXELS:
            raise InvalidParameterError(
                "dpi", self.dpi, f"{side:g} in at {self.dpi:g} dpi is more than {MAX_PIXELS} "
                "pixels a side (a PNG that size takes gigabytes); lower --dpi or --size",
            )  # fmt: skip

    @property
    def look(self) -> Style:
        """The style's settings."""
        return STYLES[self.style]

    def figsize(self, width: float, height: float) -> tuple[float, float]:
        """A figure's size [in]: ``size`` if given, else its own scaled to the style's width.

        A narrower figure keeps more of its height than its width (its panels keep
        room for their labels), so the height scales by the square root.

        Args:
            width: The figure's own width on screen [in].
            height: Its own height [in].
        """
        if self.size is not None:
            return self.size
        target = self.look.width
        if target is None:
            return (width, height)
        return (target, height * math.sqrt(target / width))

    def title(self, result: Result, what: str) -> str | None:
        """A figure's title, or None when the style has none."""
        if not self.look.titles:
            return None
        controller = result.info.get("controller")
        return f"{what} ({controller})" if self.spec_in_titles and controller else what


def _pair(value: object) -> bool:
    """Whether a value is two finite numbers (a tuple or a list)."""
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        return False
    return all(map(is_finite_number, value))


@contextmanager
def styled(options: FigureOptions) -> Iterator[None]:
    """Apply the style's matplotlib settings while a figure is made and saved."""
    import matplotlib as mpl

    look = options.look
    settings: dict[str, Any] = {
        "font.size": look.font,
        "axes.titlesize": look.font,
        "axes.labelsize": look.font,
        "xtick.labelsize": look.font * 0.9,
        "ytick.labelsize": look.font * 0.9,
        "legend.fontsize": look.font * 0.85,
        "lines.linewidth": look.line,
        "pdf.fonttype": 42,  # TrueType, embedded: journals refuse Type 3 fonts
        "ps.fonttype": 42,
        "svg.fonttype": "path",  # text as outlines: the SVG needs no font installed
    }
    with mpl.rc_context(settings):  # type: ignore[arg-type]
        yield


def figure(draw: Callable[..., Any]) -> Callable[..., Any]:
    """Make a figure function ``draw(runs, path, options)`` callable as users call it.

    The decorated function takes a :class:`~dffsm.results.Result` or a list of
    :class:`Run` and ``options`` by default, and draws in the style's settings:
    ``tracking(result, "t.png")`` works as ``tracking(runs, "t.png", options)`` does.
    """

    @functools.wraps(draw)
    def drawn(
        runs: Result | Sequence[Run], path: Any, options: FigureOptions | None = None, **kw: Any
    ) -> Any:
        options = options or FigureOptions()
        given: list[Any] = [runs] if isinstance(runs, Result) else list(runs)
        if not given or isinstance(given[0], Result):  # results, not runs: label and window them
            given = make_runs(given, window=options.window)
        with styled(options):
            return draw(given, path, options, **kw)

    return drawn


@dataclass(frozen=True)
class Run:
    """One result to draw, with its label in an overlay's legend.

    Attributes:
        label: The legend's name for it.
        result: The result (cut to the window already).
    """

    label: str
    result: Result


def make_runs(
    results: Result | Sequence[Result],
    labels: Sequence[str] | None = None,
    window: tuple[float, float] | None = None,
) -> list[Run]:
    """The runs a drawing overlays, labelled, each cut to ``window``, checked alike.

    Args:
        results: One result, or several of the same robot layout.
        labels: One label per result (default: each one's controller, numbered when
            two share one).
        window: ``(start, end)`` [s] to keep of each.

    Returns:
        The runs, in the order given.

    Raises:
        OverlayError: If there is no result, the labels do not match them, the
            window holds no sample of one, or their robot layouts differ.
    """
    items = [results] if isinstance(results, Result) else list(results)
    if not items:
        raise OverlayError("no result to draw")
    if labels is None:
        names = [str(r.info.get("controller") or f"run {k + 1}") for k, r in enumerate(items)]
        labels = [n if names.count(n) == 1 else f"{n} #{k + 1}" for k, n in enumerate(names)]
    labels = [str(label) for label in labels]
    if len(labels) != len(items):
        raise OverlayError(f"{len(labels)} labels for {len(items)} results; give one each")
    runs = [Run(label, _window(r, window, label)) for label, r in zip(labels, items, strict=True)]
    check_runs(runs)
    return runs


def _window(result: Result, window: tuple[float, float] | None, label: str) -> Result:
    if window is None:
        return result
    keep = (result.t >= window[0]) & (result.t <= window[1])
    if not keep.any():
        span = f"{result.t[0]:g} to {result.t[-1]:g} s" if len(result.t) else "no samples"
        raise OverlayError(
            f"the window {window[0]:g}:{window[1]:g} s holds no sample of {label} ({span})"
        )
    return result.rows(keep)


def _layout(result: Result) -> tuple[Any, ...]:
    """What must agree for runs to share figures: arms, task rows, joints, base."""
    names = tuple(result.info.get("end_effectors", ()))
    return (names, result.n_ee, result.ee_dim, result.tau.shape[1], result.q.shape[1])


def check_runs(runs: Sequence[Run]) -> None:
    """Refuse runs of different robot layouts (they cannot share panels).

    Raises:
        OverlayError: Naming the first run that differs and both layouts.
    """
    first = _layout(runs[0].result)
    for run in runs[1:]:
        other = _layout(run.result)
        if other != first:
            what = "end effectors {}, {} of {} rows, {} joints, {} q columns"
            raise OverlayError(
                f"{run.label} is of another robot layout than {runs[0].label}: "
                f"{what.format(*other)} against {what.format(*first)}; overlay runs of one robot"
            )


#: Colours of arms (paths, errors) and of joints (torques, angles, disturbances): tab10.
_TAB10 = [f"C{k}" for k in range(10)]
#: Colours of runs in an overlay: a palette of its own, so a run is never read as an arm.
_RUNS = ["#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d", "#666666"]


def arm_color(i: int) -> str:
    """The colour of arm ``i`` in every figure."""
    return _TAB10[i % len(_TAB10)]


def joint_color(j: int) -> str:
    """The colour of an arm's ``j``-th joint in every figure."""
    return _TAB10[j % len(_TAB10)]


def run_color(k: int) -> str:
    """The colour of run ``k`` of an overlay."""
    return _RUNS[k % len(_RUNS)]


def steady_limits(t: np.ndarray, y: np.ndarray, start: float) -> tuple[float, float] | None:
    """The range of ``y`` after ``start`` (padded 8 %), or None when nothing is after it."""
    after = y[t >= start]
    after = after[np.isfinite(after)]
    if not after.size:
        return None
    lo, hi = float(after.min()), float(after.max())
    pad = 0.08 * (hi - lo) or 0.08 * max(abs(hi), 1e-12)
    return lo - pad, hi + pad
