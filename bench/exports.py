"""Benchmark: the exports' file sizes and times, and the animated GLB's compact basis
against one morph target per frame.

Run alone: ``.venv/bin/python bench/exports.py`` (``--quick``: the bunny only).

For each sample model and a moving genome, every file format is written (best of three
runs: the machine is shared); the animated GLB is also written with one target per
frame (one-hot weights, the other layout glTF allows) to show what the SVD basis saves.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from shapebreeder.export import glb_animation
from shapebreeder.export.files import export_file
from shapebreeder.expr import validate_genome
from shapebreeder.meshes import parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

GENOME = validate_genome({"mode": "axes", "trees": [["sin", ["mul", "y", "t"]], ["mul", 0.3, ["cos", "t"]],
                                                    ["mul", "x", ["sin", ["mul", 0.5, "t"]]]]})
FORMATS = ("glb", "obj", "stl", "3mf", "glb-animation")


def best_of(repeats, run):
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        best = min(best, time.perf_counter() - start)
    return best, result


def one_target_per_frame(animation: glb_animation.Animation) -> bytes:
    frames = np.stack([animation.positions(k) for k in range(animation.times.size)])
    one_hot = glb_animation.Animation(frames[0], animation.normals, animation.faces, frames[:, :, :] - frames[0],
                                      np.eye(frames.shape[0]), animation.times, animation.max_error)
    return glb_animation.to_glb(one_hot)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    models = ["bunny"] if args.quick else ["bunny", "suzanne", "human"]
    repeats = 1 if args.quick else 3
    print("| model | vertices | format | bytes | ms | what the server says |")
    print("|---|---|---|---|---|---|")
    for name in models:
        mesh = parse_model(json.loads((SAMPLES_DIR / f"{name}.json").read_text()))
        for fmt in FORMATS:
            seconds, exported = best_of(repeats, lambda: export_file(GENOME, mesh, fmt, t=1.5))
            facts = ", ".join(f"{k.lower()} {v}" for k, v in exported.facts.items())
            print(f"| {name} | {mesh.vertex_count:,} | {fmt} | {len(exported.data):,} | {seconds * 1000:.0f} | {facts} |")
        animation = glb_animation.animate(GENOME, mesh)
        basis, per_frame = len(glb_animation.to_glb(animation)), len(one_target_per_frame(animation))
        print(f"| {name} | | glb-animation, one target per frame ({animation.times.size}) | {per_frame:,} | | "
              f"the basis ({animation.targets.shape[0]} targets) is {per_frame / basis:.1f}x smaller |")


if __name__ == "__main__":
    main()
