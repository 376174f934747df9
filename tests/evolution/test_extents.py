"""evolution/extents.py: the robust displaced box the front end frames the nine by."""

from __future__ import annotations

import numpy as np
import pytest

from shapebreeder.evolution.extents import EXTENT_TIMES, displaced_box, displaced_boxes
from shapebreeder.expr.parse import parse
from shapebreeder.expr.tree import Genome
from shapebreeder.meshes import Mesh


def cube(count: int = 2000, half: float = 5.0, outliers: int = 0) -> Mesh:
    rng = np.random.default_rng(1)
    vertices = rng.uniform(-half, half, size=(count, 3))
    # A few far vertices, spread through the list (the sampler strides over it).
    for k in range(outliers):
        vertices[(k * count) // max(1, outliers)] = (100.0, -100.0, 100.0)
    normals = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    return Mesh(vertices, normals, np.zeros((0, 3), dtype=np.int64))


def uniform(text: str) -> Genome:
    return Genome("uniform", (parse(text),))


def test_no_displacement_is_the_model_box():
    low, high = displaced_box(uniform("0"), cube(), 5.0)
    assert np.allclose(low, -5, atol=0.3) and np.allclose(high, 5, atol=0.3)


def test_a_few_outlier_vertices_do_not_count():
    low, high = displaced_box(uniform("0"), cube(outliers=3), 5.0)
    assert max(high) < 5.5 and min(low) > -5.5


def test_a_shift_moves_the_box_and_the_clamp_bounds_it():
    low, high = displaced_box(uniform("x * 0 + 30"), cube(), 4.0)
    # 30 clamped to 4 on every axis.
    assert np.allclose(low, -1, atol=0.3) and np.allclose(high, 9, atol=0.3)


def test_the_box_holds_the_whole_loop():
    # Moves by t (clamped to 5): the union over the loop spans both ends.
    low, high = displaced_box(uniform("t"), cube(), 5.0)
    assert min(EXTENT_TIMES) < -5 and max(EXTENT_TIMES) > 5
    assert np.allclose(low, -10, atol=0.3) and np.allclose(high, 10, atol=0.3)


def test_axes_and_normal_modes():
    low, high = displaced_box(Genome("axes", (parse("3"), parse("0"), parse("-2"))), cube(), 5.0)
    assert np.allclose(low, [-2, -5, -7], atol=0.3) and np.allclose(high, [8, 5, 3], atol=0.3)
    low, high = displaced_box(Genome("normal", (parse("1"),)), cube(), 5.0)
    assert all(h > 5.2 for h in high) and all(v < -5.2 for v in low)


def test_non_finite_displacement_is_zero_as_in_the_shader():
    low, high = displaced_box(uniform("log(x - x)"), cube(), 5.0)
    assert np.all(np.isfinite(low)) and np.all(np.isfinite(high))


def test_no_vertices_no_box():
    empty = Mesh(np.zeros((0, 3)), None, np.zeros((0, 3), dtype=np.int64))
    assert displaced_box(uniform("x"), empty, 5.0) is None


@pytest.mark.parametrize("text", ["x + sqrt(t)", "y * y / (y - z)", "3.7 * (log(0.561 * y) * x)"])
def test_boxes_are_ordered_and_finite(text):
    low, high = displaced_box(uniform(text), cube(), 5.0)
    assert all(a <= b for a, b in zip(low, high))
    assert all(abs(v) <= 10.5 for v in low + high)


def test_the_nine_at_once_are_each_alone():
    # displaced_boxes samples the model once for a response's nine; each box is
    # the one displaced_box gives alone, in every mode, with and without normals.
    genomes = [uniform("x + sqrt(t)"), uniform("0"), Genome("axes", (parse("3"), parse("y * t"), parse("-2"))),
               Genome("normal", (parse("sin(x) * 2"),))]
    with_normals = cube(outliers=2)
    without = Mesh(with_normals.vertices, None, with_normals.faces)
    for mesh in (with_normals, without):
        assert displaced_boxes(genomes, mesh, 4.0) == [displaced_box(g, mesh, 4.0) for g in genomes]
    empty = Mesh(np.zeros((0, 3)), None, np.zeros((0, 3), dtype=np.int64))
    assert displaced_boxes(genomes, empty, 5.0) == [None] * len(genomes)
