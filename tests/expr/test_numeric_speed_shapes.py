"""numeric.py's fast paths give the table's numbers: fast functions, shapes, batches, distances.

No timings here (the machine is shared): bench/expr_eval.py measures speed.
"""

import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapebreeder.expr import numeric
from shapebreeder.expr.primitives import PRIMITIVES, SATURATION, VARIABLES
from reference import reference
from strategies import random_tree, trees

DTYPES = [np.float64, np.float32]


def full_grid(n=10, dtype=np.float64):
    """The grid's variables as full flat arrays (the slow, obvious layout)."""
    variables = numeric.grid_variables(n, dtype=dtype)
    shape = (n,) * 4
    return {name: np.broadcast_to(value, shape).reshape(-1) for name, value in variables.items()}


def population(seed, count=60, max_depth=6):
    rng = random.Random(seed)
    return [random_tree(rng, max_depth) for _ in range(count)]


def direct_distance(value, field):
    clamped = numeric.clamp_displacement(np.asarray(value), 1.0, numeric.DEFAULT_MAX_DISPLACEMENT)
    difference = np.broadcast_to(clamped, field.shape).astype(np.float64) - field
    return float(np.sum(difference**2))


# --- the fast functions ------------------------------------------------------------


def test_every_fast_function_is_in_use():
    # A fast function that disagrees with the table is dropped at import (correct,
    # but slower): this says so, so that it gets updated with the table.
    for name, fast in numeric._FAST.items():
        assert numeric._FUNCTIONS[name] is fast, f"{name}: the fast path no longer matches the table"


@pytest.mark.parametrize("name", sorted(numeric._FAST))
def test_a_fast_function_that_disagrees_is_detected(name):
    arity = PRIMITIVES[name].arity
    assert not numeric._agrees_with_table(name, lambda *args: np.add(args[0], 1.0) if arity == 1 else args[0])


@pytest.mark.parametrize("dtype", DTYPES)
def test_a_small_constant_divisor_gives_one_everywhere(dtype):
    evaluator = numeric.Evaluator(numeric.grid_variables(dtype=dtype), dtype)
    for divisor in (0.0, -0.0, 5e-7, -9.9e-7):
        value = evaluator.evaluate(["div", "x", divisor])
        assert value.shape == (10,) * 4 and value.dtype == dtype
        assert np.all(value == 1.0)
    assert np.all(evaluator.evaluate(["log", ["mul", 0.0, 1e-7]]) == 0.0)
    assert evaluator.evaluate(["mul", 1e6, ["mul", 1e6, ["mul", 1e6, 1e6]]]).max() == np.asarray(SATURATION, dtype)


# --- shapes --------------------------------------------------------------------------


def test_grid_variables_lie_along_separate_axes():
    grid = numeric.grid_variables()
    assert [grid[name].shape for name in VARIABLES] == [(10, 1, 1, 1), (1, 10, 1, 1), (1, 1, 10, 1), (1, 1, 1, 10)]
    np.testing.assert_array_equal(grid["t"].ravel(), np.linspace(-10.0, 10.0, 10))
    assert numeric.grid_variables(3, 0.0, 1.0, np.float32)["y"].dtype == np.float32
    assert np.broadcast_shapes(*(v.shape for v in grid.values())) == (10, 10, 10, 10)


@settings(max_examples=100, deadline=None)
@given(trees(6), st.sampled_from(DTYPES))
def test_the_grid_with_broadcast_axes_gives_the_full_arrays_numbers(tree, dtype):
    on_grid = numeric.Evaluator(numeric.grid_variables(dtype=dtype), dtype).evaluate(tree)
    expected = np.broadcast_to(reference(tree, full_grid(dtype=dtype), dtype), (10_000,))
    assert on_grid.shape == (10,) * 4 and on_grid.dtype == dtype
    np.testing.assert_array_equal(on_grid.reshape(-1), expected)


@pytest.mark.parametrize("dtype", DTYPES)
def test_evaluate_many_stacks_each_trees_value(dtype):
    trees_ = population(1)
    evaluator = numeric.Evaluator(numeric.grid_variables(dtype=dtype), dtype)
    stacked = evaluator.evaluate_many(trees_)
    assert stacked.shape == (len(trees_), 10, 10, 10, 10) and stacked.dtype == dtype
    fresh = numeric.Evaluator(numeric.grid_variables(dtype=dtype), dtype)
    for row, tree in zip(stacked, trees_):
        np.testing.assert_array_equal(row, fresh.evaluate(tree))
    assert evaluator.evaluate_many([]).shape == (0, 10, 10, 10, 10)


def test_a_tree_deeper_than_pythons_stack_is_evaluated_iteratively():
    tree = "x"
    for index in range(5_000):
        tree = ["sin", tree] if index % 2 else ["add", tree, 0.001]
    evaluator = numeric.Evaluator({"x": np.array([0.5, -2.0]), "y": 0.0, "z": 0.0, "t": 0.0})
    value = evaluator.evaluate(tree)
    expected = np.array([0.5, -2.0])
    for index in range(5_000):
        expected = np.sin(expected) if index % 2 else expected + 0.001
    np.testing.assert_array_equal(value, expected)
    # Its subtrees are cached like any other's.
    np.testing.assert_array_equal(evaluator.evaluate(["neg", tree]), -expected)


def test_a_small_cache_budget_changes_no_value():
    trees_ = population(2, count=80)
    grid = numeric.grid_variables()
    roomy = numeric.Evaluator(grid)
    for budget in ({"max_cached": 5}, {"max_cached_bytes": 50_000}, {"max_cached": 0, "max_cached_bytes": 0}):
        tight = numeric.Evaluator(grid, **budget)
        for tree in trees_ + trees_[::-1]:
            np.testing.assert_array_equal(tight.evaluate(tree), roomy.evaluate(tree))


