"""Locked joints: the joints of a description frozen before the dynamics are built.

A gripper's fingers, a head or a torso are joints the task does not move;
Pinocchio's ``buildReducedModel`` fixes their bodies to their parents.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pinocchio as pin

from ..exceptions import InvalidParameterError, UnknownNameError
from ..params import is_finite_number

__all__ = ["lock_joints"]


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
