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


def test_the_showcase_counts_the_surface_by_area_not_vertices():
    # A strip whose first 20 columns of vertices (40 of 200) are packed into its
    # first half percent: cells differing only there differ on a fifth of the
    # vertices but on 0.5 % of the surface, which a person does not see (the
    # rigged model's two look-alikes on the held-out split, issue 11).
    import pytest

    from shapebreeder import meshes
    from shapebreeder.evolution.behaviour import Behaviours
    from shapebreeder.evolution.forest import Forest
    from shapebreeder.evolution.samples import LOOP_SAMPLES, LOOP_TIMES, area_weights, model_samples
    from shapebreeder.evolution.showcase import _alike_any, live

    xs = np.concatenate([np.linspace(-5, -4.95, 20), np.linspace(-4.9, 5, 80)])
    vertices = np.array([(x, y, 0.0) for x in xs for y in (0.0, 1.0)])
    faces = [(2 * k, 2 * k + 2, 2 * k + 1) for k in range(len(xs) - 1)]
    faces += [(2 * k + 1, 2 * k + 2, 2 * k + 3) for k in range(len(xs) - 1)]
    mesh = meshes.normalise(meshes.Mesh(vertices, None, np.array(faces)))
    band = mesh.vertices[:, 0] < mesh.vertices[:, 0].min() + 0.06
    assert band.sum() == 40 and mesh.areas[band].sum() / mesh.areas.sum() < 0.01
    by_area = Behaviours(Forest(), model_samples(mesh, LOOP_TIMES, LOOP_SAMPLES), "uniform", 5.0)
    by_index = Behaviours(Forest(), model_samples(meshes.Mesh(mesh.vertices, mesh.normals, mesh.faces),
                                                  LOOP_TIMES, LOOP_SAMPLES), "uniform", 5.0)  # fmt: skip
    assert by_index.samples.weights is None
    weights = by_area.samples.weights
    assert weights.sum() == pytest.approx(1.0) and np.allclose(weights, mesh.areas / mesh.areas.sum())
    times = len(LOOP_TIMES)
    base = np.repeat(np.linspace(-1.0, 1.0, len(xs) * 2), times).astype(np.float32)[None, :]
    other = base.copy()
    other[0, np.repeat(band, times)] += 0.5
    assert _alike_any(base, other[0], by_area)  # 0.5 % of the surface apart
    assert not _alike_any(base, other[0], by_index)  # a fifth of the vertices apart
    only_band = np.zeros_like(base)
    only_band[0, np.repeat(band, times)] = 0.5
    assert not live(by_area, only_band)[0] and live(by_index, only_band)[0]
    # Systematic draws on a model of more vertices than samples: each drawn vertex
    # stands for as many draws as fell on it.
    from shapebreeder.evolution.samples import by_area as draw

    areas = np.array([8.0, 1.0, 1.0, 0.5, 0.5, 1.0])  # four draws, 3 units apart: three land on the first
    index = draw(areas, 6, 4)
    assert index.tolist() == [0, 3] and np.allclose(area_weights(areas, 6, index, 4), [0.75, 0.25])
