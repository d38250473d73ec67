"""Fitting a new robot description: root choice, tool frames, locked joints and URDF limits.

What a user's own URDF needs before dffsm can use it, each answered from the
Pinocchio model rather than from the file's names:

* :func:`check_planar_root`: a planar root only fits a robot whose every arm
  joint moves its body within the base's xy plane;
* :func:`tool_frame_candidates`: the leaf frames of each arm, offered when no
  end effectors are named;
* :func:`lock_joints`: Pinocchio's ``buildReducedModel`` on the joints to
  freeze (a Panda's fingers), at the neutral configuration or given values;
* :func:`torque_limits` and :func:`joint_limit_violations`: the URDF's
  ``effort`` and ``lower``/``upper`` limits of the arm joints.
"""

from __future__ import annotations

import hashlib
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..exceptions import (
    DffsmWarning,
    EndEffectorError,
    InvalidParameterError,
    UnknownNameError,
    UnsupportedJointError,
    is_finite_number,
)

if TYPE_CHECKING:
    from .robot import FreeFloatingRobot

__all__ = [
    "DEFAULT_END_EFFECTORS",
    "check_planar_root",
    "joint_limit_violations",
    "lock_joints",
    "out_of_plane_joints",
    "position_limits",
    "resolve_end_effectors",
    "robot_file_record",
    "root_note",
    "tool_frame_candidates",
    "torque_limits",
    "warn_start_limits",
]

#: The end-effector frames assumed when none are named (the shipped robots' names).
DEFAULT_END_EFFECTORS = ("a_ee", "b_ee")

#: Joint-axis components off the plane below this count as round-off (URDF axes are
#: written with a few digits, e.g. rpy = 1.5708 for pi/2).
_PLANE_TOL = 1e-3

#: Pinocchio's stand-in for "no limit given" (the URDF had none) is +-max float.
_NO_LIMIT = 1e300


def out_of_plane_joints(model: pin.Model) -> list[str]:
    """Arm joints that move their body out of the base's xy plane (at the neutral pose).

    A revolute joint fits a planar root when its axis is parallel to the base's
    z; a prismatic one when its axis lies in the base's xy plane. The test is
    on the world Jacobian at the neutral configuration with the base at the
    origin: a joint column with an angular x/y or a linear z component moves
    out of the plane. Axes parallel to z stay so in every configuration, so one
    pose decides.

    Args:
        model: A model whose joint 1 is the root (planar or free-flyer).

    Returns:
        The offending joint names, in model order (empty: the robot is planar).
    """
    data = model.createData()
    q = pin.neutral(model)
    J = pin.computeJointJacobians(model, data, q)
    bad = []
    for k in range(2, model.njoints):
        joint = model.joints[k]
        cols = J[:, joint.idx_v : joint.idx_v + joint.nv]
        if np.any(np.abs(cols[[2, 3, 4]]) > _PLANE_TOL * max(1.0, float(np.abs(cols).max()))):
            bad.append(model.names[k])
    return bad


def check_planar_root(model: pin.Model, source: str) -> None:
    """Refuse a planar root on a spatial robot.

    Args:
        model: The model, built on the planar root (after any locked joints).
        source: The file, for the message.

    Raises:
        UnsupportedJointError: Naming the joints that leave the plane and the fix.
    """
    bad = out_of_plane_joints(model)
    if bad:
        shown = bad if len(bad) <= 6 else [*bad[:6], f"... ({len(bad)} in all)"]
        raise UnsupportedJointError(
            shown,
            f"{source} is a spatial robot: these arm joints do not turn about an axis parallel "
            'to the base\'s z, so a planar root cannot carry it; set root = "free-flyer" '
            "([robot] root in a scenario, --root free-flyer on the command line)",
        )


def root_note(root: str | None, path: str) -> str:
    """How a robot's root was chosen, for ``dffsm info`` and ``dffsm check``.

    Args:
        root: The root asked for (None: the default).
        path: The robot as given (a file or a shipped robot's name).

    Returns:
        A few words.
    """
    from .robot import BUILTIN_ROBOTS

    if root is not None:
        return "as given"
    if path in BUILTIN_ROBOTS and not Path(path).is_file():
        return "the shipped robot's own"
    return "the default for a file: every arm joint turns about the base's z"


