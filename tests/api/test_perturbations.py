import base64
import io
import json
import struct
import zlib

import numpy as np
import pytest

from shapebreeder.expr import numeric, validate_genome
from shapebreeder.meshes import normalise, parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

GENOME = {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]}


def tiny_png() -> str:
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    raw = b"\x00\xff\x00\x00"
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")
    return "data:image/png;base64," + base64.b64encode(png).decode()


def save(client, name="wave", genome=GENOME, **extra):
    response = client.post("/api/perturbations", json={"name": name, "genome": genome, **extra})
    assert response.status_code == 201, response.get_json()
    return response.get_json()


def test_a_thumbnail_data_url_in_any_case_and_mime_base64_lines_reads_the_same(client):
    png = tiny_png()
    payload = png.partition(",")[2]
    wrapped = "\r\n".join(payload[k : k + 76] for k in range(0, len(payload), 76))
    for thumbnail in ("DATA:image/PNG;Base64," + payload, "data:image/png;base64," + wrapped):
        created = save(client, thumbnail=thumbnail)
        stored = client.get(client.get(f"/api/perturbations/{created['id']}").get_json()["thumbnail_url"])
        assert stored.status_code == 200 and stored.data == base64.b64decode(payload)


def test_save_read_and_thumbnail(client):
    created = save(client, note="a note", model_id="human", thumbnail=tiny_png())
    assert created["text"] == "sin(y*t)" and created["owner_token"]
    body = client.get(f"/api/perturbations/{created['id']}").get_json()
    assert body["name"] == "wave" and body["note"] == "a note" and "owner_token" not in body
    thumb = client.get(body["thumbnail_url"])
    assert thumb.status_code == 200 and thumb.mimetype == "image/png" and thumb.data.startswith(b"\x89PNG")
    assert "max-age" in thumb.headers["Cache-Control"]


def test_lineage_must_exist(client):
    parent = save(client, "parent")
    child = save(client, "child", parent_id=parent["id"])
    assert child["parent_id"] == parent["id"]
    response = client.post("/api/perturbations", json={"name": "orphan", "genome": GENOME, "parent_id": 999999})
    assert response.status_code == 404


def test_list_search_sort_and_pages(client):
    for i in range(7):
        save(client, f"item {i}", genome={"mode": "uniform", "trees": [["sin", "x"] if i % 2 else ["cos", "z"]]})
    newest = client.get("/api/perturbations?limit=3").get_json()
    assert newest["total"] == 7 and [i["name"] for i in newest["items"]] == ["item 6", "item 5", "item 4"]
    seen = [i["name"] for i in newest["items"]]
    cursor = newest["next"]
    while cursor:
        page = client.get(f"/api/perturbations?limit=3&cursor={cursor}").get_json()
        seen += [i["name"] for i in page["items"]]
        cursor = page["next"]
    assert seen == [f"item {i}" for i in range(6, -1, -1)]
    oldest = client.get("/api/perturbations?sort=oldest&limit=2").get_json()
    assert [i["name"] for i in oldest["items"]] == ["item 0", "item 1"]
    by_text = client.get("/api/perturbations?q=COS(z").get_json()
    assert by_text["total"] == 4 and all("cos" in i["text"] for i in by_text["items"])
    by_name = client.get("/api/perturbations?q=item 3").get_json()
    assert [i["name"] for i in by_name["items"]] == ["item 3"]
    assert client.get("/api/perturbations?q=%25").get_json()["total"] == 0  # % is literal, not a wildcard


def test_bad_cursor_and_query_are_4xx(client):
    assert client.get("/api/perturbations?cursor=garbage!!").status_code == 400
    assert client.get("/api/perturbations?limit=0").status_code == 422
    assert client.get("/api/perturbations?sort=sideways").status_code == 422
    # Found from outside: a hand-made cursor with another offset paged apart on the two databases.
    from shapebreeder.storage.pages import encode_cursor
    for key in (["2026-12-22T10:00:00+05:00", 3], ["2026-12-22T10:00:00", 3, 1]):
        assert client.get(f"/api/perturbations?cursor={encode_cursor(key)}").status_code == 400, key
    for key in (["2026-12-22T10:00:00+00:00", 3], ["2026-12-22T10:00:00", 3]):  # as each database gives them
        assert client.get(f"/api/perturbations?cursor={encode_cursor(key)}").status_code == 200, key


def test_delete_only_with_owner_token(client):
    created = save(client)
    url = f"/api/perturbations/{created['id']}"
    assert client.delete(url).status_code == 403
    assert client.delete(url, headers={"Authorization": "Bearer " + "x" * 43}).status_code == 403
    assert client.get(url).status_code == 200
    assert client.delete(url, headers={"Authorization": f"Bearer {created['owner_token']}"}).status_code == 204
    assert client.get(url).status_code == 404


@pytest.mark.parametrize(
    "body, status",
    [
        ({"name": "", "genome": GENOME}, 422),
        ({"name": "x" * 101, "genome": GENOME}, 422),
        ({"name": "bell\x07", "genome": GENOME}, 422),
        ({"name": "ok", "genome": {"mode": "uniform", "trees": [["nope", "x"]]}}, 422),
        ({"name": "ok", "genome": {"mode": "axes", "trees": ["x"]}}, 422),
        ({"name": "ok", "genome": GENOME, "thumbnail": "data:image/png;base64,AAAA"}, 422),
        ({"name": "ok", "genome": GENOME, "thumbnail": "not base64 !!"}, 422),
        # A PNG signature with junk behind it (found from outside: it was served as image/png).
        ({"name": "ok", "genome": GENOME,
          "thumbnail": base64.b64encode(b"\x89PNG\r\n\x1a\njunk").decode()}, 422),
        ({"name": "ok", "genome": GENOME, "thumbnail": tiny_png()[:-8] + "AAAAAA=="}, 422),
        ({"name": "bidi \u202e override", "genome": GENOME}, 422),
        ({"name": "ok", "genome": GENOME, "model_id": "no-such-model"}, 404),
    ],
)
def test_bad_saves_change_nothing(client, body, status):
    response = client.post("/api/perturbations", json=body)
    assert response.status_code == status, response.get_json()
    assert response.mimetype == "application/problem+json"
    assert client.get("/api/perturbations").get_json()["total"] == 0


