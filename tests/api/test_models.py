import json

from shapebreeder.storage.samples import SAMPLES

CUBE = {
    "metadata": {"version": 4.6, "type": "BufferGeometry"},
    "type": "BufferGeometry",
    "data": {
        "attributes": {
            "position": {"itemSize": 3, "type": "Float32Array", "array": [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]}
        },
        "index": {"type": "Uint16Array", "array": [0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3]},
    },
}


def test_samples_present_from_first_start(client):
    body = client.get("/api/models").get_json()
    ids = {item["id"] for item in body["items"]}
    assert set(SAMPLES) <= ids and body["total"] >= len(SAMPLES)


def test_get_model_returns_three_json(client):
    body = client.get("/api/models/human").get_json()
    assert body["vertex_count"] == 13524
    assert body["model"]["metadata"]["type"] == "Object"
    assert len(body["model"]["geometries"][0]["data"]["attributes"]["position"]["array"]) == 3 * 13524


def test_unknown_model_is_404(client):
    assert client.get("/api/models/nope").status_code == 404


def test_upload_then_delete_only_with_token(client):
    response = client.post("/api/models", json={"name": "tetra", "model": CUBE})
    assert response.status_code == 201, response.get_json()
    created = response.get_json()
    assert created["vertex_count"] == 4 and created["owner_token"]
    model_id = created["id"]
    assert client.get(f"/api/models/{model_id}").get_json()["model"] == CUBE
    assert client.delete(f"/api/models/{model_id}").status_code == 403
    assert client.delete(f"/api/models/{model_id}", headers={"Authorization": "Bearer wrong"}).status_code == 403
    assert client.get(f"/api/models/{model_id}").status_code == 200
    ok = client.delete(f"/api/models/{model_id}", headers={"Authorization": f"Bearer {created['owner_token']}"})
    assert ok.status_code == 204
    assert client.get(f"/api/models/{model_id}").status_code == 404


def test_a_model_in_use_is_not_deleted(client):
    # Others' evolutions and saved shapes deform it: a 409 that changes nothing,
    # and an unused model deleted is gone for every request (the mesh cache asks).
    created = client.post("/api/models", json={"name": "tetra", "model": CUBE}).get_json()
    owner = {"Authorization": f"Bearer {created['owner_token']}"}
    evolution = client.post("/api/evolutions", json={"params": {"model_id": created["id"], "population": 30}})
    assert evolution.status_code == 201, evolution.get_json()
    refused = client.delete(f"/api/models/{created['id']}", headers=owner)
    assert refused.status_code == 409 and "in use by 1 evolution" in refused.get_json()["detail"]
    assert client.get(f"/api/models/{created['id']}").status_code == 200
    assert client.get(f"/api/evolutions/{evolution.get_json()['id']}").status_code == 200

    unused = client.post("/api/models", json={"name": "tetra", "model": CUBE}).get_json()
    shader = {"genome": {"mode": "uniform", "trees": [["sin", "x"]]}, "model": unused["id"]}
    assert client.post("/api/shaders", json={**shader, "target": "unity"}).status_code == 200
    gone = client.delete(f"/api/models/{unused['id']}", headers={"Authorization": f"Bearer {unused['owner_token']}"})
    assert gone.status_code == 204
    for target in ("unity", "three", "glsl", "godot"):
        assert client.post("/api/shaders", json={**shader, "target": target}).status_code == 404, target
    assert client.post("/api/evolutions", json={"params": {"model_id": unused["id"]}}).status_code == 404


def test_samples_cannot_be_deleted(client):
    assert client.delete("/api/models/human", headers={"Authorization": "Bearer x"}).status_code == 403


def _with_position(array, index=None):
    model = json.loads(json.dumps(CUBE))
    model["data"]["attributes"]["position"]["array"] = array
    if index is not None:
        model["data"]["index"]["array"] = index
    return model