def tool_frame_candidates(model: pin.Model) -> dict[str, tuple[str, ...]]:
    """The leaf frames of each arm: the frames no other frame hangs from.

    An arm is a subtree hanging from the base; it is named after its first
    joint. A frame on the base itself is no tool.

    Args:
        model: The model (joint 1 is the root).

    Returns:
        First joint of each arm -> its leaf frames, in model order.
    """
    parents = {model.frames[i].parentFrame for i in range(model.nframes)}
    out: dict[str, list[str]] = {}
    for i in range(model.nframes):
        f = model.frames[i]
        if i in parents or f.parentJoint <= 1:
            continue
        j = f.parentJoint
        while model.parents[j] > 1:
            j = model.parents[j]
        out.setdefault(model.names[j], []).append(f.name)
    return {arm: tuple(frames) for arm, frames in out.items()}


def resolve_end_effectors(
    model: pin.Model, end_effectors: Sequence[str] | None, source: str
) -> tuple[str, ...]:
    """The end-effector frames to use: the given ones, or ``a_ee, b_ee`` if the file has them.

    Args:
        model: The model.
        end_effectors: The names given, or None for the default.
        source: The file, for the message.

    Returns:
        The names.

    Raises:
        EndEffectorError: A name that is not a frame (or no names and no
            ``a_ee``/``b_ee``), with the candidate tool frames of each arm.
    """
    names = tuple(end_effectors) if end_effectors is not None else DEFAULT_END_EFFECTORS
    for name in names:
        if not model.existFrame(name):
            raise EndEffectorError(
                source,
                name,
                tool_frame_candidates(model),
                [model.frames[i].name for i in range(model.nframes)],
                given=end_effectors is not None,
            )
    return names


def lock_joints(
    model: pin.Model, locked: Sequence[str] | Mapping[str, float], source: str
) -> pin.Model:
    """Freeze joints with Pinocchio's ``buildReducedModel``.

    The joints' bodies become fixed to their parents at the locking
    configuration: the neutral one (0 for a revolute or prismatic joint), or
    the values given per joint [rad or m].

    Args:
        model: The model (joint 1 is the root).
        locked: Joint names, or joint names -> values.
        source: The file, for messages.

    Returns:
        The reduced model (the input if nothing is locked).

    Raises:
        UnknownNameError: A name that is not an arm joint.
        InvalidParameterError: A value for a joint of more than one coordinate,
            or a value that is not a finite number.
    """
    if not locked:
        return model
    arm = [model.names[k] for k in range(2, model.njoints)]
    q_lock = pin.neutral(model)
    ids = []
    for name in locked:
        if name not in arm:
            raise UnknownNameError("arm joint", name, arm)
        k = model.getJointId(name)
        ids.append(k)
        if isinstance(locked, Mapping):
            value = locked[name]
            if model.joints[k].nq != 1:
                raise InvalidParameterError(
                    f"locked_joints[{name!r}]", value, "only a one-coordinate joint takes a value"
                )
            if not is_finite_number(value):
                raise InvalidParameterError(
                    f"locked_joints[{name!r}]", value, "must be a finite number [rad or m]"
                )
            q_lock[model.joints[k].idx_q] = float(value)
    return pin.buildReducedModel(model, sorted(ids), q_lock)


def _arm_slice(robot: FreeFloatingRobot) -> slice:
    return slice(robot.nb, robot.nv)


