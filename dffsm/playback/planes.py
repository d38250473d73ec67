"""The plane a path is drawn in: the coordinate plane it lies in, or the plane it spans.

A desired path's positions (T x 3) spread along at most three principal
directions (the singular vectors of the centred samples). The direction of
least spread is the normal of the plane the path spans. ``auto`` draws the
path in the coordinate plane (x-y, x-z, y-z) whose normal is nearest to it,
when that is within :data:`ALIGNED_DEG`; a path in an oblique plane is drawn
in that plane itself, its two principal directions, each axis labelled with
its direction in world coordinates. A planar task has only the x-y plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidOptionError

__all__ = ["ALIGNED_DEG", "Plane", "path_plane"]

#: A path whose plane's normal is within this of a coordinate axis is drawn in that
#: coordinate plane (its axes are the world's own) [deg].
ALIGNED_DEG = 15.0
#: Spread below this is no spread [m]: a point, or a line, spans no plane of its own (nor
#: does a line whose second spread is below 1e-4 of its first: a micrometre of jitter on
#: half a metre gives no plane).
_FLAT = 1e-9

_COORDINATE = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
_NAMES = "xyz"


@dataclass(frozen=True)
class Plane:
    """Two directions to draw positions along.

    Attributes:
        name: ``"xy"``, ``"xz"``, ``"yz"`` or ``"path"``.
        basis: The directions (2 x dim), unit rows, in world coordinates.
        labels: The axes' labels, with the unit.
    """

    name: str
    basis: np.ndarray
    labels: tuple[str, str]

    def project(self, points: np.ndarray) -> np.ndarray:
        """Positions (T x dim) [m] as coordinates along the two directions (T x 2) [m]."""
        return np.asarray(points) @ self.basis.T


def _coordinate(name: str, dim: int) -> Plane:
    a, b = _COORDINATE[name]
    basis = np.zeros((2, dim))
    basis[0, a] = basis[1, b] = 1.0
    return Plane(name, basis, (f"{_NAMES[a]} [m]", f"{_NAMES[b]} [m]"))


def _direction_label(d: np.ndarray) -> str:
    terms = [f"{c:+.2f}{_NAMES[k]}" for k, c in enumerate(d) if abs(c) >= 0.005]
    return f"along {' '.join(terms).lstrip('+')} [m]"


def path_plane(points: np.ndarray, choice: str = "auto") -> Plane:
    """The plane to draw a path in.

    Args:
        points: The path's positions (T x 2 or T x 3) [m], world frame.
        choice: ``"auto"``, ``"xy"``, ``"xz"``, ``"yz"`` or ``"path"`` (see the module).

    Returns:
        The plane.

    Raises:
        InvalidOptionError: If ``choice`` is not one of them, or not ``auto``/``xy``
            for a planar task.
    """
    points = np.asarray(points, dtype=float)
    dim = points.shape[1]
    if dim == 2:
        if choice not in ("auto", "xy"):
            raise InvalidOptionError("plane (a planar task's)", choice, ("auto", "xy"))
        return _coordinate("xy", 2)
    if choice in _COORDINATE:
        return _coordinate(choice, dim)
    if choice not in ("auto", "path"):
        raise InvalidOptionError("plane", choice, ("auto", "xy", "xz", "yz", "path"))
    finite = points[np.isfinite(points).all(axis=1)]
    if len(finite) < 3:
        return _coordinate("xy", dim)
    centred = finite - finite.mean(axis=0)
    _, spread, vt = np.linalg.svd(centred, full_matrices=False)
    if spread[1] < max(_FLAT * math.sqrt(len(finite)), 1e-4 * spread[0]):
        # a point or a line: the coordinate plane that holds most of it
        k = int(np.argmin(np.abs(vt[0]))) if spread[0] > _FLAT else 2
        return _coordinate({0: "yz", 1: "xz", 2: "xy"}[k], dim)
    normal = vt[2]
    axis = int(np.argmax(np.abs(normal)))
    if choice == "auto" and abs(normal[axis]) >= math.cos(math.radians(ALIGNED_DEG)):
        return _coordinate({0: "yz", 1: "xz", 2: "xy"}[axis], dim)
    u, v = vt[0], vt[1]
    # signs that read naturally: each direction's largest component positive
    u = u if u[np.argmax(np.abs(u))] > 0 else -u
    v = v if v[np.argmax(np.abs(v))] > 0 else -v
    return Plane("path", np.vstack([u, v]), (_direction_label(u), _direction_label(v)))
