"""The plane a path is drawn in (dffsm.playback.planes): its own, or the coordinate one."""

from __future__ import annotations

import numpy as np
import pytest

from dffsm.exceptions import InvalidOptionError
from dffsm.playback.planes import ALIGNED_DEG, path_plane


def _circle(center, u, v, radius=0.05, samples=400):
    s = np.linspace(0.0, 2 * np.pi, samples)
    return np.asarray(center) + radius * (np.outer(np.cos(s), u) + np.outer(np.sin(s), v))


@pytest.mark.parametrize(("plane", "u", "v"), [
    ("yz", (0, 1, 0), (0, 0, 1)), ("xz", (1, 0, 0), (0, 0, 1)), ("xy", (1, 0, 0), (0, 1, 0)),
])  # fmt: skip
def test_a_circle_in_a_coordinate_plane_is_drawn_in_that_plane(plane, u, v):
    """Baxter's circles lie in the y-z plane: drawn there, axes labelled in world coordinates."""
    found = path_plane(_circle((0.6, -0.3, 0.2), u, v), "auto")
    assert found.name == plane
    assert found.labels == (f"{plane[0]} [m]", f"{plane[1]} [m]")


def test_a_slightly_tilted_circle_still_takes_the_coordinate_plane():
    tilt = np.radians(ALIGNED_DEG - 3.0)
    v = (0.0, np.cos(tilt), np.sin(tilt))  # an x-y circle tilted about x
    assert path_plane(_circle((0, 0, 0), (1, 0, 0), v), "auto").name == "xy"
    tilt = np.radians(ALIGNED_DEG + 3.0)
    v = (0.0, np.cos(tilt), np.sin(tilt))
    assert path_plane(_circle((0, 0, 0), (1, 0, 0), v), "auto").name == "path"


@pytest.mark.parametrize("seed", range(5))
def test_an_oblique_circle_is_drawn_in_its_own_plane_at_its_own_size(seed):
    rng = np.random.default_rng(seed)
    u, v = np.linalg.qr(rng.standard_normal((3, 3)))[0][:, :2].T
    normal = np.cross(u, v)
    if np.abs(normal).max() > np.cos(np.radians(ALIGNED_DEG)):
        pytest.skip("this draw is near a coordinate plane")
    center = rng.uniform(-1, 1, 3)
    points = _circle(center, u, v, radius=0.07)
    found = path_plane(points, "auto")
    assert found.name == "path"
    np.testing.assert_allclose(found.basis @ found.basis.T, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(found.basis @ normal, 0.0, atol=1e-9)  # in the path's plane
    uv = found.project(points)
    radii = np.linalg.norm(uv - found.project(center), axis=1)
    np.testing.assert_allclose(radii, 0.07, rtol=1e-6)  # the circle stays a circle, to scale
    assert all(label.startswith("along ") and label.endswith(" [m]") for label in found.labels)


def test_points_and_lines_and_planar_tasks():
    assert path_plane(np.tile([0.1, 0.2, 0.3], (50, 1))).name == "xy"
    line = np.outer(np.linspace(0, 1, 50), [0.0, 0.0, 1.0])
    assert path_plane(line).name in ("xz", "yz")  # a vertical line: a plane that holds it
    assert path_plane(np.zeros((10, 2))).name == "xy"
    with pytest.raises(InvalidOptionError, match="planar task's.*'auto', 'xy'"):
        path_plane(np.zeros((10, 2)), "yz")
    with pytest.raises(InvalidOptionError, match="plane='sideways'"):
        path_plane(np.zeros((10, 3)), "sideways")
    assert path_plane(np.zeros((10, 3)), "xz").name == "xz"
