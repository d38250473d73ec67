"""Replay results in meshcat: the robot's URDF visuals, the paths, the traces, the base and CoM.

A :class:`Scene` is built from a :class:`~dffsm.results.Result`: the robot is
rebuilt from the scenario stored in the result (:func:`robot_for_result`), its
visual geometry is loaded through Pinocchio's
:class:`pinocchio.visualize.MeshcatVisualizer` (:func:`robot_visualizer`), and
the run becomes one meshcat animation, decimated to a display frame rate
(:func:`frame_indices`). Beside the robot the scene holds the desired paths
(faint lines), the actual end-effector traces (growing as the run plays), the
moving desired points, the base frame (a triad) and the system centre of mass
with a cross-hair at its start: at zero momentum it must stay put.

Two ways to look at it:

* :func:`show` (``dffsm view DIR``) starts a meshcat server on loopback in a
  child process (:class:`LiveViewer`), prints its URL and serves the animation
  with meshcat's play / pause / scrub controls until Ctrl-C.
* :func:`to_html` (``dffsm export DIR --html FILE``) writes one self-contained
  HTML file that plays offline: meshcat's viewer script and the scene
  (gzip-compressed, identical meshes stored once) are embedded, nothing is
  fetched from the network.

meshcat is imported lazily; without it these functions raise
:class:`ViewerError` with an install hint.
"""

from __future__ import annotations

import atexit
import base64
import functools
import gzip
import html
import math
import os
import re
import select
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import uuid
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path
from string import Template
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from ..exceptions import DffsmError, InvalidParameterError
from ..results import Result, ResultError, write_atomic

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = [
    "EXPORT_FPS",
    "LIVE_FPS",
    "LiveViewer",
    "PortInUseError",
    "RobotMismatchError",
    "Scene",
    "ViewerError",
    "build_scene",
    "check_result_robot",
    "frame_indices",
    "robot_for_result",
    "robot_visualizer",
    "scene_html",
    "show",
    "to_html",
]

#: Default display rates [frames/s]: the HTML export (file size) and the live viewer.
EXPORT_FPS = 30.0
LIVE_FPS = 60.0

_INSTALL_HINT = "pip install 'dffsm[viz]' (or: pip install meshcat)"
_BLOB_MARK = "@@dffsm-blob:"
_LOOP_REPEAT = 2201  # THREE.LoopRepeat
_BACKGROUND = ((0.10, 0.11, 0.15), (0.015, 0.017, 0.025))  # top, bottom (RGB 0-1)
#: Per end effector: actual trace colour (cycled for more than four).
_TRACE_COLOURS = (0x36C5F0, 0xFFB02E, 0x7EE787, 0xFF7EB6)
_DESIRED_COLOUR = 0xE8EAF0
_COM_COLOUR = 0xFF4FD8
_AXIS_COLOURS = (0xFF4D4D, 0x4DFF6A, 0x4D8DFF)


class ViewerError(DffsmError):
    """The viewer cannot run: meshcat missing, or its server failed or stopped."""


class PortInUseError(ViewerError):
    """The web port asked for is taken.

    Attributes:
        port: The port number.
    """

    def __init__(self, port: int) -> None:
        """Build the message from the port."""
        super().__init__(
            f"port {port} on 127.0.0.1 is already in use (another viewer or web server?); "
            "pick another one with --port, or leave --port out to take a free one"
        )
        self.port = port


class RobotMismatchError(DffsmError):
    """A result whose arrays do not fit the robot it names (or the one given).

    Attributes:
        robot: The robot's source.
    """

    def __init__(self, robot: str, why: str) -> None:
        """Build the message from the robot and the mismatch."""
        super().__init__(f"result is from another robot: {why} (robot {robot})")
        self.robot = robot


# ----------------------------------------------------------------------------- meshcat access
def _meshcat() -> Any:
    """Import meshcat (and its geometry module), or say how to install it."""
    try:
        with warnings.catch_warnings():  # meshcat's server module imports a deprecated zmq API
            warnings.simplefilter("ignore", DeprecationWarning)
            import meshcat
            import meshcat.geometry  # noqa: F401
            import meshcat.servers.zmqserver  # noqa: F401
    except ImportError as exc:
        raise ViewerError(
            f"the viewer needs meshcat, which is not installed: {_INSTALL_HINT}"
        ) from exc
    return meshcat


def _pinocchio_visualizer_class() -> Any:
    _meshcat()
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer


def _packb(obj: Any) -> bytes:
    import umsgpack

    return bytes(umsgpack.packb(obj))


def _f32(a: np.ndarray) -> Any:
    """A float32 array as msgpack-lite's Float32Array extension (meshcat's encoding)."""
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype="<f4").tobytes())


class _Recorder:
    """A meshcat window that keeps the lowered commands instead of sending them."""

    def __init__(self) -> None:
        self.commands: list[dict[str, Any]] = []

    def send(self, command: Any) -> None:
        self.commands.append(command.lower())


class _PoseCapture:
    """Stands in for the meshcat visualizer while Pinocchio displays one configuration.

    ``MeshcatVisualizer.display`` calls ``viewer[name].set_transform(T)`` per
    geometry; this keeps ``T`` per node name.
    """

    def __init__(self) -> None:
        self.poses: dict[str, list[np.ndarray]] = {}

    def __getitem__(self, name: str) -> _PoseNode:
        return _PoseNode(self, name)


@dataclass
class _PoseNode:
    capture: _PoseCapture
    name: str

    def set_transform(self, matrix: np.ndarray) -> None:
        self.capture.poses.setdefault(self.name, []).append(np.array(matrix, dtype=float))

    def set_property(self, key: str, value: Any) -> None:
        """Ignored (display only sets transforms)."""


# ----------------------------------------------------------------------------- robot
def _resolve(base: Path, path: str) -> str:
    candidate = base / path
    return str(candidate) if candidate.exists() else path


