"""Loading a free-floating robot: a URDF or xacro file, or a shipped robot by name.

:func:`load_robot` reads the description, adds the root joint and hands the
Pinocchio model to :class:`~dffsm.model.free_floating.FreeFloatingRobot` (which
sets gravity to zero and checks the frames and inertias; importable from here
too, as before).
"""

from __future__ import annotations

import hashlib
import sys
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pinocchio as pin

from .._stderr import capture_stderr
from ..exceptions import DffsmError, DffsmWarning, InvalidOptionError, RobotDescriptionError
from .description import read_description, robots_dir
from .free_floating import ROOTS, TASKS, Body, FreeFloatingRobot
from .locking import LockedJoint, lock_joints, plan_locks
from .repair import InertiaRepair, repair_inertias
from .root import check_planar_root
from .shipped import BUILTIN_ROBOTS, dual_ur5_urdf
from .tools import resolve_end_effectors
from .validation import check_description

__all__ = [
    "BUILTIN_ROBOTS",
    "MAX_ARM_JOINTS",
    "ROOTS",
    "TASKS",
    "Body",
    "FreeFloatingRobot",
    "InertiaRepair",
    "LockedJoint",
    "load_robot",
    "robot_file_record",
    "robot_from_urdf",
]



def _root_joint(root: str) -> pin.JointModel:
    if root == "planar":
        return pin.JointModelPlanar()
    if root == "free-flyer":
        return pin.JointModelFreeFlyer()
    raise InvalidOptionError("root", root, ROOTS)


#: The most arm joints a robot may have: the fused loop's kernels pack nq, nv, n and the
#: body count into 8-bit fields (dffsm.simulation.fused.layout.SHAPE_FIELDS), and the
#: kinematic parameters grow as the square of n (2 x 160 joints: 4.5 GB in ``dffsm info``).
MAX_ARM_JOINTS = 240


def _memory_gb(n: int) -> float:
    """About what ``dffsm info`` takes for n arm joints [GB] (measured: 0.74 at 160, 4.5 at 320)."""
    return 4.5 * (n / 320) ** 2.6


def robot_from_urdf(
    urdf: str,
    *,
    root: str = "planar",
    end_effectors: Sequence[str] | None = None,
    task: str = "position",
    source: str = "<string>",
    locked_joints: Sequence[str] | Mapping[str, float | None] = (),
    keep_joints: Sequence[str] = (),
    repair_inertia: bool = False,
) -> FreeFloatingRobot:
    """A robot from URDF text in memory, with the checks :func:`load_robot` makes of a file.

    Args:
        urdf: URDF XML; its root link becomes the base.
        root: ``"planar"`` (x, y, yaw) or ``"free-flyer"`` (6 DoF) root joint; a
            planar root is refused on a robot whose arm joints leave the base's xy plane.
        end_effectors: Frame names of the end effectors (two or more); None:
            ``a_ee, b_ee``.
        task: ``"position"`` or ``"pose"``.
        source: Where the text came from, for messages.
        locked_joints: More joints to freeze (see :func:`load_robot`).
        keep_joints: Joints to keep moving that would be locked by default.
        repair_inertia: Replace unphysical body inertias by the nearest physical ones.

    Returns:
        The robot.

    Raises:
        DffsmError: A subclass naming what is wrong (see :func:`load_robot`).
    """
    joint = _root_joint(root)
    if task not in TASKS:
        raise InvalidOptionError("task", task, TASKS)
    check_description(urdf, source)
    with capture_stderr() as urdfdom:  # its complaints go to fd 2, not into the exception
        try:
            model = pin.buildModelFromXML(urdf, joint)
        except Exception as exc:  # Pinocchio raises ValueError/RuntimeError with C++ text
            failure: Exception | None = exc
        else:
            failure = None
    if failure is not None:
        error = RobotDescriptionError(
            f"Pinocchio could not build {source}: {urdfdom.first_error() or failure}", source
        )
        error.detail = f"{urdfdom.text}{failure}"
        raise error from failure
    try:
        robot = _robot_from_model(
            model, urdf, root, end_effectors, task, source, locked_joints, keep_joints,
            repair_inertia,
        )  # fmt: skip
    except DffsmError as exc:  # urdfdom's complaint, if any, is the detail behind the error
        exc.detail = f"{exc.detail}{urdfdom.text}"
        raise
    if urdfdom.text:  # a warning on a model that did build: pass it on
        sys.stderr.write(urdfdom.text)
    return robot


def _robot_from_model(
    model: pin.Model,
    urdf: str,
    root: str,
    end_effectors: Sequence[str] | None,
    task: str,
    source: str,
    locked_joints: Sequence[str] | Mapping[str, float | None],
    keep_joints: Sequence[str],
    repair_inertia: bool,
) -> FreeFloatingRobot:
    """:func:`robot_from_urdf` once Pinocchio has built the model: the locks and the checks."""
    end_effectors = resolve_end_effectors(model, end_effectors, source)
    frame_ids = [model.getFrameId(name) for name in end_effectors]
    plan = plan_locks(model, frame_ids, locked_joints, keep_joints, end_effectors)
    moving = [ee for ee, f in zip(end_effectors, frame_ids, strict=True)
              if model.frames[f].parentJoint > 1]  # fmt: skip
    model = lock_joints(model, plan)
    if model.njoints <= 2:
        raise RobotDescriptionError(
            f"{source}: no joint is left to move the end effectors {', '.join(end_effectors)} "
            "(each is on the base, or every joint on its path is locked)",
            source,
        )
    # a tool the file puts on the base is the user's choice; one whose joints were all locked
    # would move only through the base's reaction
    still = [ee for ee in moving if model.frames[model.getFrameId(ee)].parentJoint <= 1]
    if still:
        raise RobotDescriptionError(
            f"{source}: every joint on the path to end effector{'s' if len(still) > 1 else ''} "
            f"{', '.join(still)} is locked ({len(plan)} locked; check locked_joints and "
            "keep_joints)",
            source,
        )
    n = model.nv - (3 if root == "planar" else 6)
    if n > MAX_ARM_JOINTS:
        raise RobotDescriptionError(
            f"{source}: {n} arm joints, more than the {MAX_ARM_JOINTS} dffsm takes (its compiled "
            f"kernels hold sizes in 8 bits, and the model's self-checks alone would take "
            f"~{_memory_gb(n):.0f} GB); lock joints (locked_joints) or split the robot",
            source,
        )
    if root == "planar":
        check_planar_root(model, source)
    repairs = repair_inertias(model, source) if repair_inertia else ()
    for fix in repairs:
        warnings.warn(f"{source}: repaired body {fix.describe()}", DffsmWarning, stacklevel=3)
    return FreeFloatingRobot(
        model,
        root=root,
        task=task,
        end_effectors=end_effectors,
        urdf=urdf,
        source=source,
        locked=plan,
        repairs=repairs,
    )


