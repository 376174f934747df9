"""One entry for every file format: a genome and a model in, the bytes and what to say about them out."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..bake import bake
from ..expr.tree import Genome
from ..meshes import Mesh
from . import FORMATS, FRAME_FORMATS, PRINT_FORMATS, glb_animation, print3d, static_mesh
from .errors import InvalidExport

_FRAME_WRITERS = {"glb": static_mesh.to_glb, "obj": static_mesh.to_obj, "json": static_mesh.to_three_json}
_PRINT_WRITERS = {"stl": print3d.to_stl, "3mf": print3d.to_3mf}


@dataclass(frozen=True)
class ExportFile:
    data: bytes
    media_type: str
    extension: str
    facts: dict[str, str] = field(default_factory=dict)  # e.g. folded faces, frames; sent as headers


# The ranges the API's schemas take (api/schemas.py), for every caller: the command line
# had passed --size-mm nan or -100 through to an STL of NaN or mirrored, inside-out faces.
MAX_T = 1e6
MAX_AMPLITUDE = 100.0
MIN_SIZE_MM, MAX_SIZE_MM = 1.0, 10_000.0


def _within(name: str, value: float, low: float, high: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and low <= value <= high):
        raise InvalidExport(f"{name} must be a number from {low:g} to {high:g}, not {value!r}")


def export_file(genome: Genome, mesh: Mesh, fmt: str, t: float = 0.0, amplitude: float = 1.0,
                frames: int | None = None, size_mm: float = print3d.DEFAULT_SIZE_MM) -> ExportFile:
    """``mesh`` (as stored, not yet normalised) with ``genome`` in format ``fmt`` (a FORMATS key)."""
    _within("t", t, -MAX_T, MAX_T)
    _within("amplitude", amplitude, -MAX_AMPLITUDE, MAX_AMPLITUDE)
    if fmt in PRINT_FORMATS:
        _within("size_mm", size_mm, MIN_SIZE_MM, MAX_SIZE_MM)
    spec = FORMATS[fmt]
    if fmt in FRAME_FORMATS:
        return ExportFile(_FRAME_WRITERS[fmt](bake(genome, mesh, t=t, amplitude=amplitude)), spec.media_type,
                          spec.extension)
    if fmt in PRINT_FORMATS:
        part = print3d.printable(genome, mesh, t=t, amplitude=amplitude, size_mm=size_mm)
        return ExportFile(_PRINT_WRITERS[fmt](part), spec.media_type, spec.extension,
                          {"Folded-Faces": str(part.folded_faces), "Watertight": str(part.watertight).lower()})
    animation = glb_animation.animate(genome, mesh, frames=frames, amplitude=amplitude)
    return ExportFile(glb_animation.to_glb(animation), spec.media_type, spec.extension,
                      {"Frames": str(animation.times.size), "Targets": str(animation.targets.shape[0]),
                       "Max-Error": f"{animation.max_error:.2e}"})
