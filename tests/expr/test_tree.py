"""Validation of trees and genomes: what is accepted, and what each rejection says."""

import json
import math

import pytest
from hypothesis import given, settings

from shapebreeder.expr import InvalidTree, validate_genome, validate_tree
from shapebreeder.expr.tree import MAX_CONSTANT, MAX_DEPTH, MAX_NODES, Genome, depth, size
from strategies import genomes, trees


def chain(name: str, length: int, leaf="x"):
    """``name`` applied ``length`` times: a tree of height ``length``, built without recursion."""
    node = leaf
    for _ in range(length):
        node = [name, node]
    return node


def balanced(nodes: int):
    """A tree of exactly ``nodes`` nodes and height about log2(nodes)."""
    if nodes == 1:
        return "x"
    if nodes == 2:
        return ["neg", "x"]
    left = (nodes - 1) // 2
    return ["add", balanced(left), balanced(nodes - 1 - left)]


def rejection(raw) -> InvalidTree:
    with pytest.raises(InvalidTree) as caught:
        validate_tree(raw)
    return caught.value


# --- what is accepted ---------------------------------------------------------


@pytest.mark.parametrize(
    "raw, clean",
    [
        ("x", "x"),
        ("t", "t"),
        (0.5, 0.5),
        (3, 3.0),
        (-1e-3, -1e-3),
        (MAX_CONSTANT, MAX_CONSTANT),
        (["sin", ["mul", "y", "t"]], ["sin", ["mul", "y", "t"]]),
        (["div", "x", ["add", "x", "z"]], ["div", "x", ["add", "x", "z"]]),
        (["add", 1, ["neg", 2]], ["add", 1.0, ["neg", 2.0]]),
    ],
)
def test_valid_trees_come_back_clean(raw, clean):
    result = validate_tree(raw)
    assert result == clean
    assert json.dumps(result) == json.dumps(clean)  # ints became floats


def test_validation_returns_a_copy():
    raw = ["sin", ["mul", "y", "t"]]
    clean = validate_tree(raw)
    raw[1][1] = "bogus"
    assert clean == ["sin", ["mul", "y", "t"]]


@settings(deadline=None)
@given(trees(6))
def test_generated_trees_validate_to_themselves(tree):
    assert validate_tree(tree) == tree
    assert validate_tree(json.loads(json.dumps(tree))) == tree


def test_limits_are_inclusive():
    assert depth(validate_tree(chain("sin", MAX_DEPTH))) == MAX_DEPTH
    assert size(validate_tree(balanced(MAX_NODES))) == MAX_NODES


def test_depth_and_size():
    assert depth("x") == 0 and size("x") == 1
    tree = ["div", "x", ["add", "x", "z"]]
    assert depth(tree) == 2 and size(tree) == 5


# --- what is rejected, and the message names the node ---------------------------


@pytest.mark.parametrize(
    "raw, words, path",
    [
        (["foo", "x"], ["unknown function", "'foo'"], ()),
        (["sin", ["foo", "x"]], ["unknown function", "'foo'", "at node 1"], (1,)),
        (["add", "x", ["cos", "w"]], ["unknown variable", "'w'", "at node 2/1"], (2, 1)),
        (["add", "x", "sin"], ["'sin'", "a function goes first"], (2,)),
        (["sin", "x", "y"], ["sin takes 1 argument", "got 2"], ()),
        (["mul", ["add", "x"], "y"], ["add takes 2 argument", "got 1", "at node 1"], (1,)),
        (["neg"], ["neg takes 1 argument", "got 0"], ()),
        ([], ["empty list"], ()),
        (["sin", []], ["empty list", "at node 1"], (1,)),
        ([1, "x"], ["must start with a function name", "a number"], ()),
        ([["sin", "x"], "y"], ["must start with a function name", "a list"], ()),
        (["sin", ["add", None, "x"]], ["null is not a number", "at node 1/1"], (1, 1)),
        (["sin", [None, "x"]], ["must start with a function name", "null"], (1,)),
    ],
)
def test_bad_names_and_arities(raw, words, path):
    error = rejection(raw)
    for word in words:
        assert word in str(error)
    assert error.path == path


@pytest.mark.parametrize(
    "constant, words",
    [
        (math.nan, ["nan", "not finite"]),
        (math.inf, ["inf", "not finite"]),
        (-math.inf, ["-inf", "not finite"]),
        (json.loads("NaN"), ["not finite"]),
        (json.loads("Infinity"), ["not finite"]),
        (json.loads("-Infinity"), ["not finite"]),
        (json.loads("1e400"), ["not finite"]),  # json reads an overflowing float as inf
        (10**400, ["outside"]),  # ...and an overflowing integer as an int float() refuses
        (MAX_CONSTANT * 1.5, ["1500000", "outside"]),
        (-1e7, ["outside"]),
        ("3.0", ["'3.0'", "a JSON number, not a string"]),
        ("nan", ["'nan'", "not a string"]),
        (True, ["true is not a number"]),
        (False, ["false is not a number"]),
        (None, ["null is not a number"]),
        ({"value": 1}, ["an object is not a number"]),
        ((1, 2), ["tuple is not a number"]),
    ],
)
def test_bad_constants_are_named_where_they_are(constant, words):
    error = rejection(["add", "x", ["sin", constant]])
    for word in words:
        assert word in str(error), str(error)
    assert error.path == (2, 1)
    assert str(error).endswith("at node 2/1")


