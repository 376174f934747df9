"""Constant and point mutation, constant rounding: what they change and what they keep."""

import random

from deap import gp
from hypothesis import given, settings
from hypothesis import strategies as st

from shapebreeder.evolution.deap_trees import TreeConverter
from shapebreeder.evolution.forest import CONSTANT, Forest
from shapebreeder.evolution.operators import gen_half_and_half, mut_constants, mut_point, round_constant
from shapebreeder.expr import validate_tree
from shapebreeder.expr.parse import parse
from shapebreeder.expr.primitives import PRIMITIVES
from shapebreeder.expr.tree import MAX_CONSTANT, to_text


def random_root(forest: Forest, seed: int) -> int:
    tree = gp.PrimitiveTree(gen_half_and_half(1, 5, random.Random(seed)))
    return TreeConverter(forest).root(tree)


def prefix(forest: Forest, root: int) -> list[tuple]:
    """The tree's nodes in prefix order, each as its key without child ids."""
    out, stack = [], [root]
    while stack:
        key = forest.nodes[stack.pop()]
        if len(key) > 1 and key[0] != CONSTANT:
            out.append((key[0],))
            stack.extend(reversed(key[1:]))
        else:
            out.append(key)
    return out


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10**9), st.sampled_from([0.01, 0.3, 1.0]))
def test_constant_mutation_changes_only_constants(seed, sigma):
    forest = Forest()
    root = random_root(forest, seed)
    before = prefix(forest, root)
    after = prefix(forest, mut_constants(forest, root, sigma, random.Random(seed), digits=3))
    assert len(after) == len(before)
    moved = 0
    for old, new in zip(before, after):
        if old[0] == CONSTANT:
            assert new[0] == CONSTANT
            moved += new != old
        else:
            assert new == old  # the same function or variable, in the same place
    if any(key[0] == CONSTANT for key in before) and sigma > 0.01:
        assert moved >= 1  # (a tiny step may round back to the same value)


def test_constant_mutation_without_constants_changes_nothing():
    forest = Forest()
    root = forest.add(["sin", ["mul", "x", "y"]])
    assert mut_constants(forest, root, 0.5, random.Random(1)) == root


def test_constant_mutation_moves_each_occurrence_of_a_shared_constant_on_its_own():
    forest = Forest()
    root = forest.add(["add", ["mul", 0.5, "x"], ["mul", 0.5, "y"]])  # one node 0.5, used twice
    seen = set()
    for seed in range(40):
        tree = forest.tree(mut_constants(forest, root, 0.5, random.Random(seed), digits=3))
        seen.add(tree[1][1] == 0.5)
        seen.add(tree[2][1] == 0.5)
    assert seen == {True, False}


def test_constant_steps_shrink_with_sigma():
    forest = Forest()
    root = forest.add(["mul", 0.5, ["sin", "x"]])

    def mean_step(sigma):
        rng = random.Random(7)
        steps = [abs(forest.tree(mut_constants(forest, root, sigma, rng))[1] - 0.5) for _ in range(300)]
        return sum(steps) / len(steps)

    assert mean_step(0.02) < mean_step(0.2) < mean_step(1.0)


@settings(max_examples=80, deadline=None)
@given(st.integers(0, 10**9))
def test_point_mutation_changes_one_node_and_keeps_the_shape(seed):
    forest = Forest()
    root = random_root(forest, seed)
    before = prefix(forest, root)
    mutated = mut_point(forest, root, random.Random(seed), digits=2)
    after = prefix(forest, mutated)
    assert len(after) == len(before)
    differences = [k for k, (a, b) in enumerate(zip(before, after)) if a != b]
    assert len(differences) <= 1
    for k in differences:
        old, new = before[k], after[k]
        if old[0] in PRIMITIVES:
            assert new[0] in PRIMITIVES and PRIMITIVES[new[0]].arity == PRIMITIVES[old[0]].arity
        else:
            assert new[0] not in PRIMITIVES  # a leaf for a leaf
    assert forest.heights[mutated] == forest.heights[root]
    validate_tree(forest.tree(mutated))


def test_point_mutation_reaches_every_node():
    forest = Forest()
    root = forest.add(["add", ["sin", "x"], ["mul", 0.5, "y"]])
    changed = set()
    for seed in range(200):
        after = prefix(forest, mut_point(forest, root, random.Random(seed)))
        changed |= {k for k, (a, b) in enumerate(zip(prefix(forest, root), after)) if a != b}
    assert changed == set(range(6))


@settings(max_examples=200, deadline=None)
@given(st.floats(-2e6, 2e6, allow_nan=False), st.sampled_from([2, 3]))
def test_rounded_constants_read_back_exactly(value, digits):
    rounded = round_constant(value, digits)
    assert abs(rounded) <= MAX_CONSTANT
    text = to_text(rounded)
    assert parse(text) == rounded  # text -> tree -> text is exact
    assert significant_digits(text) <= digits


def significant_digits(text: str) -> int:
    mantissa = text.lstrip("-").split("e")[0].replace(".", "")
    return len(mantissa.strip("0")) or 1


def test_generated_constants_have_few_digits():
    rng = random.Random(3)
    constants = [
        node.value
        for _ in range(200)
        for node in gen_half_and_half(1, 4, rng, digits=2)
        if isinstance(node, gp.Terminal) and not isinstance(node.value, str)
    ]
    assert constants
    assert all(float(f"{c:.2g}") == c and -1.0 <= c <= 1.0 for c in constants)
    assert all(significant_digits(to_text(c)) <= 2 for c in constants)
