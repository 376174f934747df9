"""Exports over large models in bounded memory, with the same numbers.

Found from outside: four animated-GLB bakes of a 490,000-vertex model took a worker to
8.4 GB, because every distinct subtree's values over all (time, vertex) pairs were
held at once and kept past the export (the evaluator's walk is a reference cycle).
"""

from __future__ import annotations

import gc
import tracemalloc

import numpy as np

from shapebreeder import bake
from shapebreeder.expr import numeric
from shapebreeder.expr.tree import validate_genome
from shapebreeder.meshes import Mesh


def _genome(depth: int = 6):
    def tree(d, k):
        if d == 0:
            return ["x", "y", "z", "t", 0.5][k % 5]
        op = ["add", "mul", "sub", "div", "sin", "cos"][(d * 7 + k) % 6]
        return [op, tree(d - 1, k + 1)] if op in ("sin", "cos") else [op, tree(d - 1, 2 * k + 1), tree(d - 1, 2 * k + 2)]

    return validate_genome({"mode": "axes", "trees": [tree(depth, 0), tree(depth, 1), tree(depth, 2)]})


def _mesh(count: int) -> Mesh:
    vertices = np.random.default_rng(5).uniform(-5, 5, (count, 3))
    return Mesh(vertices, None, np.zeros((1, 3), dtype=np.int64))


def test_baking_in_chunks_gives_the_same_displacements(monkeypatch):
    genome, mesh, times = _genome(), _mesh(5_000), np.linspace(-10, 10, 7)
    whole = bake.displacements(genome, mesh, times)
    monkeypatch.setattr(bake, "CHUNK_VALUES", 7 * 333)  # 333 vertices a chunk, the last one short
    assert np.array_equal(bake.displacements(genome, mesh, times), whole)
    assert np.array_equal(bake.displacements(genome, mesh, 2.5), numeric.displacement(genome, mesh.vertices, t=2.5))


def test_a_bake_holds_little_more_than_its_result_and_keeps_nothing_after():
    genome, mesh, times = _genome(), _mesh(200_000), np.linspace(-10, 10, 5)
    gc.collect()
    gc.disable()  # what is freed must be freed by reference counting, not by a later collection
    try:
        tracemalloc.start()
        result = bake.displacements(genome, mesh, times)
        current, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    finally:
        gc.enable()
    # The result is 24 MB; the genome's distinct subtrees over all 10^6 (time, vertex)
    # values at once would be over a gigabyte.
    assert current < result.nbytes + 4 * 2**20, current
    assert peak < 3 * result.nbytes, peak
