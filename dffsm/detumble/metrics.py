"""The figures of merit of a post-capture run, read off its logged arrays (docs/detumble.md).

* detumble time: from the closure to the first instant after which the target's
  spin ``|omega|`` stays under 1 % of its spin at the start;
* peak internal force: ``max |f_a - f_b| / 2`` after the closure, ``f_i`` the
  force of tool i's grasp on the target (its part that the target's motion
  does not need: equal and opposite);
* peak base attitude excursion: the largest angle between the base's orientation
  and its start orientation;
* peak torque, before and after the closure; whole-system momentum change.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["SPIN_FRACTION", "base_angles", "detumble_metrics", "internal_forces"]

#: The target counts as detumbled once its spin stays under this fraction of its start spin.
SPIN_FRACTION = 0.01


def internal_forces(grasp_force: np.ndarray) -> np.ndarray:
    """``|f_a - f_b| / 2`` per row from the logged grasp forces on the tools (N, E, 3) [N].

    The logged forces act on the tools; the target feels their opposites, and
    the difference of the two is the same either way.
    """
    return 0.5 * np.linalg.norm(grasp_force[:, 0] - grasp_force[:, 1], axis=1)


def base_angles(q: np.ndarray, planar: bool) -> np.ndarray:
    """The base's rotation angle from its start orientation, per row [rad].

    Args:
        q: Logged configurations (N, nq), Pinocchio's layout (planar: x, y, cos, sin;
            free-flyer: position, quaternion x, y, z, w).
        planar: A planar root.
    """
    if planar:
        yaw = np.unwrap(np.arctan2(q[:, 3], q[:, 2]))
        return np.abs(yaw - yaw[0])
    quat = q[:, 3:7] / np.linalg.norm(q[:, 3:7], axis=1, keepdims=True)
    dots = np.clip(np.abs(quat @ quat[0]), 0.0, 1.0)
    return 2.0 * np.arccos(dots)


def detumble_metrics(
    arrays: dict[str, np.ndarray], closed_at: float, planar: bool
) -> dict[str, Any]:
    """The post-capture figures of a run's arrays (rows cut to those run).

    Args:
        arrays: ``t``, ``q``, ``tau``, ``target_v``, ``grasp_force``, ``momentum``.
        closed_at: When the grasp closed [s].
        planar: A planar root.

    Returns:
        A JSON-ready dict (units in the keys).
    """
    t = arrays["t"]
    after = t >= closed_at
    spin = np.linalg.norm(arrays["target_v"][:, 3:6], axis=1)
    spin0 = float(spin[0]) if len(spin) else 0.0
    out: dict[str, Any] = {"start_spin_radps": spin0}
    if after.any():
        out["final_spin_radps"] = float(spin[after][-1])
        out["final_spin_fraction"] = float(spin[after][-1] / spin0) if spin0 > 0 else 0.0
        above = np.nonzero(after & (spin >= SPIN_FRACTION * spin0))[0]
        if spin0 > 0 and (not len(above) or above[-1] + 1 < len(t)):
            first = int(above[-1]) + 1 if len(above) else int(np.argmax(after))
            out["detumble_time_s"] = float(t[first] - closed_at)
        else:
            out["detumble_time_s"] = None
        out["peak_internal_force_N"] = float(internal_forces(arrays["grasp_force"][after]).max())
        out["peak_torque_after_Nm"] = float(np.abs(arrays["tau"][after]).max())
    out["peak_torque_Nm"] = float(np.abs(arrays["tau"]).max()) if len(t) else 0.0
    out["peak_base_angle_rad"] = float(base_angles(arrays["q"], planar).max()) if len(t) else 0.0
    h = arrays["momentum"]
    out["momentum_change"] = float(np.abs(h - h[0]).max()) if len(h) else 0.0
    return out