def robot_for_result(result: Result) -> FreeFloatingRobot:
    """Rebuild the robot that produced a result, as the plant saw it.

    The robot comes from ``result.info["scenario"]["robot"]`` (its path resolved
    against the scenario file's folder, as :func:`dffsm.simulate` does); the
    plant's mass, inertia and length scales are applied, so that the centre of
    mass and the end-effector positions are the plant's.

    Args:
        result: A result written by ``dffsm run`` or :func:`dffsm.simulate`.

    Returns:
        The robot (position task).

    Raises:
        ResultError: If the result does not say which robot it is from, or the
            robot cannot be loaded.
        RobotMismatchError: If the result's arrays do not fit that robot.
    """
    from ..model.robot import load_robot
    from ..scenario import expand_scales

    scenario = result.info.get("scenario")
    rc = scenario.get("robot") if isinstance(scenario, Mapping) else None
    if not isinstance(rc, Mapping) or "path" not in rc:
        raise ResultError(
            "the result does not say which robot it is from (info['scenario']['robot'] is "
            "missing); write it with `dffsm run`",
            "<result>",
        )
    assert isinstance(scenario, Mapping)
    source = str(scenario.get("source") or "")
    base = Path(source).parent if source else Path(".")
    path = _resolve(base, str(rc["path"]))
    xacro_args = dict(rc.get("xacro_args") or {})
    try:
        robot = load_robot(
            path,
            root=rc.get("root"),
            end_effectors=tuple(rc.get("end_effectors") or ("a_ee", "b_ee")),
            task="position",
            xacro_args=xacro_args or None,
        )
    except DffsmError as exc:
        raise ResultError(f"cannot rebuild the robot of this result ({path}): {exc}", path) from exc
    plant = scenario.get("plant") if isinstance(scenario.get("plant"), Mapping) else {}
    assert isinstance(plant, Mapping)
    scales = {
        key: expand_scales(plant.get(key, 1.0), robot.body_names, f"plant.{key}")
        for key in ("mass_scale", "inertia_scale", "length_scale")
    }
    if any(isinstance(v, Mapping) or float(v) != 1.0 for v in scales.values()):
        robot = robot.perturbed(**scales)
    check_result_robot(result, robot)
    return robot


def check_result_robot(result: Result, robot: FreeFloatingRobot) -> None:
    """Check that a result's arrays come from ``robot``.

    Compares the configuration width with ``nq``, the end-effector names, the
    task width and the end-effector positions at the first tick (1 mm).

    Args:
        result: The result.
        robot: The robot.

    Raises:
        RobotMismatchError: On any mismatch.
    """
    name = robot.source
    nq = result.q.shape[1] if result.q.ndim == 2 else -1
    if nq != robot.nq:
        raise RobotMismatchError(
            name, f"its configurations have {nq} coordinates, the robot has nq = {robot.nq}"
        )
    ees = tuple(result.info.get("end_effectors") or robot.end_effectors)
    if ees != tuple(robot.end_effectors):
        raise RobotMismatchError(
            name,
            f"its end effectors are {', '.join(ees)}, the robot's {', '.join(robot.end_effectors)}",
        )
    if result.x.ndim != 2 or result.x.shape[1] != robot.m:
        raise RobotMismatchError(
            name, f"its task has {result.x.shape[1:]} rows, the robot's position task {robot.m}"
        )
    if len(result.t) and np.all(np.isfinite(result.q[0])):
        gap = float(np.abs(robot.task_position(result.q[0]) - result.x[0]).max())
        if not gap <= 1e-3:
            raise RobotMismatchError(
                name,
                f"its end-effector positions at t = {result.t[0]:g} s are {gap * 1e3:.1f} mm "
                "away from the robot's forward kinematics",
            )


def _package_dirs(robot: FreeFloatingRobot) -> list[str]:
    from ..model.description import example_robot_data_dir

    dirs = []
    try:
        dirs.append(str(example_robot_data_dir().parent))
    except DffsmError:
        pass
    src = Path(robot.source)
    if src.is_file():
        dirs += [str(src.parent), str(src.parent.parent)]
    return dirs


def robot_visualizer(robot: FreeFloatingRobot, viewer: Any, root: str = "robot") -> Any:
    """Load a robot's URDF visual geometry into a meshcat viewer through Pinocchio.

    Boxes, cylinders, spheres and meshes (``package://`` URIs resolve against
    example-robot-data's share folder and the robot file's folder) become
    nodes ``<root>/visuals/<geometry name>`` under the viewer.

    Args:
        robot: The robot.
        viewer: A ``meshcat.Visualizer``.
        root: Root node name of the robot in the viewer.

    Returns:
        The ``pinocchio.visualize.MeshcatVisualizer`` (its ``display(q)`` places
        the geometry at a configuration).

    Raises:
        ViewerError: If meshcat is not installed.
        DffsmError: If the visual geometry cannot be read.
    """
    import pinocchio as pin

    visualizer_class = _pinocchio_visualizer_class()
    try:
        visual = pin.buildGeomFromUrdfString(
            robot.model, robot.urdf, pin.GeometryType.VISUAL, package_dirs=_package_dirs(robot)
        )
    except (RuntimeError, ValueError) as exc:
        raise DffsmError(f"cannot read the visual geometry of {robot.source}: {exc}") from exc
    viz = visualizer_class(robot.model, None, visual)
    viz.initViewer(viewer=viewer)
    viz.loadViewerModel(rootNodeName=root)
    return viz


# ----------------------------------------------------------------------------- frames
def _check_rates(fps: float, speed: float) -> None:
    if not (math.isfinite(fps) and 0.0 < fps <= 240.0):
        raise InvalidParameterError("fps", fps, "the display rate must be in (0, 240] frames/s")
    if not (math.isfinite(speed) and 0.0 < speed <= 1e4):
        raise InvalidParameterError("speed", speed, "the speed factor must be in (0, 1e4]")


