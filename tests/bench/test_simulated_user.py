"""The simulated person of bench/simulated_user.py: its rules and one short run."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from shapebreeder.expr.parse import parse
from shapebreeder.expr.tree import validate_genome

PATH = Path(__file__).resolve().parents[2] / "bench" / "simulated_user.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("simulated_user", PATH)
    module = importlib.util.module_from_spec(spec)
    sys.modules["simulated_user"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    del sys.modules["simulated_user"]


@pytest.fixture(scope="module")
def viewer(bench):
    return bench.Viewer(bench.human(), 5.0)


def field(viewer, text, mode="uniform"):
    trees = [parse(t) for t in text.split(";")]
    return viewer.field(validate_genome({"mode": mode, "trees": trees}))


def test_dead_means_invisible_or_a_static_rigid_shift(bench, viewer):
    assert bench.dead(*field(viewer, "0.01 * x"))
    assert bench.dead(*field(viewer, "0.8"))  # the whole model moves, its shape does not
    assert bench.dead(*field(viewer, "0.5; -1; 2", "axes"))
    assert not bench.dead(*field(viewer, "sin(t)"))  # moves over time
    assert not bench.dead(*field(viewer, "0.8", "normal"))  # inflates
    assert not bench.dead(*field(viewer, "0.3 * sin(x)"))


def test_look_alikes_and_distance(bench, viewer):
    a, _ = field(viewer, "0.3 * sin(x)")
    b, _ = field(viewer, "0.3 * sin(x) + 0.01")
    c, _ = field(viewer, "0.3 * cos(x)")
    assert bench.looks_alike(a, b) and not bench.looks_alike(a, c)
    assert bench.rms(a - a) == 0.0 and bench.rms(a) > 0.0


def test_targets_are_live_and_the_same_every_time(bench, viewer):
    chosen = bench.targets(viewer, 2, 3)
    assert [t["name"] for t in chosen][-3:] == ["fig7 sin(x)", "fig7 sin(x) * sin(y)", "fig7 ceil(y)"]
    assert len(chosen) == 9 and chosen == bench.targets(viewer, 2, 3)
    for target in chosen[:6]:
        assert not bench.dead(*viewer.field(validate_genome(target["genome"])))
    assert [bench.kind(t["name"], t["genome"]["mode"]) for t in chosen] == ["uniform"] * 2 + ["axes"] * 2 + ["normal"] * 2 + ["fig7"] * 3


@pytest.mark.parametrize("config", ["paper", "guided"])
def test_a_short_run_reports_what_the_table_needs(bench, viewer, config):
    target = {"name": "fig7 sin(x)", "genome": {"mode": "uniform", "trees": [parse("sin(x)")]}}
    result = bench.run(bench.Job(config, target, 1001, 3))
    assert len(result["closest"]) == 4 and result["cells"] == 36
    assert all(0.0 <= d < 10.0 for d in result["closest"])
    assert 0 <= result["dead"] + result["duplicates"] <= result["cells"]
    assert len(result["offenders"]) == result["dead"] + result["duplicates"]
    table = bench.summarise([result], [config], 3)
    assert config in table and "<0.3" in table
    assert np.isfinite(result["seconds"]) and result["best"]