def test_a_bad_root_constant_is_rejected_too():
    assert "not finite" in str(rejection(math.nan))
    assert "null" in str(rejection(None))


def test_too_deep_names_the_first_node_past_the_limit():
    error = rejection(["add", "y", chain("sin", MAX_DEPTH)])  # "x" at depth 18
    assert f"deeper than {MAX_DEPTH}" in str(error)
    assert error.path == (2,) + (1,) * MAX_DEPTH
    assert len(error.path) == MAX_DEPTH + 1


def test_too_many_nodes_names_the_first_node_past_the_limit():
    error = rejection(balanced(MAX_NODES + 1))
    assert f"more than {MAX_NODES} nodes" in str(error)
    assert error.path and "at node" in str(error)
    # Pre-order: the 501st node is the last leaf, at the far right.
    assert error.path == (2,) * len(error.path)


def test_a_custom_limit_is_honoured():
    with pytest.raises(InvalidTree, match="deeper than 3"):
        validate_tree(chain("cos", 4), max_depth=3)
    with pytest.raises(InvalidTree, match="more than 4 nodes"):
        validate_tree(balanced(5), max_nodes=4)


@pytest.mark.parametrize("builder", [lambda: chain("sin", 10_000), lambda: _nested_lists(10_000)])
def test_a_nesting_bomb_fails_fast_without_recursion(builder):
    # json.loads("[" * 100000 + "]" * 100000) already fails inside json (RecursionError),
    # so the bomb is built directly; validation must not recurse through it.
    bomb = builder()
    with pytest.raises(InvalidTree):  # not RecursionError: 10,000 levels, Python's limit is 1,000
        validate_tree(bomb)


def _nested_lists(levels: int):
    node: list = []
    for _ in range(levels):
        node = [node]
    return node


def test_a_wide_list_fails_on_its_arity_at_once():
    with pytest.raises(InvalidTree, match="add takes 2 argument"):
        validate_tree(["add"] + ["x"] * 1_000_000)


def test_long_names_are_shortened_in_messages():
    error = rejection(["f" * 10_000, "x"])
    assert len(str(error)) < 120
    error = rejection("v" * 10_000)
    assert len(str(error)) < 160


# --- genomes ------------------------------------------------------------------


@pytest.mark.parametrize(
    "raw, count",
    [
        ({"mode": "uniform", "trees": [["sin", "x"]]}, 1),
        ({"mode": "normal", "trees": [["sin", ["mul", "y", "t"]]]}, 1),
        ({"mode": "axes", "trees": [["sin", "x"], 0.5, "z"]}, 3),
    ],
)
def test_valid_genomes(raw, count):
    genome = validate_genome(raw)
    assert genome.mode == raw["mode"]
    assert len(genome.trees) == count
    assert genome.to_json() == {"mode": raw["mode"], "trees": [validate_tree(t) for t in raw["trees"]]}
    assert validate_genome(json.loads(json.dumps(genome.to_json()))) == genome


@settings(deadline=None)
@given(genomes())
def test_generated_genomes_survive_json(genome):
    assert validate_genome(json.loads(json.dumps(genome.to_json()))) == genome


@pytest.mark.parametrize(
    "raw, words",
    [
        (None, ["genome must be an object"]),
        ([["sin", "x"]], ["genome must be an object"]),
        ("sin(x)", ["genome must be an object"]),
        ({"mode": "sideways", "trees": ["x"]}, ["unknown mode", "'sideways'", "uniform, axes, normal"]),
        ({"mode": ["axes"], "trees": ["x"]}, ["unknown mode"]),
        ({"mode": None, "trees": ["x"]}, ["unknown mode"]),
        ({"mode": "axes", "trees": [["sin", "x"]]}, ["'axes' needs 3 tree(s), got 1"]),
        ({"mode": "uniform", "trees": ["x", "y"]}, ["'uniform' needs 1 tree(s), got 2"]),
        ({"mode": "normal", "trees": []}, ["'normal' needs 1 tree(s), got 0"]),
        ({"mode": "uniform"}, ["'trees' must be a list"]),
        ({"mode": "uniform", "trees": {"0": "x"}}, ["'trees' must be a list"]),
        ({"mode": "uniform", "trees": "x"}, ["'trees' must be a list"]),
        ({"mode": "uniform", "trees": ["x"], "colour": "red"}, ["unknown genome field", "colour"]),
        ({"mode": "uniform", "trees": ["x"], 7: 1, "b": 2}, ["unknown genome field", "7, b"]),
    ],
)
def test_bad_genomes(raw, words):
    with pytest.raises(InvalidTree) as caught:
        validate_genome(raw)
    for word in words:
        assert word in str(caught.value), str(caught.value)


def test_a_bad_tree_in_a_genome_names_the_tree_and_the_node():
    raw = {"mode": "axes", "trees": ["x", ["add", "y", ["log", math.nan]], "z"]}
    with pytest.raises(InvalidTree) as caught:
        validate_genome(raw)
    assert str(caught.value) == "tree 1: constant nan is not finite at node 2/1"
    assert caught.value.path == (2, 1)


def test_genome_is_a_value():
    assert Genome("uniform", ("x",)) == validate_genome({"mode": "uniform", "trees": ["x"]})
