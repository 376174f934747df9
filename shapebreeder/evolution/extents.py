"""How far a shown individual reaches: a robust box of the displaced model over the loop.

The front end fits its one shared camera to the union of the nine's boxes, so a pick
with a large shift or a spike stays in its cell. The box is taken where it is cheap,
on the server that already evaluates the nine on the model: EXTENT_VERTICES of the
model's vertices at EXTENT_TIMES over the loop the front end plays, displaced exactly
as the shader does (float32, per-component clamp, amplitude 1).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from ..expr.numeric import Evaluator, displacement
from ..expr.tree import Genome
from .samples import DTYPE, model_samples

# Eight times spread over the loop's [-10, 10] (the front end's clock.ts), 500 vertices
# each: 4,000 points, a few milliseconds for nine individuals.
EXTENT_TIMES = tuple(-10.0 + 2.5 * (k + 0.5) for k in range(8))
EXTENT_VERTICES = 500
# Per time and axis, the box runs from this percentile to 100 minus it, so a few spike
# vertices (1 % of them) do not shrink every cell's view to a dot; the union over the
# times keeps a shape that travels in view along its whole path.
OUTLIER_PERCENT = 1.0


def displaced_box(genome: Genome, mesh: Any, max_displacement: float) -> tuple[list[float], list[float]] | None:
    """[low, high] corners (x, y, z) of ``genome`` displacing ``mesh`` over the loop,
    robust to outlier vertices; None for a mesh without vertices."""
    return displaced_boxes([genome], mesh, max_displacement)[0]


def displaced_boxes(genomes: Sequence[Genome], mesh: Any, max_displacement: float) -> list:
    """``displaced_box`` of each genome, the mesh sampled once for all (a response's
    nine share one model: sampling it was a third of a box's cost)."""
    vertices = np.asarray(getattr(mesh, "vertices", ()), dtype=DTYPE).reshape(-1, 3)
    if len(vertices) == 0:
        return [None for _ in genomes]
    samples = model_samples(mesh, EXTENT_TIMES, EXTENT_VERTICES * len(EXTENT_TIMES))
    count, times = samples.shape
    points = np.stack([np.broadcast_to(samples.variables[axis], (count, times)) for axis in "xyz"], axis=-1)
    t = np.broadcast_to(samples.variables["t"], (count, times))
    normals = None if samples.normals is None else np.broadcast_to(samples.normals, (count, times, 3))
    # The variables along their own axes (vertices, times): a subtree of x alone
    # is 500 values, not 4,000, and the nine share one evaluator (and so their
    # common subtrees); it broadcasts each tree's values to the points, so the
    # displacements are the same, value for value.
    with Evaluator({name: samples.variables[name] for name in ("x", "y", "z", "t")}, DTYPE) as evaluator:
        return [_box(genome, points, t, normals, max_displacement, evaluator) for genome in genomes]


def _box(genome: Genome, points, t, normals, max_displacement: float, evaluator) -> tuple[list[float], list[float]]:
    if genome.mode == "normal" and normals is None:
        normals = np.zeros(points.shape, dtype=DTYPE)
    moved = displacement(genome, points, t=t, normals=normals, max_displacement=max_displacement, dtype=DTYPE,
                         evaluator=evaluator)  # fmt: skip
    displaced = (points + np.broadcast_to(moved, points.shape)).astype(np.float64)
    # Both percentiles in one call: one partition of the data, the same values.
    low, high = np.percentile(displaced, (OUTLIER_PERCENT, 100.0 - OUTLIER_PERCENT), axis=0)
    return [round(float(v), 3) for v in low.min(axis=0)], [round(float(v), 3) for v in high.max(axis=0)]
