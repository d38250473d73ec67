"""The robot behind a result: rebuilt from its scenario, checked, and its visuals for meshcat."""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..exceptions import DffsmError, DffsmWarning
from ..results import Result, ResultError
from .backend import pinocchio_visualizer_class
from .errors import RobotMismatchError

if TYPE_CHECKING:
    from ..model.robot import FreeFloatingRobot

__all__ = [
    "check_result_robot",
    "nominal_robot",
    "plant_of",
    "plant_robot",
    "robot_for_result",
    "robot_visualizer",
]


def _robot_file(result: Result | None, written: str, source: str) -> str:
    """The robot file of a result, wherever it is read from.

    In order: the absolute path the run recorded; the path as written, against
    the scenario's folder; against the result's folder (a robot file copied
    along with the result); else as written (a shipped robot's name).
    """
    record = result.info.get("robot_file") if result is not None else None
    candidates = []
    if isinstance(record, Mapping) and record.get("path"):
        candidates.append(Path(str(record["path"])))
    if source and not source.startswith("<"):
        candidates.append(Path(source).parent / written)
    if result is not None and result.folder:
        candidates += [Path(result.folder) / written, Path(result.folder) / Path(written).name]
    for candidate in candidates:
        try:
            if candidate.is_file():
                return str(candidate)
        except OSError:  # a name too long: try the next
            continue
    return written


def _check_hash(result: Result, robot: FreeFloatingRobot) -> None:
    """Warn when the robot file changed since the run (its URDF text hashes otherwise)."""
    from ..model.robot import robot_file_record

    record = result.info.get("robot_file")
    if not isinstance(record, Mapping) or "sha256" not in record:
        return
    now = robot_file_record(robot)["sha256"]
    if now != record["sha256"]:
        warnings.warn(
            f"{robot.source} has changed since the run (sha256 {now[:12]}..., the run's "
            f"{str(record['sha256'])[:12]}...); the playback uses the file as it is now",
            DffsmWarning,
            stacklevel=3,
        )


def robot_for_result(result: Result) -> FreeFloatingRobot:
    """Rebuild the robot that produced a result, as the plant saw it.

    The robot comes from ``result.info["scenario"]["robot"]``: the file the run
    recorded (``info["robot_file"]``), else its path resolved against the
    scenario file's folder (as :func:`dffsm.simulate` does), else against the
    result's folder; a warning says when the file changed since the run. The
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
    return plant_robot(result, nominal_robot(result.info.get("scenario"), result))


def nominal_robot(scenario: object, result: Result | None = None) -> FreeFloatingRobot:
    """The nominal robot of a resolved scenario (a result's ``info["scenario"]``).

    Args:
        scenario: The scenario as a result stores it.
        result: The result it comes from, if any: its recorded robot file and
            its folder are tried first, and a changed file is warned about.

    Returns:
        The robot (position task), without the plant's scales.

    Raises:
        ResultError: If the scenario does not name a robot, or it cannot be loaded.
    """
    from ..model.robot import load_robot

    table: Mapping[str, Any] = scenario if isinstance(scenario, Mapping) else {}
    rc = table.get("robot")
    if not isinstance(rc, Mapping) or "path" not in rc:
        raise ResultError(
            "the result does not say which robot it is from (info['scenario']['robot'] is "
            "missing); write it with `dffsm run`",
            "<result>",
        )
    path = _robot_file(result, str(rc["path"]), str(table.get("source") or ""))
    xacro_args = dict(rc.get("xacro_args") or {})
    try:
        robot = load_robot(
            path,
            root=rc.get("root"),
            end_effectors=tuple(rc.get("end_effectors") or ("a_ee", "b_ee")),
            task="position",
            xacro_args=xacro_args or None,
            locked_joints=_locked(rc.get("locked_joints")),
            keep_joints=tuple(rc.get("keep_joints") or ()),
            repair_inertia=bool(rc.get("repair_inertia", False)),
        )
    except DffsmError as exc:
        raise ResultError(f"cannot rebuild the robot of this result ({path}): {exc}", path) from exc
    if result is not None:
        _check_hash(result, robot)
    return robot


def plant_robot(result: Result, nominal: FreeFloatingRobot) -> FreeFloatingRobot:
    """The plant of a result: its nominal robot with the scenario's plant scales applied.

    Args:
        result: The result.
        nominal: Its nominal robot (:func:`nominal_robot`).

    Returns:
        The plant robot, checked against the result's arrays.

    Raises:
        ResultError: If the result does not say which robot it is from.
        RobotMismatchError: If the result's arrays do not fit it.
    """
    robot = plant_of(result.info.get("scenario"), nominal)
    check_result_robot(result, robot)
    return robot


def plant_of(scenario: object, nominal: FreeFloatingRobot) -> FreeFloatingRobot:
    """A scenario's plant: its nominal robot with the ``[plant]`` scales applied, unchecked.

    Args:
        scenario: The resolved scenario (a result's ``info["scenario"]``).
        nominal: Its nominal robot (:func:`nominal_robot`).

    Returns:
        The plant robot (``nominal`` itself when every scale is 1).

    Raises:
        ResultError: If ``scenario`` is not a table.
    """
    from ..scenario import expand_scales

    if not isinstance(scenario, Mapping):
        raise ResultError("the result does not hold its scenario (info['scenario'])", "<result>")
    plant = scenario.get("plant")
    pc: Mapping[str, Any] = plant if isinstance(plant, Mapping) else {}
    scales = {
        key: expand_scales(pc.get(key, 1.0), nominal.body_names, f"plant.{key}")
        for key in ("mass_scale", "inertia_scale", "length_scale")
    }
    if any(isinstance(v, Mapping) or float(v) != 1.0 for v in scales.values()):
        return nominal.perturbed(**scales)
    return nominal


def _locked(value: Any) -> Any:
    """``locked_joints`` as summary.json keeps it: a list of names or a table."""
    if isinstance(value, Mapping):
        return dict(value)
    return tuple(value or ())


def check_result_robot(result: Result, robot: FreeFloatingRobot) -> None:
    """Check that a result's arrays come from ``robot``.

    Compares the configuration width with ``nq``, the end-effector names, the
    task width and the end-effector positions at the first tick (1 mm).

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

    visualizer_class = pinocchio_visualizer_class()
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
