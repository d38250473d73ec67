"""A result as a meshcat scene: the robot, the paths and traces, base and CoM, one animation.

:func:`build_scene` rebuilds the robot, poses its URDF visuals at the display
frames through Pinocchio's ``MeshcatVisualizer.display`` (captured, not sent),
and lowers everything to meshcat commands plus one ``set_animation``. What it
adds beside the robot:

* per end effector: the desired path (a faint line), the actual trace (grows
  as the run plays; the page sets its draw range) and the moving desired point;
* the base frame (a triad sized from the base body);
* the system centre of mass, with a cross-hair at its start;
* a capture's target: its box, grey until the grasp closes, then green
  (:mod:`~dffsm.playback.target`);
* the page's readout (title, times, legend) and a camera fitted to the run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..results import Result, ResultError
from .backend import _PoseCapture, _Recorder, meshcat_module
from .frames import EXPORT_FPS, check_rates, frame_indices
from .geometry import (
    _colour_track,
    _crosshair,
    _fit_camera,
    _material,
    _Obj,
    _points_geometry,
    _pose,
    _set_object,
    _set_property,
    _set_transform,
    _sphere_geometry,
    _split_pose,
    _track_pair,
    _triad,
)
from .robot import check_result_robot, robot_for_result, robot_visualizer
from .target import target_motion

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = ["Scene", "build_scene"]

_LOOP_REPEAT = 2201  # THREE.LoopRepeat
_BACKGROUND = ((0.10, 0.11, 0.15), (0.015, 0.017, 0.025))  # top, bottom (RGB 0-1)
#: Per end effector: actual trace colour (cycled for more than four).
_TRACE_COLOURS = (0x36C5F0, 0xFFB02E, 0x7EE787, 0xFF7EB6)
_DESIRED_COLOUR = 0xE8EAF0
_COM_COLOUR = 0xFF4FD8
_NO_TURN = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w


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
        colours: Node path -> (clip times (K) [s], RGB (K, 3) in [0, 1]): a mesh
            whose colour changes (a capture's target at the grasp), each key's
            colour held until the next key.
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
    colours: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    @property
    def n_frames(self) -> int:
        """Ticks shown: one every ``speed / fps`` simulated seconds (:func:`frame_indices`)."""
        return int(self.times.size)

    def frame(self, j: int) -> list[dict[str, Any]]:
        """Commands that pose every moving node at frame ``j`` (and colour what changes colour).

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
        for path, (at, rgb) in self.colours.items():
            k = max(int(np.searchsorted(at, self.clip_times[j], side="right")) - 1, 0)
            out.append(_set_property(path, "color", [*map(float, rgb[k]), 1.0]))
        return out

    def all_commands(self) -> list[dict[str, Any]]:
        """The set-up commands followed by the animation.

        Returns:
            The commands.
        """
        return [*self.commands, self.animation]


@dataclass
class _Motion:
    """What the robot does at the display frames (F frames, E end effectors)."""

    base: np.ndarray  # (F, 4, 4) placement of the base joint
    com: np.ndarray  # (F, 3) system centre of mass
    ee: np.ndarray  # (F, E, 3) end-effector positions
    visuals: dict[str, list[np.ndarray]]  # visual node name -> its placements (F of them)


@dataclass
class _Tracks:
    """The moving nodes: path -> (positions, quaternions), and each one's constant scale."""

    poses: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    scales: dict[str, np.ndarray] = field(default_factory=dict)

    def add(
        self,
        path: str,
        pos: np.ndarray,
        quat: np.ndarray | None = None,
        scale: np.ndarray | None = None,
    ) -> None:
        if quat is None:
            quat = np.tile(_NO_TURN, (len(pos), 1))
        self.poses[path] = (pos, quat)
        self.scales[path] = np.ones(3) if scale is None else scale


