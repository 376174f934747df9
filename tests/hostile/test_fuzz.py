"""Property-based fuzzing of what reads user input: the infix parser, the tree and genome
validators, and the model validator.  Whatever comes in, the only exceptions out are the
domain's own (ExprError, InvalidModel); what is accepted is clean."""

from __future__ import annotations

import json
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shapebreeder.expr import ExprError, parse, validate_genome, validate_tree
from shapebreeder.expr.primitives import PRIMITIVES, VARIABLES
from shapebreeder.expr.tree import MAX_DEPTH, MAX_NODES, depth, size, to_text
from shapebreeder.meshes import MAX_VERTICES, InvalidModel, normalise, parse_model
from strategies import trees as valid_trees

FUZZ = settings(max_examples=300, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much, HealthCheck.data_too_large])

NAMES = list(PRIMITIVES)

# --- JSON of every shape, leaning towards the tree grammar ----------------------------------

json_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(), st.integers(-(10**400), 10**400),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=8),
    st.sampled_from(NAMES + list(VARIABLES) + ["", "X", "time", "1.5", "nan", "__class__", "sin "]),
)


def json_values(leaves=json_scalars):
    return st.recursive(
        leaves,
        lambda children: st.one_of(
            st.lists(children, max_size=4),
            st.builds(lambda name, args: [name, *args], st.sampled_from(NAMES), st.lists(children, max_size=3)),
            st.dictionaries(st.text(max_size=5), children, max_size=3),
        ),
        max_leaves=40,
    )


@st.composite
def mutated_trees(draw):
    """A valid tree with one node replaced by anything: near misses of the grammar."""
    tree = draw(valid_trees(max_depth=8))
    if not isinstance(tree, list) or draw(st.booleans()):
        return tree
    node = tree
    while True:
        index = draw(st.integers(0, len(node) - 1))
        child = node[index]
        if index == 0 or not isinstance(child, list) or draw(st.integers(0, 3)) == 0:
            node[index] = draw(st.one_of(json_scalars, json_values(), st.just([]), st.just(node[:])))
            return tree
        node = child


@FUZZ
@given(st.one_of(json_values(), mutated_trees()))
def test_validate_tree_raises_only_expr_errors(raw):
    try:
        tree = validate_tree(raw)
    except ExprError:
        return
    assert depth(tree) <= MAX_DEPTH and size(tree) <= MAX_NODES
    assert validate_tree(tree) == tree  # the clean copy is itself valid
    json.dumps(tree, allow_nan=False)  # strict JSON: no NaN, no infinities
    parse(to_text(tree))  # its infix text reads back


@FUZZ
@given(st.one_of(
    json_values(),
    st.fixed_dictionaries({"mode": json_scalars, "trees": st.lists(json_values(), max_size=4)}),
    st.fixed_dictionaries({"mode": st.sampled_from(["uniform", "axes", "normal"]),
                           "trees": st.lists(st.one_of(json_values(), mutated_trees()), max_size=4)},
                          optional={"extra": json_scalars}),
))
def test_validate_genome_raises_only_expr_errors(raw):
    try:
        genome = validate_genome(raw)
    except ExprError:
        return
    assert genome.mode in ("uniform", "axes", "normal")
    json.dumps(genome.to_json(), allow_nan=False)


# --- infix text ------------------------------------------------------------------------------

TOKENS = NAMES + list(VARIABLES) + [
    "(", ")", ",", ";", "+", "-", "*", "/", "^", "**", "−", " ", "1", "0.5", "1e308", "1e-400", "nan", "inf",
    "٣", "１", "time", "pi", "e", ".", "..", "1..2", "\x00", "\u202e", "\ud800", "x'", "__import__", "'", '"',
]


@FUZZ
@given(st.one_of(
    st.text(max_size=200),
    st.lists(st.sampled_from(TOKENS), max_size=60).map("".join),
    st.lists(st.sampled_from(TOKENS), max_size=60).map(" ".join),
    st.integers(0, 300).map(lambda n: "sin(" * n + "x" + ")" * n),
    st.integers(0, 300).map(lambda n: "(" * n + "x" + ")" * n),
    st.integers(0, 3000).map(lambda n: "x+" * n + "x"),
))
def test_parse_raises_only_expr_errors(text):
    try:
        tree = parse(text)
    except ExprError:
        return
    assert validate_tree(tree) == tree


# --- models ----------------------------------------------------------------------------------

