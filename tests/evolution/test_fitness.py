import random

import numpy as np
import pytest
from deap import gp
from hypothesis import given, settings
from hypothesis import strategies as st

from shapebreeder.evolution import start, step
from shapebreeder.evolution.behaviour import Behaviours
from shapebreeder.evolution.deap_trees import TreeConverter
from shapebreeder.evolution.fitness import nearest_pick, tree_distances
from shapebreeder.evolution.forest import CONSTANT
from shapebreeder.evolution.forest import Forest
from shapebreeder.evolution.operators import gen_half_and_half
from shapebreeder.evolution.samples import MAX_MODEL_SAMPLES, model_samples, paper_grid
from shapebreeder.expr import validate_genome
from shapebreeder.expr.numeric import displacement

from .conftest import small_params, sphere_model

TREES = [
    "x", ["sin", ["mul", "y", "t"]], ["div", "z", ["sub", "x", "x"]], ["mul", 3.0, ["cos", "t"]],
    ["log", ["add", "x", "y"]], 0.5, ["floor", ["mul", "z", "t"]], ["mul", ["mul", "x", "x"], ["mul", "y", "y"]],
]  # fmt: skip


def members(forest, mode):
    width = 3 if mode == "axes" else 1
    return [tuple(forest.add(TREES[(k + j) % len(TREES)]) for j in range(width)) for k in range(len(TREES))]


def expected(forest, member, mode, samples):
    """Clamped displacement by expr.numeric, for comparison."""
    genome = validate_genome({"mode": mode, "trees": [forest.tree(r) for r in member]})
    shape = samples.shape
    v = {name: np.broadcast_to(a, shape) for name, a in samples.variables.items()}
    points = np.stack([v["x"], v["y"], v["z"]], axis=-1)
    normals = None if samples.normals is None else np.broadcast_to(samples.normals, (*shape, 3))
    if mode == "normal" and normals is None:
        normals = np.broadcast_to(np.array([1.0, 0.0, 0.0], dtype=np.float32), (*shape, 3))
    return displacement(genome, points, v["t"], normals, dtype=np.float32)


@pytest.mark.parametrize("mode", ["uniform", "axes", "normal"])
@pytest.mark.parametrize("where", ["grid", "model"])
def test_distances_agree_with_expr_numeric(mode, where):
    samples = paper_grid() if where == "grid" else model_samples(sphere_model())
    forest = Forest()
    population = members(forest, mode)
    behaviours = Behaviours(forest, samples, mode, 5.0)
    picks = population[1:3]
    nearest, reach = behaviours.scan(population, picks)
    truth = [expected(forest, m, mode, samples) for m in population]
    truth_picks = [expected(forest, p, mode, samples) for p in picks]
    for k, value in enumerate(truth):
        if mode == "normal" and samples.normals is None:
            value = value[..., :1]  # f along a unit normal: one component
            refs = [p[..., :1] for p in truth_picks]
        else:
            refs = truth_picks
        want = min(((value.astype(np.float64) - p) ** 2).sum() for p in refs)
        if mode == "uniform":
            assert behaviours.weight == 3.0
        assert nearest[k] == pytest.approx(want, rel=1e-5, abs=1e-3)
        true_reach = float(np.abs(value).max())
        if mode == "normal" and samples.normals is not None:
            # Along normals the scan gives an upper bound (showcase checks exactly).
            assert true_reach - 1e-6 <= reach[k] <= true_reach * 3**0.5 + 1e-6
        else:
            assert reach[k] == pytest.approx(true_reach, rel=1e-6)
    assert nearest[1] == pytest.approx(0.0, abs=1e-3) and nearest[2] == pytest.approx(0.0, abs=1e-3)


def test_grid_is_the_papers():
    grid = paper_grid()
    assert grid.count == 10_000
    assert grid.variables["x"].min() == -10 and grid.variables["t"].max() == 10


def test_model_samples_are_deterministic_and_bounded():
    model = sphere_model(20_000)
    first, second = model_samples(model), model_samples(model)
    assert first.count <= MAX_MODEL_SAMPLES
    assert first.shape[1] == 3  # t = 0, 1.5, 3
    assert np.array_equal(first.variables["x"], second.variables["x"])


