"""An Object-format scene becomes on the server the shape three.js makes of it.

Found from outside: the server merged a scene's geometries as listed, ignoring the
meshes' transforms, so it bred and baked another shape than the page showed. The
expected positions come from three.js itself (web/scripts/scene_positions.mjs, node).
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from shapebreeder.meshes import InvalidModel, parse_model

ROOT = Path(__file__).resolve().parents[1]


def _geometry(uuid: str, positions: list[float], index: list[int]) -> dict:
    return {"uuid": uuid, "type": "BufferGeometry", "data": {
        "attributes": {"position": {"itemSize": 3, "type": "Float32Array", "array": positions, "normalized": False}},
        "index": {"type": "Uint16Array", "array": index}}}


TETRA = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
FACES = [0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3]
SCENE = {
    "metadata": {"version": 4.6, "type": "Object"},
    "geometries": [_geometry("a", TETRA, FACES), _geometry("b", [2 * v for v in TETRA], FACES),
                   _geometry("unused", [5, 5, 5, 6, 5, 5, 5, 6, 5], [0, 1, 2])],
    "materials": [],
    "object": {"uuid": "root", "type": "Scene", "layers": 1, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
               "children": [
                   {"uuid": "m1", "type": "Mesh", "layers": 1, "geometry": "a",
                    "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 10, 0, 0, 1]},
                   {"uuid": "g", "type": "Group", "layers": 1,
                    # a 90 degree turn about z, a non-uniform negative scale, moved
                    "matrix": [0, 2, 0, 0, -1, 0, 0, 0, 0, 0, -3, 0, 1, 2, 3, 1],
                    "children": [
                        {"uuid": "m2", "type": "Mesh", "layers": 1, "geometry": "b",
                         "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1]},
                        {"uuid": "m3", "type": "Mesh", "layers": 1, "geometry": "a",  # the same geometry again
                         "matrix": [0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, -4, 0, 0, 1]},
                    ]},
               ]},
}


def three_positions(scene: dict) -> np.ndarray:
    node = shutil.which("node")
    assert node is not None, "node is needed (it builds the front end)"
    done = subprocess.run([node, str(ROOT / "web" / "scripts" / "scene_positions.mjs")], input=json.dumps(scene), text=True,
                          capture_output=True, cwd=ROOT / "web", timeout=60, check=True)
    return np.array(json.loads(done.stdout), dtype=np.float64).reshape(-1, 3)


def test_a_scene_is_the_shape_three_js_makes_of_it():
    mesh = parse_model(SCENE)
    expected = three_positions(SCENE)
    assert mesh.vertex_count == 12, "three meshes of four vertices; the unused geometry left out"
    # three.js works in float32 (its position arrays)
    assert np.allclose(mesh.vertices, expected, atol=1e-5), np.c_[mesh.vertices, expected]


def test_one_written_by_position_quaternion_and_scale_too():
    scene = json.loads(json.dumps(SCENE))
    del scene["object"]["children"][0]["matrix"]
    scene["object"]["children"][0].update(position=[1, 2, 3], quaternion=[0.2, 0.3, 0.1, 0.927], scale=[1, 2, 0.5])
    del scene["object"]["children"][1]["matrix"]
    scene["object"]["children"][1].update(rotation=[0.3, -0.7, 1.1, "ZXY"], scale=[-1, 1, 1])
    assert np.allclose(parse_model(scene).vertices, three_positions(scene), atol=1e-5)


@pytest.mark.parametrize("change, says", [
    (lambda s: s["object"]["children"][0].update(geometry="nope"), "not in 'geometries'"),
    (lambda s: s["object"]["children"][0].update(matrix=[1] * 15), "16 finite numbers"),
    (lambda s: s["object"].update(children=[{"uuid": "x", "type": "Group"}]), "no mesh"),
    (lambda s: s["object"]["children"][0].update(matrix=[0] * 16), "affine"),
])
def test_a_scene_that_cannot_be_read_is_refused(change, says):
    scene = json.loads(json.dumps(SCENE))
    change(scene)
    with pytest.raises(InvalidModel, match=says):
        parse_model(scene)