@pytest.mark.parametrize("name, says", [
    ("\u2800", "blank"), ("\u3164 \u3164", "blank"), (" \uffa0", "blank"),
    ("a\u2028b", "control characters"), ("a\u2029b", "control characters"),
    ("a\ufffe", "control characters"), ("\ufdd0x", "control characters"), ("x\U0001ffff", "control characters"),
])
def test_names_that_look_blank_or_break_lines_are_refused(client, name, says):
    # Found from outside: the braille blank and the Hangul filler made names that look
    # empty, and a line separator broke a name across lines.
    response = client.post("/api/perturbations", json={"name": name, "genome": {"mode": "uniform", "trees": ["x"]}})
    assert response.status_code == 422 and says in response.get_json()["detail"], response.get_json()
    assert client.get("/api/perturbations").get_json()["total"] == 0
    # Inside a name with letters they are the person's to use (braille text is all U+28xx).
    assert save(client, "\u2800\u2801\u2803")["name"] == "\u2800\u2801\u2803"


def test_names_keep_joiners_and_search_finds_either_form_of_an_accent(client):
    # Found from outside: the family emoji and Persian need U+200D and U+200C, and
    # "e" + U+0301 found nothing although names are stored composed (NFC).
    family = save(client, "\U0001F468\u200d\U0001F469\u200d\U0001F467 \u0645\u06cc\u200c\u062e\u0648\u0627\u0647\u0645")
    assert "\u200d" in family["name"] and "\u200c" in family["name"]
    # A right-to-left mark after the digits of a Hebrew name (typed by Hebrew keyboards); an override is refused.
    assert save(client, "\u05d2\u05dc 3\u200f")["name"] == "\u05d2\u05dc 3\u200f"
    overridden = client.post("/api/perturbations", json={"name": "abc\u202e", "genome": {"mode": "uniform", "trees": ["x"]}})
    assert overridden.status_code == 422 and "control characters" in overridden.get_json()["detail"]
    save(client, "e\u0301cole")
    for query in ("e\u0301cole", "\u00e9cole"):
        found = client.get("/api/perturbations", query_string={"q": query}).get_json()
        assert [i["name"] for i in found["items"]] == ["\u00e9cole"], query


def test_xss_name_is_stored_as_text(client):
    created = save(client, "<img src=x onerror=alert(1)>")
    assert client.get(f"/api/perturbations/{created['id']}").get_json()["name"] == "<img src=x onerror=alert(1)>"


@pytest.mark.parametrize("target, marker", [("three", "onBeforeCompile"), ("glsl", "#version 300 es"), ("godot", "shader_type spatial")])
def test_shader_targets(client, target, marker):
    created = save(client)
    body = client.get(f"/api/perturbations/{created['id']}/shader?target={target}").get_json()
    assert body["target"] == target and marker in body["code"] and "sb_displacement" in body["code"]


def _expected_vertices(genome_json, t, mode_normals=True):
    mesh = normalise(parse_model(json.loads((SAMPLES_DIR / "bunny.json").read_text())))
    genome = validate_genome(genome_json)
    return mesh.vertices + numeric.displacement(genome, mesh.vertices, t=t, normals=mesh.normals), mesh


@pytest.mark.parametrize("mode, trees", [
    ("uniform", [["sin", ["mul", "y", "t"]]]),
    ("axes", [["sin", "x"], ["mul", "y", 0.5], ["cos", "t"]]),
    ("normal", [["sin", ["mul", 2.0, "y"]]]),
])
def test_bake_glb_and_obj_open_in_trimesh(client, mode, trees):
    import trimesh

    genome = {"mode": mode, "trees": trees}
    created = save(client, genome=genome, model_id="bunny")
    expected, mesh = _expected_vertices(genome, 1.5)
    for fmt in ("glb", "obj"):
        response = client.get(f"/api/perturbations/{created['id']}/bake?t=1.5&format={fmt}")
        assert response.status_code == 200, response.data[:300]
        loaded = trimesh.load(io.BytesIO(response.data), file_type=fmt, process=False, force="mesh")
        assert loaded.vertices.shape == expected.shape
        np.testing.assert_allclose(loaded.vertices, expected, atol=2e-5 if fmt == "glb" else 2e-6)
        assert len(loaded.faces) == len(mesh.faces)
    as_json = client.get(f"/api/perturbations/{created['id']}/bake?t=1.5&format=json").get_json()
    positions = np.array(as_json["data"]["attributes"]["position"]["array"]).reshape(-1, 3)
    np.testing.assert_allclose(positions, expected, atol=1e-5)


def test_bake_bad_query(client):
    created = save(client)
    assert client.get(f"/api/perturbations/{created['id']}/bake?format=fbx").status_code == 422
    assert client.get(f"/api/perturbations/{created['id']}/bake?t=nan").status_code == 422
    assert client.get(f"/api/perturbations/{created['id']}/bake?model=nope").status_code == 404
