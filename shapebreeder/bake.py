"""A perturbation baked onto a mesh at one time: vertices moved, written as GLB, OBJ or three.js JSON.

The mesh is first normalised (centred, largest extent 10) because that is the space
the expression's x, y, z live in; the output stays in those units.
"""

from __future__ import annotations

import io
import json

import numpy as np

from .expr import numeric
from .expr.tree import Genome
from .meshes import Mesh, normalise, vertex_normals

FORMATS = {"glb": "model/gltf-binary", "obj": "text/plain", "json": "application/json"}


def bake(genome: Genome, mesh: Mesh, t: float = 0.0, amplitude: float = 1.0,
         max_displacement: float = numeric.DEFAULT_MAX_DISPLACEMENT) -> Mesh:
    """The normalised mesh with ``genome``'s displacement at time ``t`` added."""
    mesh = normalise(mesh)
    delta = numeric.displacement(genome, mesh.vertices, t=t, normals=mesh.normals, amplitude=amplitude,
                                 max_displacement=max_displacement)
    vertices = mesh.vertices + delta
    return Mesh(vertices, vertex_normals(vertices, mesh.faces), mesh.faces)


def to_obj(mesh: Mesh) -> bytes:
    out = io.StringIO()
    out.write("# baked by shapebreeder\n")
    np.savetxt(out, mesh.vertices, fmt="v %.6f %.6f %.6f")
    if mesh.normals is not None:
        np.savetxt(out, mesh.normals, fmt="vn %.6f %.6f %.6f")
        faces = mesh.faces + 1
        np.savetxt(out, np.repeat(faces, 2, axis=1), fmt="f %d//%d %d//%d %d//%d")
    else:
        np.savetxt(out, mesh.faces + 1, fmt="f %d %d %d")
    return out.getvalue().encode()


def to_glb(mesh: Mesh) -> bytes:
    import trimesh  # imported here: a heavy import only bake needs

    shape = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, vertex_normals=mesh.normals, process=False)
    return shape.export(file_type="glb")


def to_three_json(mesh: Mesh) -> bytes:
    index_type = "Uint16Array" if mesh.vertex_count < 65536 else "Uint32Array"
    attributes = {"position": {"itemSize": 3, "type": "Float32Array", "normalized": False,
                               "array": np.round(mesh.vertices, 5).ravel().tolist()}}
    if mesh.normals is not None:
        attributes["normal"] = {"itemSize": 3, "type": "Float32Array", "normalized": False,
                                "array": np.round(mesh.normals, 4).ravel().tolist()}
    geometry = {"metadata": {"version": 4.6, "type": "BufferGeometry", "generator": "shapebreeder"},
                "type": "BufferGeometry",
                "data": {"attributes": attributes, "index": {"type": index_type, "array": mesh.faces.ravel().tolist()}}}
    return json.dumps(geometry, separators=(",", ":")).encode()


WRITERS = {"glb": to_glb, "obj": to_obj, "json": to_three_json}