def test_ints_subclasses_and_equal_constants_are_plain_trees():
    class Node(list):
        pass

    evaluator = numeric.Evaluator(numeric.grid_variables())
    np.testing.assert_array_equal(evaluator.evaluate(Node(["add", "x", 2])), evaluator.evaluate(["add", "x", 2.0]))
    # 0.0 and -0.0 share a cache entry; no primitive tells them apart.
    np.testing.assert_array_equal(evaluator.evaluate(["div", "y", -0.0]), evaluator.evaluate(["div", "y", 0.0]))


# --- distances ---------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("seed", [3, 4])
def test_squared_distances_equal_the_point_by_point_sums(dtype, seed):
    trees_ = population(seed, count=120)
    trees_ += trees_[:10] + [1000.0, -1000.0, "x", 0.25, ["mul", "x", ["mul", "y", ["mul", "z", "t"]]]]
    evaluator = numeric.Evaluator(numeric.grid_variables(dtype=dtype), dtype)
    picks = [trees_[0], trees_[5], ["sin", ["mul", "x", "t"]]]
    distances = evaluator.squared_distances(trees_, picks)
    assert distances.shape == (len(trees_), len(picks)) and distances.dtype == np.float64
    fields = [evaluator.clamped(pick).astype(np.float64) for pick in picks]
    for row, tree in zip(distances, trees_):
        value = evaluator.evaluate(tree)
        expected = [direct_distance(value, field) for field in fields]
        np.testing.assert_allclose(row, expected, rtol=1e-9, atol=1e-9)
    assert distances[0, 0] == 0.0 and distances[5, 1] == 0.0


def test_a_tree_that_behaves_like_the_pick_is_at_distance_exactly_zero():
    evaluator = numeric.Evaluator(numeric.grid_variables())
    same = [["add", "x", "y"], ["add", "y", "x"], ["sub", "x", ["neg", "y"]], ["mul", 1.0, ["add", "x", "y"]]]
    far_out = [1e6, ["mul", 1e3, "x"]]  # clamped to ±5, like the picks below
    distances = evaluator.squared_distances(same + far_out, [same[0], 5.0, np.full((10,) * 4, -5.0)])
    np.testing.assert_array_equal(distances[:4, 0], 0.0)
    assert distances[4, 1] == 0.0 and distances[4, 2] == 100.0 * 10_000


@pytest.mark.parametrize("amplitude, limit", [(1.0, 5.0), (0.5, 2.0), (-3.0, 1.0), (1e30, 5.0)])
def test_squared_distances_use_the_amplitude_and_the_clamp(amplitude, limit):
    trees_ = population(5, count=40)
    evaluator = numeric.Evaluator(numeric.grid_variables(dtype=np.float32), np.float32)
    reference_field = np.broadcast_to(np.linspace(-3, 3, 10, dtype=np.float32), (10,) * 4)
    distances = evaluator.squared_distances(trees_, [reference_field], amplitude, limit)
    for row, tree in zip(distances, trees_):
        clamped = numeric.clamp_displacement(evaluator.evaluate(tree), amplitude, limit).astype(np.float64)
        expected = np.sum((clamped - reference_field) ** 2)
        np.testing.assert_allclose(row[0], expected, rtol=1e-9, atol=1e-9)


def test_squared_distances_over_a_models_vertices():
    # Not a grid: x, y, z one value per vertex, t along its own axis.
    rng = np.random.default_rng(0)
    vertices = rng.uniform(-5, 5, size=(50, 3))
    variables = {"x": vertices[:, :1], "y": vertices[:, 1:2], "z": vertices[:, 2:], "t": np.array([[0.0, 1.5, 3.0]])}
    evaluator = numeric.Evaluator(variables)
    trees_ = population(6, count=50)
    distances = evaluator.squared_distances(trees_, [trees_[1], trees_[2]])
    for row, tree in zip(distances, trees_):
        value = evaluator.evaluate(tree)
        expected = [direct_distance(value, evaluator.clamped(pick)) for pick in (trees_[1], trees_[2])]
        np.testing.assert_allclose(row, expected, rtol=1e-9, atol=1e-9)


def test_squared_distances_of_no_trees_or_in_small_chunks(monkeypatch):
    evaluator = numeric.Evaluator(numeric.grid_variables())
    assert evaluator.squared_distances([], ["x"]).shape == (0, 1)
    trees_ = population(7, count=50)
    whole = evaluator.squared_distances(trees_, ["x", "t"])
    monkeypatch.setattr(numeric._Distances, "CHUNK_ELEMENTS", 1_000)
    monkeypatch.setattr(numeric._Distances, "CHUNK_TREES", 7)
    chunked = numeric.Evaluator(numeric.grid_variables()).squared_distances(trees_, ["x", "t"])
    np.testing.assert_allclose(chunked, whole, rtol=1e-12)  # sums in another order: the last digit may move


# --- the clamp -----------------------------------------------------------------------------


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("amplitude", [1.0, 0.5, -2.0, 0.0, 1e30])
def test_clamp_displacement_is_where_then_clip(dtype, amplitude):
    raw = np.array([np.inf, -np.inf, np.nan, 0.0, 1.0, -7.0, 4.9, 1e20, -1e20], dtype=dtype)
    with np.errstate(all="ignore"):
        scaled = raw * np.asarray(amplitude, dtype=dtype)
    expected = np.clip(np.where(np.isfinite(scaled), scaled, 0.0).astype(dtype), -5.0, 5.0)
    got = numeric.clamp_displacement(raw, amplitude, 5.0)
    assert got.dtype == dtype
    np.testing.assert_array_equal(got, expected)
