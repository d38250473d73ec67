"""The root joint of a description: whether a planar root fits it, and how it was chosen.

A planar root only fits a robot whose every arm joint moves its body within the
base's xy plane (:func:`check_planar_root`); a free-flyer fits any tree.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import UnsupportedJointError
from .shipped import BUILTIN_ROBOTS

__all__ = ["check_planar_root", "out_of_plane_joints", "root_note"]

#: Joint-axis components off the plane below this count as round-off (URDF axes are
#: written with a few digits, e.g. rpy = 1.5708 for pi/2).
_PLANE_TOL = 1e-3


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
    if root is not None:
        return "as given"
    if path in BUILTIN_ROBOTS and not Path(path).is_file():
        return "the shipped robot's own"
    return "the default for a file: every arm joint turns about the base's z"
