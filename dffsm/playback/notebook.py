"""Results in a Jupyter notebook: the animation inline, and a live viewer that does not block.

:func:`inline` returns an object that Jupyter (or any IPython display) shows
as the self-contained animation of :func:`~dffsm.playback.viz.to_html`, in
an ``<iframe>`` of the cell: nothing is served, the notebook keeps it when
saved. :func:`in_notebook` tells :func:`~dffsm.playback.viz.show` not to
block when it runs in a notebook's kernel; the :class:`~dffsm.playback.viz.LiveViewer`
it returns then displays as an ``<iframe>`` of the server's page.
"""

from __future__ import annotations

import html
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..results import Result
from .export import scene_html
from .frames import EXPORT_FPS
from .scene import build_scene

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = ["InlineAnimation", "in_notebook", "inline", "iframe"]

#: Height of an inline animation or viewer [px].
HEIGHT = 520


def in_notebook() -> bool:
    """Whether this runs in a Jupyter kernel (an IPython shell that is not the terminal one)."""
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def iframe(src: str | None = None, srcdoc: str | None = None, height: int = HEIGHT) -> str:
    """An ``<iframe>`` of a URL or of a whole page, escaped for an attribute.

    Args:
        src: The page's URL.
        srcdoc: The page itself.
        height: Height [px].

    Returns:
        The HTML element.
    """
    attr = (
        f'src="{html.escape(src)}"' if src is not None else f'srcdoc="{html.escape(srcdoc or "")}"'
    )
    return f'<iframe {attr} style="width: 100%; height: {height}px; border: 0"></iframe>'


@dataclass
class InlineAnimation:
    """A result's animation as one page, displayed inline by Jupyter.

    Attributes:
        page: The self-contained HTML page (as ``dffsm export`` writes it).
        title: The scene's title.
        n_frames: Frames in the animation.
    """

    page: str
    title: str
    n_frames: int

    def _repr_html_(self) -> str:
        """The page in an ``<iframe>`` (Jupyter's rich display)."""
        return iframe(srcdoc=self.page)

    def __repr__(self) -> str:
        """A one-line description (outside a notebook)."""
        return f"<InlineAnimation {self.title!r}: {self.n_frames} frames, {len(self.page)} bytes>"


def inline(
    result: Result,
    *,
    fps: float = EXPORT_FPS,
    speed: float = 1.0,
    loop: bool = False,
    robot: FreeFloatingRobot | None = None,
) -> InlineAnimation:
    """A result's animation for a notebook cell (make ``dffsm.viz.inline(result)`` its last line).

    Args:
        result: The run.
        fps: Display rate [frames/s]; frames are decimated to it.
        speed: Playback speed factor (1 = real time).
        loop: Repeat forever.
        robot: The robot (default: rebuilt from the result's scenario).

    Returns:
        The animation (Jupyter displays it; ``.page`` is the HTML text).

    Raises:
        ViewerError: If meshcat is not installed.
        ResultError: If the result is empty or does not name its robot.
    """
    scene = build_scene(result, fps=fps, speed=speed, loop=loop, robot=robot)
    return InlineAnimation(page=scene_html(scene), title=scene.title, n_frames=scene.n_frames)
