"""The end effectors of a description: the frames named, or the tool frames to choose from.

Answered from the Pinocchio model rather than from the file's names: the leaf
frames of each arm are the candidates offered when a name is not a frame.
"""

from __future__ import annotations

from collections.abc import Sequence

import pinocchio as pin

from ..exceptions import EndEffectorError

__all__ = ["DEFAULT_END_EFFECTORS", "resolve_end_effectors", "tool_frame_candidates"]

#: The end-effector frames assumed when none are named (the shipped robots' names).
DEFAULT_END_EFFECTORS = ("a_ee", "b_ee")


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