def test_tree_edit_distance():
    forest = Forest()
    x, sin_x, sin_y, half, near = (forest.add(t) for t in ("x", ["sin", "x"], ["sin", "y"], 0.5, 0.25))
    distances = tree_distances(forest, [(x,), (sin_x,), (sin_y,), (half,)], [(sin_x,)])
    assert distances.tolist() == [1.0, 0.0, 1.0, 2.0]
    # Nudging a constant costs its change, capped at 1.
    assert tree_distances(forest, [(half,)], [(near,)]).tolist() == [0.25]


def test_large_trees_are_compared_by_a_lower_bound_of_their_edit_distance():
    # Zhang-Shasha in Python takes seconds a pair of trees of a few hundred nodes:
    # past EDIT_DISTANCE_NODES squared, the distance is half the L1 difference of
    # the trees' label counts, a lower bound of the edit distance.

    import zss

    from shapebreeder.evolution.fitness import EDIT_DISTANCE_NODES, label_bound

    rng = random.Random(5)

    def full(height):
        if height == 0:
            return rng.choice(["x", "y", "z", "t", round(rng.uniform(-1, 1), 2)])
        return [rng.choice(["add", "mul", "sub", "div"]), full(height - 1), full(height - 1)]

    forest = Forest()
    a, b = forest.add(full(5)), forest.add(full(5))  # 63 nodes each: over the cap
    assert forest.sizes[a] * forest.sizes[b] > EDIT_DISTANCE_NODES**2
    bound = label_bound(forest, a, b)
    assert tree_distances(forest, [(a,)], [(b,)]).tolist() == [bound]
    nodes = forest.nodes

    def children(ident):
        key = nodes[ident]
        return [] if len(key) == 1 or key[0] == CONSTANT else list(key[1:])

    exact = zss.simple_distance(a, b, children, lambda i: nodes[i][0], lambda p, q: 0.0 if p == q else 1.0)
    assert 0 < bound <= exact
    assert label_bound(forest, a, a) == 0.0


@pytest.mark.parametrize("method", ["paper", "model", "tree"])
def test_every_fitness_method_evolves(method, model):
    state = start(small_params(fitness=method), model=model)
    pick = state.shown_ids[2]
    after = step(state, [pick], generations=2, model=model)
    assert after.shown_ids[0] == pick and len(after.shown) == 9


@pytest.mark.parametrize("method", ["paper", "tree"])
def test_offspring_move_towards_the_pick(method):
    state = start(small_params(fitness=method, population=60))
    pick = state.shown_ids[0]
    forest_members = state.members
    after = step(state, [pick], generations=6)
    run_forest = after.forest
    behaviours = Behaviours(run_forest, paper_grid(), "uniform", 5.0)
    pick_member = after.members[after.ids.index(pick)]
    before_forest = state.forest
    before = Behaviours(before_forest, paper_grid(), "uniform", 5.0)
    old, _ = nearest_pick("paper", before, forest_members, [state.members[state.ids.index(pick)]])
    new, _ = nearest_pick("paper", behaviours, after.members, [pick_member])
    assert np.median(new) < np.median(old)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10**9), st.sampled_from(["uniform", "axes", "normal"]), st.booleans())
def test_scoring_by_parts_equals_scoring_point_by_point(seed, mode, on_model):
    rng = random.Random(seed)
    samples = model_samples(sphere_model(300)) if on_model else paper_grid()
    forest = Forest()
    converter = TreeConverter(forest)
    width = 3 if mode == "axes" else 1
    population = [
        tuple(converter.root(gp.PrimitiveTree(gen_half_and_half(0, 5, rng))) for _ in range(width)) for _ in range(30)
    ]
    behaviours = Behaviours(forest, samples, mode, 2.0)
    picks = population[:2]
    nearest, reach = behaviours.scan(population, picks)
    rows, finite = behaviours.batch(population)
    references = rows[:2].astype(np.float64)
    for k, row in enumerate(rows.astype(np.float64)):
        want = min(((row - r) ** 2).sum() for r in references) * behaviours.weight
        assert nearest[k] == pytest.approx(want, rel=1e-6, abs=1e-4 * (1 + want))
        assert reach[k] >= np.abs(row).max() - 1e-6


