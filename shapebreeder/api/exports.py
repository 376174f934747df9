"""Exports of a genome that is not saved (POST /shaders, POST /bakes), and the one
place that turns an export into a download, shared with the gallery's GET endpoints."""

from __future__ import annotations

import json

from flask import Blueprint, Response

from ..export import FORMATS
from ..export.files import export_file
from ..expr import glsl, hlsl
from ..expr.simplify import simplify_genome
from ..expr.tree import Genome, validate_genome
from ..meshes import parse_model
from ..storage import models as model_store
from ..storage.errors import NotFound
from ..storage.samples import DEFAULT_MODEL_ID
from .context import database, model_units
from .endpoints import endpoint
from .schemas import BakeIn, ShaderIn, ShaderOut

bp = Blueprint("exports", __name__)

SHADER_FILES = {"three": "perturbation.js", "glsl": "perturbation.vert", "godot": "perturbation.gdshader",
                "unity": "ShapebreederPerturbation.hlsl", "unreal": "perturbation-unreal-custom-node.hlsl"}
# The game engines' snippets carry the model's normalisation; the GLSL targets take it as a uniform.
ENGINE_SHADERS = {"unity": hlsl.unity_custom_function, "unreal": hlsl.unreal_custom_node}
# What the export says about itself, as response headers the dialog can read.
FACT_HEADER = "X-Shapebreeder-{}"
EXPOSED_HEADERS = "Content-Length, Content-Disposition, " + ", ".join(
    FACT_HEADER.format(name) for name in ("Folded-Faces", "Watertight", "Frames", "Targets", "Max-Error"))


def shader_code(genome: Genome, target: str, model_id: str) -> ShaderOut:
    genome = simplify_genome(genome)  # the same shape, fewer operations per vertex
    if target == "three":  # positions in shapebreeder units, as the grid's: no model's units
        if not model_store.exists(database(), model_id):  # a 404 whatever the target, as for the others
            raise NotFound("model", model_id)
        return ShaderOut(target=target, filename=SHADER_FILES[target], code=glsl.three_export(genome))
    # A model shared from a file is stored normalised: the file's own units, as its page
    # recorded them, are what the person's own mesh is in.
    centre, scale = model_units(model_id)
    if target in ENGINE_SHADERS:
        code = ENGINE_SHADERS[target](genome, hlsl.Normalisation(centre, scale))
    else:
        code = glsl.with_model_units(glsl.TARGETS[target](genome), centre, scale)
    return ShaderOut(target=target, filename=SHADER_FILES[target], code=code)



def download(genome: Genome, model_id: str, fmt: str, stem: str, **settings) -> Response:
    """The file of ``genome`` on the stored model ``model_id`` in format ``fmt``, as an attachment."""
    model = model_store.get(database(), model_id)
    exported = export_file(genome, parse_model(json.loads(model.geometry)), fmt, **settings)
    response = Response(exported.data, mimetype=exported.media_type)
    suffix = "-loop" if fmt == "glb-animation" else ""
    response.headers["Content-Disposition"] = f'attachment; filename="{stem}{suffix}.{exported.extension}"'
    for name, value in exported.facts.items():
        response.headers[FACT_HEADER.format(name)] = value
    response.headers["Access-Control-Expose-Headers"] = EXPOSED_HEADERS
    return response


@endpoint(bp, "POST", "/shaders", "Shader code for a genome that is not saved (three.js, GLSL ES 3.00, Godot 4, "
          "Unity Shader Graph, Unreal Custom node)", body=ShaderIn, response=ShaderOut, errors=(404,))
def shader(body: ShaderIn):
    return shader_code(validate_genome(body.genome.as_json()), body.target, body.model or DEFAULT_MODEL_ID)


@endpoint(bp, "POST", "/bakes", "A genome that is not saved, baked onto a model: one frame, or one loop (glb-animation)",
          body=BakeIn, errors=(404,), content_type=tuple(dict.fromkeys(f.media_type for f in FORMATS.values())))
def bake(body: BakeIn):
    genome = validate_genome(body.genome.as_json())
    return download(genome, body.model or DEFAULT_MODEL_ID, body.format, "perturbation", t=body.t,
                    amplitude=body.amplitude, frames=body.frames, size_mm=body.size_mm)