def torque_limits(
    value: float | Sequence[float] | str, robot: FreeFloatingRobot, where: str = "torque_limit"
) -> np.ndarray | None:
    """The per-joint torque limits a scenario's ``torque_limit`` asks for.

    Args:
        value: 0 (none), one number for every joint, one per arm joint (0: that
            joint unlimited), or ``"urdf"`` for the URDF's ``effort`` limits [N m].
        robot: The robot.
        where: The key, for messages.

    Returns:
        The limits (n) [N m], ``inf`` where a joint has none; None when no joint has one.

    Raises:
        InvalidParameterError: A list of the wrong length, a negative value, or
            ``"urdf"`` when an arm joint has no effort limit in the file.
    """
    if isinstance(value, str):
        if value != "urdf":
            raise InvalidParameterError(where, value, 'a number, a list of numbers or "urdf"')
        eff = np.asarray(robot.model.effortLimit, dtype=float)[_arm_slice(robot)]
        missing = [n for n, e in zip(robot.joint_names, eff, strict=True) if not 0 < e < _NO_LIMIT]
        if missing:
            raise InvalidParameterError(
                where,
                value,
                f"joints {', '.join(missing)} have no effort limit in {robot.source}; "
                "give the limits as a list [N m]",
            )
        return eff.copy()
    lim = np.asarray(value, dtype=float)
    if lim.ndim == 0:
        lim = np.full(robot.n, float(lim))
    if lim.shape != (robot.n,):
        raise InvalidParameterError(
            where,
            list(value) if not np.isscalar(value) else value,  # type: ignore[arg-type]
            f"{lim.size} limits for {robot.n} arm joints ({', '.join(robot.joint_names)})",
        )
    if np.any(lim < 0) or not np.all(np.isfinite(lim)):
        raise InvalidParameterError(where, lim.tolist(), "limits must be >= 0 [N m]")
    if not np.any(lim > 0):
        return None
    return np.where(lim > 0, lim, np.inf)


def position_limits(robot: FreeFloatingRobot) -> list[tuple[str, int, float, float]]:
    """Arm joints with finite URDF position limits.

    Args:
        robot: The robot.

    Returns:
        ``(joint name, index in q, lower, upper)`` [rad or m] for each one-coordinate
        arm joint whose limits the file gives.
    """
    model = robot.model
    out = []
    for k in range(2, model.njoints):
        joint = model.joints[k]
        if joint.nq != 1:
            continue
        i = joint.idx_q
        lo, hi = float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])
        if -_NO_LIMIT < lo and hi < _NO_LIMIT and lo < hi:
            out.append((model.names[k], i, lo, hi))
    return out


def joint_limit_violations(
    robot: FreeFloatingRobot, q: np.ndarray
) -> list[tuple[str, float, float, float]]:
    """Arm joints outside their URDF limits at ``q``.

    Args:
        robot: The robot.
        q: Full configuration (nq).

    Returns:
        ``(joint name, value, lower, upper)`` [rad or m] of each joint outside.
    """
    return [
        (name, float(q[i]), lo, hi)
        for name, i, lo, hi in position_limits(robot)
        if not lo <= q[i] <= hi
    ]


def warn_start_limits(robot: FreeFloatingRobot, q: np.ndarray) -> None:
    """Warn (:class:`~dffsm.exceptions.DffsmWarning`) when a start leaves the URDF's joint limits.

    Args:
        robot: The robot.
        q: The start configuration (nq).
    """
    bad = joint_limit_violations(robot, q)
    if bad:
        listed = "; ".join(f"{n} = {v:.4g} not in [{lo:.4g}, {hi:.4g}]" for n, v, lo, hi in bad)
        warnings.warn(
            f"the start leaves the URDF's joint limits [rad or m]: {listed} "
            "(dffsm does not enforce them; change initial.joint_guess or the paths)",
            DffsmWarning,
            stacklevel=3,
        )


def robot_file_record(robot: FreeFloatingRobot) -> dict[str, Any]:
    """Where a run's robot came from, so a result can find and check it again.

    Args:
        robot: The robot.

    Returns:
        ``path``: the file, absolute (a shipped robot's name as it is); ``sha256``:
        the hash of the URDF text the model was built from (xacro expanded).
    """
    source = Path(robot.source)
    path = str(source.resolve()) if source.is_file() else robot.source
    return {"path": path, "sha256": hashlib.sha256(robot.urdf.encode()).hexdigest()}
