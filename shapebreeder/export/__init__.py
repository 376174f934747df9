"""File exports of a perturbation: a baked frame (GLB, OBJ, three.js JSON, STL, 3MF) and
one loop as an animated GLB.  Knows nothing of HTTP or the database."""

from __future__ import annotations

from dataclasses import dataclass

from .errors import InvalidExport


@dataclass(frozen=True)
class Format:
    media_type: str
    extension: str
    summary: str


FORMATS = {
    "glb": Format("model/gltf-binary", "glb", "the mesh at one time (glTF binary)"),
    "obj": Format("text/plain", "obj", "the mesh at one time (Wavefront OBJ)"),
    "json": Format("application/json", "json", "the mesh at one time (three.js BufferGeometry JSON)"),
    "stl": Format("model/stl", "stl", "one frame for 3D printing (binary STL, millimetres)"),
    "3mf": Format("model/3mf", "3mf", "one frame for 3D printing (3MF Core, millimetres)"),
    "glb-animation": Format("model/gltf-binary", "glb", "one loop as morph targets and a weights animation"),
}
FRAME_FORMATS = ("glb", "obj", "json")
PRINT_FORMATS = ("stl", "3mf")

__all__ = ["FORMATS", "FRAME_FORMATS", "PRINT_FORMATS", "Format", "InvalidExport"]
