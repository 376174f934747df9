"""Public models: list, upload (three.js JSON), get, delete."""

from __future__ import annotations

import json
from datetime import timezone

from flask import Blueprint, Response, request

from ..meshes import parse_model, require_surface
from ..storage import models as store
from .context import database
from .endpoints import endpoint
from .problems import Problem
from .schemas import ModelCreated, ModelIn, ModelList, ModelOut, ModelSummary, PageQuery

bp = Blueprint("models", __name__)


def _utc(value):
    return value.replace(tzinfo=timezone.utc) if value.tzinfo is None else value


def summary(row) -> dict:
    return {"id": row.id, "name": row.name, "vertex_count": row.vertex_count, "sample": row.sample,
            "created_at": _utc(row.created_at)}


def bearer_token() -> str | None:
    header = request.headers.get("Authorization", "")
    scheme, _, token = header.partition(" ")
    return token.strip() if scheme.lower() == "bearer" and token.strip() else None


@endpoint(bp, "GET", "/models", "Sample and uploaded models", query=PageQuery, response=ModelList, errors=(400,))
def list_models(query: PageQuery):
    rows, total, next_cursor = store.list_page(database(), query.limit, query.cursor)
    return ModelList(items=[ModelSummary(**summary(r)) for r in rows], total=total, next=next_cursor)


@endpoint(bp, "GET", "/models/<token:model_id>", "One model with its three.js JSON", response=ModelOut, errors=(404,))
def get_model(model_id: str):
    row = store.get(database(), model_id)
    # The geometry is stored as JSON text: splice it instead of parsing megabytes.
    head = ModelSummary(**summary(row)).model_dump_json()
    body = head[:-1] + ', "model": ' + row.geometry + "}"
    response = Response(body, mimetype="application/json")
    response.headers["Cache-Control"] = "public, max-age=3600"
    return response


@endpoint(bp, "POST", "/models", "Share a model (three.js JSON); returns its owner token",
          body=ModelIn, response=ModelCreated, status=201, max_body=None, links={
              "read": ("models_get_model", {"model_id": "$response.body#/id"}, None),
              "delete": ("models_delete_model", {"model_id": "$response.body#/id",
                                                  "header.Authorization": "Bearer {$response.body#/owner_token}"}, None),
              "evolve_on_it": ("evolutions_create", {}, {"params": {"model_id": "$response.body#/id"}}),
          }, location="/api/models/{id}")
def upload(body: ModelIn):
    mesh = parse_model(body.model)
    require_surface(mesh)
    try:
        # Stored as strict JSON, so every client can read it back.
        geometry = json.dumps(body.model, separators=(",", ":"), allow_nan=False)
    except ValueError:
        raise Problem(422, "Invalid model", "model contains NaN or Infinity (not JSON)") from None
    row, token = store.add(database(), body.name, geometry, mesh.vertex_count)
    return ModelCreated(**summary(row), owner_token=token)


@endpoint(bp, "DELETE", "/models/<token:model_id>", "Delete a model with its owner token (Authorization: Bearer)",
          status=204, errors=(403, 404, 409), owner_token=True)
def delete_model(model_id: str):
    if not store.delete(database(), model_id, bearer_token()):
        raise Problem(403, "Forbidden", "only the owner token given when the model was shared can delete it")
    return Response(status=204)
