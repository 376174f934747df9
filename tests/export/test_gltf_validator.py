"""Every GLB we write, static or animated, passes Khronos' glTF-Validator with 0 errors."""

import json

import numpy as np

from shapebreeder.export.glb import GlbBuilder

from shapebreeder.export.files import export_file
from shapebreeder.expr import validate_genome
from shapebreeder.meshes import parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

from consumers import validate_gltf

GENOMES = {
    "uniform": {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]},
    "axes": {"mode": "axes", "trees": [["sin", "x"], ["mul", "y", ["cos", "t"]], 0.5]},
    "normal": {"mode": "normal", "trees": [["mul", 0.4, ["sin", ["add", ["mul", 2.0, "y"], "t"]]]]},
    "still": {"mode": "uniform", "trees": [0.25]},
}


def test_every_glb_passes_the_khronos_validator(tmp_path):
    files = []
    for model in ("bunny", "suzanne"):
        mesh = parse_model(json.loads((SAMPLES_DIR / f"{model}.json").read_text()))
        for name, genome in GENOMES.items():
            for fmt, settings in (("glb", {"t": 1.5}), ("glb-animation", {"frames": 21})):
                path = tmp_path / f"{model}-{name}-{fmt}.glb"
                path.write_bytes(export_file(validate_genome(genome), mesh, fmt, **settings).data)
                files.append(path)
    reports = validate_gltf(*files)
    assert len(reports) == len(files)
    for report in reports:
        assert report["errors"] == 0, report
    assert all(report["warnings"] == 0 for report in reports), [r for r in reports if r["warnings"]]


def test_the_validator_finds_errors(tmp_path):
    # The check can fail: a GLB whose POSITION bounds lie is an error.
    builder = GlbBuilder()
    position = builder.floats(np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]))
    builder.accessors[position]["max"] = [0.5, 0.5, 0.0]
    path = tmp_path / "lie.glb"
    path.write_bytes(builder.pack({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
                                   "nodes": [{"mesh": 0}],
                                   "meshes": [{"primitives": [{"attributes": {"POSITION": position}}]}]}))
    [report] = validate_gltf(path)
    assert report["errors"] >= 1 and any("ACCESSOR_MAX_MISMATCH" in m for m in report["messages"]), report
