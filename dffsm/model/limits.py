"""The URDF's limits of the arm joints: effort (torque saturation) and position.

dffsm does not enforce position limits; a start outside them is warned about
(:func:`warn_start_limits`), and ``dffsm check`` and a run's notices report
paths that leave them.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..exceptions import DffsmWarning, InvalidParameterError

if TYPE_CHECKING:
    from .free_floating import FreeFloatingRobot

__all__ = ["joint_limit_violations", "position_limits", "torque_limits", "warn_start_limits"]

#: Pinocchio's stand-in for "no limit given" (the URDF had none) is +-max float.
_NO_LIMIT = 1e300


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
