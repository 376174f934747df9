"""The models the benchmark breeds on, and what a person sees of them.

``MODELS``: the three shipped in shapebreeder/models (the human, the bunny,
Suzanne: the tuning models) and five that tuning never touches, under
bench/models (see its CREDITS.md): the front end's procedural teapot, torus
knot and sphere (web/src/rendering/procedural.ts, written by bench/models/procedural.mjs
with the same parameters and welding), a low-poly chess rook (110 vertices) and
a rigged four-legged creature in its rest pose (both made in Blender,
bench/models/blender_models.py).

``Surface``: points spread over a model by surface area, not by index, so that
dense regions (the human's face and hands, the teapot's spout) do not dominate
what the person judges: ``POINTS`` vertices drawn with probability proportional
to their share of the area (a third of each adjacent triangle's), with
replacement, each draw weighing the same; or every vertex, weighted by its area,
when the model has fewer.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shapebreeder import meshes
from shapebreeder.meshes import vertex_areas  # noqa: F401  (the bench's tests call it here too)

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = ROOT / "shapebreeder" / "models"
BENCH = Path(__file__).resolve().parent / "models"
MODELS = {
    "human": SHIPPED / "human.json",
    "bunny": SHIPPED / "bunny.json",
    "suzanne": SHIPPED / "suzanne.json",
    "teapot": BENCH / "teapot.json",
    "torus-knot": BENCH / "torus-knot.json",
    "sphere": BENCH / "sphere.json",
    "lowpoly": BENCH / "lowpoly.json",
    "rigged": BENCH / "rigged.json",
}
TUNING_MODELS = ("human", "bunny", "suzanne")
HELD_OUT_MODELS = tuple(name for name in MODELS if name not in TUNING_MODELS)
POINTS = 3000
SURFACE_SEED = 7


@dataclass(frozen=True)
class Surface:
    """Points on a model (normalised as the API does), their unit normals, and
    weights summing to 1: each point's share of the surface."""

    points: np.ndarray
    normals: np.ndarray
    weights: np.ndarray


def path_of(model: str | Path) -> Path:
    """A model's JSON: a name of MODELS, or a path."""
    return MODELS[model] if str(model) in MODELS else Path(model)


def engine_mesh(model: str | Path) -> meshes.Mesh:
    """The model as the API hands it to the engine."""
    return meshes.fitness_mesh(path_of(model).read_text())


def surface(model: str | Path, points: int = POINTS) -> Surface:
    """What the person judges on: points spread over ``model`` by area (see the module)."""
    import json

    mesh = meshes.normalise(meshes.parse_model(json.loads(path_of(model).read_text())))
    areas = mesh.areas
    normals = mesh.normals
    if mesh.vertex_count <= points:
        chosen = np.flatnonzero(areas > 0)
        weights = areas[chosen]
    else:
        rng = np.random.default_rng(SURFACE_SEED)
        draws = rng.choice(mesh.vertex_count, size=points, p=areas / areas.sum())
        chosen, counts = np.unique(draws, return_counts=True)
        weights = counts.astype(np.float64)
    return Surface(
        mesh.vertices[chosen].astype(np.float32), normals[chosen].astype(np.float32), weights / weights.sum()
    )
