"""Real programs that read our files (glTF-Validator under node, admesh, ffprobe, Blender),
and a small GLB reader for the tests' own arithmetic.  A missing program fails in CI
and skips elsewhere (.ci/run installs them)."""

from __future__ import annotations

import json
import os
import shutil
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
WEB = ROOT / "web"
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def need(program: str) -> str:
    path = shutil.which(program)
    if path is None:
        message = f"{program} is missing (.ci/run installs it)"
        if IN_CI:
            pytest.fail(message)
        pytest.skip(message)
    return path


def validate_gltf(*files: Path) -> list[dict]:
    """Khronos glTF-Validator's report on each file (web/scripts/validate-gltf.mjs)."""
    node = need("node")
    if not (WEB / "node_modules" / "gltf-validator").is_dir():
        pytest.fail("web/node_modules/gltf-validator is missing: run `make install`")
    done = subprocess.run([node, "scripts/validate-gltf.mjs", *map(str, files)], cwd=WEB, capture_output=True,
                          text=True, timeout=300, check=True)
    return [json.loads(line) for line in done.stdout.splitlines()]


def read_glb(data: bytes) -> tuple[dict, bytes]:
    magic, version, length = struct.unpack_from("<III", data)
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    json_length, _ = struct.unpack_from("<II", data, 12)
    document = json.loads(data[20:20 + json_length])
    bin_length, _ = struct.unpack_from("<II", data, 20 + json_length)
    start = 28 + json_length
    return document, data[start:start + bin_length]


def accessor(document: dict, binary: bytes, index: int) -> np.ndarray:
    spec = document["accessors"][index]
    view = document["bufferViews"][spec["bufferView"]]
    dtype = {5126: "<f4", 5123: "<u2", 5125: "<u4"}[spec["componentType"]]
    width = {"SCALAR": 1, "VEC3": 3}[spec["type"]]
    values = np.frombuffer(binary, dtype=dtype, count=spec["count"] * width,
                           offset=view["byteOffset"] + spec.get("byteOffset", 0))
    return values.reshape(spec["count"], width) if width > 1 else values


def glb_animation_positions(data: bytes, seconds: float) -> np.ndarray:
    """Vertices of an animated GLB at file time ``seconds``, by the glTF spec's LINEAR rule."""
    document, binary = read_glb(data)
    primitive = document["meshes"][0]["primitives"][0]
    base = accessor(document, binary, primitive["attributes"]["POSITION"]).astype(np.float64)
    targets = np.stack([accessor(document, binary, t["POSITION"]) for t in primitive["targets"]]).astype(np.float64)
    sampler = document["animations"][0]["samplers"][0]
    times = accessor(document, binary, sampler["input"]).astype(np.float64)
    weights = accessor(document, binary, sampler["output"]).astype(np.float64).reshape(times.size, -1)
    now = np.array([np.interp(seconds, times, column) for column in weights.T])
    return base + np.tensordot(now, targets, axes=1)