def load_robot(
    path: str | Path,
    *,
    root: str | None = None,
    end_effectors: Sequence[str] | None = None,
    task: str = "position",
    xacro_args: Mapping[str, object] | None = None,
    locked_joints: Sequence[str] | Mapping[str, float | None] = (),
    keep_joints: Sequence[str] = (),
    repair_inertia: bool = False,
) -> FreeFloatingRobot:
    """Load a free-floating robot from a URDF or xacro file, or a shipped robot by name.

    Only the arms move: a joint on exactly one path from the base to an end
    effector. Every other joint (a hand's, a head's, a wheel's, a leg's, and a
    torso both arms share) is locked at 0, or at its nearest limit when 0 lies
    outside them; :attr:`FreeFloatingRobot.locked` says which and why.

    Args:
        path: A ``.urdf``/``.xacro`` file, or a name from :data:`BUILTIN_ROBOTS`
            (``"paper"``: the paper's planar dual-arm robot; ``"dual-ur5"``: two
            UR5 arms from example-robot-data on a 1 m box).
        root: ``"planar"`` or ``"free-flyer"``; by default the shipped robot's
            own, ``"planar"`` for files. A planar root is refused on a robot whose
            arm joints do not all turn about axes parallel to the base's z.
        end_effectors: End-effector frame names, two or more, in task order;
            None: ``a_ee, b_ee`` (the error then lists each arm's leaf frames).
        task: ``"position"`` or ``"pose"``.
        xacro_args: xacro argument values (``.xacro`` files and ``"paper"``).
        locked_joints: More joints to lock (an arm's own wrist, say), or locked ones
            at other values: names or shell-style patterns (``"*_finger_*"``), or a
            table of them to values [rad or m; a continuous joint's angle].
        keep_joints: Names or patterns of joints to keep moving that would be
            locked by default (a torso: both arms then use it).
        repair_inertia: Replace each body whose merged inertia is unphysical by
            the nearest physical one (:func:`~dffsm.model.repair.nearest_physical_inertia`)
            and warn what changed (:attr:`FreeFloatingRobot.repairs`), instead of
            refusing it.

    Returns:
        The robot.

    Raises:
        RobotDescriptionError: The file is missing, not URDF/xacro, or invalid.
        XacroArgumentError: A xacro argument the file does not declare.
        InertiaError: A body (links on fixed or locked joints merged) whose mass
            or inertia is unphysical, and ``repair_inertia`` is off or cannot mend it.
        EndEffectorError: An end-effector frame that does not exist (lists each
            arm's candidate tool frames).
        UnsupportedJointError: A planar root on a spatial robot.
        UnknownNameError: A locked or kept name or pattern that matches no joint.
        InvalidOptionError: An unsupported root or task.
        InvalidParameterError: Fewer than two end effectors.
    """
    key = str(path)
    if key in BUILTIN_ROBOTS and not Path(key).is_file():
        root = root or BUILTIN_ROBOTS[key]
        if key == "paper":
            path = robots_dir() / "dffsm.urdf.xacro"
        else:
            urdf = dual_ur5_urdf()
            if xacro_args:
                raise RobotDescriptionError(
                    "dual-ur5 is composed in Python and takes no xacro arguments", key
                )
            return robot_from_urdf(
                urdf,
                root=root,
                end_effectors=end_effectors,
                task=task,
                source="dual-ur5",
                locked_joints=locked_joints,
                keep_joints=keep_joints,
                repair_inertia=repair_inertia,
            )
    elif Path(key).suffix == "" and not key.startswith("package:/") and not Path(key).is_file():
        raise RobotDescriptionError(
            f"{key!r} is neither a file nor a shipped robot; shipped robots: "
            + ", ".join(BUILTIN_ROBOTS),
            key,
        )
    root = root or "planar"
    _root_joint(root)  # reject a bad root before reading any file
    urdf = read_description(path, xacro_args)
    return robot_from_urdf(
        urdf,
        root=root,
        end_effectors=end_effectors,
        task=task,
        source=str(path),
        locked_joints=locked_joints,
        keep_joints=keep_joints,
        repair_inertia=repair_inertia,
    )


def robot_file_record(robot: FreeFloatingRobot) -> dict[str, Any]:
    """Where a run's robot came from, so a result can find and check it again.

    Returns:
        ``path``: the file, absolute (a shipped robot's name as it is); ``sha256``:
        the hash of the URDF text the model was built from (xacro expanded).
    """
    source = Path(robot.source)
    path = str(source.resolve()) if source.is_file() else robot.source
    return {"path": path, "sha256": hashlib.sha256(robot.urdf.encode()).hexdigest()}
