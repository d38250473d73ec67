"""What every desired orientation is, and the ways a scenario writes one rotation.

One rotation is written as roll-pitch-yaw ``rpy`` [rad] (URDF's convention,
``R = Rz(yaw) Ry(pitch) Rx(roll)``), as a unit quaternion ``quaternion``
``(w, x, y, z)``, or, on a planar robot, as a ``yaw`` [rad] about z.
"""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import InvalidParameterError
from ..params import Params

__all__ = ["Orientation", "QUATERNION_TOLERANCE", "rotation", "unit_vector"]

#: How far from 1 a quaternion's or an axis's norm may be: rounded numbers
#: (0.7071) pass and are normalised; anything further is a mistake.
QUATERNION_TOLERANCE = 1e-3


class Orientation(Params):
    """A desired end-effector orientation ``R_d(t)``."""

    table = "paths.orientation"

    @property
    def rows(self) -> int:
        """Task rows: 3 (spatial, a rotation vector) or 1 (planar, a yaw)."""
        raise NotImplementedError

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Orientation, world angular velocity [rad/s] and acceleration [rad/s^2] at ``t`` [s].

        Args:
            t: Time [s].

        Returns:
            ``(o, omega, omega_dot)``, each of length :attr:`rows`: ``o`` the
            rotation vector ``log(R_d)`` [rad] (in a ball of radius pi) or the yaw [rad].
        """
        o, w, dw = self.evaluate_many(np.array([float(t)]))
        return o[0], w[0], dw[0]

    def evaluate_many(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`evaluate` at many times: three arrays (N, :attr:`rows`).

        Args:
            t: Times (N) [s].
        """
        raise NotImplementedError


def unit_vector(name: str, value: tuple[float, ...], size: int, what: str) -> np.ndarray:
    """A vector of ``size`` entries whose norm is 1 within :data:`QUATERNION_TOLERANCE`, normalised.

    Raises:
        InvalidParameterError: If it has another size, or another norm (zero included).
    """
    v = np.asarray(value, dtype=float)
    if v.shape != (size,):
        raise InvalidParameterError(name, value, f"give {size} numbers ({what})")
    norm = float(np.linalg.norm(v))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        hint = "" if norm == 0.0 else f": divide it by its norm {norm:.6g}"
        raise InvalidParameterError(
            name, value, f"must be a unit {what} (its norm is {norm:.6g}){hint}"
        )
    return v / norm


def rotation(
    names: tuple[str, str, str],
    rpy: tuple[float, ...] | None,
    quaternion: tuple[float, ...] | None,
    yaw: float | None,
) -> np.ndarray | float:
    """The one rotation that exactly one of ``rpy``, ``quaternion`` and ``yaw`` gives.

    Args:
        names: The three fields' names, for messages (``("start_rpy", ...)``).
        rpy: Roll, pitch, yaw [rad], or None.
        quaternion: ``(w, x, y, z)``, or None.
        yaw: A planar yaw [rad], or None.

    Returns:
        The rotation matrix (3 x 3), or the yaw [rad] (planar).

    Raises:
        InvalidParameterError: If none or more than one is given, or one is malformed.
    """
    given = [n for n, v in zip(names, (rpy, quaternion, yaw), strict=True) if v is not None]
    if len(given) != 1:
        raise InvalidParameterError(
            given[0] if given else names[0],
            tuple(given) if given else None,
            f"give exactly one of {', '.join(names)} (the yaw for a planar robot)",
        )
    if yaw is not None:
        return float(yaw)
    if rpy is not None:
        if len(rpy) != 3:
            raise InvalidParameterError(names[0], rpy, "give roll, pitch, yaw [rad]")
        return _rpy_matrix(*rpy)
    w, x, y, z = unit_vector(names[1], quaternion or (), 4, "quaternion (w, x, y, z)")
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])  # fmt: skip
