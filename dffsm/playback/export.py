"""The offline HTML export: one self-contained file with meshcat's viewer and the scene.

The scene's commands are packed into one binary stream (identical mesh files
stored once; :func:`to_html` simplifies the robot's meshes first and the
animation keeps its key frames only), gzip-compressed and base64-embedded in the page; the page's
boot script (``assets/boot_embedded.js``) decompresses and replays them.
Nothing is fetched from the network.
"""

from __future__ import annotations

import base64
import gzip
import struct
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..files import make_folder, write_atomic
from ..results import Result
from .backend import packb
from .frames import EXPORT_FPS
from .meshes import MAX_FACES
from .page import EMBEDDED_BOOT, render_page, viewer_js
from .scene import Scene, build_scene

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = ["scene_html", "to_html"]

# assets/hud.js recognises this prefix in a mesh's data and swaps in the stored text
_BLOB_MARK = "@@dffsm-blob:"


def _payload(commands: Sequence[Mapping[str, Any]]) -> bytes:
    """Commands as one binary stream: the unique mesh texts, then msgpack commands."""
    blobs: dict[str, int] = {}
    packed = []
    for cmd in commands:
        obj = cmd.get("object")
        inner = obj.get("object") if isinstance(obj, Mapping) else None
        if (
            isinstance(inner, Mapping)
            and inner.get("type") == "_meshfile_object"
            and isinstance(inner.get("data"), str)
        ):
            k = blobs.setdefault(inner["data"], len(blobs))
            cmd = {**cmd, "object": {**obj, "object": {**inner, "data": f"{_BLOB_MARK}{k}"}}}  # type: ignore[dict-item]
        packed.append(packb(dict(cmd)))
    out = [struct.pack("<I", len(blobs))]
    for text in blobs:
        data = text.encode("utf-8")
        out += [struct.pack("<I", len(data)), data]
    out.append(struct.pack("<I", len(packed)))
    for p in packed:
        out += [struct.pack("<I", len(p)), p]
    return b"".join(out)


def scene_html(scene: Scene) -> str:
    """A self-contained HTML page that plays the scene offline.

    Returns:
        The page: meshcat's viewer script and the gzip-compressed scene inline.

    Raises:
        ViewerError: If meshcat is not installed.
    """
    data = gzip.compress(_payload(scene.all_commands()), compresslevel=6, mtime=0)
    payload = (
        '<script id="dffsm-payload" type="application/octet-stream" data-encoding="gzip">'
        + base64.b64encode(data).decode("ascii")
        + "</script>"
    )
    return render_page(scene.title, f"<script>{viewer_js()}</script>", EMBEDDED_BOOT, payload)


def to_html(
    result: Result,
    path: str | Path,
    *,
    fps: float = EXPORT_FPS,
    speed: float = 1.0,
    loop: bool = False,
    robot: FreeFloatingRobot | None = None,
    title: str | None = None,
) -> Path:
    """Write a result as one self-contained HTML file that plays offline.

    Args:
        result: The run.
        path: The HTML file (its folder is created if missing); written atomically.
        fps: Display rate [frames/s]; frames are decimated to it.
        speed: Playback speed factor (1 = real time).
        loop: Repeat forever.
        robot: The robot (default: rebuilt from the result's scenario).
        title: Page title.

    Returns:
        The file written.

    Raises:
        ViewerError: If meshcat is not installed.
        ResultError: If the result is empty or does not name its robot.
        RobotMismatchError: If the result is from another robot.
        InvalidParameterError: If ``fps`` or ``speed`` is out of range.
    """
    scene = build_scene(
        result, fps=fps, speed=speed, loop=loop, robot=robot, title=title, mesh_faces=MAX_FACES
    )
    text = scene_html(scene)
    path = Path(path)
    make_folder(path.parent)
    write_atomic(path, lambda fh: fh.write(text.encode("utf-8")), binary=True)
    return path
