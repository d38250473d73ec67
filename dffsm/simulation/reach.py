"""Whether the desired paths stay within the arms' reach while the base drifts.

With a nonzero momentum the base drifts and turns for the whole run
(docs/math.md section 10), carrying the arms' workspaces away from paths fixed
in the world. :func:`reach_problem` finds the first tick at which a desired
end-effector position lies beyond what its arm can reach from its first
joint: an upper bound, the sum of the distances between the chain's joint
origins and the end-effector frame, so a run it flags cannot track.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..model.kinematics import arm_reach
from ..model.robot import FreeFloatingRobot

__all__ = ["reach_distances", "reach_problem"]


def reach_distances(
    robot: FreeFloatingRobot, q: np.ndarray, x_des: np.ndarray
) -> list[tuple[str, np.ndarray, float]]:
    """Each desired position's distance from its arm's first joint, and the arm's reach.

    Args:
        robot: The robot (its geometry).
        q: Configurations, one row a tick (N, nq).
        x_des: Desired task positions (N, nee pe) [m], or a pose task's coordinates (N, m).

    Returns:
        Per end effector: its name, the distances (N) [m] and its reach [m].
    """
    pe = len(robot.pos_rows)
    p = q[:, :pe]
    if robot.root == "planar":
        c, s = q[:, 2], q[:, 3]
        rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)
    else:
        rot = np.array([pin.Quaternion(*row[[6, 3, 4, 5]]).toRotationMatrix() for row in q])
    # positions alone (a result's x_des) or each end effector's position and orientation rows
    r = x_des.shape[1] // len(robot.frame_ids)
    out = []
    for e, (joint, reach) in enumerate(arm_reach(robot.model, robot.frame_ids)):
        mount = robot.model.jointPlacements[joint].translation[:pe]
        shoulder = p + rot @ mount
        dist = np.linalg.norm(x_des[:, e * r : e * r + pe] - shoulder, axis=1)
        out.append((robot.end_effectors[e], dist, float(reach)))
    return out


def reach_problem(
    robot: FreeFloatingRobot, q: np.ndarray, x_des: np.ndarray
) -> tuple[int, str] | None:
    """The first tick at which a desired position is out of its arm's reach.

    Args:
        robot: The plant's robot (its geometry).
        q: Plant configurations, one row a tick (N, nq).
        x_des: Desired task positions (N, m) [m].

    Returns:
        ``(tick, detail)``, the detail following the quantity ``x_des`` and naming
        the end effector, the distance and the reach; None if every desired
        position is within reach.
    """
    if not len(q):
        return None
    p = q[:, : len(robot.pos_rows)]
    first_bad, detail = len(q), ""
    for name, dist, reach in reach_distances(robot, q, x_des):
        bad = np.flatnonzero(dist > reach)
        if bad.size and bad[0] < first_bad:
            k = int(bad[0])
            first_bad = k
            detail = (
                f"of {name} is {dist[k]:.3f} m from its arm's first "
                f"joint, beyond the arm's reach of {reach:.3f} m (the base drifted "
                f"{float(np.linalg.norm(p[k] - p[0])):.3f} m); lower the momentum or shorten "
                "the run"
            )
    return None if first_bad == len(q) else (first_bad, detail)
