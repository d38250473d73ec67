"""Robots composed in Python from other packages' descriptions (``"dual-ur5"``)."""

from __future__ import annotations

import numpy as np

from ..exceptions import DffsmError
from .description import ArmMount, compose_robot, example_robot_data_dir

__all__ = ["BUILTIN_ROBOTS", "dual_ur5_urdf"]

#: Robots shipped with dffsm, loadable by name, with their natural root joint.
BUILTIN_ROBOTS = {"paper": "planar", "dual-ur5": "free-flyer"}


def dual_ur5_urdf() -> str:
    """URDF of two UR5 arms on a 1 m cube base of 100 kg, arms pointing along +y.

    Returns:
        URDF text; end effectors ``a_ee`` and ``b_ee`` at the arms' ``tool0``.
    """
    ur5 = example_robot_data_dir() / "robots/ur_description/urdf/ur5_robot.urdf"
    if not ur5.is_file():
        raise DffsmError(f"the UR5 description is missing from example-robot-data: {ur5}")
    arms = [
        ArmMount(
            ur5,
            prefix=f"{side}_",
            tip="tool0",
            ee=f"{side}_ee",
            xyz=(x, 0.5, 0.0),
            rpy=(-np.pi / 2, 0.0, 0.0),
        )
        for side, x in (("a", 0.3), ("b", -0.3))
    ]
    return compose_robot(arms, name="dual_ur5", base_size=(1.0, 1.0, 1.0), base_mass=100.0)
