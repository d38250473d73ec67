"""Locked joints: which joints of a description move, and freezing the others.

A real robot's file describes more than its two arms: fingers, a head, wheels,
casters, legs, a torso. The controllers move the arms: the joints on exactly one
path from the base to an end effector. :func:`plan_locks` locks every other
joint by default and says why for each (:class:`LockedJoint`); ``locked_joints``
locks more (names or shell-style patterns, optionally with values) and
``keep_joints`` keeps moving what the default would lock (a torso that both
arms share, say). :func:`lock_joints` then freezes them with Pinocchio's
``buildReducedModel``, which merges each locked body into its parent.
"""

from __future__ import annotations

import fnmatch
import math
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import pinocchio as pin

from ..exceptions import InvalidParameterError, UnknownNameError
from ..params import is_finite_number

if TYPE_CHECKING:
    from .repair import InertiaRepair

__all__ = [
    "NAMED",
    "OFF_PATH",
    "SHARED",
    "LockedJoint",
    "load_notes",
    "lock_joints",
    "plan_locks",
]

#: Why a joint was locked: it is on no path from the base to an end effector.
OFF_PATH = "on no path from the base to an end effector"
#: It is on the paths of two or more end effectors (a torso).
SHARED = "shared by the paths of"
#: It was named (or matched a pattern) in ``locked_joints``.
NAMED = "named in locked_joints"

#: Pinocchio's stand-in for "no limit given" is +-max float.
_NO_LIMIT = 1e300


@dataclass(frozen=True)
class LockedJoint:
    """A joint frozen when the robot was loaded.

    Attributes:
        name: The joint.
        value: Where it is frozen: its angle [rad] or position [m] (a continuous
            joint's angle; NaN for a joint of more than one coordinate, frozen at
            its neutral configuration).
        reason: Why: :data:`OFF_PATH`, :data:`SHARED` (followed by the end
            effectors) or :data:`NAMED`, and a note when the neutral value lay
            outside the joint's limits.
    """

    name: str
    value: float
    reason: str

    def describe(self) -> str:
        """One line: the joint, its value and why it was locked."""
        shown = "neutral" if math.isnan(self.value) else f"{self.value:.6g}"
        return f"{self.name} = {shown}: {self.reason}"


def _paths(model: pin.Model, frame_ids: Sequence[int]) -> dict[int, list[int]]:
    """Joint index -> the end effectors (indices) whose path from the base it lies on."""
    on: dict[int, list[int]] = {}
    for i, fid in enumerate(frame_ids):
        k = model.frames[fid].parentJoint
        while k > 1:
            on.setdefault(k, []).append(i)
            k = model.parents[k]
    return on


def _patterns(value: object, key: str) -> list[str]:
    """The names or patterns of ``locked_joints`` or ``keep_joints``, checked."""
    if isinstance(value, str):  # list("torso") would be five one-letter names
        raise InvalidParameterError(key, value, f'must be a list of names or patterns: ["{value}"]')
    names = list(value)  # type: ignore[call-overload]
    bad = [v for v in names if not isinstance(v, str) or not v]
    if bad:
        raise InvalidParameterError(key, bad, "must be joint names or patterns (strings)")
    return names


def _match(patterns: Sequence[str], joints: Sequence[str], key: str) -> dict[str, list[str]]:
    """Joint -> the patterns that name it, an exact name first; one naming none is an error."""
    out: dict[str, list[str]] = {}
    for pattern in patterns:
        hits = [j for j in joints if fnmatch.fnmatchcase(j, pattern)]
        if not hits:
            raise UnknownNameError("joint", pattern, list(joints), where=key)
        for j in hits:
            out.setdefault(j, []).append(pattern)
    for j, named in out.items():
        named.sort(key=lambda pattern: pattern != j)  # the joint's own name beats a pattern
    return out


def _given(locked: Mapping[str, object], joint: str, patterns: list[str]) -> object:
    """The value a table of locked joints gives ``joint``: its own entry, or one pattern's."""
    if patterns[0] == joint:
        return locked[joint]
    values = {repr(locked[p]) for p in patterns}
    if len(values) > 1:
        raise InvalidParameterError(
            "locked_joints",
            {p: locked[p] for p in patterns},
            f"these patterns give {joint} different values; name {joint} itself to choose",
        )
    return locked[patterns[0]]


def _value(model: pin.Model, k: int, given: object, key: str) -> tuple[float, str]:
    """Where a locked joint stays (NaN: its neutral configuration), and a note on its limits.

    Without a value a one-coordinate joint stays at 0, or at its nearest limit
    when 0 lies outside them (a gripper whose fingers cannot close fully).
    """
    joint = model.joints[k]
    name = model.names[k]
    i, nq = joint.idx_q, joint.nq
    one_angle = nq == 1 or (nq == 2 and joint.nv == 1)  # revolute, prismatic, continuous
    if given is None:
        if nq != 1:
            return (0.0 if one_angle else math.nan), ""
        lo, hi = float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])
        if -_NO_LIMIT < lo <= hi < _NO_LIMIT and not lo <= 0.0 <= hi:
            near = lo if lo > 0 else hi
            return near, f" (0 lies outside its limits [{lo:g}, {hi:g}])"
        return 0.0, ""
    if not is_finite_number(given):
        raise InvalidParameterError(f"{key}[{name!r}]", given, "must be a finite number [rad or m]")
    if one_angle:
        value = float(given)  # type: ignore[arg-type]
        lo, hi = float(model.lowerPositionLimit[i]), float(model.upperPositionLimit[i])
        if nq == 1 and -_NO_LIMIT < lo <= hi < _NO_LIMIT and not lo <= value <= hi:
            return value, f" (outside its limits [{lo:g}, {hi:g}])"
        return value, ""
    raise InvalidParameterError(
        f"{key}[{name!r}]", given, "only a joint of one angle or length takes a value"
    )