def test_bad_models_are_refused_and_nothing_is_stored(client):
    before = client.get("/api/models").get_json()["total"]
    cases = [
        _with_position([0, 0, "a", 1, 0, 0, 0, 1, 0, 0, 0, 1]),
        _with_position([0, 0, 0, 1, 0]),
        _with_position([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1], index=[0, 1, 9]),
        _with_position([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1], index=[0, 1, -1]),
        {"nothing": True},
        {"geometries": []},
        # Nothing to see or deform: every vertex at one point (no cell of it is
        # ever a live shape), collinear triangles, no triangle at all.
        _with_position([1, 1, 1] * 4),
        _with_position([0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0]),
        _with_position([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1], index=[]),
    ]
    for model in cases:
        response = client.post("/api/models", json={"name": "bad", "model": model})
        assert response.status_code == 422, (model, response.get_json())
        assert response.mimetype == "application/problem+json"
    assert "one point" in client.post("/api/models", json={"name": "p", "model": cases[-3]}).get_json()["detail"]
    assert "no surface" in client.post("/api/models", json={"name": "l", "model": cases[-2]}).get_json()["detail"]
    huge = client.post("/api/models", json={"name": "h", "model": _with_position([0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 2**64])})
    assert huge.status_code == 422 and "too large" in huge.get_json()["detail"]
    # A tiny model and a huge one still have a surface.
    for scale in (1e-30, 1e15):
        model = _with_position([scale * v for v in (0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1)])
        assert client.post("/api/models", json={"name": "s", "model": model}).status_code == 201
        before += 1
    # What the browser cannot draw as the server measures it (found from outside: a
    # vertex no triangle uses stretched the box, and a run showed fewer than nine;
    # the page could not load the others): refused, saying why.
    tetra = [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]
    for model, why in ((_with_position(tetra + [1e6, 1e6, 1e6]), "used by no triangle"),
                       (_with_position([1e30 * v for v in tetra]), "beyond"),
                       (_with_position([1000 + 1e-6 * v for v in tetra]), "from the origin")):
        refused = client.post("/api/models", json={"name": "far", "model": model})
        assert refused.status_code == 422 and why in refused.get_json()["detail"], refused.get_json()
    nan = client.post("/api/models", data='{"name":"n","model":' + json.dumps(CUBE).replace('"array": [0, 0, 0', '"array": [NaN, 0, 0') + "}",
                      content_type="application/json")
    assert nan.status_code == 422 and "finite" in nan.get_json()["detail"]
    assert client.get("/api/models").get_json()["total"] == before


def test_uploads_three_js_would_read_otherwise_are_refused(client):
    # Found from outside: three.js reads a Uint16Array index into that typed array,
    # which wraps 69,999 to 4,463 (the page drew other triangles than the server bred);
    # and a sliver that welding collapses printed as an STL of no facets, with a 200.
    count = 70_000
    positions = [float(v) for k in range(count) for v in (k % 300, k // 300, (k * 7) % 5)]
    index = [0, 1, count - 1] * 2
    model = {"type": "BufferGeometry", "data": {"attributes": {"position": {"itemSize": 3, "type": "Float32Array",
                                                                            "array": positions}},
                                                 "index": {"type": "Uint16Array", "array": index}}}
    refused = client.post("/api/models", json={"name": "wide", "model": model})
    assert refused.status_code == 422 and "use Uint32Array" in refused.get_json()["detail"]

    sliver = {"type": "BufferGeometry", "data": {"attributes": {"position": {
        "itemSize": 3, "type": "Float32Array", "array": [0, 0, 0, 1, 0, 0, 0, 1e-12, 0]}}}}
    made = client.post("/api/models", json={"name": "sliver", "model": sliver})
    assert made.status_code == 201  # it has an area, and is drawn; too thin to print
    body = {"genome": {"mode": "uniform", "trees": [["sin", "x"]]}, "model": made.get_json()["id"]}
    for fmt in ("stl", "3mf"):
        printed = client.post("/api/bakes", json={**body, "format": fmt})
        assert printed.status_code == 422 and "nothing is left to print" in printed.get_json()["detail"], fmt
    assert client.post("/api/bakes", json={**body, "format": "glb"}).status_code == 200

    tiny = {"type": "BufferGeometry", "data": {"attributes": {"position": {
        "itemSize": 3, "type": "Float32Array", "array": [0, 0, 0, 1e-300, 0, 0, 0, 1e-300, 0]}}}}
    refused = client.post("/api/models", json={"name": "tiny", "model": tiny})
    assert refused.status_code == 422 and "scale it up" in refused.get_json()["detail"]
