"""Per-app services reached from views: the database, parsed model meshes, the work limit."""

from __future__ import annotations

from collections import OrderedDict

from flask import current_app

from ..evolution import work
from ..meshes import Mesh, fitness_mesh
from ..storage import models as model_store
from ..storage.db import Database
from ..storage.errors import NotFound

MESH_CACHE_SIZE = 8


def database() -> Database:
    return current_app.extensions["shapebreeder.database"]


def limited_work():
    """Breeding within the app's WORK_SECONDS of CPU time and of wall time (evolution/work.py)."""
    return work.limit(current_app.config.get("WORK_SECONDS"))


def model_mesh(model_id: str) -> Mesh:
    """The model's normalised vertices (at most 10,000), for fitness and normals.

    Stored models never change (they are only deleted), so a small per-process cache
    keeps their parsed form; whether the model still exists is asked of the database
    each time (one lookup by key), so every worker answers alike after a delete.
    """
    cache: OrderedDict[str, Mesh] = current_app.extensions.setdefault("shapebreeder.meshes", OrderedDict())
    mesh = cache.get(model_id)
    if mesh is not None and not model_store.exists(database(), model_id):
        del cache[model_id]
        raise NotFound("model", model_id)
    if mesh is None:
        row = model_store.get(database(), model_id)
        mesh = fitness_mesh(row.geometry)
        cache[model_id] = mesh
        while len(cache) > MESH_CACHE_SIZE:
            cache.popitem(last=False)
    cache.move_to_end(model_id)
    return mesh