def frame_indices(t: np.ndarray, fps: float = EXPORT_FPS, speed: float = 1.0) -> np.ndarray:
    """Ticks shown as animation frames: one every ``speed / fps`` simulated seconds.

    The frame grid starts at the first tick; each grid time takes the nearest
    tick, repeats are dropped, and the last tick is always included.

    Args:
        t: Tick times (N) [s], increasing.
        fps: Display rate [frames/s].
        speed: Playback speed (1 = real time, 2 = twice as fast).

    Returns:
        Increasing tick indices.

    Raises:
        InvalidParameterError: If ``fps`` or ``speed`` is out of range.
        ResultError: If there are no ticks.
    """
    _check_rates(fps, speed)
    t = np.asarray(t, dtype=float)
    if t.size == 0:
        raise ResultError("the result has no ticks to show", "<result>")
    step = speed / fps
    n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    targets = t[0] + step * np.arange(n)
    hi = np.clip(np.searchsorted(t, targets), 0, t.size - 1)
    lo = np.clip(hi - 1, 0, t.size - 1)
    idx = np.where(np.abs(t[lo] - targets) <= np.abs(t[hi] - targets), lo, hi)
    return np.unique(np.append(idx, t.size - 1))


# ----------------------------------------------------------------------------- scene objects
def _uuid() -> str:
    return str(uuid.uuid4())


def _column_major(T: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(T, dtype=float).flatten(order="F")]


def _material(
    kind: str, colour: int, *, opacity: float = 1.0, on_top: bool = False, **extra: Any
) -> dict[str, Any]:
    mat: dict[str, Any] = {
        "uuid": _uuid(),
        "type": kind,
        "color": int(colour),
        "transparent": opacity < 1.0 or on_top,
        "opacity": float(opacity),
        "depthTest": not on_top,
        "depthWrite": not on_top,
    }
    mat.update(extra)
    return mat


def _points_geometry(points: np.ndarray) -> dict[str, Any]:
    return {
        "uuid": _uuid(),
        "type": "BufferGeometry",
        "data": {
            "attributes": {
                "position": {
                    "itemSize": 3,
                    "type": "Float32Array",
                    "array": _f32(np.asarray(points, dtype=float).reshape(-1, 3)),
                    "normalized": False,
                }
            }
        },
    }


def _sphere_geometry(radius: float) -> dict[str, Any]:
    return {
        "uuid": _uuid(),
        "type": "SphereGeometry",
        "radius": float(radius),
        "widthSegments": 24,
        "heightSegments": 16,
    }


def _cylinder_geometry(r_top: float, r_bottom: float, height: float) -> dict[str, Any]:
    return {
        "uuid": _uuid(),
        "type": "CylinderGeometry",
        "radiusTop": float(r_top),
        "radiusBottom": float(r_bottom),
        "height": float(height),
        "radialSegments": 16,
    }


@dataclass
class _Obj:
    """A three.js object (JSON) with its geometry, material and children."""

    kind: str
    geometry: dict[str, Any] | None = None
    material: dict[str, Any] | None = None
    matrix: np.ndarray | None = None
    render_order: int = 0
    user_data: dict[str, Any] | None = None
    children: list[_Obj] = field(default_factory=list)

    def lower(self, geometries: list[dict[str, Any]], materials: list[dict[str, Any]]) -> dict:
        out: dict[str, Any] = {"uuid": _uuid(), "type": self.kind}
        if self.geometry is not None:
            if all(g["uuid"] != self.geometry["uuid"] for g in geometries):
                geometries.append(self.geometry)
            out["geometry"] = self.geometry["uuid"]
        if self.material is not None:
            materials.append(self.material)
            out["material"] = self.material["uuid"]
        if self.matrix is not None:
            out["matrix"] = _column_major(self.matrix)
        if self.render_order:
            out["renderOrder"] = self.render_order
        if self.user_data is not None:
            out["userData"] = self.user_data
        if self.children:
            out["children"] = [c.lower(geometries, materials) for c in self.children]
        return out


def _set_object(path: str, obj: _Obj) -> dict[str, Any]:
    geometries: list[dict[str, Any]] = []
    materials: list[dict[str, Any]] = []
    body = obj.lower(geometries, materials)
    return {
        "type": "set_object",
        "path": path,
        "object": {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": geometries,
            "materials": materials,
            "object": body,
        },
    }


def _set_property(path: str, prop: str, value: Any) -> dict[str, Any]:
    return {"type": "set_property", "path": path, "property": prop, "value": value}


def _set_transform(path: str, T: np.ndarray) -> dict[str, Any]:
    return {"type": "set_transform", "path": path, "matrix": _column_major(T)}


def _pose(position: np.ndarray, rotation: np.ndarray | None = None) -> np.ndarray:
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    T[:3, 3] = position
    return T


def _triad(length: float) -> _Obj:
    """Three arrows (x red, y green, z blue), drawn on top of the robot."""
    radius = 0.035 * length
    head = 0.22 * length
    shaft = length - head
    # three.js cylinders run along their local y axis
    to_axis = (
        np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),  # y -> x
        np.eye(3),
        np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),  # y -> z
    )
    children = []
    for k in range(3):
        R = to_axis[k]
        axis = R[:, 1]
        for geom, centre in (
            (_cylinder_geometry(radius, radius, shaft), 0.5 * shaft),
            (_cylinder_geometry(0.0, 2.6 * radius, head), shaft + 0.5 * head),
        ):
            children.append(
                _Obj(
                    "Mesh",
                    geom,
                    _material("MeshBasicMaterial", _AXIS_COLOURS[k], on_top=True),
                    matrix=_pose(centre * axis, R),
                    render_order=20,
                )
            )
    return _Obj("Group", children=children)


