"""POST /shaders and /bakes for a genome that is not saved; GET .../animation; stl and 3mf."""

import io
import json

import numpy as np
import pytest

from shapebreeder.bake import bake
from shapebreeder.expr import validate_genome
from shapebreeder.meshes import parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

from consumers import glb_animation_positions, read_glb
from .test_perturbations import save

GENOME = {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]}


def _bunny():
    return parse_model(json.loads((SAMPLES_DIR / "bunny.json").read_text()))


def test_shader_for_an_unsaved_genome_is_the_saved_ones(client):
    created = save(client)
    for target in ("three", "glsl", "godot"):
        posted = client.post("/api/shaders", json={"genome": GENOME, "target": target})
        assert posted.status_code == 200, posted.get_json()
        assert posted.get_json() == client.get(f"/api/perturbations/{created['id']}/shader?target={target}").get_json()


def test_bake_an_unsaved_genome_as_each_frame_format(client):
    expected = bake(validate_genome(GENOME), _bunny(), t=1.5).vertices
    response = client.post("/api/bakes", json={"genome": GENOME, "model": "bunny", "format": "json", "t": 1.5})
    assert response.status_code == 200
    positions = np.array(response.get_json()["data"]["attributes"]["position"]["array"]).reshape(-1, 3)
    np.testing.assert_allclose(positions, expected, atol=1e-5)
    for fmt, media_type in (("glb", "model/gltf-binary"), ("obj", "text/plain"), ("stl", "model/stl"),
                            ("3mf", "model/3mf")):
        response = client.post("/api/bakes", json={"genome": GENOME, "model": "bunny", "format": fmt})
        assert response.status_code == 200 and response.mimetype == media_type
        assert response.headers["Content-Length"] == str(len(response.data))
        assert f'filename="perturbation.{fmt}"' in response.headers["Content-Disposition"]
    stl = client.post("/api/bakes", json={"genome": GENOME, "model": "bunny", "format": "stl"})
    assert stl.headers["X-Shapebreeder-Folded-Faces"].isdigit() and stl.headers["X-Shapebreeder-Watertight"] == "true"


def test_animation_of_a_saved_and_of_an_unsaved_genome_are_the_same_loop(client):
    created = save(client, model_id="bunny")
    got = client.get(f"/api/perturbations/{created['id']}/animation?frames=21&amplitude=0.5")
    assert got.status_code == 200 and got.mimetype == "model/gltf-binary"
    assert 'filename="perturbation-%d-loop.glb"' % created["id"] in got.headers["Content-Disposition"]
    assert got.headers["X-Shapebreeder-Frames"] == "21" and 1 <= int(got.headers["X-Shapebreeder-Targets"]) <= 64
    posted = client.post("/api/bakes", json={"genome": GENOME, "model": "bunny", "format": "glb-animation",
                                             "frames": 21, "amplitude": 0.5})
    assert posted.status_code == 200 and posted.data == got.data
    expected = bake(validate_genome(GENOME), _bunny(), t=3.0, amplitude=0.5).vertices
    np.testing.assert_allclose(glb_animation_positions(got.data, 13.0), expected, atol=2e-3)
    default = client.get(f"/api/perturbations/{created['id']}/animation")
    assert default.headers["X-Shapebreeder-Frames"] == "61"
    document, _ = read_glb(default.data)
    assert document["animations"][0]["samplers"][0]["interpolation"] == "LINEAR"


@pytest.mark.parametrize("body, status, field", [
    ({"genome": {"mode": "uniform", "trees": [["sin"]]}}, 422, "sin"),
    ({"genome": {"mode": "uniform", "trees": [["eval", "x"]]}}, 422, "eval"),
    ({"genome": GENOME, "format": "fbx"}, 422, "format"),
    ({"genome": GENOME, "format": "glb-animation", "frames": 1}, 422, "frames"),
    ({"genome": GENOME, "format": "glb-animation", "frames": 400}, 422, "frames"),
    ({"genome": GENOME, "t": "soon"}, 422, "t"),
    ({"genome": GENOME, "size_mm": 0}, 422, "size_mm"),
    ({"genome": GENOME, "model": "nope"}, 404, "nope"),
    ({"genome": GENOME, "colour": "red"}, 422, "colour"),
    ({"format": "glb"}, 422, "genome"),
])
def test_bad_bakes_are_problems(client, body, status, field):
    response = client.post("/api/bakes", json=body)
    assert response.status_code == status and response.mimetype == "application/problem+json"
    assert field in response.get_json()["detail"]


def test_too_many_frames_for_a_large_model_say_how_many(client):
    # human has 13,524 vertices: at most 5,000,000 / 13,524 = 369 frames, so 241 is allowed;
    # a 30,000-vertex upload allows 166.
    # Points at random, so each triple is a triangle with some area (an upload needs a surface).
    points = np.round(np.random.default_rng(3).uniform(0, 100, (30_000, 3)), 2)
    model = {"data": {"attributes": {"position": {"itemSize": 3, "type": "Float32Array",
                                                  "array": points.ravel().tolist()}}}}
    uploaded = client.post("/api/models", json={"name": "points", "model": model}).get_json()
    response = client.post("/api/bakes", json={"genome": GENOME, "model": uploaded["id"], "format": "glb-animation",
                                               "frames": 200})
    assert response.status_code == 422 and "between 2 and 166" in response.get_json()["detail"]


