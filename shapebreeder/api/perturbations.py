"""The public gallery: save, list and search, read, delete, thumbnail, shader export, bake."""

from __future__ import annotations

import base64
import binascii
import json
from datetime import timezone

from flask import Blueprint, Response, url_for

from .. import bake as baking
from ..expr import glsl
from ..expr.tree import genome_text, validate_genome
from ..meshes import parse_model
from ..storage import models as model_store
from ..storage import perturbations as store
from ..storage.samples import DEFAULT_MODEL_ID
from .context import database
from .endpoints import endpoint
from .models import bearer_token
from .problems import Problem
from .schemas import (
    BakeQuery,
    PerturbationCreated,
    PerturbationIn,
    PerturbationList,
    PerturbationOut,
    PerturbationQuery,
    ShaderOut,
    ShaderQuery,
)

bp = Blueprint("perturbations", __name__)

_ID = {"perturbation_id": "$response.body#/id"}
SAVED = {
    "read": ("perturbations_read", _ID, None),
    "shader": ("perturbations_shader", _ID, None),
    "bake": ("perturbations_bake", _ID, None),
    "thumbnail": ("perturbations_thumbnail", _ID, None),
    "delete": ("perturbations_delete", {**_ID, "header.Authorization": "Bearer {$response.body#/owner_token}"}, None),
    "seed_an_evolution": ("evolutions_create", {}, {"seed_perturbation_id": "$response.body#/id"}),
}

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MAX_THUMBNAIL_BYTES = 512 * 1024
SHADER_FILES = {"three": "perturbation.js", "glsl": "perturbation.vert", "godot": "perturbation.gdshader"}


def _utc(value):
    return value.replace(tzinfo=timezone.utc) if value.tzinfo is None else value


def _decode_thumbnail(text: str | None) -> bytes | None:
    if text is None:
        return None
    if text.startswith("data:"):
        header, _, text = text.partition(",")
        if header != "data:image/png;base64":
            raise Problem(422, "Invalid thumbnail", "thumbnail must be a PNG (data:image/png;base64,...)")
    try:
        data = base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError):
        raise Problem(422, "Invalid thumbnail", "thumbnail is not valid base64") from None
    if not data.startswith(PNG_SIGNATURE):
        raise Problem(422, "Invalid thumbnail", "thumbnail is not a PNG image")
    if len(data) > MAX_THUMBNAIL_BYTES:
        raise Problem(413, "Thumbnail too large", f"thumbnail must be at most {MAX_THUMBNAIL_BYTES // 1024} KiB")
    return data


def _out(row, has_thumbnail: bool) -> dict:
    return {
        "id": row.id, "name": row.name, "note": row.note, "genome": row.genome, "text": row.text,
        "model_id": row.model_id, "parent_id": row.parent_id, "created_at": _utc(row.created_at),
        "thumbnail_url": url_for("perturbations.thumbnail", perturbation_id=row.id) if has_thumbnail else None,
    }


@endpoint(bp, "GET", "/perturbations", "The gallery: search by name or equation, newest or oldest first",
          query=PerturbationQuery, response=PerturbationList, errors=(400,))
def list_perturbations(query: PerturbationQuery):
    page = store.list_page(database(), query.q, query.sort == "newest", query.limit, query.cursor)
    return PerturbationList(items=[PerturbationOut(**_out(r, r.has_thumbnail)) for r in page.rows], total=page.total,
                            total_is_exact=page.total_is_exact, next=page.next)


@endpoint(bp, "POST", "/perturbations", "Save a perturbation to the gallery; returns its owner token",
          body=PerturbationIn, response=PerturbationCreated, status=201, errors=(404,), links=SAVED)
def create(body: PerturbationIn):
    genome = validate_genome(body.genome.as_json())
    thumbnail = _decode_thumbnail(body.thumbnail)
    if body.model_id is not None:
        model_store.get(database(), body.model_id)
    row, token = store.add(database(), body.name, body.note, genome.to_json(), genome_text(genome),
                           body.model_id, body.parent_id, thumbnail)
    return PerturbationCreated(**_out(row, thumbnail is not None), owner_token=token)


@endpoint(bp, "GET", "/perturbations/<id:perturbation_id>", "One saved perturbation",
          response=PerturbationOut, errors=(404,))
def read(perturbation_id: int):
    row = store.get(database(), perturbation_id)
    return PerturbationOut(**_out(row, row.has_thumbnail))


@endpoint(bp, "DELETE", "/perturbations/<id:perturbation_id>", "Delete with the owner token (Authorization: Bearer)",
          status=204, errors=(403, 404), owner_token=True)
def delete(perturbation_id: int):
    if not store.delete(database(), perturbation_id, bearer_token()):
        raise Problem(403, "Forbidden", "only the owner token given when it was saved can delete it")
    return Response(status=204)


@endpoint(bp, "GET", "/perturbations/<id:perturbation_id>/thumbnail.png", "The thumbnail PNG",
          errors=(404,), content_type="image/png")
def thumbnail(perturbation_id: int):
    data = store.thumbnail(database(), perturbation_id)
    if data is None:
        raise Problem(404, "Not Found", "this perturbation has no thumbnail")
    response = Response(data, mimetype="image/png")
    response.headers["Cache-Control"] = "public, max-age=86400, immutable"
    return response


@endpoint(bp, "GET", "/perturbations/<id:perturbation_id>/shader", "Shader code: three.js, GLSL ES 3.00 or Godot 4",
          query=ShaderQuery, response=ShaderOut, errors=(400, 404))
def shader(perturbation_id: int, query: ShaderQuery):
    genome = validate_genome(store.get(database(), perturbation_id).genome)
    return ShaderOut(target=query.target, filename=SHADER_FILES[query.target], code=glsl.TARGETS[query.target](genome))


@endpoint(bp, "GET", "/perturbations/<id:perturbation_id>/bake", "The perturbation baked onto a model at time t",
          query=BakeQuery, errors=(400, 404), content_type=tuple(baking.FORMATS.values()))
def bake(perturbation_id: int, query: BakeQuery):
    row = store.get(database(), perturbation_id)
    genome = validate_genome(row.genome)
    model = model_store.get(database(), query.model or row.model_id or DEFAULT_MODEL_ID)
    mesh = baking.bake(genome, parse_model(json.loads(model.geometry)), t=query.t, amplitude=query.amplitude)
    data = baking.WRITERS[query.format](mesh)
    response = Response(data, mimetype=baking.FORMATS[query.format])
    response.headers["Content-Disposition"] = f'attachment; filename="perturbation-{perturbation_id}.{query.format}"'
    return response
