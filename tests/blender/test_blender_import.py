"""Debian's Blender (3.4) imports the animated GLB headless: its shape keys give the bake's
vertices at three times of the loop, and the file's LINEAR motion in between."""

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from shapebreeder.bake import bake
from shapebreeder.export import glb_animation
from shapebreeder.expr import validate_genome
from shapebreeder.meshes import parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

from consumers import glb_animation_positions, need

SCRIPT = Path(__file__).with_name("import_glb.py")
WAVE = validate_genome({"mode": "axes", "trees": [["sin", ["mul", "y", "t"]], ["mul", 0.3, ["cos", "t"]],
                                                  ["mul", "x", ["sin", ["mul", 0.5, "t"]]]]})


def test_blender_plays_the_loop(tmp_path):
    blender = need("blender")
    mesh = parse_model(json.loads((SAMPLES_DIR / "bunny.json").read_text()))
    animation = glb_animation.animate(WAVE, mesh, frames=21)
    data = glb_animation.to_glb(animation)
    path = tmp_path / "loop.glb"
    path.write_bytes(data)
    fps = 24  # Blender's default scene rate: file second s is frame s * 24
    seconds = {"start": 0.0, "k=7": 7.0, "end": 20.0, "between": 5.5}
    out = tmp_path / "vertices.json"
    done = subprocess.run([blender, "-b", "--factory-startup", "--python", str(SCRIPT), "--", str(path), str(out),
                           *(str(s * fps) for s in seconds.values())], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and out.is_file(), done.stdout[-3000:] + done.stderr[-3000:]
    result = json.loads(out.read_text())
    assert result["fps"] == fps and result["keys"] == animation.targets.shape[0]
    assert all(r == [0.0, 1.0] for r in result["slider_ranges"])
    for name, second in seconds.items():
        vertices = np.array(result["frames"][str(second * fps)])
        assert vertices.shape == (mesh.vertex_count, 3), name
        np.testing.assert_allclose(vertices, glb_animation_positions(data, second), atol=1e-4, err_msg=name)
        if name != "between":  # at a frame of the bake: the bake itself
            np.testing.assert_allclose(vertices, bake(WAVE, mesh, t=second - 10.0).vertices, atol=2e-3, err_msg=name)
