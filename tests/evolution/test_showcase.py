import numpy as np

from shapebreeder.expr.parse import parse
from shapebreeder.evolution.behaviour import Behaviours
from shapebreeder.evolution.forest import Forest
from shapebreeder.evolution.samples import paper_grid
from shapebreeder.evolution.showcase import _share_of_vertices, choose_nine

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


def model_setup(texts, mode="uniform"):
    from shapebreeder.evolution.samples import LOOP_TIMES, model_samples

    from .conftest import sphere_model

    forest = Forest()
    members = [tuple(forest.add(parse(t)) for t in text.split(";")) for text in texts]
    return Behaviours(forest, model_samples(sphere_model(500), LOOP_TIMES, 2000), mode, 5.0), members


def test_a_rigid_translation_moving_with_time_is_dead():
    texts = ["sin(floor(sin(t)))", "2 * sin(t)", "0.3 * sin(x)", "0.8", "sin(t) * x"]
    behaviours, members = model_setup(texts)
    assert choose_nine(behaviours, members, [], range(len(members)), None).chosen == [2, 4]
    behaviours, members = model_setup(["sin(t); 0; cos(t)", "sin(t); x; 0"], "axes")
    assert choose_nine(behaviours, members, [], range(2), None).chosen == [1]


def test_cells_apart_on_a_few_vertices_only_are_look_alikes():
    # On the sphere of radius 5, |z| > 4.95 is 1 % of the surface: the second differs
    # from the first there only (floor(z * z / 24.5) is 1 there, 0 elsewhere); the
    # third where |z| > 4, a fifth of it.
    texts = ["0.3 * sin(x)", "0.3 * sin(x) + floor(z * z / 24.5)", "0.3 * sin(x) + 0.5 * floor(z * z / 16)"]
    behaviours, members = model_setup(texts)
    assert choose_nine(behaviours, members, [], range(3), None).chosen == [0, 2]


def test_share_of_vertices_is_the_boolean_mean_bit_for_bit():
    # The showcase counts by a float32 product with ones (issue 12: the boolean
    # mean along a strided axis was a tenth of a step); the shares it compares
    # with SHARE_MARGIN must be exactly numpy's mean.
    rng = np.random.default_rng(3)
    for shape, density in (((27, 1000, 4), 0.02), ((1, 1000, 16), 0.5), ((3, 7, 2), 0.3), ((2, 16000, 1), 0.02)):
        flags = rng.random(shape) < density
        assert np.array_equal(_share_of_vertices(flags), flags.mean(axis=1))
        assert _share_of_vertices(flags).dtype == np.float64
