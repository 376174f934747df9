from shapebreeder.evolution.behaviour import Behaviours
from shapebreeder.evolution.forest import Forest
from shapebreeder.evolution.samples import paper_grid
from shapebreeder.evolution.showcase import choose_nine

TREES = [
    "x", ["add", "x", 0.01], 0.01, ["mul", 0.001, "y"], "y", ["sin", "z"], ["neg", "x"], "t",
    ["cos", "t"], ["mul", "x", "y"], ["sin", "x"], ["cos", "z"], ["floor", "y"], ["ceil", "t"],
]  # fmt: skip


def setup():
    forest = Forest()
    members = [(forest.add(tree),) for tree in TREES]
    return Behaviours(forest, paper_grid(), "uniform", 5.0), members


def test_dead_and_look_alikes_are_skipped():
    behaviours, members = setup()
    shown = choose_nine(behaviours, members, [], range(len(members)), None).chosen
    # x+0.01 looks like x; 0.01 and 0.001*y do nothing visible.
    assert shown == [0, 4, 5, 6, 7, 8, 9, 10, 11]


def test_forced_come_first_even_if_dead_or_alike():
    behaviours, members = setup()
    shown = choose_nine(behaviours, members, [2, 1], [0, 3, 4, 5], None).chosen
    assert shown == [2, 1, 4, 5]  # x is too like the forced x+0.01


def test_duplicate_members_are_one():
    behaviours, members = setup()
    doubled = [members[0]] * 3 + [members[4]]
    assert choose_nine(behaviours, doubled, [], range(4), None).chosen == [0, 3]
