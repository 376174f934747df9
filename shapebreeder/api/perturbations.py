"""The public gallery: save, list and search, read, delete, thumbnail, shader export, bake."""

from __future__ import annotations

import base64
import binascii
import zlib
from datetime import timezone

from flask import Blueprint, Response, url_for

from ..export import FORMATS
from ..expr.simplify import simplify_genome
from ..expr.tree import genome_text, validate_genome
from ..storage import models as model_store
from ..storage import perturbations as store
from ..storage.samples import DEFAULT_MODEL_ID
from .context import database
from .exports import download, shader_code
from .endpoints import endpoint
from .models import bearer_token
from .problems import Problem
from .schemas import (
    AnimationQuery,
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
    "animation": ("perturbations_animation", _ID, None),
    "thumbnail": ("perturbations_thumbnail", _ID, None),
    "delete": ("perturbations_delete", {**_ID, "header.Authorization": "Bearer {$response.body#/owner_token}"}, None),
    "seed_an_evolution": ("evolutions_create", {}, {"seed_perturbation_id": "$response.body#/id"}),
}

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MAX_THUMBNAIL_BYTES = 512 * 1024


def _utc(value):
    return value.replace(tzinfo=timezone.utc) if value.tzinfo is None else value


def _decode_thumbnail(text: str | None) -> bytes | None:
    if text is None:
        return None
    if text[:5].lower() == "data:":
        header, _, text = text.partition(",")
        # A media type and its parameters are case-insensitive (RFC 2397).
        if header.lower().replace(" ", "") != "data:image/png;base64":
            raise Problem(422, "Invalid thumbnail", "thumbnail must be a PNG (data:image/png;base64,...)")
    # MIME base64 breaks its lines; whitespace carries nothing.
    text = "".join(text.split())
    try:
        data = base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError):
        raise Problem(422, "Invalid thumbnail", "thumbnail is not valid base64") from None
    if len(data) > MAX_THUMBNAIL_BYTES:
        raise Problem(413, "Thumbnail too large", f"thumbnail must be at most {MAX_THUMBNAIL_BYTES // 1024} KiB")
    why = _not_png(data)
    if why is not None:
        raise Problem(422, "Invalid thumbnail", f"thumbnail is not a PNG image: {why}")
    return data


def _not_png(data: bytes) -> str | None:
    """Why ``data`` is not a whole PNG file (None if it is): the signature, then
    chunks each with its CRC, IHDR first and of a sane size, IEND last. It is
    served as image/png and cached for good, so junk behind a signature is refused."""
    if not data.startswith(PNG_SIGNATURE):
        return "no PNG signature"
    at, first = len(PNG_SIGNATURE), True
    while at < len(data):
        if at + 12 > len(data):
            return "a chunk is cut short"
        length = int.from_bytes(data[at : at + 4], "big")
        kind = data[at + 4 : at + 8]
        end = at + 12 + length
        if end > len(data):
            return "a chunk is cut short"
        if zlib.crc32(data[at + 4 : end - 4]) != int.from_bytes(data[end - 4 : end], "big"):
            return f"the {kind.decode('latin-1')!r} chunk's checksum is wrong"
        if first:
            if kind != b"IHDR" or length != 13:
                return "it does not begin with an image header (IHDR)"
            width, height = int.from_bytes(data[at + 8 : at + 12], "big"), int.from_bytes(data[at + 12 : at + 16], "big")
            if not (0 < width <= 4096 and 0 < height <= 4096):
                return f"{width} x {height} pixels (at most 4096 a side)"
            first = False
        if kind == b"IEND":
            return None if end == len(data) else "data after its end (IEND)"
        at = end
    return "it has no end (IEND)"


def _out(row, has_thumbnail: bool) -> dict:
    # Shown simplified (exactly: the same shape), also what was saved before simplification.
    genome = simplify_genome(validate_genome(row.genome))
    return {
        "id": row.id, "name": row.name, "note": row.note, "genome": genome.to_json(), "text": genome_text(genome),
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
          body=PerturbationIn, response=PerturbationCreated, status=201, errors=(404,), links=SAVED,
          location="/api/perturbations/{id}")
def create(body: PerturbationIn):
    genome = simplify_genome(validate_genome(body.genome.as_json()))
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


@endpoint(bp, "GET", "/perturbations/<id:perturbation_id>/shader",
          "Shader code: three.js, GLSL ES 3.00, Godot 4, Unity Shader Graph Custom Function, Unreal Custom node",
          query=ShaderQuery, response=ShaderOut, errors=(400, 404))
def shader(perturbation_id: int, query: ShaderQuery):
    row = store.get(database(), perturbation_id)
    return shader_code(validate_genome(row.genome), query.target, query.model or row.model_id or DEFAULT_MODEL_ID)


@endpoint(bp, "GET", "/perturbations/<id:perturbation_id>/bake",
          "The perturbation baked onto a model at time t: glb, obj, json, or stl / 3mf (millimetres) to print",
          query=BakeQuery, errors=(400, 404),
          content_type=tuple(FORMATS[f].media_type for f in ("glb", "obj", "json", "stl", "3mf")))
def bake(perturbation_id: int, query: BakeQuery):
    row = store.get(database(), perturbation_id)
    return download(validate_genome(row.genome), query.model or row.model_id or DEFAULT_MODEL_ID, query.format,
                    f"perturbation-{perturbation_id}", t=query.t, amplitude=query.amplitude, size_mm=query.size_mm)


@endpoint(bp, "GET", "/perturbations/<id:perturbation_id>/animation",
          "One loop of the animation (t over -10..10, 20 s) as a GLB with morph targets and a weights animation",
          query=AnimationQuery, errors=(400, 404), content_type=FORMATS["glb-animation"].media_type)
def animation(perturbation_id: int, query: AnimationQuery):
    row = store.get(database(), perturbation_id)
    return download(validate_genome(row.genome), query.model or row.model_id or DEFAULT_MODEL_ID, "glb-animation",
                    f"perturbation-{perturbation_id}", amplitude=query.amplitude, frames=query.frames)
