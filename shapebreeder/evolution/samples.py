"""Where individuals are compared: the paper's sample grid, or a model's vertices.

Variables are float32, the precision of the shader that draws them, and lie along
separate broadcast axes so a subtree that depends on few variables costs few values.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..expr.numeric import grid_variables
from ..expr.primitives import VARIABLES
from .strategies import Strategy

DTYPE = np.float32
GRID_STEPS = 10  # 10 values each of x, y, z, t: the paper's 10,000 points
GRID_RANGE = (-10.0, 10.0)
MODEL_TIMES = (0.0, 1.5, 3.0)
MAX_MODEL_SAMPLES = 10_000  # vertices x times, the paper's budget of points
# Strategy samples "loop": the front end loops time over [-10, 10]; four times
# spread over that loop, 1,000 vertices each (a human's shape is well drawn by
# 1,000 of its vertices, and fitting costs in proportion).
LOOP_TIMES = (-7.5, -2.5, 2.5, 7.5)
LOOP_SAMPLES = 4_000
# What the showcase checks its nine on before showing them (strategy samples
# "loop"): the same 1,000 vertices at sixteen times over the loop, so that a
# cell that only moves, or only differs from another, at a moment the four
# fitness times happen to hit is not shown as if it did throughout.
VIEW_TIMES = tuple(-10.0 + 1.25 * (k + 0.5) for k in range(16))
VIEW_SAMPLES = 16_000


@dataclass(frozen=True)
class Samples:
    """Variable arrays broadcasting to ``shape``, and unit normals or None.

    With ``normals`` None, mode ``normal`` is measured by the scalar f itself:
    for any unit normal n, |f1 n - f2 n| = |f1 - f2|, so the grid needs no normals
    (the one difference, the shader's per-component clamp of f n, only bites past
    max_displacement).
    """

    variables: dict[str, np.ndarray]
    shape: tuple[int, ...]
    normals: np.ndarray | None = None
    # A model's sampled vertices' shares of the surface (float32, summing to 1),
    # or None: every sample counts the same.  The showcase's "share of the
    # surface" rules count by these.
    weights: np.ndarray | None = None

    @functools.cached_property
    def count(self) -> int:  # cached: the showcase asks for it per comparison, np.prod costs microseconds
        return int(np.prod(self.shape))


def paper_grid() -> Samples:
    """10 x 10 x 10 x 10 evenly spaced values of x, y, z, t over [-10, 10]."""
    variables = grid_variables(GRID_STEPS, *GRID_RANGE, dtype=DTYPE)
    return Samples(variables, np.broadcast_shapes(*(v.shape for v in variables.values())))


def model_samples(model: Any, times=MODEL_TIMES, max_samples: int = MAX_MODEL_SAMPLES) -> Samples:
    """A model's vertices (at most ``max_samples`` points in all) at each of
    ``times``; normals along, for mode ``normal``.  Vertices are spread over the
    surface by area when the model knows its vertices' areas (``meshes.Mesh``):
    dense regions (a face, the hands) do not outweigh the rest of the shape, as
    they do not for a person looking at it; else evenly by index."""
    vertices = np.asarray(model.vertices, dtype=DTYPE).reshape(-1, 3)
    normals = getattr(model, "normals", None)
    if len(vertices) == 0:
        return paper_grid()
    limit = max(1, max_samples // len(times))
    areas = getattr(model, "areas", None)
    index = by_area(areas, len(vertices), limit)
    weights = area_weights(areas, len(vertices), index, limit)
    chosen = vertices[index]
    t = np.asarray(times, dtype=DTYPE).reshape(1, -1)
    variables = {name: chosen[:, k : k + 1] for k, name in enumerate(VARIABLES[:3])}
    variables["t"] = t
    unit = None
    if normals is not None:
        unit = np.asarray(normals, dtype=DTYPE).reshape(-1, 3)[index][:, None, :]
    return Samples(variables, (len(index), len(times)), unit, weights)


def by_area(areas: np.ndarray | None, count: int, limit: int) -> np.ndarray:
    """At most ``limit`` of ``count`` vertex indices, deterministic and spread over
    the mesh: systematic sampling along the vertices' cumulative area (a vertex
    is drawn once however large its share), or evenly strided without areas."""
    if not _usable(areas, count):
        return np.unique(np.linspace(0, count - 1, min(limit, count)).astype(np.int64))
    if count <= limit:
        return np.flatnonzero(np.asarray(areas) > 0) if np.any(np.asarray(areas) > 0) else np.arange(count)
    return np.unique(_draws(areas, count, limit))


def area_weights(areas: np.ndarray | None, count: int, index: np.ndarray, limit: int) -> np.ndarray | None:
    """The shares of the surface the vertices ``by_area`` chose stand for:
    every vertex's own area when all are taken; else how many of the systematic
    draws fell on it (a vertex larger than the spacing is drawn once but stands
    for several); None without areas."""
    if not _usable(areas, count):
        return None
    if count <= limit:
        weights = np.asarray(areas, dtype=np.float64)[index]
    else:
        weights = np.bincount(_draws(areas, count, limit), minlength=count)[index].astype(np.float64)
    return (weights / weights.sum()).astype(np.float32)


def _usable(areas: np.ndarray | None, count: int) -> bool:
    return not (areas is None or len(areas) != count or not np.isfinite(areas).all() or float(np.sum(areas)) <= 0)


def _draws(areas: np.ndarray, count: int, limit: int) -> np.ndarray:
    """The vertex each of ``limit`` systematic draws along the cumulative area falls on."""
    cumulative = np.cumsum(np.asarray(areas, dtype=np.float64))
    marks = (np.arange(limit) + 0.5) * (cumulative[-1] / limit)
    return np.minimum(np.searchsorted(cumulative, marks), count - 1)


def samples_for(strategy: Strategy, model: Any = None) -> Samples:
    """The points behaviour is measured on: the strategy's (see strategies.py),
    the paper's grid when there is no model."""
    if model is None or strategy.samples == "grid":
        return paper_grid()
    if strategy.samples == "loop":
        return model_samples(model, LOOP_TIMES, LOOP_SAMPLES)
    return model_samples(model, MODEL_TIMES)


def view_samples_for(strategy: Strategy, model: Any = None) -> Samples | None:
    """Where the showcase checks what it shows (see VIEW_TIMES), or None: only
    strategies measuring over the loop on a model have a view to check."""
    if model is None or strategy.samples != "loop" or len(np.asarray(model.vertices).reshape(-1, 3)) == 0:
        return None
    return model_samples(model, VIEW_TIMES, VIEW_SAMPLES)