def _shown_frames(
    result: Result, fps: float, speed: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Tick indices, simulated and clip times, configurations of the frames shown.

    A diverged run is shown up to its last finite configuration.
    """
    idx = frame_indices(result.t, fps, speed)
    times = np.asarray(result.t[idx], dtype=float)
    clip = (times - times[0]) / speed
    qs = np.asarray(result.q[idx], dtype=float)
    finite = np.all(np.isfinite(qs), axis=1)
    if not finite.all():
        bad = int(np.argmax(~finite))
        if bad == 0:
            raise ResultError("the result's first configuration is not finite", "<result>")
        qs, times, clip = qs[:bad], times[:bad], clip[:bad]
    return idx, times, clip, qs


def _robot_motion(robot: FreeFloatingRobot, viz: Any, qs: np.ndarray) -> _Motion:
    """Run the configurations through Pinocchio (and its visualizer's display, captured)."""
    import pinocchio as pin

    model = robot.model
    data = model.createData()
    n_frames = len(qs)
    motion = _Motion(
        base=np.zeros((n_frames, 4, 4)),
        com=np.zeros((n_frames, 3)),
        ee=np.zeros((n_frames, len(robot.frame_ids), 3)),
        visuals={},
    )
    capture = _PoseCapture()
    viewer, viz.viewer = viz.viewer, capture
    try:
        for j, q in enumerate(qs):
            viz.display(q)
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            motion.base[j] = data.oMi[1].homogeneous
            motion.com[j] = pin.centerOfMass(model, data, q, False)
            for i, fid in enumerate(robot.frame_ids):
                motion.ee[j, i] = data.oMf[fid].translation
    finally:
        viz.viewer = viewer
    motion.visuals = capture.poses
    return motion


def _local_corners(geometry_object: Any) -> np.ndarray:
    """The 8 corners (8, 3) of a geometry's local bounding box (all zero if it has none)."""
    try:
        geometry_object.geometry.computeLocalAABB()
        box = geometry_object.geometry.aabb_local
        lo, hi = np.array(box.min_), np.array(box.max_)
    except (AttributeError, RuntimeError):
        lo = hi = np.zeros(3)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


def _visual_tracks(
    viz: Any, vis: Any, motion: _Motion, tracks: _Tracks
) -> tuple[list[str], list[np.ndarray]]:
    """Add a track per visual geometry; return their node paths and bounding-box corners.

    The corners (8 per frame, (8 F, 3) per geometry) are what the camera must see.
    """
    import pinocchio as pin

    nodes, corners = [], []
    for g in viz.visual_model.geometryObjects:
        name = viz.getViewerNodeName(g, pin.GeometryType.VISUAL)
        path = vis[name].path.lower()
        Ts = np.array(motion.visuals[name])
        pos, quat, scale = _split_pose(Ts)
        tracks.add(path, pos, quat, scale)
        R = Ts[:, :3, :3] / scale[None, None, :]
        box = pos[:, None, :] + np.einsum("fij,kj->fki", R, _local_corners(g))
        nodes.append(path)
        corners.append(box.reshape(-1, 3))
    return nodes, corners


def _desired_points(result: Result, idx: np.ndarray, ee: np.ndarray) -> np.ndarray:
    """Desired end-effector positions (F, E, 3); a planar task's stay in the effectors' plane."""
    n_frames, n_ee = ee.shape[:2]
    dim = result.ee_dim
    x_des = np.asarray(result.x_des[idx][:n_frames], dtype=float).reshape(n_frames, n_ee, dim)
    desired = ee.copy()
    desired[:, :, :dim] = x_des[:, :, :3]
    return desired


def _trace(points: np.ndarray, clip: np.ndarray, colour: int) -> _Obj:
    """An end-effector trace: a line and, over it, points of a few pixels.

    The points make it thicker than WebGL's 1 px lines; the page draws both up
    to the animation time, which ``userData.dffsm_trace`` holds per point.
    """
    geometry = _points_geometry(points)
    user_data = {"dffsm_trace": {"times": [float(c) for c in clip]}}
    line = _Obj(
        "Line",
        geometry,
        _material("LineBasicMaterial", colour, on_top=True),
        render_order=16,
        user_data=user_data,
    )
    dots = _Obj(
        "Points",
        geometry,
        _material("PointsMaterial", colour, on_top=True, size=3.0, sizeAttenuation=False),
        render_order=16,
        user_data=user_data,
    )
    return _Obj("Group", children=[line, dots])


def _path_commands(
    root: str,
    names: list[str],
    desired: np.ndarray,
    ee: np.ndarray,
    clip: np.ndarray,
    extent: float,
    tracks: _Tracks,
) -> list[dict[str, Any]]:
    """Per end effector: the desired path, the actual trace and the moving desired point.

    All are drawn on top: the links would otherwise hide them behind the arms.
    """
    cmds = []
    for i, name in enumerate(names):
        path = _Obj(
            "Line",
            _points_geometry(desired[:, i]),
            _material("LineBasicMaterial", _DESIRED_COLOUR, opacity=0.45, on_top=True),
            render_order=15,
        )
        target = _Obj(
            "Mesh",
            _sphere_geometry(0.006 * extent),
            _material("MeshBasicMaterial", _DESIRED_COLOUR, opacity=0.9, on_top=True),
            render_order=17,
        )
        colour = _TRACE_COLOURS[i % len(_TRACE_COLOURS)]
        cmds += [
            _set_object(f"{root}/paths/{name}", path),
            _set_object(f"{root}/traces/{name}", _trace(ee[:, i], clip, colour)),
            _set_object(f"{root}/targets/{name}", target),
        ]
        tracks.add(f"{root}/targets/{name}", desired[:, i])
    return cmds


def _base_frame_commands(
    root: str,
    viz: Any,
    corners: list[np.ndarray],
    extent: float,
    base: np.ndarray,
    tracks: _Tracks,
) -> list[dict[str, Any]]:
    """The base frame as a triad, sized from the base body's geometry at the first frame."""
    base_geoms = [k for k, g in enumerate(viz.visual_model.geometryObjects) if g.parentJoint == 1]
    if base_geoms:
        c0 = np.concatenate([corners[k][:8] for k in base_geoms])
        half = 0.5 * float((c0.max(axis=0) - c0.min(axis=0)).max())
        # the base's own size: a 10 cm base in a 3 m scene gets 7 cm arrows, not 15 cm
        length = max(0.7 * half, 0.02 * extent)
    else:
        length = 0.1 * extent
    bpos, bquat, _ = _split_pose(base)
    tracks.add(f"{root}/base_frame", bpos, bquat)
    return [_set_object(f"{root}/base_frame", _triad(length))]


def _com_commands(
    root: str, com: np.ndarray, extent: float, tracks: _Tracks
) -> list[dict[str, Any]]:
    """A marker that moves with the centre of mass and a cross-hair where it started."""
    marker = _Obj(
        "Mesh",
        _sphere_geometry(0.012 * extent),
        _material("MeshBasicMaterial", _COM_COLOUR, on_top=True),
        render_order=22,
    )
    tracks.add(f"{root}/com", com)
    return [
        _set_object(f"{root}/com", marker),
        _set_object(f"{root}/com_start", _crosshair(0.035 * extent, _COM_COLOUR)),
        _set_transform(f"{root}/com_start", _pose(com[0])),
    ]


def _default_title(result: Result, robot: FreeFloatingRobot) -> str:
    """Scenario, controller and robot, as far as the result names them."""
    info = result.info
    scen = info.get("scenario") if isinstance(info.get("scenario"), Mapping) else {}
    assert isinstance(scen, Mapping)
    robot_name = Path(str(info.get("robot", robot.source))).name
    parts = [str(scen.get("name") or ""), str(info.get("controller") or ""), robot_name]
    return " \u00b7 ".join(p for p in parts if p) or "dffsm result"


def _hud(
    result: Result,
    title: str,
    names: list[str],
    times: np.ndarray,
    com: np.ndarray,
    fps: float,
    speed: float,
) -> dict[str, Any]:
    """What the page's time readout and legend need (assets/hud.js reads it)."""
    trace_keys = [
        {"colour": f"#{_TRACE_COLOURS[i % len(_TRACE_COLOURS)]:06x}", "label": f"{n} actual"}
        for i, n in enumerate(names)
    ]
    return {
        "title": title,
        "t0": float(times[0]),
        "t1": float(times[-1]),
        "speed": float(speed),
        "fps": float(fps),
        "frames": len(times),
        "diverged": str(result.info.get("diverged") or ""),
        "com_drift_m": float(np.linalg.norm(com - com[0], axis=1).max()),
        "legend": [
            *trace_keys,
            {"colour": f"#{_DESIRED_COLOUR:06x}", "label": "desired path / point"},
            {"colour": f"#{_COM_COLOUR:06x}", "label": "centre of mass (+ start)"},
            {"colour": "#ff4d4d", "label": "base frame x y z"},
        ],
    }


def _camera(
    points: np.ndarray, planar: bool, motion: _Motion, fov: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Orbit target, eye and distance: top-down for a planar robot, else from the arms' side.

    The side view looks across the base towards the end effectors, turned a
    little and raised, so that both arms show.
    """
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre = 0.5 * (lo + hi)
    if planar:
        direction, up = np.array([0.0, -1e-3, 1.0]), np.array([0.0, 1.0, 0.0])
    else:
        h = motion.ee[0].mean(axis=0) - motion.base[0, :3, 3]
        h[2] = 0.0
        if np.linalg.norm(h) < 1e-6:
            h = np.array([1.0, -1.0, 0.0])
        h /= np.linalg.norm(h)
        side = np.cross(np.array([0.0, 0.0, 1.0]), h)
        direction, up = h + 0.45 * side + np.array([0.0, 0.0, 0.75]), np.array([0.0, 0.0, 1.0])
    direction = direction / np.linalg.norm(direction)
    step = max(1, len(points) // 20000)  # a subsample is enough to fit the view
    dist = _fit_camera(points[::step], centre, direction, up, fov)
    return centre, centre + dist * direction, dist


def _camera_commands(eye: np.ndarray, dist: float, fov: float) -> list[dict[str, Any]]:
    # meshcat's camera node is Y-up and its orbit controls turn about the world
    # origin; with /Cameras/default at the origin, camera coordinates are
    # (x, z, -y) of the world's, and the page moves the orbit target to the centre
    node = "/Cameras/default/rotated/<object>"
    return [
        _set_property(node, "position", [float(eye[0]), float(eye[2]), float(-eye[1])]),
        _set_property(node, "fov", fov),
        _set_property(node, "far", max(100.0, 10.0 * dist)),
    ]


def _animation(
    tracks: _Tracks,
    clip: np.ndarray,
    play: bool,
    loop: bool,
    colours: Mapping[str, tuple[np.ndarray, np.ndarray]],
) -> dict[str, Any]:
    """The ``set_animation`` command: one clip per moving node, one per changing colour."""
    moving = [(path, _track_pair(clip, pos, quat)) for path, (pos, quat) in tracks.poses.items()]
    recoloured = [(path, _colour_track(at, rgb)) for path, (at, rgb) in colours.items()]
    return {
        "type": "set_animation",
        "path": "/animation",
        "animations": [
            {"path": path, "clip": {"fps": 1.0, "name": "default", "tracks": clip_tracks}}
            for path, clip_tracks in [*moving, *recoloured]
        ],
        "options": {
            "play": bool(play),
            "repetitions": math.inf if loop else 1,
            "loopMode": _LOOP_REPEAT,
            "clampWhenFinished": True,
        },
    }


def _visual_kind() -> Any:
    import pinocchio as pin

    return pin.GeometryType.VISUAL


def build_scene(
    result: Result,
    *,
    fps: float = EXPORT_FPS,
    speed: float = 1.0,
    loop: bool = False,
    play: bool = True,
    robot: FreeFloatingRobot | None = None,
    title: str | None = None,
    mesh_faces: int | None = None,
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
        mesh_faces: Simplify each visual mesh to about this many triangles
            (:func:`~dffsm.playback.meshes.compact_meshes`, for a page to embed);
            None: the mesh files as they are.

    Returns:
        The scene.

    Raises:
        ViewerError: If meshcat is not installed.
        ResultError: If the result is empty or does not name its robot.
        RobotMismatchError: If the result is from another robot.
        InvalidParameterError: If ``fps`` or ``speed`` is out of range.
    """
    mc = meshcat_module()
    check_rates(fps, speed)
    if robot is None:
        robot = robot_for_result(result)
    else:
        check_result_robot(result, robot)
    idx, times, clip, qs = _shown_frames(result, fps, speed)

    recorder = _Recorder()
    vis = mc.Visualizer(window=recorder)
    viz = robot_visualizer(robot, vis, root="robot")
    motion = _robot_motion(robot, viz, qs)
    root = vis.path.lower()
    tracks = _Tracks()
    visual_nodes, corners = _visual_tracks(viz, vis, motion, tracks)
    desired = _desired_points(result, idx, motion.ee)
    target = target_motion(result, idx, times, speed, motion.ee, robot.root == "planar")
    points = np.concatenate(
        [*corners, motion.ee.reshape(-1, 3), desired.reshape(-1, 3), motion.com]
        + ([] if target is None else [target.corners()])
    )
    extent = float(np.linalg.norm(points.max(axis=0) - points.min(axis=0))) or 1.0

    # dark, no grid, no origin axes
    viz.setBackgroundColor(col_top=list(_BACKGROUND[0]), col_bot=list(_BACKGROUND[1]))
    cmds = list(recorder.commands)
    if mesh_faces is not None:
        from .meshes import compact_meshes

        shown = {vis[viz.getViewerNodeName(g, _visual_kind())].path.lower(): g
                 for g in viz.visual_model.geometryObjects}  # fmt: skip
        cmds = compact_meshes(cmds, shown, mesh_faces)
    cmds += [_set_property("/Grid", "visible", False), _set_property("/Axes", "visible", False)]
    names = list(robot.end_effectors)
    cmds += _path_commands(root, names, desired, motion.ee, clip, extent, tracks)
    cmds += _base_frame_commands(root, viz, corners, extent, motion.base, tracks)
    cmds += _com_commands(root, motion.com, extent, tracks)
    colours: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    if target is not None:
        cmds += target.commands(root)
        tracks.add(target.node(root), target.pos, target.quat)
        colours = target.colours(root, float(clip[-1]))

    if title is None:
        title = _default_title(result, robot)
    hud = _hud(result, title, names, times, motion.com, fps, speed)
    if target is not None:
        hud["legend"] += target.legend()
    fov = 40.0
    centre, eye, dist = _camera(points, robot.root == "planar", motion, fov)
    hud["camera_target"] = [float(v) for v in centre]
    cmds.append(_set_object(f"{root}/info", _Obj("Object3D", user_data={"dffsm_info": hud})))
    cmds += _camera_commands(eye, dist, fov)

    scene = Scene(
        commands=cmds,
        animation=_animation(tracks, clip, play, loop, colours),
        times=times,
        clip_times=clip,
        poses=tracks.poses,
        scales=tracks.scales,
        visual_nodes=visual_nodes,
        fps=float(fps),
        speed=float(speed),
        title=title,
        colours=colours,
    )
    scene.commands += scene.frame(0)  # every moving node at the first frame
    return scene
