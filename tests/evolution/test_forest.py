import pytest

from shapebreeder.evolution.forest import Forest

TREE = ["add", ["sin", "x"], ["mul", ["sin", "x"], 0.5]]


def test_shared_subtrees_are_one_node():
    forest = Forest()
    root = forest.add(TREE)
    assert len(forest) == 5  # x, sin x, 0.5, mul, add
    assert forest.tree(root) == TREE
    assert forest.heights[root] == 3 and forest.sizes[root] == 7
    assert forest.add(["sin", "x"]) < root


def test_trees_read_back_as_fresh_lists():
    forest = Forest()
    tree = forest.tree(forest.add(TREE))
    tree[1][0] = "cos"
    assert tree[2][1] == ["sin", "x"]


def test_compact_keeps_what_is_reached():
    forest = Forest()
    keep = forest.add(["cos", "y"])
    forest.add(TREE)
    compact, mapping = forest.compact([keep])
    assert len(compact) == 2 and compact.tree(mapping[keep]) == ["cos", "y"]


def test_compact_lists_what_only_the_later_roots_reach_last():
    forest = Forest()
    later = forest.add(["add", ["sin", "x"], "z"])  # before the first in id
    first = forest.add(TREE)
    compact, mapping = forest.compact([first], [later])
    assert compact.tree(mapping[first]) == TREE and compact.tree(mapping[later]) == ["add", ["sin", "x"], "z"]
    # sin x is shared, so among the first; only z and the sum come after them.
    boundary = len(compact.closure([mapping[first]]))
    assert boundary == 5 and sorted(mapping[n] for n in forest.closure([later]) - forest.closure([first])) == [5, 6]
    assert all(child < ident for ident, key in enumerate(compact.nodes) if len(key) > 1 for child in key[1:]
               if not isinstance(key[1], float))  # fmt: skip


def test_json_round_trip():
    forest = Forest()
    root = forest.add(TREE)
    again = Forest.from_json(forest.to_json())
    assert again.nodes == forest.nodes and again.tree(root) == TREE


@pytest.mark.parametrize(
    "raw", [[["sin", 0]], [["sin"]], ["x", ["sin", 0, 0]], ["q"], [True], [None], ["x", "x"], ["x", ["sin", 0.0]]]
)
def test_bad_json(raw):
    with pytest.raises(ValueError):
        Forest.from_json(raw)


def test_deep_trees_need_no_recursion():
    tree = "x"
    for _ in range(900):  # deeper than any valid tree; == itself recurses past ~1000
        tree = ["neg", tree]
    forest = Forest()
    assert forest.tree(forest.add(tree)) == tree
