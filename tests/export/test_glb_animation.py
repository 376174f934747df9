import json

import numpy as np
import pytest

from shapebreeder.bake import bake
from shapebreeder.export import InvalidExport, glb_animation
from shapebreeder.export.glb_animation import compact_basis
from shapebreeder.expr import validate_genome
from shapebreeder.meshes import parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

from consumers import accessor, glb_animation_positions, read_glb

WAVE = validate_genome({"mode": "axes", "trees": [["sin", ["mul", "y", "t"]], ["mul", 0.3, ["cos", "t"]],
                                                  ["mul", "x", ["sin", ["mul", 0.5, "t"]]]]})


@pytest.fixture(scope="module")
def bunny():
    return parse_model(json.loads((SAMPLES_DIR / "bunny.json").read_text()))


def test_basis_reconstructs_every_frame_with_weights_in_unit_range():
    rng = np.random.default_rng(3)
    # A rank-5 motion plus an offset: five components suffice, and the offset goes in the base.
    deltas = (rng.normal(size=(40, 5)) @ rng.normal(size=(5, 300))).reshape(40, 100, 3) + 2.0
    offset, targets, weights, error = compact_basis(deltas)
    assert targets.shape == (5, 100, 3) and weights.shape == (40, 5)
    assert weights.min() == 0.0 and weights.max() == 1.0
    rebuilt = offset + np.tensordot(weights, targets, axes=1)
    np.testing.assert_allclose(rebuilt, deltas, atol=1e-9)
    assert error < 1e-9


def test_basis_stops_at_the_target_limit():
    deltas = np.random.default_rng(4).normal(size=(80, 50, 3))
    _, targets, weights, error = compact_basis(deltas, max_targets=64)
    assert targets.shape[0] == 64 and error > 0 and 0 <= weights.min() and weights.max() <= 1


def test_still_genome_has_one_still_target(bunny):
    animation = glb_animation.animate(validate_genome({"mode": "uniform", "trees": [["sin", "x"]]}), bunny, frames=5)
    assert animation.targets.shape[0] == 1 and not animation.targets.any()
    np.testing.assert_allclose(animation.positions(3), bake(validate_genome({"mode": "uniform", "trees": [["sin", "x"]]}),
                                                             bunny, t=0.0).vertices, atol=1e-9)


def test_frames_default_by_model_size_and_are_bounded(bunny):
    assert glb_animation.default_frames(1_839) == 61
    assert glb_animation.default_frames(500_000) == 9
    assert glb_animation.max_frames(1_839) == 241 and glb_animation.max_frames(500_000) == 10
    with pytest.raises(InvalidExport, match="between 2 and 241"):
        glb_animation.animate(WAVE, bunny, frames=242)


def test_the_file_plays_the_bake_at_every_frame_and_between(bunny):
    animation = glb_animation.animate(WAVE, bunny, frames=41)
    data = glb_animation.to_glb(animation)
    document, binary = read_glb(data)
    mesh = document["meshes"][0]
    sampler = document["animations"][0]["samplers"][0]
    assert sampler["interpolation"] == "LINEAR"
    times = accessor(document, binary, sampler["input"])
    # One loop of the front end's clock at speed 1x: t = -10..10 is 0..20 s.
    assert times[0] == 0.0 and times[-1] == pytest.approx(20.0) and times.size == 41
    count = len(mesh["primitives"][0]["targets"])
    assert 1 <= count <= 64 and len(mesh["weights"]) == count and len(mesh["extras"]["targetNames"]) == count
    weights = accessor(document, binary, sampler["output"])
    assert weights.size == 41 * count and weights.min() >= 0 and weights.max() <= 1
    for k in (0, 7, 20, 40):
        t = -10 + 20 * k / 40
        np.testing.assert_allclose(glb_animation_positions(data, t + 10), bake(WAVE, bunny, t=t).vertices, atol=2e-3)
    # mesh.weights is the shape at t = 0, which three.js and Blender show before playing.
    document_weights = np.array(mesh["weights"])
    targets = np.stack([accessor(document, binary, t["POSITION"]) for t in mesh["primitives"][0]["targets"]])
    still = accessor(document, binary, mesh["primitives"][0]["attributes"]["POSITION"]) + np.tensordot(
        document_weights, targets, axes=1)
    np.testing.assert_allclose(still, bake(WAVE, bunny, t=0.0).vertices, atol=2e-3)


def test_a_loop_that_jumps_in_time_keeps_every_frame_at_the_most_frames(bunny):
    # Found from outside: at 241 frames, 64 targets left a frame of floor(t t x y)
    # 1.3 units from the bake, under a 200 and a Max-Error header nobody reads.
    jumps = validate_genome({"mode": "uniform", "trees": [["floor", ["mul", ["mul", "t", "t"], ["mul", "x", "y"]]]]})
    animation = glb_animation.animate(jumps, bunny, frames=241)
    assert animation.max_error <= glb_animation.TOLERANCE and animation.targets.shape[0] > 64
    for k in (3, 120, 239):
        np.testing.assert_allclose(animation.positions(k), bake(jumps, bunny, t=float(animation.times[k])).vertices,
                                   atol=glb_animation.TOLERANCE)
