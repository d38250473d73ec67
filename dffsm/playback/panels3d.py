"""3-D panels whose labels fit: ticks for each edge's drawn length, then settled by drawing.

matplotlib gives every axis of a 3-D panel the ticks the whole panel's width would
hold, and sets its labels off by a fixed guess: on a short edge (Baxter's 4 cm of x
beside 70 cm of y) the tick labels run into each other, an axis label sits on its tick
labels, and the labels of the edge nearest a neighbouring panel reach into it. A panel
made by :func:`setup` gives each axis the ticks its own edge holds, as drawn
(:func:`tick_space`); once the figure's panels are placed,
:func:`~dffsm.playback.figkit.save_figure` calls :func:`settle`, which draws the panel
and, while its labels still collide or leave its cell, thins the crowded axis, sets the
axis label further off, or draws the box smaller. The fixed margins of the flat panels
(:mod:`~dffsm.playback.figkit`) need no drawing; a 3-D panel's labels go where its
projection puts them, so they are measured: a few draws of one panel, for the figures
that ask for 3-D.
"""

from __future__ import annotations

import functools
import math
import weakref
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["FLATTEST", "ZOOM", "settle", "setup", "tick_space"]

#: No edge of a 3-D panel's box is drawn shorter than this share of the longest: to
#: scale, Baxter's 4 cm of x beside 70 cm of y is an edge too short for any tick label.
FLATTEST = 0.4
#: The box's size in its panel (matplotlib's 1 leaves the labels of the edges beside
#: the panel no room within it).
ZOOM = 0.85
#: A tick label's room along an edge [em]: 3.5 wide (``-0.25``), 1.8 high with its spacing.
_TICK_EM = (3.5, 1.8)
#: The most draws :func:`settle` makes of one panel.
_ROUNDS = 8


@dataclass
class _Fit:
    """What :func:`settle` may change of a panel made by :func:`setup`.

    Attributes:
        size: The tick labels' font size [pt].
        aspect: The box's proportions (x, y, z).
        spacing: Per axis, a tick's room as a multiple of a tick label's.
        zoom: The box's size in the panel.
    """

    size: float
    aspect: tuple[float, float, float]
    spacing: list[float] = field(default_factory=lambda: [1.0, 1.0, 1.0])
    zoom: float = ZOOM


# the panels made by setup, and what settle may change of each
_FITS: weakref.WeakKeyDictionary[Any, _Fit] = weakref.WeakKeyDictionary()


def setup(ax: Any, points: np.ndarray, labels: tuple[str, str, str]) -> None:
    """Scale a 3-D panel's box to its points, label its axes, and fit its ticks to its edges.

    Args:
        ax: The 3-D panel (``projection="3d"``).
        points: What it draws (T x 3), in its data units: the box takes their
            proportions, no edge under :data:`FLATTEST` of the longest.
        labels: The x, y and z axes' labels.
    """
    spans = np.maximum(np.ptp(np.asarray(points, dtype=float), axis=0), 1e-3)
    x, y, z = (float(s) for s in np.maximum(spans, FLATTEST * spans.max()))
    fit = _Fit(size=float(ax.xaxis.majorTicks[0].label1.get_fontsize()), aspect=(x, y, z))
    _FITS[ax] = fit
    ax.set_box_aspect(fit.aspect, zoom=fit.zoom)
    for index, (axis, label) in enumerate(zip((ax.xaxis, ax.yaxis, ax.zaxis), labels, strict=True)):
        axis.set_label_text(label)
        axis.labelpad = fit.size  # [pt]: beyond the tick labels
        # the instance's own estimate, read by its locator (MaxNLocator's nbins="auto")
        axis.get_tick_space = functools.partial(tick_space, ax, index)


