import random

from deap import gp
from hypothesis import given, settings
from hypothesis import strategies as st

from shapebreeder.evolution.deap_trees import PSET, GenomeTrees, TreeConverter
from shapebreeder.evolution.forest import Forest
from shapebreeder.evolution.operators import (
    cx_one_point, gen_full, gen_grow, gen_half_and_half, mut_uniform, sel_tournament, static_limit,
)  # fmt: skip
from shapebreeder.expr import validate_tree
from shapebreeder.expr.primitives import PRIMITIVES, VARIABLES


def test_the_primitive_set_is_the_expression_language():
    assert {p.name: p.arity for p in PSET.primitives[PSET.ret]} == {n: p.arity for n, p in PRIMITIVES.items()}
    assert sorted(t.value for t in PSET.terminals[PSET.ret]) == sorted(VARIABLES)


def random_tree(seed: int, low: int = 0, high: int = 6) -> gp.PrimitiveTree:
    return gp.PrimitiveTree(gen_half_and_half(low, high, random.Random(seed)))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10**9))
def test_conversions_round_trip(seed):
    forest = Forest()
    converter = TreeConverter(forest)
    tree = random_tree(seed)
    root = converter.root(tree)
    nested = forest.tree(root)
    assert validate_tree(nested) == nested
    assert forest.add(nested) == root
    assert str(converter.primitive_tree(root)) == str(tree)
    assert forest.heights[root] == tree.height and forest.sizes[root] == len(tree)


def test_generators_respect_their_depths_and_constants():
    rng = random.Random(1)
    for _ in range(200):
        full = gp.PrimitiveTree(gen_full(2, 3, rng))
        assert 2 <= full.height <= 3
        grown = gp.PrimitiveTree(gen_grow(1, 4, rng))
        assert 1 <= grown.height <= 4
        for node in grown:
            if isinstance(node, gp.Terminal) and not isinstance(node.value, str):
                assert -1.0 <= node.value < 1.0


def test_operators_draw_only_from_their_generator():
    before = random.getstate()
    one = [str(random_tree(s)) for s in range(20)]
    random.seed(0)
    assert [str(random_tree(s)) for s in range(20)] == one
    random.setstate(before)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**9))
def test_crossover_and_mutation_keep_trees_valid(seed):
    rng = random.Random(seed)
    a, b = random_tree(seed, 1, 4), random_tree(seed + 1, 1, 4)
    sizes = len(a) + len(b)
    cx_one_point(a, b, rng)
    if len(a) > 1 and len(b) > 1:
        assert len(a) + len(b) == sizes
    (c,) = mut_uniform(a, lambda: gen_full(0, 2, rng), rng)
    forest = Forest()
    converter = TreeConverter(forest)
    for tree in (b, c):
        validate_tree(forest.tree(converter.root(tree)))


def test_static_limit_replaces_tall_children_by_a_parent():
    rng = random.Random(0)
    heights = {"short": 2, "tall": 9, "p1": 1, "p2": 3}
    children = static_limit(["short", "tall"], ["p1", "p2"], heights.get, 5, rng)
    assert children[0] == "short" and children[1] in ("p1", "p2")


def test_tournament_prefers_smaller_distances():
    rng = random.Random(0)
    chosen = sel_tournament([5.0, 1.0, 3.0, 0.0], 1000, 3, rng)
    counts = [chosen.count(k) for k in range(4)]
    assert counts[3] > counts[1] > counts[2] > counts[0]
    assert sel_tournament([5.0, 1.0], 10, 1, random.Random(1)) != []


def test_genome_type_is_made_once():
    from deap import creator

    from shapebreeder.evolution import deap_trees

    assert GenomeTrees is creator.ShapebreederGenome is deap_trees.GenomeTrees
