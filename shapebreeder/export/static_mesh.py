"""One baked frame as a plain mesh file: GLB (trimesh), OBJ and three.js JSON (written here)."""

from __future__ import annotations

import io
import json

import numpy as np

from ..meshes import Mesh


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


def unit_normals(normals: np.ndarray) -> np.ndarray:
    """glTF requires unit NORMALs: a vertex without faces (zero normal) gets +Y."""
    length = np.linalg.norm(normals, axis=1)
    fixed = normals.copy()
    fixed[length < 0.5] = (0.0, 1.0, 0.0)
    return fixed / np.linalg.norm(fixed, axis=1, keepdims=True)


def to_glb(mesh: Mesh) -> bytes:
    import trimesh  # imported here: a heavy import only exports need

    normals = None if mesh.normals is None else unit_normals(mesh.normals)
    shape = trimesh.Trimesh(vertices=mesh.vertices, faces=mesh.faces, vertex_normals=normals, process=False)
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