def tick_space(ax: Any, index: int) -> int:
    """How many ticks the drawn edge of axis ``index`` of a 3-D panel holds.

    The edge is projected as the panel draws it (its view, its box, its place in the
    figure); a tick label needs the room its box (:data:`_TICK_EM`, times the axis's
    spacing) takes along the edge's direction on the page.

    Args:
        ax: A panel made by :func:`setup`.
        index: 0, 1, 2 for x, y, z.

    Returns:
        The ticks that fit (at least 2).
    """
    from mpl_toolkits.mplot3d import proj3d  # type: ignore[import-untyped]

    fit = _FITS[ax]
    limits = (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d())
    start = [lo for lo, _ in limits]
    end = list(start)
    end[index] = limits[index][1]
    projected = [proj3d.proj_transform(*p, ax.get_proj())[:2] for p in (start, end)]
    (x0, y0), (x1, y1) = ax.transData.transform(projected)
    dx, dy = abs(x1 - x0), abs(y1 - y0)
    length = math.hypot(dx, dy)
    if not length > 0:
        return 2
    em = fit.size * ax.get_figure(root=True).dpi / 72.0 * fit.spacing[index]
    width, height = _TICK_EM[0] * em, _TICK_EM[1] * em
    # along the edge, a label's box is passed after width / |cos| or height / |sin|
    need = min(width * length / dx if dx > 0 else math.inf,
               height * length / dy if dy > 0 else math.inf)  # fmt: skip
    return max(2, int(length // need))


def settle(fig: Any, renderer: Any) -> None:
    """Draw each 3-D panel of ``fig`` made by :func:`setup` until its labels fit.

    Each round draws the panel and reads where its labels went: an axis whose tick
    labels overlap (each other, or another axis's at a corner) gets fewer ticks; an
    axis label on tick labels is set further off; anything beyond the panel's cell
    (into the next panel) shrinks the box. It stops when nothing collides, or after
    :data:`_ROUNDS` draws.

    Args:
        fig: The figure, its panels placed.
        renderer: A renderer of it (text is measured with it).
    """
    for ax in fig.axes:
        fit = _FITS.get(ax)
        if fit is None:
            continue
        cell = ax.get_subplotspec().get_position(fig).transformed(fig.transFigure)
        for _ in range(_ROUNDS):
            crowded, covered, outside = _collisions(ax, renderer, cell)
            if not (crowded or covered or outside):
                break
            for index in crowded:
                fit.spacing[index] *= 1.3
            for index in covered:
                ax_axis = (ax.xaxis, ax.yaxis, ax.zaxis)[index]
                ax_axis.labelpad += 0.6 * fit.size
            if outside:
                fit.zoom *= 0.92
                ax.set_box_aspect(fit.aspect, zoom=fit.zoom)


def _collisions(ax: Any, renderer: Any, cell: Any) -> tuple[set[int], set[int], bool]:
    """``(crowded axes, axes whose label covers tick labels, whether a label leaves the cell)``.

    Draws the panel, which places its ticks and labels.
    """
    ax.draw(renderer)
    axes = (ax.xaxis, ax.yaxis, ax.zaxis)
    ticks = [[t.get_window_extent(renderer) for t in _drawn_tick_labels(axis)] for axis in axes]
    labels = [axis.label.get_window_extent(renderer) if axis.label.get_text() else None
              for axis in axes]  # fmt: skip
    crowded: set[int] = set()
    for i in range(3):
        if any(a.overlaps(b) for k, a in enumerate(ticks[i]) for b in ticks[i][k + 1 :]):
            crowded.add(i)
        for j in range(i + 1, 3):
            if any(a.overlaps(b) for a in ticks[i] for b in ticks[j]):  # at a corner
                crowded.add(i if len(ticks[i]) >= len(ticks[j]) else j)
    every_tick = [box for boxes in ticks for box in boxes]
    covered = {i for i, box in enumerate(labels) if box is not None and (
        any(box.overlaps(t) for t in every_tick)
        or any(other is not None and j != i and box.overlaps(other)
               for j, other in enumerate(labels)))}  # fmt: skip
    shown = every_tick + [box for box in labels if box is not None]
    legend = ax.get_legend()
    if legend is not None:
        shown.append(legend.get_window_extent(renderer))
    outside = any(not _within(box, cell) for box in shown)
    return crowded, covered, outside


def _drawn_tick_labels(axis: Any) -> list[Any]:
    """The tick labels a 3-D axis drew (within its view), where it drew them.

    Asking the axis for its tick labels would place them again, as a flat axis's.
    """
    lo, hi = sorted(axis.get_view_interval())
    ticks = axis.majorTicks[: len(axis.get_majorticklocs())]
    return [t.label1 for t in ticks if lo <= t.get_loc() <= hi and t.label1.get_text()]


def _within(box: Any, cell: Any) -> bool:
    """Whether a drawn box lies within a panel's cell (a pixel of slack)."""
    return bool(
        box.x0 >= cell.x0 - 1 and box.x1 <= cell.x1 + 1
        and box.y0 >= cell.y0 - 1 and box.y1 <= cell.y1 + 1
    )  # fmt: skip
