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


def displacements(genome: Genome, mesh: Mesh, times: np.ndarray | float, amplitude: float = 1.0,
                  max_displacement: float = numeric.DEFAULT_MAX_DISPLACEMENT) -> np.ndarray:
    """Displacements of the (already normalised) ``mesh``'s vertices: shape (V, 3) for one
    time, (K, V, 3) for K times."""
    times = np.asarray(times, dtype=np.float64)
    if times.ndim == 0:
        return numeric.displacement(genome, mesh.vertices, t=float(times), normals=mesh.normals,
                                    amplitude=amplitude, max_displacement=max_displacement)
    # Times along a leading axis; the evaluator broadcasts (K, 1) against (1, V).
    return numeric.displacement(genome, mesh.vertices[None], t=times[:, None],
                                normals=None if mesh.normals is None else mesh.normals[None],
                                amplitude=amplitude, max_displacement=max_displacement)


def bake(genome: Genome, mesh: Mesh, t: float = 0.0, amplitude: float = 1.0,
         max_displacement: float = numeric.DEFAULT_MAX_DISPLACEMENT) -> Mesh:
    """The normalised mesh with ``genome``'s displacement at time ``t`` added."""
    mesh = normalise(mesh)
    vertices = mesh.vertices + displacements(genome, mesh, t, amplitude, max_displacement)
    return Mesh(vertices, vertex_normals(vertices, mesh.faces), mesh.faces)
