"""The simulated people of bench/simulated_user.py: models, people, targets, one short run."""

import importlib.util
import json
import random
import sys
from pathlib import Path

import numpy as np
import pytest

from shapebreeder import meshes
from shapebreeder.expr.parse import parse
from shapebreeder.expr.tree import validate_genome

BENCH = Path(__file__).resolve().parents[2] / "bench"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("simulated_user", BENCH / "simulated_user.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["simulated_user"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)  # puts bench/ on sys.path for its own modules
    yield module
    del sys.modules["simulated_user"]


@pytest.fixture(scope="module")
def viewer(bench):
    return bench.model("human")[1]


def seen(viewer, text, mode="uniform"):
    return viewer.see(validate_genome({"mode": mode, "trees": [parse(t) for t in text.split(";")]}))


def test_every_model_loads_and_the_held_out_ones_are_new(bench):
    surfaces = sys.modules["surfaces"]
    assert set(surfaces.HELD_OUT_MODELS) >= {"teapot", "torus-knot", "sphere", "lowpoly", "rigged"}
    assert not set(surfaces.HELD_OUT_MODELS) & set(surfaces.TUNING_MODELS)
    for name in surfaces.MODELS:
        mesh = surfaces.engine_mesh(name)  # as the API reads an upload
        assert mesh.vertex_count > 0 and np.isfinite(mesh.vertices).all()
        surface = surfaces.surface(name)
        assert abs(surface.weights.sum() - 1) < 1e-9 and (surface.weights > 0).all()
    raw = json.loads(surfaces.MODELS["lowpoly"].read_text())
    assert meshes.parse_model(raw).vertex_count < 1000
    rigged = json.loads(surfaces.MODELS["rigged"].read_text())
    weights = np.array(rigged["data"]["attributes"]["skinWeight"]["array"]).reshape(-1, 4)
    assert np.allclose(weights.sum(axis=1), 1, atol=1e-3) and len(rigged["userData"]["bones"]) > 4


def test_points_are_spread_by_area_not_by_index(bench):
    surfaces = sys.modules["surfaces"]
    # Two squares of equal area, one split into far more triangles: each holds half the weight.
    fine = [(x / 10, y / 10, 0.0) for x in range(11) for y in range(11)]
    faces = [(a + 11 * b, a + 1 + 11 * b, a + 11 * (b + 1)) for a in range(10) for b in range(10)]
    faces += [(a + 1 + 11 * b, a + 1 + 11 * (b + 1), a + 11 * (b + 1)) for a in range(10) for b in range(10)]
    coarse = [(2.0, 0.0, 0.0), (3.0, 0.0, 0.0), (2.0, 1.0, 0.0), (3.0, 1.0, 0.0)]
    n = len(fine)
    faces += [(n, n + 1, n + 2), (n + 1, n + 3, n + 2)]
    areas = surfaces.vertex_areas(np.array(fine + coarse), np.array(faces))
    assert areas[:n].sum() == pytest.approx(1.0) and areas[n:].sum() == pytest.approx(1.0)


def test_dead_means_invisible_or_a_rigid_translation(viewer):
    assert viewer.dead(seen(viewer, "0.01 * x"))
    assert viewer.dead(seen(viewer, "0.8"))  # the whole model moves, its shape does not
    assert viewer.dead(seen(viewer, "sin(floor(sin(t)))"))  # ... moving with time
    assert viewer.dead(seen(viewer, "sin(t); 0.5; cos(t)", "axes"))
    assert not viewer.dead(seen(viewer, "0.8", "normal"))  # inflates
    assert not viewer.dead(seen(viewer, "0.3 * sin(x)"))
    assert not viewer.dead(seen(viewer, "sin(t) * x"))


def test_duplicates_differ_on_under_one_percent_of_the_surface(viewer):
    a = seen(viewer, "0.3 * sin(x)")
    assert viewer.duplicate(a, seen(viewer, "0.3 * sin(x) + 0.01 * y"))
    assert not viewer.duplicate(a, seen(viewer, "0.3 * cos(x)"))
    # The human's top: y > 4.97 is a sliver of the surface (the crown of the head).
    top = seen(viewer, "0.3 * sin(x) + floor(y / 4.97)")
    share = viewer.share_apart(a.clamped, top.clamped, 0.05).max()
    assert (share < 0.01) == viewer.duplicate(a, top) and 0 < share


def test_people_differ_and_pick_as_described():
    people = sys.modules["people"]
    persons = people.PEOPLE.values()
    assert len(people.PEOPLE) >= 4
    assert {len(p.times) for p in persons} >= {1, len(people.TIMES)}  # a frozen instant, the whole loop
    assert {p.distance for p in persons} == {"clamped", "unclamped", "share"}
    assert {p.slip for p in persons} == {0.1, 0.25} and any(p.pair > 0 for p in persons)
    rng = random.Random(3)
    picks = [people.PEOPLE["hasty"].choose([0.5, 0.1, 0.9, 0.2], rng) for _ in range(2000)]
    assert np.mean([len(p) == 2 for p in picks]) == pytest.approx(0.75 * 0.25, abs=0.03)  # two cells: 1 in 4 of the non-slips
    assert np.mean([p[0] != 1 for p in picks]) == pytest.approx(0.25 * 0.75, abs=0.04)  # slips land anywhere
    assert all(p == [1, 3] for p in picks if len(p) == 2)


def test_distances(viewer):
    people = sys.modules["people"]
    goal = seen(viewer, "0.5 * sin(y)")
    rest = seen(viewer, "0")
    for person in people.PEOPLE.values():
        assert viewer.perceived(person, goal, goal) < 0.01
        assert viewer.perceived(person, rest, goal) == pytest.approx(1.0, abs=0.01)
    assert viewer.yardstick(goal, goal) == 0.0 and viewer.yardstick(rest, goal) == pytest.approx(1.0)


def test_splits_share_no_target_and_repeat(bench, viewer):
    targets = sys.modules["targets"]
    tuning = targets.targets(viewer, 2, 8, "tuning")
    held = targets.targets(viewer, 2, 8, "held-out")
    assert tuning == targets.targets(viewer, 2, 8, "tuning")
    assert [t["name"] for t in tuning][-8:] == [f"fig7 {text}" for text in targets.FIGURE_7]
    assert not {json.dumps(t["genome"]) for t in tuning} & {json.dumps(t["genome"]) for t in held}
    assert [t["kind"] for t in held] == ["uniform"] * 2 + ["axes"] * 2 + ["normal"] * 2 + ["fig7"] * 8
    for target in held[:6]:
        assert not viewer.dead(viewer.see(validate_genome(target["genome"])))
    assert targets.run_seed("tuning", 40, 3) < targets.run_seed("held-out", 0, 0)


@pytest.mark.parametrize("config", ["paper", "guided"])
def test_a_short_run_reports_what_the_tables_need(bench, config):
    target = {"name": "fig7 sin(x)", "kind": "fig7", "genome": {"mode": "uniform", "trees": [parse("sin(x)")]}}
    result = bench.run(bench.Job(config, "lowpoly", "hasty", "tuning", target, 1001, 3))
    assert len(result["closest"]) == 4 and result["cells"] == 36
    assert all(0.0 <= d < 10.0 for d in result["closest"])
    assert len(result["offenders"]) == result["dead"] + result["duplicates"]
    orders = {"config": [config, "paper"], "model": ["lowpoly"], "person": ["hasty"]}
    table = bench.table([result], ("model", "config"), orders, 3)
    assert f"| lowpoly | {config} | 1 |" in table
    assert "| lowpoly | hasty | 1 |" in bench.goals([result], orders, 3, config) or config == "paper"


def test_perception_along_the_way_to_a_target(bench, viewer):
    # bench/perception.py: on the straight way to the target the RMS people see
    # the yardstick itself; the share people see the whole way at its end only.
    spec = importlib.util.spec_from_file_location("perception", BENCH / "perception.py")
    perception = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(perception)
    genome = validate_genome({"mode": "uniform", "trees": [parse("0.8 * sin(x) + 0.5 * y")]})
    along = perception.perceived_along(viewer, genome)
    assert set(along) == {"loop", "glance", "still", "hasty"}
    yardsticks = [1 - lam for lam in perception.LAMBDAS]
    np.testing.assert_allclose(along["loop"], yardsticks, rtol=1e-4)
    for person in ("still", "hasty"):
        row = along[person]
        assert row[0] == pytest.approx(1.0, abs=1e-2) and row[-1] < 0.5
        assert all(a >= b - 1e-9 for a, b in zip(row, row[1:]))  # never further on the way