def _crosshair(size: float, colour: int) -> _Obj:
    pts = []
    for k in range(3):
        e = np.zeros(3)
        e[k] = size
        pts += [-e, e]
    return _Obj(
        "LineSegments",
        _points_geometry(np.array(pts)),
        _material("LineBasicMaterial", colour, opacity=0.8, on_top=True),
        render_order=21,
    )


# ----------------------------------------------------------------------------- scene
@dataclass
class Scene:
    """A result as meshcat commands: the set-up, one animation, and per-frame poses.

    Attributes:
        commands: Set-up commands (meshcat's lowered form), in order: the robot,
            paths, markers, background, camera, all posed at the first frame.
        animation: The ``set_animation`` command (position and quaternion
            tracks of every moving node).
        times: Simulated time of each frame (F) [s].
        clip_times: Animation time of each frame (F) [s]: ``(times - times[0]) / speed``.
        poses: Node path -> (positions (F, 3) [m], quaternions x, y, z, w (F, 4)).
        scales: Node path -> constant scale (3) of the node.
        visual_nodes: Node paths of the robot's visual geometry.
        fps: Display rate [frames/s].
        speed: Playback speed factor.
        title: What the page shows as its title.
    """

    commands: list[dict[str, Any]]
    animation: dict[str, Any]
    times: np.ndarray
    clip_times: np.ndarray
    poses: dict[str, tuple[np.ndarray, np.ndarray]]
    scales: dict[str, np.ndarray]
    visual_nodes: list[str]
    fps: float
    speed: float
    title: str

    @property
    def n_frames(self) -> int:
        """Number of animation frames."""
        return int(self.times.size)

    def frame(self, j: int) -> list[dict[str, Any]]:
        """``set_transform`` commands that pose every moving node at frame ``j``.

        Args:
            j: Frame index (negative counts from the end).

        Returns:
            The commands.
        """
        from scipy.spatial.transform import Rotation

        out = []
        for path, (pos, quat) in self.poses.items():
            R = Rotation.from_quat(quat[j]).as_matrix() * self.scales[path][None, :]
            out.append(_set_transform(path, _pose(pos[j], R)))
        return out

    def all_commands(self) -> list[dict[str, Any]]:
        """The set-up commands followed by the animation.

        Returns:
            The commands.
        """
        return [*self.commands, self.animation]


