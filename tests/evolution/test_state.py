import json

import pytest

from shapebreeder.evolution import InvalidState, State, seed, step
from shapebreeder.expr import validate_genome


def test_json_round_trip_is_exact(state):
    stepped = step(seed(state, validate_genome({"mode": "uniform", "trees": [["cos", "x"]]})), [state.shown_ids[0]])
    stepped = seed(stepped, validate_genome({"mode": "uniform", "trees": [["sin", "z"]]}))
    raw = json.loads(json.dumps(stepped.to_json()))
    again = State.from_json(raw)
    assert again.to_json() == stepped.to_json()
    assert [i.genome for i in again.shown] == [i.genome for i in stepped.shown]
    # ... and goes on exactly as the original would.
    assert step(again, [again.shown_ids[1]]).to_json() == step(stepped, [stepped.shown_ids[1]]).to_json()


def test_the_node_table_shares_subtrees(state):
    after = step(state, [state.shown_ids[0]], generations=3)
    total = sum(after.forest.sizes[r] for member in after.members for r in member)
    assert len(after.forest) < total


def corrupt(raw, path, value):
    target = raw
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return raw


@pytest.mark.parametrize(
    "path, value",
    [
        (("format",), 99),
        (("params", "population"), 3),
        (("nodes",), [["add", 0, 5]]),
        (("nodes",), [["sin", 0]]),
        (("nodes",), [{"x": 1}]),
        (("nodes",), ["w"]),
        (("population", "roots"), [[10**6]]),
        (("population", "ids"), ["a"]),
        (("shown",), ["nobody"]),
        (("random", "internal"), [1, 2, 3]),
        (("generation",), "one"),
        (("history",), 5),
        (("unsimplified_from",), -1),
        (("unsimplified_from",), 10**6),
        (("unsimplified_from",), "0"),
        (("unsimplified_from",), True),
    ],
)
def test_a_corrupt_state_raises_invalid_state(state, path, value):
    raw = corrupt(json.loads(json.dumps(state.to_json())), path, value)
    with pytest.raises(InvalidState):
        State.from_json(raw)


def test_not_a_state():
    with pytest.raises(InvalidState):
        State.from_json([])
