"""numpy evaluation: protected semantics, saturation, the clamp, modes, dtypes, broadcasting."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapebreeder.expr import numeric, validate_genome
from shapebreeder.expr.parse import parse
from shapebreeder.expr.primitives import PROTECTION_EPSILON, SATURATION, VARIABLES
from shapebreeder.expr.tree import Genome
from reference import reference
from strategies import genomes, trees

DTYPES = [np.float64, np.float32]

# Values on which protections fire or nearly fire, and ordinary ones.
SPECIAL = np.array(
    [0.0, -0.0, 1e-7, -1e-7, 5e-7, 9.9e-7, 1e-6, 1.1e-6, -2e-6, 1e-3, 0.5, 1.0, -1.0, 2.0, -3.5, 10.0, -10.0]
)


def variables(dtype=np.float64, seed=0, count=200):
    """x, y, z, t over ``count`` points: the special values, exact opposites and random ones."""
    rng = np.random.default_rng(seed)
    columns = rng.uniform(-10, 10, size=(4, count))
    columns[:, : len(SPECIAL)] = SPECIAL
    columns[0, len(SPECIAL) : 2 * len(SPECIAL)] = SPECIAL
    columns[2, len(SPECIAL) : 2 * len(SPECIAL)] = -SPECIAL  # x + z == 0
    columns[1, 40:60] = np.round(columns[1, 40:60])  # exact integers for floor/ceil
    return {name: columns[i].astype(dtype) for i, name in enumerate(VARIABLES)}


def value(text, dtype=np.float64, **values):
    points = {name: np.asarray(values.get(name, 0.0), dtype=dtype) for name in VARIABLES}
    return numeric.evaluate(parse(text), points, dtype)


# --- the table's semantics ------------------------------------------------------------


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize(
    "text, values, expected",
    [
        ("x / z", {"x": 3.0, "z": 0.0}, 1.0),
        ("x / z", {"x": 3.0, "z": -0.0}, 1.0),
        ("x / z", {"x": 3.0, "z": 1e-7}, 1.0),
        ("x / z", {"x": 3.0, "z": -9e-7}, 1.0),
        ("x / z", {"x": 3.0, "z": 2.0}, 1.5),
        ("x / z", {"x": 1e-6, "z": 2e-6}, 0.5),
        ("x / (x + z)", {"x": 2.5, "z": -2.5}, 1.0),
        ("log(x)", {"x": 0.0}, 0.0),
        ("log(x)", {"x": 1e-7}, 0.0),
        ("log(x)", {"x": -1e-7}, 0.0),
        ("log(x)", {"x": -np.e}, 1.0),
        ("log(x)", {"x": 1.0}, 0.0),
        ("sqrt(x)", {"x": -4.0}, 2.0),
        ("sqrt(x)", {"x": 0.0}, 0.0),
        ("sqrt(x)", {"x": 2.25}, 1.5),
        ("ceil(x)", {"x": -0.5}, 0.0),
        ("ceil(x)", {"x": 2.0}, 2.0),
        ("floor(x)", {"x": -0.5}, -1.0),
        ("floor(x)", {"x": 3.0}, 3.0),
        ("-x", {"x": 2.0}, -2.0),
        ("x - y", {"x": 2.0, "y": 5.0}, -3.0),
        ("sin(x)", {"x": np.pi / 2}, 1.0),
        ("cos(t)", {"t": 0.0}, 1.0),
    ],
)
def test_protected_semantics(text, values, expected, dtype):
    result = value(text, dtype, **values)
    assert result.dtype == dtype
    np.testing.assert_allclose(result, expected, rtol=1e-6)


@pytest.mark.parametrize("dtype", DTYPES)
def test_the_protection_threshold_is_the_same_number_in_both_dtypes(dtype):
    # |b| < epsilon, with epsilon read in the evaluation's own precision (as GLSL does).
    epsilon = np.asarray(PROTECTION_EPSILON, dtype=dtype)
    below = np.nextafter(epsilon, np.asarray(0, dtype=dtype))
    assert value("x / z", dtype, x=3.0, z=epsilon) == np.asarray(3.0, dtype) / epsilon
    assert value("x / z", dtype, x=3.0, z=below) == 1.0
    assert value("log(x)", dtype, x=below) == 0.0
    assert value("log(x)", dtype, x=epsilon) == np.log(epsilon)


@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize(
    "text, expected",
    [
        ("x * 1000000 * 1000000 * 1000000 * 1000000", SATURATION),
        ("-x * 1000000 * 1000000 * 1000000 * 1000000", -SATURATION),
        ("x / 0.000001 / 0.000001 / 0.000001 / 0.000001", SATURATION),
        ("x / -0.000001 / 0.000001 / 0.000001 / 0.000001", -SATURATION),
        # Saturated, so never inf: inf * 0 would be nan here, and GPUs fold v * 0.0 to 0.
        ("x * 1000000 * 1000000 * 1000000 * 1000000 * 1000000 * 1000000 * 1000000 * 0 + 1", 1.0),
        ("x / 0.000001 / 0.000001 / 0.000001 / 0.000001 / 0.000001 / 0.000001 / 0.000001 * 0 + 1", 1.0),
        ("(x * 1000000 * 1000000 * 1000000 * 1000000) - (x * 1000000 * 1000000 * 1000000 * 1000000)", 0.0),
    ],
)
def test_products_and_quotients_saturate_instead_of_overflowing(text, expected, dtype):
    result = value(text, dtype, x=4.0)
    assert np.isfinite(result)
    np.testing.assert_allclose(result, np.asarray(expected, dtype), rtol=1e-6)


@settings(max_examples=150, deadline=None)
@given(trees(6), st.sampled_from(DTYPES))
def test_the_evaluator_computes_the_table(tree, dtype):
    points = variables(dtype)
    expected = reference(tree, points, dtype)
    got = numeric.evaluate(tree, points, dtype)
    assert got.dtype == dtype
    assert got.shape == (200,)
    np.testing.assert_array_equal(got, np.broadcast_to(expected, got.shape))


@settings(max_examples=60, deadline=None)
@given(st.lists(trees(5), min_size=2, max_size=8))
def test_one_evaluator_gives_each_tree_its_own_value(population):
    # Shared subtrees are cached across trees; the cache must not mix them up.
    points = variables()
    evaluator = numeric.Evaluator(points)
    for tree in population + population[::-1]:
        np.testing.assert_array_equal(
            evaluator.evaluate(tree), np.broadcast_to(reference(tree, points, np.float64), (200,))
        )


# --- broadcasting --------------------------------------------------------------


@settings(max_examples=80, deadline=None)
@given(trees(6))
def test_variables_along_separate_axes_equal_the_flattened_grid(tree):
    axis = np.array([-10.0, -1.0, -1e-7, 0.0, 0.5, 1.0, 3.0])
    n = len(axis)
    grid = {name: axis.reshape([n if i == k else 1 for k in range(4)]) for i, name in enumerate(VARIABLES)}
    mesh = np.meshgrid(axis, axis, axis, axis, indexing="ij")
    flat = {name: mesh[i].ravel() for i, name in enumerate(VARIABLES)}
    on_grid = numeric.evaluate(tree, grid)
    assert on_grid.shape == (n,) * 4
    np.testing.assert_array_equal(on_grid.ravel(), numeric.evaluate(tree, flat))


# --- displacement: modes, amplitude, clamp -----------------------------------------


POINTS = np.array([[1.0, 2.0, 3.0], [-4.0, 0.5, 0.0], [0.0, 0.0, 0.0]])
NORMALS = np.array([[0.0, 0.0, 1.0], [0.6, 0.8, 0.0], [1.0, 0.0, 0.0]])


@pytest.mark.parametrize("dtype", DTYPES)
def test_uniform_mode_adds_f_to_every_component(dtype):
    genome = validate_genome({"mode": "uniform", "trees": [["mul", "x", "y"]]})
    result = numeric.displacement(genome, POINTS, dtype=dtype, max_displacement=100.0)
    assert result.dtype == dtype and result.shape == (3, 3)
    np.testing.assert_array_equal(result, np.repeat([[2.0], [-2.0], [0.0]], 3, axis=1))


@pytest.mark.parametrize("dtype", DTYPES)
def test_axes_mode_has_one_tree_per_component(dtype):
    genome = validate_genome({"mode": "axes", "trees": ["y", ["neg", "x"], 0.25]})
    result = numeric.displacement(genome, POINTS, dtype=dtype)
    np.testing.assert_array_equal(result, [[2.0, -1.0, 0.25], [0.5, 4.0, 0.25], [0.0, 0.0, 0.25]])


@pytest.mark.parametrize("dtype", DTYPES)
def test_normal_mode_moves_along_the_normal(dtype):
    genome = validate_genome({"mode": "normal", "trees": [["add", "x", 2.0]]})
    result = numeric.displacement(genome, POINTS, normals=NORMALS, dtype=dtype)
    expected = np.array([[3.0], [-2.0], [2.0]]) * NORMALS
    np.testing.assert_allclose(result, expected, rtol=1e-6)
    with pytest.raises(ValueError, match="normals"):
        numeric.displacement(genome, POINTS)


@pytest.mark.parametrize("dtype", DTYPES)
def test_time_is_a_scalar_or_one_value_per_point(dtype):
    genome = validate_genome({"mode": "uniform", "trees": [["mul", "x", "t"]]})
    once = numeric.displacement(genome, POINTS, t=2.0, dtype=dtype, max_displacement=100.0)
    each = numeric.displacement(genome, POINTS, t=np.array([2.0, 1.0, 5.0]), dtype=dtype, max_displacement=100.0)
    np.testing.assert_array_equal(once[:, 0], [2.0, -8.0, 0.0])
    np.testing.assert_array_equal(each[:, 0], [2.0, -4.0, 0.0])


@pytest.mark.parametrize("dtype", DTYPES)
def test_amplitude_scales_before_the_per_component_clamp(dtype):
    genome = validate_genome({"mode": "axes", "trees": [10.0, -10.0, 0.5]})
    points = np.zeros((1, 3))
    np.testing.assert_array_equal(numeric.displacement(genome, points, dtype=dtype, amplitude=0.5), [[5.0, -5.0, 0.25]])
    np.testing.assert_array_equal(
        numeric.displacement(genome, points, dtype=dtype, amplitude=0.5, max_displacement=2.0), [[2.0, -2.0, 0.25]]
    )
    np.testing.assert_array_equal(numeric.displacement(genome, points, dtype=dtype, amplitude=0.0), [[0.0, 0.0, 0.0]])
    np.testing.assert_array_equal(
        numeric.displacement(genome, points, dtype=dtype, amplitude=-1.0, max_displacement=3.0), [[-3.0, 3.0, -0.5]]
    )


def test_the_default_clamp_is_half_the_model():
    genome = validate_genome({"mode": "uniform", "trees": [1000.0]})
    assert numeric.DEFAULT_MAX_DISPLACEMENT == 5.0
    np.testing.assert_array_equal(numeric.displacement(genome, np.zeros((1, 3))), [[5.0, 5.0, 5.0]])


@pytest.mark.parametrize("dtype", DTYPES)
def test_non_finite_displacements_become_zero(dtype):
    raw = np.array([np.inf, -np.inf, np.nan, 1.0, -7.0], dtype=dtype)
    np.testing.assert_array_equal(numeric.clamp_displacement(raw, 1.0, 5.0), [0.0, 0.0, 0.0, 1.0, -5.0])
    # Saturated values are finite, but an amplitude can still overflow float32.
    genome = validate_genome({"mode": "uniform", "trees": [parse("x * 1000000 * 1000000 * 1000000 * 1000000")]})
    result = numeric.displacement(genome, np.ones((1, 3)), dtype=dtype, amplitude=1e30, max_displacement=5.0)
    expected = 0.0 if dtype is np.float32 else 5.0  # 1e20 * 1e30 is inf only in float32
    np.testing.assert_array_equal(result, [[expected] * 3])


@settings(max_examples=60, deadline=None)
@given(genomes(5))
def test_displacements_are_finite_and_within_the_clamp(genome):
    rng = np.random.default_rng(1)
    points = rng.uniform(-10, 10, size=(64, 3))
    points[:8] = 0.0
    normals = rng.normal(size=(64, 3))
    for dtype in DTYPES:
        result = numeric.displacement(genome, points, t=1.5, normals=normals, dtype=dtype, max_displacement=2.0)
        assert result.shape == (64, 3) and result.dtype == dtype
        assert np.isfinite(result).all()
        assert np.abs(result).max() <= 2.0


@pytest.mark.parametrize("dtype", DTYPES)
def test_a_given_evaluator_is_used(dtype):
    genome = Genome("uniform", (["add", "x", "t"],))
    evaluator = numeric.Evaluator({"x": np.array([1.0, 2.0]), "y": 0.0, "z": 0.0, "t": 10.0}, dtype)
    result = numeric.displacement(genome, np.zeros((2, 3)), evaluator=evaluator, dtype=dtype, max_displacement=100.0)
    np.testing.assert_array_equal(result[:, 0], [11.0, 12.0])