def _split_pose(T: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (F, 3), unit quaternions x, y, z, w (F, 4, sign-continuous), scale (3)."""
    from scipy.spatial.transform import Rotation

    scale = np.linalg.norm(T[0, :3, :3], axis=0)
    scale = np.where(scale > 0, scale, 1.0)
    R = T[:, :3, :3] / scale[None, None, :]
    quat = Rotation.from_matrix(R).as_quat()
    flips = np.sign(np.einsum("ij,ij->i", quat[1:], quat[:-1]))
    flips[flips == 0] = 1.0
    quat[1:] *= np.cumprod(flips)[:, None]
    return T[:, :3, 3].copy(), quat, scale


def _track_pair(times: np.ndarray, pos: np.ndarray, quat: np.ndarray) -> list[dict[str, Any]]:
    return [
        {"name": ".position", "type": "vector3", "times": _f32(times), "values": _f32(pos)},
        {"name": ".quaternion", "type": "quaternion", "times": _f32(times), "values": _f32(quat)},
    ]


def _fit_camera(
    points: np.ndarray, centre: np.ndarray, direction: np.ndarray, up: np.ndarray, fov_deg: float
) -> float:
    """Distance [m] from ``centre`` along ``direction`` at which every point is in view."""
    d = direction / np.linalg.norm(direction)
    right = np.cross(-d, up)
    right /= np.linalg.norm(right)
    upv = np.cross(right, -d)
    rel = points - centre
    tan_v = math.tan(math.radians(fov_deg) / 2)
    aspect = 1.5  # a typical browser window; narrower windows crop the sides a little
    need = rel @ d + np.maximum(np.abs(rel @ upv) / tan_v, np.abs(rel @ right) / (tan_v * aspect))
    return float(max(need.max() * 1.1, 0.3))


def build_scene(
    result: Result,
    *,
    fps: float = EXPORT_FPS,
    speed: float = 1.0,
    loop: bool = False,
    play: bool = True,
    robot: FreeFloatingRobot | None = None,
    title: str | None = None,
) -> Scene:
    """Turn a result into meshcat commands and one animation.

    Args:
        result: The run.
        fps: Display rate [frames/s] (frames are decimated to it).
        speed: Playback speed factor (1 = real time).
        loop: Repeat the animation forever.
        play: Start playing as soon as a browser shows the scene.
        robot: The robot (default: rebuilt with :func:`robot_for_result`).
        title: Page title (default: scenario, controller and robot).

    Returns:
        The scene.

    Raises:
        ViewerError: If meshcat is not installed.
        ResultError: If the result is empty or does not name its robot.
        RobotMismatchError: If the result is from another robot.
        InvalidParameterError: If ``fps`` or ``speed`` is out of range.
    """
    import pinocchio as pin

    mc = _meshcat()
    _check_rates(fps, speed)
    if robot is None:
        robot = robot_for_result(result)
    else:
        check_result_robot(result, robot)
    idx = frame_indices(result.t, fps, speed)
    times = np.asarray(result.t[idx], dtype=float)
    clip = (times - times[0]) / speed
    qs = np.asarray(result.q[idx], dtype=float)
    if not np.all(np.isfinite(qs)):
        bad = int(np.argmax(~np.all(np.isfinite(qs), axis=1)))
        qs, times, clip = qs[:bad], times[:bad], clip[:bad]
        if bad == 0:
            raise ResultError("the result's first configuration is not finite", "<result>")

    recorder = _Recorder()
    vis = mc.Visualizer(window=recorder)
    viz = robot_visualizer(robot, vis, root="robot")
    visual_nodes = [
        vis[viz.getViewerNodeName(g, pin.GeometryType.VISUAL)].path.lower()
        for g in viz.visual_model.geometryObjects
    ]

    # robot poses through Pinocchio's display(q), captured per frame
    capture = _PoseCapture()
    viz.viewer = capture
    model = robot.model
    data = model.createData()
    n_frames = len(qs)
    base = np.zeros((n_frames, 4, 4))
    com = np.zeros((n_frames, 3))
    ee = np.zeros((n_frames, len(robot.frame_ids), 3))
    for j, q in enumerate(qs):
        viz.display(q)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        base[j] = data.oMi[1].homogeneous
        com[j] = pin.centerOfMass(model, data, q, False)
        for i, fid in enumerate(robot.frame_ids):
            ee[j, i] = data.oMf[fid].translation
    viz.viewer = vis
    root = vis.path.lower()

    poses: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    scales: dict[str, np.ndarray] = {}
    corners_all = []
    for g in viz.visual_model.geometryObjects:
        name = viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
        path = vis[name].path.lower()
        Ts = np.array(capture.poses[name])
        pos, quat, scale = _split_pose(Ts)
        poses[path], scales[path] = (pos, quat), scale
        try:
            g.geometry.computeLocalAABB()
            box = g.geometry.aabb_local
            lo_l, hi_l = np.array(box.min_), np.array(box.max_)
        except (AttributeError, RuntimeError):
            lo_l = hi_l = np.zeros(3)
        local = np.array(
            [
                [x, y, z]
                for x in (lo_l[0], hi_l[0])
                for y in (lo_l[1], hi_l[1])
                for z in (lo_l[2], hi_l[2])
            ]
        )
        R = Ts[:, :3, :3] / scale[None, None, :]
        corners_all.append((pos[:, None, :] + np.einsum("fij,kj->fki", R, local)).reshape(-1, 3))

    # desired positions (planar tasks: in the end effectors' plane)
    n_ee, dim = len(robot.frame_ids), result.ee_dim
    x_des = np.asarray(result.x_des[idx][:n_frames], dtype=float).reshape(n_frames, n_ee, dim)
    desired = ee.copy()
    desired[:, :, :dim] = x_des[:, :, :3]
    planar = robot.root == "planar"

    points = np.concatenate([*corners_all, ee.reshape(-1, 3), desired.reshape(-1, 3), com])
    lo, hi = points.min(axis=0), points.max(axis=0)
    extent = float(np.linalg.norm(hi - lo)) or 1.0

    # the scene: dark, no grid, no origin axes
    viz.setBackgroundColor(col_top=list(_BACKGROUND[0]), col_bot=list(_BACKGROUND[1]))
    cmds = list(recorder.commands)
    cmds += [_set_property("/Grid", "visible", False), _set_property("/Axes", "visible", False)]

    on_top = True  # paths and traces stay visible through the links (the arms hide them)
    names = list(robot.end_effectors)
    for i, name in enumerate(names):
        colour = _TRACE_COLOURS[i % len(_TRACE_COLOURS)]
        cmds.append(
            _set_object(
                f"{root}/paths/{name}",
                _Obj(
                    "Line",
                    _points_geometry(desired[:, i]),
                    _material("LineBasicMaterial", _DESIRED_COLOUR, opacity=0.45, on_top=on_top),
                    render_order=15,
                ),
            )
        )
        # the trace grows as the run plays (the page sets its draw range from the
        # animation time); points of a few pixels make it thicker than WebGL's 1 px lines
        trace = _points_geometry(ee[:, i])
        trace_data = {"dffsm_trace": {"times": [float(c) for c in clip]}}
        cmds.append(
            _set_object(
                f"{root}/traces/{name}",
                _Obj(
                    "Group",
                    children=[
                        _Obj(
                            "Line",
                            trace,
                            _material("LineBasicMaterial", colour, on_top=on_top),
                            render_order=16,
                            user_data=trace_data,
                        ),
                        _Obj(
                            "Points",
                            trace,
                            _material(
                                "PointsMaterial",
                                colour,
                                on_top=on_top,
                                size=3.0,
                                sizeAttenuation=False,
                            ),
                            render_order=16,
                            user_data=trace_data,
                        ),
                    ],
                ),
            )
        )
        cmds.append(
            _set_object(
                f"{root}/targets/{name}",
                _Obj(
                    "Mesh",
                    _sphere_geometry(0.006 * extent),
                    _material("MeshBasicMaterial", _DESIRED_COLOUR, opacity=0.9, on_top=True),
                    render_order=17,
                ),
            )
        )
        tpos = desired[:, i]
        poses[f"{root}/targets/{name}"] = (tpos, np.tile([0.0, 0.0, 0.0, 1.0], (n_frames, 1)))
        scales[f"{root}/targets/{name}"] = np.ones(3)

    # base frame: sized from the base body's geometry
    base_geoms = [k for k, g in enumerate(viz.visual_model.geometryObjects) if g.parentJoint == 1]
    if base_geoms:
        c0 = np.concatenate([corners_all[k][:8] for k in base_geoms])
        half = 0.5 * float((c0.max(axis=0) - c0.min(axis=0)).max())
        length = max(0.7 * half, 0.05 * extent)
    else:
        length = 0.1 * extent
    cmds.append(_set_object(f"{root}/base_frame", _triad(length)))
    bpos, bquat, _ = _split_pose(base)
    poses[f"{root}/base_frame"], scales[f"{root}/base_frame"] = (bpos, bquat), np.ones(3)

    # centre of mass: a marker that moves with it, a cross-hair where it started
    cmds.append(
        _set_object(
            f"{root}/com",
            _Obj(
                "Mesh",
                _sphere_geometry(0.012 * extent),
                _material("MeshBasicMaterial", _COM_COLOUR, on_top=True),
                render_order=22,
            ),
        )
    )
    poses[f"{root}/com"] = (com, np.tile([0.0, 0.0, 0.0, 1.0], (n_frames, 1)))
    scales[f"{root}/com"] = np.ones(3)
    cmds.append(_set_object(f"{root}/com_start", _crosshair(0.035 * extent, _COM_COLOUR)))
    cmds.append(_set_transform(f"{root}/com_start", _pose(com[0])))

    # what the page's time readout and legend need
    info = result.info
    scen = info.get("scenario") if isinstance(info.get("scenario"), Mapping) else {}
    assert isinstance(scen, Mapping)
    robot_name = Path(str(info.get("robot", robot.source))).name
    if title is None:
        parts = [str(scen.get("name") or ""), str(info.get("controller") or ""), robot_name]
        title = " \u00b7 ".join(p for p in parts if p) or "dffsm result"
    drift = float(np.linalg.norm(com - com[0], axis=1).max())
    hud = {
        "title": title,
        "t0": float(times[0]),
        "t1": float(times[-1]),
        "speed": float(speed),
        "fps": float(fps),
        "frames": int(n_frames),
        "diverged": str(info.get("diverged") or ""),
        "com_drift_m": drift,
        "legend": [
            *[
                {"colour": f"#{_TRACE_COLOURS[i % 4]:06x}", "label": f"{n} actual"}
                for i, n in enumerate(names)
            ],
            {"colour": f"#{_DESIRED_COLOUR:06x}", "label": "desired path / point"},
            {"colour": f"#{_COM_COLOUR:06x}", "label": "centre of mass (+ start)"},
            {"colour": "#ff4d4d", "label": "base frame x y z"},
        ],
    }

    # camera: top-down for a planar robot, else from the arms' side, raised
    fov = 40.0
    centre = 0.5 * (lo + hi)
    if planar:
        direction, up = np.array([0.0, -1e-3, 1.0]), np.array([0.0, 1.0, 0.0])
    else:
        h = ee[0].mean(axis=0) - base[0, :3, 3]
        h[2] = 0.0
        if np.linalg.norm(h) < 1e-6:
            h = np.array([1.0, -1.0, 0.0])
        h /= np.linalg.norm(h)
        side = np.cross(np.array([0.0, 0.0, 1.0]), h)
        direction, up = h + 0.45 * side + np.array([0.0, 0.0, 0.75]), np.array([0.0, 0.0, 1.0])
    direction = direction / np.linalg.norm(direction)
    step = max(1, len(points) // 20000)
    dist = _fit_camera(points[::step], centre, direction, up, fov)
    eye = centre + dist * direction
    hud["camera_target"] = [float(v) for v in centre]
    cmds.append(_set_object(f"{root}/info", _Obj("Object3D", user_data={"dffsm_info": hud})))
    cmds += [
        # meshcat's camera node is Y-up and its orbit controls turn about the world
        # origin; with /Cameras/default at the origin, camera coordinates are
        # (x, z, -y) of the world's, and the page moves the orbit target to the centre
        _set_property(
            "/Cameras/default/rotated/<object>",
            "position",
            [float(eye[0]), float(eye[2]), float(-eye[1])],
        ),
        _set_property("/Cameras/default/rotated/<object>", "fov", fov),
        _set_property("/Cameras/default/rotated/<object>", "far", max(100.0, 10.0 * dist)),
    ]

    animation = {
        "type": "set_animation",
        "path": "/animation",
        "animations": [
            {
                "path": path,
                "clip": {"fps": 1.0, "name": "default", "tracks": _track_pair(clip, pos, quat)},
            }
            for path, (pos, quat) in poses.items()
        ],
        "options": {
            "play": bool(play),
            "repetitions": math.inf if loop else 1,
            "loopMode": _LOOP_REPEAT,
            "clampWhenFinished": True,
        },
    }
    scene = Scene(
        commands=cmds,
        animation=animation,
        times=times,
        clip_times=clip,
        poses=poses,
        scales=scales,
        visual_nodes=visual_nodes,
        fps=float(fps),
        speed=float(speed),
        title=title,
    )
    scene.commands += scene.frame(0)  # every moving node at the first frame
    return scene


# ----------------------------------------------------------------------------- page
# The page (assets/page.html) is a string.Template; its $name placeholders are
# filled by _page only, each with a value of a known kind: $title plain text,
# HTML-escaped here; $css, $hud_js, $boot_js the package's own asset files,
# inlined in <style> / <script>; $viewer_script, $payload HTML elements built by
# the callers. Substituted text is not scanned for placeholders again.
#: The asset files, in ``dffsm/playback/assets/`` (package data, shipped in the wheel).
PAGE_TEMPLATE = "page.html"
STYLESHEET = "viewer.css"
HUD_SCRIPT = "hud.js"
EMBEDDED_BOOT = "boot_embedded.js"
LIVE_BOOT = "boot_live.js"


@functools.cache
def _asset(name: str) -> str:
    """The text of an asset file (read once per process)."""
    return (files("dffsm.playback") / "assets" / name).read_text(encoding="utf-8")


def _inline(name: str, end_tag: str) -> str:
    """An asset to inline in an element, which its text must not close early."""
    text = _asset(name)
    if end_tag in text.lower():
        raise ViewerError(f"the asset {name} contains {end_tag!r} and cannot be inlined")
    return text


def _page(title: str, viewer_script: str, boot: str, payload: str = "") -> str:
    """The page, from the template.

    Args:
        title: Page title (plain text).
        viewer_script: The ``<script>`` element(s) that define ``MeshCat``.
        boot: Asset name of the script that loads the scene (:data:`EMBEDDED_BOOT`
            or :data:`LIVE_BOOT`).
        payload: HTML placed before the boot script (the embedded scene), or "".

    Returns:
        The HTML text.

    Raises:
        ViewerError: If an asset would close its element early.
    """
    return Template(_asset(PAGE_TEMPLATE)).substitute(
        title=html.escape(title),
        css=_inline(STYLESHEET, "</style"),
        hud_js=_inline(HUD_SCRIPT, "</script"),
        viewer_script=viewer_script,
        payload=payload,
        boot_js=_inline(boot, "</script"),
    )


def _viewer_js() -> str:
    mc = _meshcat()
    path = Path(mc.__file__).parent / "viewer" / "dist" / "main.min.js"
    if not path.is_file():
        raise ViewerError(f"meshcat's viewer script is missing: {path}; reinstall meshcat")
    return path.read_text(encoding="utf-8").replace("</script", "<\\/script")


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
        packed.append(_packb(dict(cmd)))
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

    Args:
        scene: The scene.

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
    return _page(scene.title, f"<script>{_viewer_js()}</script>", EMBEDDED_BOOT, payload)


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
    scene = build_scene(result, fps=fps, speed=speed, loop=loop, robot=robot, title=title)
    text = scene_html(scene)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, lambda fh: fh.write(text.encode("utf-8")), binary=True)
    return path


# ----------------------------------------------------------------------------- live viewer
def _check_port_free(port: int) -> None:
    if not 0 < port < 65536:
        raise InvalidParameterError("port", port, "a TCP port is in 1..65535")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            raise PortInUseError(port) from exc


# The child's command line carries data only (the port and the parent's pid):
# _serve_args parses it, nothing from it is ever evaluated as code.
_SERVE_CODE = "import sys; from dffsm.playback.viz import _serve_main; _serve_main(sys.argv[1:])"
_DECIMAL = re.compile(r"[0-9]{1,10}")


def _serve_argv(port: int | None, parent: int) -> list[str]:
    """The server's arguments, as :func:`_serve_args` reads them."""
    return ["None" if port is None else str(int(port)), str(int(parent))]


def _serve_args(argv: Sequence[str]) -> tuple[int | None, int]:
    """Parse the server's command line: a port (or ``None``) and the parent's process id.

    Args:
        argv: The two arguments (decimal digits, or ``None`` for the port).

    Returns:
        The port (None: the first free one) and the parent's process id.

    Raises:
        ValueError: If the arguments are not that.
    """
    if len(argv) != 2:
        raise ValueError(f"expected a port and a parent process id, got {list(argv)!r}")
    port_text, parent_text = argv
    port: int | None = None
    if port_text != "None":
        if not _DECIMAL.fullmatch(port_text) or not 0 < int(port_text) < 65536:
            raise ValueError(f"the port must be None or in 1..65535, got {port_text!r}")
        port = int(port_text)
    if not _DECIMAL.fullmatch(parent_text) or int(parent_text) == 0:
        raise ValueError(f"the parent must be a process id, got {parent_text!r}")
    return port, int(parent_text)


def _serve_main(argv: Sequence[str]) -> None:
    """Child-process entry point: parse the arguments, then :func:`_serve`."""
    _serve(*_serve_args(argv))


def _serve(port: int | None, parent: int) -> None:
    """Run meshcat's server on loopback with the dffsm page (child-process entry point).

    Prints ``zmq_url=...`` and ``web_url=...`` on stdout, then serves until
    terminated or until the parent process is gone.

    Args:
        port: Web port (None: the first free one from 7000).
        parent: The parent's process id.
    """
    import tornado.ioloop
    import tornado.web
    from meshcat.servers import zmqserver as zs

    page = _page("dffsm viewer", '<script src="main.min.js"></script>', LIVE_BOOT)

    class PageHandler(tornado.web.RequestHandler):
        def get(self) -> None:
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.set_header("Cache-Control", "no-store")
            self.write(page)

    class NoIcon(tornado.web.RequestHandler):
        def get(self) -> None:
            self.set_status(204)

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port: int, address: str | None = None, **kwargs: Any) -> Any:
            return super().listen(port, "127.0.0.1", **kwargs)

    class Bridge(zs.ZMQWebSocketBridge):
        def make_app(self) -> tornado.web.Application:
            return LoopbackApplication(
                [
                    (r"/static/(?:index\.html)?", PageHandler),
                    (r"/(?:static/)?favicon\.ico", NoIcon),
                    (
                        r"/static/(.*)",
                        zs.StaticFileHandlerNoCache,
                        {"path": zs.VIEWER_ROOT, "default_filename": zs.VIEWER_HTML},
                    ),
                    (r"/", zs.WebSocketHandler, {"bridge": self}),
                ]
            )

    bridge = Bridge(host="127.0.0.1", port=port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    sys.stdout = sys.stderr

    def watch_parent() -> None:
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 500).start()
    bridge.run()