def test_the_functions_used_are_the_tables():
    from shapebreeder.evolution.behaviour import _FUNCTIONS
    from shapebreeder.expr.primitives import PRIMITIVES

    rng = np.random.default_rng(0)
    special = np.array([0.0, -0.0, 1e-7, -1e-7, 1e-6, 1.0, -1.0, 1e19, -1e19, 1e30, 3e38], dtype=np.float32)
    values = np.concatenate([special, rng.normal(scale=20, size=200).astype(np.float32)])
    a, b = np.meshgrid(values, values)
    with np.errstate(all="ignore"):
        for name, primitive in PRIMITIVES.items():
            args = (a, b)[: primitive.arity]
            np.testing.assert_array_equal(_FUNCTIONS[name](*args), primitive.numpy(*args), err_msg=name)


def test_model_samples_spread_over_the_surface_by_area():
    from shapebreeder import meshes
    from shapebreeder.evolution.samples import by_area, model_samples

    # A strip along x: the left half cut into 90 columns of vertices, the right half
    # into 10. By index nine samples in ten land on the left; by area half do.
    xs = np.concatenate([np.linspace(-5, 0, 91)[:-1], np.linspace(0, 5, 11)])
    vertices = np.array([(x, y, 0.0) for x in xs for y in (0.0, 1.0)])
    faces = [(2 * k, 2 * k + 2, 2 * k + 1) for k in range(len(xs) - 1)]
    faces += [(2 * k + 1, 2 * k + 2, 2 * k + 3) for k in range(len(xs) - 1)]
    mesh = meshes.normalise(meshes.Mesh(vertices, None, np.array(faces)))
    assert mesh.areas.sum() == pytest.approx(10.0, rel=1e-6)  # normalised: 10 x 1 units
    chosen = model_samples(mesh, (0.0,), 40).variables["x"][:, 0]
    assert 0.4 <= float(np.mean(chosen < 0)) <= 0.6
    strided = model_samples(meshes.Mesh(mesh.vertices, mesh.normals, mesh.faces), (0.0,), 40)
    assert float(np.mean(strided.variables["x"][:, 0] < 0)) > 0.8
    assert np.array_equal(by_area(mesh.areas, len(xs) * 2, 40), by_area(mesh.areas, len(xs) * 2, 40))
    kept = meshes.subsample(mesh, 50)
    assert kept.areas is not None and len(kept.areas) == kept.vertex_count == 50


def test_products_skip_saturation_only_where_it_cannot_bite(monkeypatch):
    # Behaviours skips a product's (quotient's) saturation where the children's
    # bounds keep it far below SATURATION (numeric.SAFE_BOUND): every node's bound
    # must hold, and the values must be bit for bit those of the table's functions.
    from shapebreeder.evolution import behaviour
    from shapebreeder.evolution.samples import LOOP_TIMES

    rng = random.Random(5)
    trees = [gp.PrimitiveTree(gen_half_and_half(0, 6, rng)) for _ in range(300)]
    big = ["mul", 1e6, ["mul", ["mul", 1e6, "x"], ["mul", 1e6, ["mul", 1e6, "y"]]]]  # near and past 1e20
    trees_json = [big, ["div", big, ["sub", "x", "x"]], ["div", ["mul", 1e6, "t"], 1e-7], ["mul", big, big]]
    for samples in (paper_grid(), model_samples(sphere_model(), LOOP_TIMES)):
        forest = Forest()
        converter = TreeConverter(forest)
        roots = [converter.root(t) for t in trees] + [forest.add(t) for t in trees_json]
        fast = Behaviours(forest, samples, "uniform", 5.0)
        fast._ensure(roots)
        with np.errstate(all="ignore"):
            for ident, value in fast._values.items():
                finite = np.abs(value[np.isfinite(value)])
                assert np.isfinite(value).all() and float(finite.max(initial=0.0)) <= fast._bounds[ident], ident
        monkeypatch.setattr(behaviour, "_UNSATURATED", {})
        slow = Behaviours(forest, samples, "uniform", 5.0)
        slow._ensure(roots)
        monkeypatch.undo()
        assert fast._values.keys() == slow._values.keys()
        for ident in fast._values:
            np.testing.assert_array_equal(fast._values[ident], slow._values[ident])
            assert np.shape(fast._values[ident]) == np.shape(slow._values[ident])
            assert np.asarray(fast._values[ident]).dtype == np.asarray(slow._values[ident]).dtype
        assert sum(np.abs(fast._values[r]).max() >= 1e20 for r in roots[-4:]) >= 2  # the saturated path was taken
