"""A robot's visual meshes made small enough to embed in one HTML page.

A description's mesh files (COLLADA, STL, OBJ) are sent to meshcat as they
are, which suits the live viewer; embedded in an offline page they dominate
it (Baxter's are 20 MB of COLLADA text). :func:`compact_meshes` replaces each
by the triangles Pinocchio loaded for it (the geometry's own mesh, in its own
frame, with the description's scale taken out again: the node's transform
applies it), simplified by vertex
clustering to about :data:`MAX_FACES` triangles, as a float32 buffer in one
colour: the lightest of the file's materials that covers a quarter of its
triangles or more, else the URDF's (the live viewer shows every material).
"""

from __future__ import annotations

import re
import uuid
from collections.abc import Sequence
from typing import Any

import numpy as np

from .backend import f32

__all__ = ["MAX_FACES", "cluster", "compact_meshes"]

#: Triangles per mesh in an embedded page: a link's silhouette survives, its rivets do not.
MAX_FACES = 1500
#: Grid divisions of a mesh's bounding-box diagonal tried, finest first.
_DIVISIONS = (400, 280, 200, 140, 100, 70, 50, 35, 25, 18, 12, 8, 5)


def cluster(vertices: np.ndarray, faces: np.ndarray, max_faces: int) -> tuple[np.ndarray, ...]:
    """A mesh simplified by vertex clustering to at most about ``max_faces`` triangles.

    The vertices of each cell of a grid are merged into their mean; triangles whose
    corners merge vanish. The finest grid (of :data:`_DIVISIONS`) that is small
    enough is taken, so the shape is kept as closely as the budget allows.

    Args:
        vertices: (V, 3) [m, in the mesh's frame].
        faces: (T, 3) vertex indices.
        max_faces: The budget.

    Returns:
        ``(vertices, faces)`` of the simplified mesh (the input if it fits already).
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    if len(faces) <= max_faces or not len(vertices):
        return vertices, faces
    lo = vertices.min(axis=0)
    diag = float(np.linalg.norm(vertices.max(axis=0) - lo)) or 1.0
    best = (vertices, faces)
    for divisions in _DIVISIONS:
        cells = np.floor((vertices - lo) / (diag / divisions)).astype(np.int64)
        _, label, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
        label = label.reshape(-1)
        merged = np.zeros((len(counts), 3))
        np.add.at(merged, label, vertices)
        merged /= counts[:, None]
        tri = label[faces]
        tri = tri[(tri[:, 0] != tri[:, 1]) & (tri[:, 1] != tri[:, 2]) & (tri[:, 0] != tri[:, 2])]
        _, first = np.unique(np.sort(tri, axis=1), axis=0, return_index=True)
        best = (merged, tri[np.sort(first)])
        if len(best[1]) <= max_faces:
            break
    return best


def _dominant_diffuse(text: str) -> list[float] | None:
    """The main diffuse colour of a COLLADA text (see the comment below), or None."""
    effects = {m.group(1): m.group(2) for m in re.finditer(
        r'<effect[^>]*\bid="([^"]+)"(.*?)</effect>', text, re.S)}  # fmt: skip
    materials = {m.group(1): m.group(2) for m in re.finditer(
        r'<material[^>]*\bid="([^"]+)"[^>]*>.*?<instance_effect[^>]*url="#([^"]+)"', text, re.S)}
    symbols = {}
    for m in re.finditer(r"<instance_material\b[^>]*>", text):  # attributes in any order
        symbol = re.search(r'\bsymbol="([^"]+)"', m.group(0))
        target = re.search(r'\btarget="#([^"]+)"', m.group(0))
        if symbol and target:
            symbols[symbol.group(1)] = target.group(1)
    counts: dict[str, int] = {}
    for m in re.finditer(r'<(?:triangles|polylist|polygons)[^>]*>', text):
        symbol = re.search(r'material="([^"]+)"', m.group(0))
        many = re.search(r'count="(\d+)"', m.group(0))
        if symbol and many:
            key = symbols.get(symbol.group(1), symbol.group(1))
            counts[key] = counts.get(key, 0) + int(many.group(1))
    # the lightest colour of those covering a quarter of the triangles: a dark trim of many
    # small triangles does not darken a white shell
    total = sum(counts.values())
    shown: list[list[float]] = []
    for key, count in counts.items():
        effect = effects.get(materials.get(key, ""), "")
        found = re.search(r"<diffuse>\s*<color[^>]*>([^<]+)</color>", effect)
        if found and count >= 0.25 * total:
            try:
                shown.append([float(v) for v in found.group(1).split()])
            except ValueError:
                continue
    if shown:
        return max(shown, key=lambda c: 0.3 * c[0] + 0.59 * c[1] + 0.11 * c[2])
    found = re.search(r"<diffuse>\s*<color[^>]*>([^<]+)</color>", text)
    try:
        return [float(v) for v in found.group(1).split()] if found else None
    except ValueError:
        return None


#: A COLLADA mesh without a colour of its own, as the live viewer's loader shows it (RGBA).
_COLLADA_DEFAULT = (0.85, 0.85, 0.85, 1.0)


def _colour(data: Any, fallback: Sequence[float]) -> tuple[int, float]:
    """``(0xRRGGBB, opacity)``: a COLLADA file's main diffuse colour, else ``fallback`` (RGBA).

    A COLLADA file with no colour is drawn light grey, as meshcat's loader draws it
    (Pinocchio's colour applies to the other formats only).
    """
    collada = isinstance(data, str) and "<COLLADA" in data[:2000]
    values = _dominant_diffuse(data) if collada else None
    rgba = list(_COLLADA_DEFAULT if collada else fallback)
    if values is not None and len(values) >= 3:
        rgba = values[:3] + [values[3] if len(values) > 3 else 1.0]
    r, g, b = (int(round(255 * min(max(c, 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b, float(rgba[3]) if len(rgba) > 3 else 1.0


def _normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit vertex normals, each the area-weighted mean of its triangles' (smooth shading)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)
    out = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(out, faces[:, k], face)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return out / np.where(length > 0, length, 1.0)


def _mesh_object(vertices: np.ndarray, faces: np.ndarray, colour: int, opacity: float) -> Any:
    """A three.js Mesh of a BufferGeometry, as meshcat's JSON (typed arrays as extensions)."""
    import umsgpack

    geometry, material, node = (str(uuid.uuid4()) for _ in range(3))
    index = umsgpack.Ext(0x16, np.ascontiguousarray(faces, dtype="<u4").tobytes())  # Uint32
    return {
        "metadata": {"version": 4.5, "type": "Object"},
        "geometries": [{
            "uuid": geometry, "type": "BufferGeometry",
            "data": {
                "attributes": {
                    "position": {"itemSize": 3, "type": "Float32Array",
                                 "array": f32(vertices.reshape(-1))},
                    "normal": {"itemSize": 3, "type": "Float32Array",
                               "array": f32(_normals(vertices, faces).reshape(-1))},
                },
                "index": {"itemSize": 1, "type": "Uint32Array", "array": index},
            },
        }],
        "materials": [{
            "uuid": material, "type": "MeshLambertMaterial", "color": colour,
            "transparent": opacity < 1.0, "opacity": opacity, "side": 2,
        }],
        "object": {"uuid": node, "type": "Mesh", "geometry": geometry, "material": material,
                   "matrix": [1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0, 0, 0, 0, 0, 1.0]},
    }  # fmt: skip


def _mesh_data(command: dict[str, Any]) -> tuple[bool, Any]:
    """Whether a ``set_object`` command sends a mesh file, and that file's text (or None)."""
    obj = command.get("object")
    if command.get("type") != "set_object" or not isinstance(obj, dict):
        return False, None
    inner = obj.get("object")
    if isinstance(inner, dict) and inner.get("type") == "_meshfile_object":
        return True, inner.get("data")
    for geometry in obj.get("geometries") or ():
        if isinstance(geometry, dict) and geometry.get("type") == "_meshfile_geometry":
            return True, geometry.get("data")
    return False, None


def compact_meshes(
    commands: list[dict[str, Any]], geometries: dict[str, Any], max_faces: int = MAX_FACES
) -> list[dict[str, Any]]:
    """The commands with each mesh file replaced by its simplified triangles.

    Args:
        commands: Lowered meshcat commands (a scene's set-up).
        geometries: Node path (as the commands spell it) -> Pinocchio ``GeometryObject``
            whose mesh it shows; a mesh without one (or without triangles) is left as it is.
        max_faces: Triangles per mesh (:func:`cluster`).

    Returns:
        The new command list (the others as they were).
    """
    out = []
    for command in commands:
        is_mesh, data = _mesh_data(command)
        g = geometries.get(str(command.get("path", ""))) if is_mesh else None
        mesh: Any = getattr(g, "geometry", None)
        try:
            vertices = np.array(mesh.vertices(), dtype=np.float64)
            triangles = map(mesh.tri_indices, range(mesh.num_tris))
            faces = np.array([[t[0], t[1], t[2]] for t in triangles], dtype=np.int64)
        except (AttributeError, TypeError, RuntimeError):
            out.append(command)
            continue
        if not len(faces):
            out.append(command)
            continue
        # Pinocchio's triangles are scaled by the description's mesh scale already, and the
        # node's transform scales too: undo the first (a mirror's -1 included)
        scale = np.asarray(getattr(g, "meshScale", np.ones(3)), dtype=float)
        vertices = vertices / np.where(scale != 0.0, scale, 1.0)
        vertices, faces = cluster(vertices, faces, max_faces)
        colour, opacity = _colour(data, np.asarray(getattr(g, "meshColor", (0.8,) * 4)).tolist())
        out.append({**command, "object": _mesh_object(vertices, faces, colour, opacity)})
    return out