class LiveViewer:
    """A meshcat server on loopback (a child process) and a client that feeds it.

    Use it as a context manager, or call :meth:`close`: the server process is
    terminated and reaped, none is left behind.

    Attributes:
        url: The page to open in a browser.
        zmq_url: The server's command socket.
        process: The server process.
    """

    def __init__(self, port: int | None = None, *, timeout: float = 30.0) -> None:
        """Start the server and connect to it.

        Args:
            port: Web port on 127.0.0.1 (None: the first free one from 7000).
            timeout: Seconds to wait for the server to start and to answer.

        Raises:
            ViewerError: If meshcat is missing or the server does not start.
            PortInUseError: If ``port`` is taken.
        """
        _meshcat()
        import zmq

        if port is not None:
            _check_port_free(port)
        self._timeout = timeout
        self._closed = False
        self._socket: Any = None
        self._stderr: IO[bytes] = tempfile.TemporaryFile()
        self.process = subprocess.Popen(
            [sys.executable, "-u", "-c", _SERVE_CODE, *_serve_argv(port, os.getpid())],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            start_new_session=True,
        )
        atexit.register(self.close)
        try:
            urls = self._read_urls(port)
        except BaseException:
            self.close()
            raise
        self.zmq_url, self.url = urls["zmq_url"], urls["web_url"]
        self._socket = zmq.Context.instance().socket(zmq.REQ)
        self._socket.setsockopt(zmq.LINGER, 0)
        self._socket.setsockopt(zmq.RCVTIMEO, int(timeout * 1000))
        self._socket.setsockopt(zmq.SNDTIMEO, int(timeout * 1000))
        self._socket.connect(self.zmq_url)

    def _server_error(self) -> str:
        self._stderr.seek(0)
        lines = self._stderr.read().decode("utf-8", "replace").strip().splitlines()
        return lines[-1] if lines else "(no message)"

    def _read_urls(self, port: int | None) -> dict[str, str]:
        assert self.process.stdout is not None
        fd = self.process.stdout.fileno()
        deadline = time.monotonic() + self._timeout
        buf = b""
        urls: dict[str, str] = {}
        while "web_url" not in urls:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerError(f"the meshcat server did not start within {self._timeout:g} s")
            ready, _, _ = select.select([fd], [], [], min(remaining, 0.2))
            chunk = os.read(fd, 4096) if ready else b""
            if ready and not chunk:
                self.process.wait(timeout=self._timeout)
                why = self._server_error()
                if port is not None and "in use" in why.lower():
                    raise PortInUseError(port)
                raise ViewerError(f"the meshcat server exited at start: {why}")
            buf += chunk
            *done, buf = buf.split(b"\n")
            for line in done:
                key, sep, value = line.decode().strip().partition("=")
                if sep and key in ("zmq_url", "web_url"):
                    urls[key] = value
        return urls

    @property
    def running(self) -> bool:
        """Whether the server process is alive."""
        return not self._closed and self.process.poll() is None

    def _request(self, frames: list[bytes]) -> bytes:
        import zmq

        if not self.running:
            raise ViewerError(f"the meshcat server is not running: {self._server_error()}")
        try:
            self._socket.send_multipart(frames)
            return bytes(self._socket.recv())
        except zmq.ZMQError as exc:
            self.close()
            raise ViewerError(f"the meshcat server stopped answering: {exc}") from exc

    def send(self, commands: Iterable[Mapping[str, Any]]) -> None:
        """Send lowered meshcat commands (as :class:`Scene` holds them).

        Args:
            commands: The commands.

        Raises:
            ViewerError: If the server does not accept them.
        """
        for cmd in commands:
            reply = self._request(
                [str(cmd["type"]).encode(), str(cmd.get("path", "")).encode(), _packb(dict(cmd))]
            )
            if reply != b"ok":
                raise ViewerError(f"the meshcat server refused {cmd['type']}: {reply!r}")

    def load(self, scene: Scene) -> None:
        """Replace what the server shows by a scene and its animation.

        Args:
            scene: The scene.
        """
        self.send([{"type": "delete", "path": "/meshcat"}])
        self.send(scene.all_commands())

    def scene_html(self) -> str:
        """What the server holds, as meshcat's static HTML (its ``get_scene``).

        Returns:
            The page text.
        """
        return self._request([b"get_scene"]).decode("utf-8")

    def close(self) -> None:
        """Stop the server and wait for it to exit (idempotent)."""
        if self._closed:
            return
        self._closed = True
        atexit.unregister(self.close)
        if self._socket is not None:
            self._socket.close(linger=0)
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self.process.stdout is not None:
            self.process.stdout.close()
        self._stderr.close()

    def __enter__(self) -> LiveViewer:
        """Return self."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Close."""
        self.close()


