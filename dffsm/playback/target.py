"""A capture's target in the scene: a box of its size that moves with ``target_q``.

A capture result (:data:`dffsm.results.CAPTURE_SCHEMA`) logs the target's pose
per tick; the scene draws the target as its contact box (centred on the CoM,
edges outlined so that its spin shows on a plain face) and poses it at the
display frames through the same animation tracks, cut to key frames, as the
robot's links. The box is light grey while free and green from the grasp's
closure on (``info["capture"]["time_s"]``): a discrete colour track on the
box's material, so the change happens at the closure time itself, not at the
display frame after it.

A planar robot moves in the plane of its end effectors; its target is drawn
there too, turned about z only, whatever the log's z and tilt (zero, up to
round-off). A result without a target, or whose target's size cannot be found,
draws nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..results import Result
from .capture import closure_time
from .geometry import _box_geometry, _material, _Obj, _points_geometry, _set_object

__all__ = ["FREE_COLOUR", "HELD_COLOUR", "TargetMotion", "target_motion"]

#: The box's colour while free and once grasped (RGB, 0xRRGGBB).
FREE_COLOUR = 0xC9CED6
HELD_COLOUR = 0x3FD07A
_EDGE_COLOUR = 0x4A505C
#: The box's node and its mesh, which the colour track drives.
NODE = "capture_target"
_MESH = "<object>"


def _rgb(colour: int) -> list[float]:
    """0xRRGGBB as three floats in [0, 1] (three.js colour values)."""
    return [((colour >> s) & 0xFF) / 255.0 for s in (16, 8, 0)]


def _valid_size(value: object) -> np.ndarray | None:
    """Three finite positive edge lengths [m], or None."""
    try:
        size = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    if size.size != 3 or not np.all(np.isfinite(size)) or not np.all(size > 0):
        return None
    return size


def target_size(result: Result) -> np.ndarray | None:
    """The target box's edge lengths (3) [m], from the scenario the result stores.

    A target given by ``target.urdf`` has no ``size`` in the stored scenario (the
    file gives it, and a re-read takes it from there again): the file is read
    from the scenario's folder or the result's. Not found or not readable:
    None, so that the playback shows the run without the box rather than not at all.

    Args:
        result: The run.

    Returns:
        The size, or None.
    """
    scenario = result.info.get("scenario")
    table = scenario.get("target") if isinstance(scenario, Mapping) else None
    if not isinstance(table, Mapping):
        return None
    if "size" in table:
        return _valid_size(table["size"])
    if not table.get("urdf"):
        return None
    from ..exceptions import DffsmError
    from ..scenario.target_urdf import body_from_urdf

    assert isinstance(scenario, Mapping)
    written = Path(str(table["urdf"]))
    source = str(scenario.get("source") or "")
    bases = [Path(source).parent] if source and not source.startswith("<") else []
    if result.folder:
        bases += [Path(result.folder)]
    files = [written] if written.is_absolute() else [base / written for base in bases]
    if result.folder:
        files.append(Path(result.folder) / written.name)  # copied along with the result
    for file in files:
        try:
            if file.is_file():
                return _valid_size(body_from_urdf(str(file), file.parent)["size"])
        except (DffsmError, OSError):
            continue
    return None


def _planar(pos: np.ndarray, quat: np.ndarray, plane_z: np.ndarray) -> None:
    """Put the poses in the robot's plane, in place: z there, turned about z only.

    Args:
        pos: Positions (F, 3) [m].
        quat: Quaternions x, y, z, w (F, 4), unit.
        plane_z: The plane's height per frame (F) [m].
    """
    x, y, z, w = quat.T
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    quat[:] = 0.0
    quat[:, 2], quat[:, 3] = np.sin(yaw / 2), np.cos(yaw / 2)
    pos[:, 2] = plane_z


@dataclass
class TargetMotion:
    """The target at the display frames (F of them).

    Attributes:
        size: The box's edge lengths (3) [m].
        pos: CoM positions (F, 3) [m], world.
        quat: Orientations as quaternions x, y, z, w (F, 4) (three.js's order).
        closed_at: Animation time of the grasp's closure [s] (clip time, simulated
            time over the speed, from the first frame); None if it did not close.
        closed_s: Simulated time of the closure [s]; None if it did not close.
    """

    size: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    closed_at: float | None
    closed_s: float | None

    def corners(self) -> np.ndarray:
        """The box's corners over the run (8 F, 3) [m]: what the camera must see."""
        from scipy.spatial.transform import Rotation

        half = 0.5 * self.size
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        R = Rotation.from_quat(self.quat).as_matrix()
        box = self.pos[:, None, :] + np.einsum("fij,kj->fki", R, local * half)
        return np.asarray(box.reshape(-1, 3))

    @staticmethod
    def node(root: str) -> str:
        """The node path the pose track moves: the box, its outline a child of it."""
        return f"{root}/{NODE}"

    def commands(self, root: str) -> list[dict[str, Any]]:
        """The box and its outline, at ``root/capture_target`` (the node the track poses).

        The outline is a child node: the colour (the animation's and the live
        frames' ``set_property``) drives the box's own material only.
        """
        box = _Obj(
            "Mesh",
            _box_geometry(self.size),
            _material("MeshLambertMaterial", FREE_COLOUR),
        )
        edges = _Obj(
            "LineSegments",
            _points_geometry(_box_edges(1.002 * self.size)),  # just outside: no z-fighting
            _material("LineBasicMaterial", _EDGE_COLOUR),
        )
        return [
            _set_object(self.node(root), box),
            _set_object(f"{self.node(root)}/edges", edges),
        ]

    def colours(self, root: str, clip_end: float) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The box's colour keys: node path -> (clip times (K) [s], RGB (K, 3) in [0, 1]).

        A key at the start, one at the closure (if it closes within the clip)
        and one at the end: the colour clip then lasts as long as the pose
        tracks, so that a looped animation restarts both together.

        Args:
            root: The scene's root node path.
            clip_end: The animation's last time [s].

        Returns:
            One entry (the box's mesh), or none when the grasp did not close
            within the clip.
        """
        if self.closed_at is None or self.closed_at > clip_end:
            return {}  # still free at the last frame shown
        c = max(self.closed_at, 0.0)
        times = [0.0, *([c] if c > 0.0 else []), *([clip_end] if clip_end > c else [])]
        rgb = [_rgb(HELD_COLOUR) if t >= c else _rgb(FREE_COLOUR) for t in times]
        return {f"{self.node(root)}/{_MESH}": (np.array(times), np.array(rgb))}

    def legend(self) -> list[dict[str, str]]:
        """The page's legend rows for the box."""
        rows = [{"colour": f"#{FREE_COLOUR:06x}", "label": "target"}]
        if self.closed_s is not None:
            rows.append(
                {"colour": f"#{HELD_COLOUR:06x}", "label": f"grasped, t = {self.closed_s:.3f} s"}
            )
        return rows


def _box_edges(size: np.ndarray) -> np.ndarray:
    """The 12 edges of a box centred at the origin, as segment end points (24, 3) [m]."""
    half = 0.5 * np.asarray(size, dtype=float)
    pts = []
    for axis in range(3):
        a, b = (k for k in range(3) if k != axis)
        for sa in (-1.0, 1.0):
            for sb in (-1.0, 1.0):
                p = np.zeros(3)
                p[a], p[b] = sa * half[a], sb * half[b]
                lo, hi = p.copy(), p.copy()
                lo[axis], hi[axis] = -half[axis], half[axis]
                pts += [lo, hi]
    return np.array(pts)


def target_motion(
    result: Result,
    idx: np.ndarray,
    times: np.ndarray,
    speed: float,
    ee: np.ndarray,
    planar: bool,
) -> TargetMotion | None:
    """The target at the display frames, or None for a run without one (or without its size).

    Args:
        result: The run.
        idx: The tick of each display frame (at least F of them; a diverged run's
            frames end early, ``times`` says where).
        times: Simulated time of each frame (F) [s].
        speed: Playback speed factor (the clip runs ``speed`` times faster).
        ee: End-effector positions at the frames (F, E, 3) [m]: a planar
            robot's plane is theirs.
        planar: The robot's root is planar.

    Returns:
        The motion.
    """
    if result.target_q is None:
        return None
    size = target_size(result)
    if size is None:
        return None
    n_frames = len(times)
    tq = np.array(result.target_q[idx][:n_frames], dtype=float)
    finite = np.all(np.isfinite(tq), axis=1)
    if not finite[0]:
        return None
    last = np.maximum.accumulate(np.where(finite, np.arange(n_frames), 0))
    tq = tq[last]  # a pose that is not finite: the last finite one
    pos = tq[:, :3].copy()
    quat = tq[:, [4, 5, 6, 3]]  # (w, x, y, z) -> three.js's (x, y, z, w)
    norm = np.linalg.norm(quat, axis=1, keepdims=True)
    quat = np.where(norm > 0, quat / np.where(norm > 0, norm, 1.0), [0.0, 0.0, 0.0, 1.0])
    if planar:
        _planar(pos, quat, ee[:, :, 2].mean(axis=1))
    closed_s = closure_time(result)
    closed_at = None if closed_s is None else (closed_s - float(times[0])) / speed
    return TargetMotion(size=size, pos=pos, quat=quat, closed_at=closed_at, closed_s=closed_s)