def plan_locks(
    model: pin.Model,
    frame_ids: Sequence[int],
    locked: Sequence[str] | Mapping[str, float | None] = (),
    keep: Sequence[str] = (),
    end_effectors: Sequence[str] = (),
) -> tuple[LockedJoint, ...]:
    """Which joints to lock, where, and why.

    Args:
        model: The model as built from the file (joint 1 is the root).
        frame_ids: The end-effector frames.
        locked: More joints to lock: names or shell-style patterns (``"*finger*"``),
            at 0 (or their nearest limit), or a table of them to values [rad or m;
            None: as for a name alone].
        keep: Names or patterns of joints to keep moving although the default
            locks them (off every path or shared by several).
        end_effectors: The end-effector names, for the reasons.

    Returns:
        The joints to lock, in model order.

    Raises:
        UnknownNameError: A name or pattern that matches no joint (the message
            lists them).
        InvalidParameterError: A joint both locked and kept, one string instead of
            a list, a value that is not a finite number, a value for a joint of
            several coordinates, or two patterns giving one joint different values.
    """
    joints = [model.names[k] for k in range(2, model.njoints)]
    named = _match(_patterns(locked, "locked_joints"), joints, "locked_joints")
    kept = _match(_patterns(keep, "keep_joints"), joints, "keep_joints")
    both = sorted(set(named) & set(kept), key=joints.index)
    if both:
        raise InvalidParameterError(
            "keep_joints",
            list(keep),
            f"{', '.join(both)} {'is' if len(both) == 1 else 'are'} also in locked_joints",
        )
    paths = _paths(model, frame_ids)
    out = []
    for k in range(2, model.njoints):
        name = model.names[k]
        on = paths.get(k, [])
        if name in named:
            reason = NAMED
        elif name in kept or len(on) == 1:
            continue
        elif not on:
            reason = OFF_PATH
        else:
            tools = [end_effectors[i] if i < len(end_effectors) else str(i) for i in on]
            reason = f"{SHARED} {', '.join(tools)}"
        given = None
        if isinstance(locked, Mapping) and name in named:
            given = _given(locked, name, named[name])
        value, note = _value(model, k, given, "locked_joints")
        out.append(LockedJoint(name, value, reason + note))
    return tuple(out)


def lock_joints(model: pin.Model, plan: Sequence[LockedJoint]) -> pin.Model:
    """Freeze the planned joints with Pinocchio's ``buildReducedModel``.

    Args:
        model: The model as built from the file.
        plan: What :func:`plan_locks` decided.

    Returns:
        The reduced model (the input itself when nothing is locked).
    """
    if not plan:
        return model
    q_lock = pin.neutral(model)
    ids = []
    for lock in plan:
        k = model.getJointId(lock.name)
        joint = model.joints[k]
        if not math.isnan(lock.value):
            i = joint.idx_q
            if joint.nq == 1:
                q_lock[i] = lock.value
            else:
                q_lock[i : i + 2] = (math.cos(lock.value), math.sin(lock.value))
        ids.append(k)
    return pin.buildReducedModel(model, sorted(ids), q_lock)


def load_notes(
    locked: Sequence[LockedJoint], repairs: Sequence[InertiaRepair] = (), width: int = 100
) -> list[str]:
    """What a load locked and repaired, grouped by why: the lines ``info`` and ``check`` print.

    Args:
        locked: The locked joints (:attr:`FreeFloatingRobot.locked`).
        repairs: The repaired bodies (:attr:`FreeFloatingRobot.repairs`).
        width: Line width the joint lists are wrapped at.

    Returns:
        The lines (none when nothing was locked or repaired).
    """
    lines = []
    if locked:
        lines.append(f"locked       {len(locked)} joints (keep_joints or --keep keeps one moving)")
        groups: dict[str, list[str]] = {}
        for j in locked:
            why, _, note = j.reason.partition(" (")  # a note on the limits is the joint's own
            shown = j.name if j.value == 0 or math.isnan(j.value) else f"{j.name} = {j.value:g}"
            groups.setdefault(why, []).append(shown + (f" ({note}" if note else ""))
        for reason, names in groups.items():
            text = f"{reason} ({len(names)}): {', '.join(names)}"
            lines += textwrap.wrap(text, width, initial_indent="  ", subsequent_indent="      ")
    lines += [f"repaired     {fix.describe()}" for fix in repairs]
    return lines