def test_bad_shader_requests(client):
    assert client.post("/api/shaders", json={"genome": GENOME, "target": "metal"}).status_code == 422
    response = client.post("/api/shaders", json={"genome": {"mode": "axes", "trees": ["x"]}})
    assert response.status_code == 422 and "3 tree" in response.get_json()["detail"]
    assert client.post("/api/shaders", data="x", content_type="text/plain").status_code == 415


def test_animation_bad_query(client):
    created = save(client)
    assert client.get(f"/api/perturbations/{created['id']}/animation?frames=0").status_code == 422
    assert client.get(f"/api/perturbations/{created['id']}/animation?amplitude=nan").status_code == 422
    assert client.get(f"/api/perturbations/{created['id']}/animation?model=nope").status_code == 404
    assert client.get("/api/perturbations/999/animation").status_code == 404


def test_engine_shaders_carry_the_models_normalisation(client):
    from shapebreeder.meshes import normalisation

    created = save(client, model_id="bunny")
    centre, scale = normalisation(_bunny())
    triangle = [100.0, 0.0, 0.0, 140.0, 0.0, 2.0, 100.0, 2.0, 0.0]
    moved = client.post("/api/models", json={"name": "moved", "model": {"data": {"attributes": {"position": {
        "itemSize": 3, "type": "Float32Array", "array": triangle}}}}}).get_json()["id"]
    for target, marker in (("unity", "ShapebreederPerturbation_float"), ("unreal", "TransformLocalVectorToWorld")):
        body = client.get(f"/api/perturbations/{created['id']}/shader?target={target}").get_json()
        assert marker in body["code"] and body["filename"].endswith(".hlsl")
        assert repr(scale)[:10] in body["code"]
        posted = client.post("/api/shaders", json={"genome": GENOME, "target": target, "model": "bunny"}).get_json()
        assert posted == body
        other = client.get(f"/api/perturbations/{created['id']}/shader?target={target}&model={moved}").get_json()
        # (sample models are stored centred at 0 with extent 2; the upload sits at 100..140 on x)
        assert "float3(120.0, 1.0, 1.0)" in other["code"] and "0.25" in other["code"]
    assert client.get(f"/api/perturbations/{created['id']}/shader?target=unity&model=nope").status_code == 404


def test_engine_shaders_of_a_model_shared_from_a_file_are_in_the_files_own_units(client):
    # Found from outside: the page shares a model normalised (centred, 10 across), so
    # Unity's file said centre 0, scale 1 for a model 3 units across at x = 1000. The
    # page records the file's box as userData.source; the engines' constants use it.
    normalised = [-5.0, -5.0, 0.0, 5.0, -5.0, 0.0, -5.0, 5.0, 0.0]
    geometry = {"data": {"attributes": {"position": {"itemSize": 3, "type": "Float32Array", "array": normalised}}}}
    shared = {**geometry, "userData": {"source": {"centre": [1000.0, -500.0, 30.0], "extent": 4.0}}}
    far = client.post("/api/models", json={"name": "far", "model": shared}).get_json()["id"]
    for target in ("unity", "unreal"):
        code = client.post("/api/shaders", json={"genome": GENOME, "target": target, "model": far}).get_json()["code"]
        assert "float3(1000.0, (-500.0), 30.0)" in code and ("SB_SCALE = 2.5;" in code or "return 2.5;" in code)
    # The GLSL ES and Godot shaders take them as uniforms (model_centre new): said in a comment.
    for target, first in (("glsl", "#version 300 es"), ("godot", "shader_type spatial;")):
        code = client.post("/api/shaders", json={"genome": GENOME, "target": target, "model": far}).get_json()["code"]
        assert code.splitlines()[0] == first and "model_centre" in code
        assert code.splitlines()[1] == "// For this model: model_scale = 2.5, model_centre = vec3(1000.0, (-500.0), 30.0)."
    # A record that is not numbers is not trusted: the stored box says what it can.
    for source in ({"centre": [1, 2], "extent": 1}, {"centre": [1, 2, "3"], "extent": 1}, {"centre": [0, 0, 0], "extent": 0},
                   {"centre": [0, 0, 1e300], "extent": 1}, "far"):
        odd = client.post("/api/models", json={"name": "odd", "model": {**geometry, "userData": {"source": source}}})
        code = client.post("/api/shaders", json={"genome": GENOME, "target": "unity", "model": odd.get_json()["id"]}).get_json()["code"]
        assert "SB_CENTRE = float3(0.0, 0.0, 0.0)" in code and "SB_SCALE = 1.0;" in code, source
