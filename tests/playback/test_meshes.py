"""What an offline page embeds, made small: key frames of the animation, simplified meshes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dffsm.playback.geometry import KEYFRAME_TOLERANCE, keyframes
from dffsm.playback.meshes import _colour, cluster

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("seed", range(6))
def test_interpolating_the_key_frames_stays_within_the_tolerance_everywhere(seed):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, 60, 1801))
    walk = np.cumsum(rng.standard_normal((1801, 3)) * rng.uniform(1e-5, 1e-3), axis=0)
    tol = 1e-4
    kept = keyframes(t, walk, tol)
    assert kept[0] == 0 and kept[-1] == len(t) - 1 and np.all(np.diff(kept) > 0)
    rebuilt = np.column_stack([np.interp(t, t[kept], walk[kept, k]) for k in range(3)])
    assert np.linalg.norm(rebuilt - walk, axis=1).max() <= tol * (1 + 1e-9)


def test_steady_motion_keeps_few_frames_and_a_jerk_keeps_its_frames():
    t = np.linspace(0, 60, 1801)
    line = np.outer(t, [0.01, 0.0, -0.02])
    assert list(keyframes(t, line, 1e-4)) == [0, 1800]
    circle = np.column_stack([0.1 * np.cos(0.3 * t), 0.1 * np.sin(0.3 * t), 0 * t])
    assert len(keyframes(t, circle, KEYFRAME_TOLERANCE[0])) < 0.25 * len(t)
    step = line.copy()
    step[900:] += [0.0, 0.05, 0.0]
    assert {899, 900} <= set(keyframes(t, step, 1e-4))


def _sphere(n: int = 80) -> tuple[np.ndarray, np.ndarray]:
    u, v = np.meshgrid(np.linspace(0, np.pi, n), np.linspace(0, 2 * np.pi, 2 * n))
    points = np.column_stack([
        (np.sin(u) * np.cos(v)).ravel(), (np.sin(u) * np.sin(v)).ravel(), np.cos(u).ravel()
    ])  # fmt: skip
    rows, cols = u.shape
    k = np.arange(rows * cols).reshape(rows, cols)
    a, b, c, d = k[:-1, :-1].ravel(), k[1:, :-1].ravel(), k[1:, 1:].ravel(), k[:-1, 1:].ravel()
    return 0.05 * points, np.vstack([np.column_stack([a, b, c]), np.column_stack([a, c, d])])


def test_a_simplified_mesh_fits_the_budget_and_keeps_its_shape():
    vertices, faces = _sphere()
    assert len(faces) > 20_000
    small_v, small_f = cluster(vertices, faces, 1500)
    assert 100 < len(small_f) <= 1500
    assert small_f.max() < len(small_v)
    assert np.all((small_f[:, 0] != small_f[:, 1]) & (small_f[:, 1] != small_f[:, 2])
                  & (small_f[:, 0] != small_f[:, 2]))  # fmt: skip
    radius = np.linalg.norm(small_v[np.unique(small_f)], axis=1)
    assert np.abs(radius - 0.05).max() < 0.1 * 0.05  # still a 5 cm sphere
    same_v, same_f = cluster(vertices[:30], faces[:10] % 30, 1500)  # fits already
    assert same_f.shape == (10, 3) and same_v.shape == (30, 3)


def test_a_mesh_colour_comes_from_its_file_else_the_description():
    dae = ('<COLLADA><library_effects><effect id="red-fx"><diffuse><color>0.8 0.1 0.1 1'
           '</color></diffuse></effect></library_effects><library_materials><material '
           'id="red" name="red"><instance_effect url="#red-fx"/></material></library_materials>'
           '<triangles material="redsym" count="10"></triangles><instance_material '
           'symbol="redsym" target="#red"/></COLLADA>')  # fmt: skip
    assert _colour(dae, (0.2, 0.2, 0.2, 1.0)) == (0xCC1A1A, 1.0)
    assert _colour("<COLLADA></COLLADA>", (0.2, 0.2, 0.2, 1.0))[0] == 0xD9D9D9  # as meshcat
    assert _colour(b"solid stl", (0.0, 0.5, 1.0, 0.5)) == (0x0080FF, 0.5)


class _Mesh:
    """A stand-in for Pinocchio's loaded mesh (coal's BVH): vertices and triangles."""

    def __init__(self, vertices, faces):
        self._v, self._f = np.asarray(vertices, dtype=float), [tuple(f) for f in faces]
        self.num_tris = len(self._f)

    def vertices(self):
        return self._v

    def tri_indices(self, i):
        return self._f[i]


def test_a_compacted_mesh_takes_the_scale_out_and_keeps_its_node_name_as_spelled():
    """Pinocchio's triangles carry the URDF's scale, which the node's transform applies again."""
    import types

    from dffsm.playback.meshes import compact_meshes

    scale = np.array([0.001, 0.001, -0.001])  # a millimetre CAD mesh, mirrored
    raw = np.array([[1000.0, 0, 0], [0, 1000.0, 0], [0, 0, 1000.0]])
    geometry = types.SimpleNamespace(geometry=_Mesh(raw * scale, [[0, 1, 2]]), meshScale=scale,
                                     meshColor=np.array([0.2, 0.4, 0.6, 1.0]))  # fmt: skip
    path = "/meshcat/robot/visuals/LeftShoulder_0"
    command = {"type": "set_object", "path": path,
               "object": {"geometries": [{"type": "_meshfile_geometry", "data": "stl"}]}}
    (out,) = compact_meshes([command], {path: geometry})
    (buffer,) = out["object"]["geometries"]
    assert buffer["type"] == "BufferGeometry"
    stored = np.frombuffer(buffer["data"]["attributes"]["position"]["array"].data, dtype="<f4")
    np.testing.assert_allclose(stored.reshape(-1, 3), raw, rtol=1e-6)
    assert out["object"]["materials"][0]["color"] == 0x336699  # the description's 0.2, 0.4, 0.6
