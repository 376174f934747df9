"""Exact simplification: the issue's examples, protected semantics left alone,
and for random trees the same values (on points the simplifier never saw),
never more nodes, text that parses back to the simplified tree."""

from __future__ import annotations

import logging
import math

import numpy as np
import pytest
from hypothesis import given, settings

from shapebreeder.expr.numeric import Evaluator
from shapebreeder.expr.parse import parse
from shapebreeder.expr.simplify import Dag, Simplifier, shortest, simplify, simplify_genome
from shapebreeder.expr.tree import Genome, depth, size, to_text
from strategies import trees


@pytest.mark.parametrize(
    "text, simplified",
    [
        ("0.48 * (x + x)", "0.96*x"),
        ("x + x", "2*x"),
        ("x - -0.694", "x + 0.694"),
        ("x + -0.694", "x - 0.694"),
        ("cos(-x)", "cos(x)"),
        ("sin(-x) + y", "y - sin(x)"),
        ("ceil(ceil(x))", "ceil(x)"),
        ("floor(ceil(x) + 1)", "ceil(x) + 1"),
        ("-(-0.465 * t)", "0.465*t"),
        ("0.74 - floor(-x)", "ceil(x) + 0.74"),
        ("0.3 * sin(x) + 0.2 * sin(x)", "0.5*sin(x)"),
        ("sin(x) + 0.5 * (sin(x) * cos(z))", "sin(x)*(0.5*cos(z) + 1)"),
        ("sin(x) * y + sin(x) * z + t", "sin(x)*(y + z) + t"),
        ("2 * (0.5 * x + y) - x", "2*y"),
        ("-0.3 * sin(x) + y", "y - 0.3*sin(x)"),
        ("sqrt(-x) + log(-0.5 * y)", "sqrt(x) + log(0.5*y)"),
        ("x / x", "1"),  # a small x gives 1 too: protected division
        ("0.821 * x / 1", "0.821*x"),  # seen at generation 0
        ("(z - 0.89) / -1", "0.89 - z"),
        ("ceil(y / 1)", "ceil(y)"),  # bit for bit, so under ceil too
        ("x / 0.5", "2*x"),
        ("x / 3", "x/3"),  # not 0.33333334 * x
        ("1e6 * (x / 1e-6)", "1000000*(x/1e-06)"),  # not 1000000 * (1000000 * x): 1e12 is past the range
        ("2.03 * (z / 0.985)", "2.0609136*z"),  # the engine rounds what it makes to 3 digits
        ("0.563 * (x / -0.777) + y", "y - 0.7245817*x"),
        ("0.5 * floor(x / 0.3)", "0.5*floor(x/0.3)"),  # under floor only bit-exact rules
        ("2 * (x / 1e-07)", "2*(x/1e-07)"),  # a divisor under the protection threshold
        ("sin(x + 0.7481329831708443 + -(-0.001))", "sin(x + 0.7481329831708443 + 0.001)"),  # found by hypothesis
        ("cos(-sin(x) * y)", "cos(sin(x)*y)"),  # (-u) v = -(u v), bit for bit
        ("sin(-sin(x) * y) + z", "z - sin(sin(x)*y)"),
        ("-(-sin(x) * y)", "sin(x)*y"),
        ("sqrt(-x * y * z)", "sqrt(x*y*z)"),
        ("sin(2 * 0.25)", "0.47942555"),  # folded in float32, the digits that float32 needs
    ],
)
def test_the_issues_examples(text, simplified):
    assert to_text(simplify(parse(text))) == simplified


@pytest.mark.parametrize(
    "text",
    [
        "x * y / y",  # y small: 1, not x
        "log(sqrt(x))",  # protected at |x| < 1e-6: not log(x) / 2
        "floor(x + 1)",  # x + 1 rounds: not floor(x) + 1
        "-x / y",  # y small: 1, not -1
        "floor(0.5 * x + 0.25 * x)",  # reassociation under floor may jump by 1
    ],
)
def test_protected_semantics_are_left_alone(text):
    assert simplify(parse(text)) == parse(text)


def test_a_rewrite_that_disagrees_on_the_points_is_rejected_and_logged(caplog):
    # Far beyond the model, products saturate at 1e20: x + 0.5 x y is not x (0.5 y + 1) there.
    points = {name: np.array([1e19, 2.0]) for name in "xyzt"}
    tree = parse("x + 0.5 * (x * y)")
    with caplog.at_level(logging.INFO, logger="shapebreeder.expr.simplify"):
        assert simplify(tree, points) == tree
    assert "rejected" in caplog.text
    assert to_text(simplify(tree)) == "x*(0.5*y + 1)"  # where the model lives it is exact


def fresh_points(count=400, seed=99) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    points = {name: rng.uniform(-5, 5, count) for name in "xyz"}
    points["t"] = rng.uniform(-10, 10, count)
    return points


