"""A perturbation baked onto a mesh at one time: the normalised mesh with its vertices moved.

The mesh is first normalised (centred, largest extent 10) because that is the space
the expression's x, y, z live in; the output stays in those units.  The file
formats that carry a bake are in ``export/``.
"""

from __future__ import annotations

import numpy as np

from .expr import numeric
from .expr.tree import Genome
from .meshes import Mesh, normalise, vertex_normals

CHUNK_VALUES = 1 << 16  # (time, vertex) values evaluated at once


def displacements(genome: Genome, mesh: Mesh, times: np.ndarray | float, amplitude: float = 1.0,
                  max_displacement: float = numeric.DEFAULT_MAX_DISPLACEMENT) -> np.ndarray:
    """Displacements of the (already normalised) ``mesh``'s vertices: shape (V, 3) for one
    time, (K, V, 3) for K times."""
    times = np.asarray(times, dtype=np.float64)
    count = len(mesh.vertices)
    # A few vertices at a time: the evaluator keeps a value for every distinct
    # subtree, so a 500-node genome over a 490,000-vertex model at ten times held
    # gigabytes at once (found from outside: 4.7 GB in one worker).
    step = max(1, CHUNK_VALUES // max(times.size, 1))
    # K times along a leading axis: the evaluator broadcasts (K, 1) against (1, V).
    lead = () if times.ndim == 0 else (None,)  # an index adding that axis, or nothing
    t = float(times) if times.ndim == 0 else times[:, None]
    parts = []
    for start in range(0, max(count, 1), step):
        part = slice(start, start + step)
        normals = None if mesh.normals is None else mesh.normals[part][lead]
        parts.append(numeric.displacement(genome, mesh.vertices[part][lead], t=t, normals=normals,
                                          amplitude=amplitude, max_displacement=max_displacement))
    return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=-2)


def bake(genome: Genome, mesh: Mesh, t: float = 0.0, amplitude: float = 1.0,
         max_displacement: float = numeric.DEFAULT_MAX_DISPLACEMENT) -> Mesh:
    """The normalised mesh with ``genome``'s displacement at time ``t`` added."""
    mesh = normalise(mesh)
    vertices = mesh.vertices + displacements(genome, mesh, t, amplitude, max_displacement)
    return Mesh(vertices, vertex_normals(vertices, mesh.faces), mesh.faces)