numbers = st.one_of(
    st.floats(-1e6, 1e6), st.integers(-5, 5), st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**30), 10**30),
)
number_or_not = st.one_of(numbers, numbers, numbers, json_scalars, st.lists(numbers, max_size=3))


@st.composite
def attributes(draw):
    n = draw(st.integers(0, 12))
    array = draw(st.one_of(
        st.lists(numbers, min_size=3 * n, max_size=3 * n),
        st.lists(number_or_not, max_size=20),
        json_scalars,
    ))
    attribute = {"itemSize": draw(st.sampled_from([3, 3, 3, 2, 4, 0, -3, "3", 3.0, None])),
                 "type": draw(st.sampled_from(["Float32Array", "Float32Array", "Float64Array", "Int8Array", 7, None])),
                 "array": array}
    if draw(st.booleans()):
        attribute["count"] = draw(st.one_of(st.just(n), st.integers(-1, 10**9), json_scalars))
    return attribute


@st.composite
def geometries(draw):
    data: dict = {"attributes": {"position": draw(attributes())}}
    if draw(st.booleans()):
        data["attributes"]["normal"] = draw(attributes())
    if draw(st.booleans()):
        data["index"] = {"type": draw(st.sampled_from(["Uint16Array", "Uint32Array", "Float32Array", None])),
                         "array": draw(st.one_of(st.lists(st.integers(-2, 14), max_size=24),
                                                 st.lists(number_or_not, max_size=12), json_scalars))}
    geometry = {"type": draw(st.sampled_from(["BufferGeometry", "BufferGeometry", "Geometry", 1])), "data": data}
    if draw(st.integers(0, 9)) == 0:
        geometry = draw(json_values())
    return geometry


@st.composite
def near_valid_models(draw):
    """A valid indexed geometry with at most one field spoiled."""
    n = draw(st.integers(1, 30))
    position = draw(st.lists(st.floats(-1e6, 1e6), min_size=3 * n, max_size=3 * n))
    index = draw(st.lists(st.integers(0, n - 1), min_size=3, max_size=30).map(lambda xs: xs[: len(xs) // 3 * 3]))
    geometry = {"type": "BufferGeometry", "data": {
        "attributes": {"position": {"itemSize": 3, "type": "Float32Array", "array": position}},
        "index": {"type": "Uint32Array", "array": index}}}
    if draw(st.booleans()):
        geometry["data"]["attributes"]["normal"] = {"itemSize": 3, "type": "Float32Array",
                                                    "array": draw(st.lists(st.floats(-1, 1), min_size=3 * n, max_size=3 * n))}
    spoil = draw(st.sampled_from(["none", "none", "position", "index", "count", "type", "normal"]))
    if spoil == "position":
        position[draw(st.integers(0, len(position) - 1))] = draw(number_or_not)
    elif spoil == "index" and index:
        index[draw(st.integers(0, len(index) - 1))] = draw(number_or_not)
    elif spoil == "count":
        geometry["data"]["attributes"]["position"]["count"] = draw(st.one_of(st.integers(-1, 2 * n), json_scalars))
    elif spoil == "type":
        geometry["data"]["index"]["type"] = draw(json_scalars)
    elif spoil == "normal":
        geometry["data"]["attributes"]["normal"] = draw(attributes())
    if draw(st.booleans()):
        return {"metadata": {"version": 4.6, "type": "Object"}, "geometries": [geometry] * draw(st.integers(1, 3))}
    return geometry


models = st.one_of(
    near_valid_models(),
    near_valid_models(),
    geometries(),
    st.builds(lambda gs: {"metadata": {"type": "Object"}, "geometries": gs}, st.lists(geometries(), max_size=4)),
    st.builds(lambda gs: {"geometries": gs}, json_values()),
    json_values(),
)


@FUZZ
@given(models)
def test_parse_model_raises_only_invalid_model(raw):
    try:
        mesh = parse_model(raw)
    except InvalidModel:
        return
    assert 0 < mesh.vertex_count <= MAX_VERTICES
    assert np.all(np.isfinite(mesh.vertices)) and mesh.vertices.shape[1] == 3
    assert mesh.faces.shape[1] == 3 and (mesh.faces.size == 0 or 0 <= mesh.faces.min() <= mesh.faces.max() < mesh.vertex_count)
    normalised = normalise(mesh)
    extent = float((normalised.vertices.max(axis=0) - normalised.vertices.min(axis=0)).max())
    assert math.isfinite(extent) and (extent == 0 or math.isclose(extent, 10.0, rel_tol=1e-6))
