"""One frame for a 3D printer: binary STL and 3MF, in millimetres, welded, Z up.

Models arrive with seams (a vertex split where normals or UVs differ); a printer
needs a closed surface whose edges are shared by vertex index, so the rest pose is
welded first (trimesh's merge_vertices) and the displacement is applied to the welded
vertices.  Mode ``normal`` then uses the welded mesh's own area-weighted normals: a
seam's two normals would move its two sides apart and open a crack.

A displaced surface can fold through itself.  ``folded_faces`` counts the triangles
whose normal turned against the rest pose's (a cheap, local sign of a fold; full
self-intersection tests are not done).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bake import displacements
from ..expr import numeric
from ..expr.tree import Genome
from ..meshes import NORMALISED_EXTENT, Mesh, normalise, vertex_normals
from .errors import InvalidExport

DEFAULT_SIZE_MM = 100.0  # the rest pose's largest extent on the print bed
# glTF and the grid are Y up; printers and slicers are Z up: (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class Printable:
    vertices: np.ndarray  # (V, 3) millimetres, Z up
    faces: np.ndarray     # (F, 3) into the welded vertices
    folded_faces: int
    watertight: bool

    def trimesh(self):
        import trimesh  # imported here: a heavy import only exports need

        return trimesh.Trimesh(self.vertices, self.faces, process=False)


def weld(mesh: Mesh) -> Mesh:
    """The mesh with coincident vertices merged and the faces that collapsed dropped."""
    import trimesh

    shape = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)
    shape.merge_vertices(merge_tex=True, merge_norm=True)
    shape.update_faces(shape.nondegenerate_faces())
    shape.remove_unreferenced_vertices()
    vertices, faces = np.asarray(shape.vertices, dtype=np.float64), np.asarray(shape.faces, dtype=np.int64)
    return Mesh(vertices, vertex_normals(vertices, faces), faces)


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    return np.cross(b - a, c - a)


def folded_faces(rest: np.ndarray, moved: np.ndarray, faces: np.ndarray) -> int:
    """Triangles whose normal points against the rest pose's (degenerate ones at rest excluded)."""
    before, after = face_normals(rest, faces), face_normals(moved, faces)
    dots = np.einsum("ij,ij->i", before, after)
    return int(np.count_nonzero((dots < 0) & (np.linalg.norm(before, axis=1) > 0)))


def _parts(faces: np.ndarray, count: int) -> np.ndarray:
    """Each face's connected part (faces sharing a vertex), numbered from 0: labels
    spread as minima along the faces, with pointer jumping (trimesh's own needs scipy)."""
    labels = np.arange(count)
    while True:
        lowest = labels.copy()
        np.minimum.at(lowest, faces.ravel(), np.repeat(labels[faces].min(axis=1), 3))
        lowest = lowest[lowest]
        if np.array_equal(lowest, labels):
            break
        labels = lowest
    return np.unique(labels[faces[:, 0]], return_inverse=True)[1]


def _outward(mesh: Mesh) -> Mesh:
    """``mesh`` with each closed part's faces turned to enclose a positive volume. An
    inside-out part (a mirrored copy whose winding was not turned back, found from
    outside) would print as a hole in space; the rest pose decides, exactly, and the
    displaced frame keeps the same faces."""
    faces = mesh.faces
    if len(faces) == 0:
        return mesh
    labels = _parts(faces, len(mesh.vertices))
    a, b, c = (mesh.vertices[faces[:, i]] for i in range(3))
    volumes = np.zeros(labels.max() + 1)
    np.add.at(volumes, labels, np.einsum("ij,ij->i", a, np.cross(b, c)) / 6.0)
    # A part is closed when each of its edges is used twice (one int64 key an edge).
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1).astype(np.int64)
    _, first, uses = np.unique(edges[:, 0] * len(mesh.vertices) + edges[:, 1], return_index=True, return_counts=True)
    open_parts = np.zeros(volumes.size, dtype=bool)
    open_parts[labels[first[uses != 2] // 3]] = True
    turned = (volumes < 0) & ~open_parts
    if not turned.any():
        return mesh
    flip = turned[labels]
    faces = faces.copy()
    faces[flip] = faces[flip][:, ::-1]
    return Mesh(mesh.vertices, vertex_normals(mesh.vertices, faces), faces)


def printable(genome: Genome, mesh: Mesh, t: float = 0.0, amplitude: float = 1.0, size_mm: float = DEFAULT_SIZE_MM,
              max_displacement: float = numeric.DEFAULT_MAX_DISPLACEMENT) -> Printable:
    """The welded, displaced frame at ``t``, scaled so the rest pose's extent is ``size_mm``."""
    rest = weld(normalise(mesh))
    if len(rest.faces) == 0:
        # A sliver that welding collapses: say so, not an STL of no facets with a 200.
        raise InvalidExport("nothing is left to print: every triangle of the model collapses when its coincident "
                            "vertices are merged (it is thinner than a printer's precision)")
    rest = _outward(rest)
    moved = rest.vertices + displacements(genome, rest, t, amplitude, max_displacement)
    folds = folded_faces(rest.vertices, moved, rest.faces)
    vertices = (moved * (size_mm / NORMALISED_EXTENT)) @ Y_UP_TO_Z_UP.T
    shape_edges = np.sort(rest.faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, uses = np.unique(shape_edges, axis=0, return_counts=True)
    return Printable(vertices, rest.faces, folds, bool(uses.size and np.all(uses == 2)))


def to_stl(part: Printable) -> bytes:
    return part.trimesh().export(file_type="stl")


def to_3mf(part: Printable) -> bytes:
    # trimesh writes 3MF Core with unit="millimeter" and one object (needs lxml and networkx).
    return part.trimesh().export(file_type="3mf")
