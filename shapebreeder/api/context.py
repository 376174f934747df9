"""Per-app services reached from views: the database, parsed model meshes, the work limit."""

from __future__ import annotations

import json
from collections import OrderedDict
from typing import Callable, TypeVar

from flask import current_app

from ..evolution import work
from ..meshes import Mesh, fitness_mesh, normalisation, parse_model, source_normalisation
from ..storage import models as model_store
from ..storage.db import Database
from ..storage.errors import NotFound

MESH_CACHE_SIZE = 8  # models kept per cache
T = TypeVar("T")


def database() -> Database:
    return current_app.extensions["shapebreeder.database"]


def limited_work():
    """Breeding within the app's WORK_SECONDS of CPU time and of wall time (evolution/work.py)."""
    return work.limit(current_app.config.get("WORK_SECONDS"))


def model_mesh(model_id: str) -> Mesh:
    """The model's normalised vertices (at most 10,000), for fitness and normals."""
    return _per_model("shapebreeder.meshes", model_id, fitness_mesh)


def model_units(model_id: str) -> tuple[tuple[float, float, float], float]:
    """(centre, scale) that take the model's own units into shapebreeder units: the
    file's, as its uploader's page recorded them, or the stored geometry's box."""
    def units(geometry: str):
        raw = json.loads(geometry)
        return source_normalisation(raw) or normalisation(parse_model(raw))

    return _per_model("shapebreeder.model_units", model_id, units)


def _per_model(name: str, model_id: str, make: Callable[[str], T]) -> T:
    """``make(geometry)`` of a stored model, kept per process. Stored models never
    change (they are only deleted), so a small cache keeps what is made of them;
    whether the model still exists is asked of the database each time (one lookup
    by key), so every worker answers alike after a delete."""
    cache: OrderedDict[str, T] = current_app.extensions.setdefault(name, OrderedDict())
    made = cache.get(model_id)
    if made is not None and not model_store.exists(database(), model_id):
        del cache[model_id]
        raise NotFound("model", model_id)
    if made is None:
        made = make(model_store.get(database(), model_id).geometry)
        cache[model_id] = made
        while len(cache) > MESH_CACHE_SIZE:
            cache.popitem(last=False)
    cache.move_to_end(model_id)
    return made