def show(
    result: Result,
    *,
    speed: float = 1.0,
    loop: bool = False,
    fps: float = LIVE_FPS,
    port: int | None = None,
    block: bool = True,
    robot: FreeFloatingRobot | None = None,
    log: Callable[[str], None] | None = None,
) -> LiveViewer:
    """Play a result in meshcat, served on loopback.

    Args:
        result: The run.
        speed: Playback speed factor (1 = real time).
        loop: Repeat forever.
        fps: Display rate [frames/s].
        port: Web port on 127.0.0.1 (None: the first free one from 7000).
        block: Serve until Ctrl-C (then stop the server); else return at once
            with the viewer running (close it when done).
        robot: The robot (default: rebuilt from the result's scenario).
        log: Where the URL and hints go (default: standard output, flushed).

    Returns:
        The viewer (closed when ``block``).

    Raises:
        ViewerError: If meshcat is missing or the server fails.
        PortInUseError: If ``port`` is taken.
        RobotMismatchError: If the result is from another robot.
    """
    if log is None:
        log = _say
    scene = build_scene(result, fps=fps, speed=speed, loop=loop, robot=robot)
    viewer = LiveViewer(port)
    try:
        viewer.load(scene)
    except BaseException:
        viewer.close()
        raise
    log(f"meshcat viewer: {viewer.url}")
    log(
        f"  {scene.title}: {scene.n_frames} frames at {scene.fps:g} fps, speed x{scene.speed:g}"
        + (", looping" if loop else "")
    )
    if not block:
        return viewer
    log("  open the URL in a browser (controls: top right); Ctrl-C stops the server")
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, _interrupt)  # `kill` stops it cleanly too
    try:
        while viewer.running:
            time.sleep(0.2)
        raise ViewerError(f"the meshcat server exited: {viewer._server_error()}")
    except KeyboardInterrupt:
        log("stopped")
    finally:
        viewer.close()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    return viewer


def _say(message: str) -> None:
    print(message, flush=True)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt
