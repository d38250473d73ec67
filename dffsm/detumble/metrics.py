"""The figures of merit of a post-capture run, read off its logged arrays (docs/detumble.md).

* detumble time: from the closure to the first instant after which the target's
  spin ``|omega|`` stays under 1 % of its spin at the start (``detumble_time_s``),
  and under 1 % of its spin just after the closure (``detumble_from_grasp_s``:
  the grasp's impulse alone may take most of a light target's spin);
* peak internal force: ``max |f_a - f_b| / 2`` after the closure, ``f_i`` the
  force of tool i's grasp on the target (its part that the target's motion
  does not need: equal and opposite);
* peak base attitude excursion: the largest angle between the base's orientation
  and its orientation at the closure (and at the start, over the whole run);
* the base's angular rate at the end (it keeps what momentum the target gave up);
* peak torque, over the run and after the closure; the whole system's momentum
  change over the run.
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


def _settled(t: np.ndarray, spin: np.ndarray, after: np.ndarray, level: float,
             closed_at: float) -> float | None:
    """From the closure to when ``spin`` stays under ``level`` (None: it does not by the end)."""
    if level <= 0:  # nothing was spinning
        return 0.0
    above = np.nonzero(after & (spin >= level))[0]
    if not len(above):
        return 0.0
    if above[-1] + 1 >= len(t):
        return None
    return float(t[above[-1] + 1] - closed_at)


def detumble_metrics(
    arrays: dict[str, np.ndarray], closed_at: float, planar: bool
) -> dict[str, Any]:
    """The post-capture figures of a run's arrays (rows cut to those run).

    Args:
        arrays: ``t``, ``q``, ``v``, ``tau``, ``target_v``, ``grasp_force``, ``momentum``.
        closed_at: When the grasp closed [s].
        planar: A planar root.

    Returns:
        A JSON-ready dict (units in the keys).
    """
    t = arrays["t"]
    if not len(t):
        return {}
    after = t >= closed_at
    spin = np.linalg.norm(arrays["target_v"][:, 3:6], axis=1)
    spin0 = float(spin[0])
    angles = base_angles(arrays["q"], planar)
    out: dict[str, Any] = {"start_spin_radps": spin0,
                           "peak_torque_Nm": float(np.abs(arrays["tau"]).max()),
                           "peak_base_angle_run_rad": float(angles.max())}  # fmt: skip
    if after.any():
        first = int(np.argmax(after))
        spin_c = float(spin[first])
        out["grasp_spin_radps"] = spin_c
        out["final_spin_radps"] = float(spin[-1])
        out["final_spin_fraction"] = float(spin[-1] / spin0) if spin0 > 0 else 0.0
        out["detumble_time_s"] = _settled(t, spin, after, SPIN_FRACTION * spin0, closed_at)
        out["detumble_from_grasp_s"] = _settled(t, spin, after, SPIN_FRACTION * spin_c,
                                                closed_at)  # fmt: skip
        out["peak_internal_force_N"] = float(internal_forces(arrays["grasp_force"][after]).max())
        out["peak_torque_after_Nm"] = float(np.abs(arrays["tau"][after]).max())
        out["peak_base_angle_rad"] = float(base_angles(arrays["q"][first:], planar).max())
        v = arrays["v"][-1]
        out["final_base_rate_radps"] = float(abs(v[2]) if planar else np.linalg.norm(v[3:6]))
    h = arrays["momentum"]
    out["run_momentum_change"] = float(np.abs(h - h[0]).max())
    return out