@settings(max_examples=300, deadline=None)
@given(trees(5))
def test_random_trees_keep_their_values_and_shrink(tree):
    simplified = simplify(tree)
    assert size(simplified) <= size(tree) and depth(simplified) <= depth(tree)
    assert parse(to_text(simplified)) == simplified
    evaluator = Evaluator(fresh_points(), np.float32)
    before, after = evaluator.evaluate(tree), evaluator.evaluate(simplified)
    scale = float(np.max(np.abs(before), initial=0.0, where=np.isfinite(before)))
    with np.errstate(all="ignore"):
        close = np.abs(before - after) <= 1e-4 * (np.abs(before) + np.abs(after) + scale) + 1e-5
    # Where float32 rounding moves a floor or ceil by one, the values jump: rare
    # on fresh points, and the simplifier only allows rewrites bit-exact there.
    assert close.mean() >= 0.99 or size(simplified) == size(tree), (to_text(tree), to_text(simplified))


@pytest.mark.parametrize(
    "text, simplified",
    [
        # Shown after 20 picks (last session's screenshots): the collected sum
        # would be taller than the tree, so the sum stays, but its signs do not.
        ("-1.29 * z + 3.86 + -16.9 * log(z)", "-1.29*z + 3.86 - 16.9*log(z)"),
        ("floor(x + -0.5 * y)", "floor(x - 0.5*y)"),  # bit for bit, so under floor too
        ("floor(x - -y)", "floor(x + y)"),
        ("x + -0.0 / (y + 1)", "x + 0/(y + 1)"),  # -0.0 is 0.0; 0 / small is 1, so it stays
        ("sqrt((log(z) - (-0.786 - y)) * x)", "sqrt((log(z) + (y + 0.786))*x)"),  # -c - y = -(c + y), bit for bit
        ("cos(-0.5 - y)", "cos(y + 0.5)"),
        ("floor(log(y) - -0.19 * t * z)", "floor(log(y) + 0.19*t*z)"),  # a product chain led by c < 0
        ("x + -0.8 / y", "x + -0.8/y"),  # y small: -0.8 / y is 1, so no sign leaves the quotient
    ],
)
def test_no_sum_adds_a_negative_term(text, simplified):
    assert to_text(simplify(parse(text))) == simplified


def _negative_operand(node) -> bool:
    if isinstance(node, float):
        return node < 0 or math.copysign(1.0, node) < 0
    return isinstance(node, list) and (node[0] == "neg" or (
        node[0] == "mul" and isinstance(node[1], float) and node[1] < 0) or (
        node[0] == "mul" and isinstance(node[1], list) and node[1][0] == "mul" and _negative_operand(node[1])) or (
        node[0] == "sub" and not (isinstance(node[1], list) and node[1][0] == "sub") and _negative_operand(node[1])))  # fmt: skip


def _subtrees(node):
    yield node
    if isinstance(node, list):
        for child in node[1:]:
            yield from _subtrees(child)


@settings(max_examples=300, deadline=None)
@given(trees(5))
def test_random_trees_simplified_never_read_plus_minus(tree):
    simplified = simplify(tree)
    for node in _subtrees(simplified):
        if isinstance(node, list) and node[0] in ("add", "sub"):
            assert not _negative_operand(node[2]), (to_text(tree), to_text(simplified))
        assert not (isinstance(node, float) and math.copysign(1.0, node) < 0 and node == 0)
    assert parse(to_text(simplified)) == simplified


def test_simplifying_twice_changes_nothing_more():
    for text in ["sin(x) + 0.5 * (sin(x) * cos(z)) + 0.25 * sin(x)", "0.74 - floor(-x) + x - -0.5", "-(-(x * -0.3))"]:
        once = simplify(parse(text))
        assert simplify(once) == once


def test_genomes_share_one_table_and_keep_their_mode():
    genome = Genome("axes", (parse("x + x"), parse("y"), parse("cos(-z)")))
    assert simplify_genome(genome) == Genome("axes", (parse("2 * x"), "y", parse("cos(z)")))


def test_nodes_below_the_fixed_line_are_left_alone():
    dag = Dag()
    old = dag.add(parse("x + x"))
    new = dag.add(parse("cos(-(x + x))"))
    simplifier = Simplifier(dag, fixed_below=old + 1)
    assert to_text(dag.tree(simplifier.root(new))) == "cos(x + x)"


def test_shortest_constants_read_back_as_the_same_float32():
    for value in (0.285 * 0.695, 1 / 3, 0.1, -2.5, 1e-7, 123456.789):
        short = shortest(value)
        assert np.float32(short) == np.float32(value)
        assert len(repr(short)) <= len(repr(float(np.float32(value))))
