"""Models in a real browser: files loaded from the file dialog or dropped on the page
(GLB with several meshes, Draco GLB, OBJ, STL, PLY, three.js JSON), a broken file
refused while the model stays, the built-in and server models, and sharing a
loaded model.

Fixtures are made here with trimesh or written as text, except the Draco GLB
(tests/browser/fixtures/draco-rings.glb; see fixtures/README.md).
"""

from __future__ import annotations

import base64
import json
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest
import trimesh
from test_breeding import api, no_errors, start, state, watched  # noqa: F401 (fixture)
from test_grid import MIN_DIFFERING_FRACTION, MIN_DRAWN_FRACTION, READY_TIMEOUT_MS, Watched, differing_fraction, drawn_fraction, read_canvas

pytestmark = pytest.mark.browser

FIXTURES = Path(__file__).parent / "fixtures"


# --- model files ------------------------------------------------------------------------


def two_meshes_glb() -> tuple[bytes, int]:
    """A GLB of a box and a sphere under different node transforms; and its welded vertex count."""
    scene = trimesh.Scene()
    box = trimesh.creation.box((1.0, 2.0, 1.0))
    ball = trimesh.creation.icosphere(subdivisions=2)
    scene.add_geometry(box, node_name="box", transform=trimesh.transformations.translation_matrix((2.0, 0.0, 0.0)))
    scene.add_geometry(ball, node_name="ball", transform=trimesh.transformations.scale_matrix(0.5))
    return scene.export(file_type="glb"), len(box.vertices) + len(ball.vertices)


def torus_obj() -> tuple[bytes, int]:
    """An OBJ with normals (so OBJLoader splits every vertex per face: the weld joins them)."""
    torus = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=24, minor_sections=12)
    return torus.export(file_type="obj", include_normals=True).encode(), len(torus.vertices)


def cylinder_stl() -> tuple[bytes, int]:
    cylinder = trimesh.creation.cylinder(radius=0.5, height=3.0, sections=32)
    return cylinder.export(file_type="stl"), len(cylinder.vertices)


def capsule_ply() -> tuple[bytes, int]:
    capsule = trimesh.creation.capsule(height=1.0, radius=0.6, count=(16, 16))
    capsule.merge_vertices()
    return capsule.export(file_type="ply", encoding="ascii"), len(capsule.vertices)


def cone_three_json() -> tuple[bytes, int]:
    """three.js JSON Object format 4, as Mesh.toJSON() writes it (one Mesh, one BufferGeometry)."""
    cone = trimesh.creation.cone(radius=1.0, height=2.5, sections=28)
    json_text = {
        "metadata": {"version": 4.7, "type": "Object", "generator": "Object3D.toJSON"},
        "geometries": [{
            "uuid": "g-1", "type": "BufferGeometry",
            "data": {
                "attributes": {"position": {"itemSize": 3, "type": "Float32Array", "normalized": False,
                                            "array": np.round(cone.vertices, 6).ravel().tolist()}},
                "index": {"type": "Uint16Array", "array": cone.faces.ravel().tolist()},
            },
        }],
        "materials": [{"uuid": "m-1", "type": "MeshStandardMaterial", "color": 14211288}],
        "object": {"uuid": "o-1", "type": "Mesh", "layers": 1, "matrix": [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
                   "geometry": "g-1", "material": "m-1"},
    }  # fmt: skip
    return json.dumps(json_text).encode(), len(cone.vertices)


def wait_model(page, name: str) -> dict:
    page.wait_for_function(
        "name => window.__shapebreederCollection.model()?.name === name && window.__shapebreeder.state().busy === null",
        arg=name,
        timeout=READY_TIMEOUT_MS,
    )
    return page.evaluate("window.__shapebreederCollection.model()")


def load_file(page, path: Path) -> dict:
    page.set_input_files("#model-file", str(path))
    return wait_model(page, path.name)


def all_nine_changed(before: dict, after: dict) -> None:
    for i, (a, b) in enumerate(zip(before["cells"], after["cells"], strict=True)):
        # Half the grid's floor: a local model is framed by the evolution's model's boxes, and
        # the union of nine random boxes can leave a small model (the Draco rings) at 0.7 %.
        assert drawn_fraction(b, after["background"]) > MIN_DRAWN_FRACTION / 2, f"cell {i + 1} shows nothing"
        # Framed to where all nine reach, a shape can take a small part of its cell.
        assert differing_fraction(a, b) > 0.004, f"cell {i + 1} did not change"


# --- tests ------------------------------------------------------------------------------


def test_glb_obj_stl_ply_json_and_draco_files_show_in_all_nine(watched: Watched, live_server, tmp_path):
    page = start(watched, live_server)
    evolution_id = state(page)["evolutionId"]
    shown = state(page)["shown"]
    frame = read_canvas(page)
    files = {
        "two-meshes.glb": two_meshes_glb(),
        "torus.obj": torus_obj(),
        "cylinder.stl": cylinder_stl(),
        "capsule.ply": capsule_ply(),
        "cone.json": cone_three_json(),
    }
    for name, (data, vertices) in files.items():
        path = tmp_path / name
        path.write_bytes(data)
        model = load_file(page, path)
        assert model["kind"] == "file"
        # Split vertices (normals, per-face OBJ and STL corners) are welded back into one.
        assert model["vertices"] == vertices, (name, model["vertices"], vertices)
        now = read_canvas(page)
        all_nine_changed(frame, now)
        frame = now
        assert name in page.locator("#model-line").text_content()

    model = load_file(page, FIXTURES / "draco-rings.glb")
    assert model["vertices"] == 2 * 24 * 12, "two Draco tori, welded"
    all_nine_changed(frame, read_canvas(page))

    # The models are model-independent genomes: the evolution and its nine stayed.
    assert state(page)["evolutionId"] == evolution_id and state(page)["shown"] == shown
    no_errors(watched)


def test_a_broken_file_is_refused_with_a_message_and_the_model_stays(watched: Watched, live_server, tmp_path):
    page = start(watched, live_server)
    before = read_canvas(page)
    model = page.evaluate("window.__shapebreederCollection.model()")
    cases = {
        "broken.glb": (b"glTF\x02\x00\x00\x00garbage" * 8, "broken.glb"),
        "empty-scene.obj": (b"# no faces here\nv 0 0 0\nv 1 0 0\n", "no mesh with triangles"),
        "flat.stl": (trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], process=False).export(file_type="stl"), "no area"),
        "not-json.json": (b"{ this is not json", "not JSON"),
        "notes.txt": (b"hello", "is not a model this page reads"),
        "geometry-v3.json": (json.dumps({"metadata": {"type": "Geometry", "version": 3}, "vertices": [0, 0, 0]}).encode(), "not a three.js model"),
    }
    for name, (data, expected) in cases.items():
        path = tmp_path / name
        path.write_bytes(data)
        page.evaluate("document.getElementById('status').hidden = true")
        page.set_input_files("#model-file", str(path))
        page.wait_for_function("() => document.getElementById('status').dataset.kind === 'error' && !document.getElementById('status').hidden")
        message = page.locator("#status").text_content()
        assert name in message and "The model on show stays." in message, message
        if expected is not None:
            assert expected in message, message
        assert page.evaluate("window.__shapebreederCollection.model()") == model
    # Cell by cell, not bit for bit: the history strip's pictures share the renderer (test_breeding).
    after = read_canvas(page)
    assert all(differing_fraction(a, b) < MIN_DIFFERING_FRACTION for a, b in zip(before["cells"], after["cells"])), "the grid still shows the same model"
    no_errors(watched)


def test_a_file_dropped_on_the_page_is_loaded(watched: Watched, live_server):
    page = start(watched, live_server)
    data, vertices = cylinder_stl()
    page.evaluate(
        """([name, base64]) => {
          const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
          const transfer = new DataTransfer();
          transfer.items.add(new File([bytes], name, { type: 'model/stl' }));
          const target = document.getElementById('view');
          target.dispatchEvent(new DragEvent('dragenter', { dataTransfer: transfer, bubbles: true }));
          window.__dropShown = !document.getElementById('drop-overlay').hidden;
          target.dispatchEvent(new DragEvent('drop', { dataTransfer: transfer, bubbles: true, cancelable: true }));
        }""",
        ["dropped.stl", base64.b64encode(data).decode()],
    )
    assert page.evaluate("window.__dropShown"), "dragging a file over the page says where it goes"
    assert wait_model(page, "dropped.stl")["vertices"] == vertices
    assert page.locator("#drop-overlay").is_hidden()
    no_errors(watched)


def test_built_in_models_keep_the_evolution_and_server_models_start_one(watched: Watched, live_server):
    page = start(watched, live_server)
    before = state(page)
    frame = read_canvas(page)
    # By its button: the closed dialog gave the focus back to it, where Enter opened
    # Models again instead of breeding (found from outside).
    page.locator("#models").click()
    dialog = page.get_by_role("dialog", name="Models")
    dialog.wait_for()
    assert dialog.get_by_role("button", name="Human (MakeHuman, CC0)").get_attribute("aria-current") == "true"
    dialog.get_by_role("button", name="Utah teapot").click()
    model = wait_model(page, "Utah teapot")
    assert model["kind"] == "procedural" and model["vertices"] > 1000
    assert state(page)["evolutionId"] == before["evolutionId"] and state(page)["shown"] == before["shown"]
    teapot = read_canvas(page)
    all_nine_changed(frame, teapot)

    # Breeding goes on on the teapot.
    page.keyboard.press("1")
    page.keyboard.press("Enter")
    page.wait_for_function("() => window.__shapebreeder.state().generation === 1 && window.__shapebreeder.state().busy === null", timeout=READY_TIMEOUT_MS)
    assert not dialog.is_visible()
    assert page.evaluate("window.__shapebreederCollection.model().name") == "Utah teapot"

    for name in ("Torus knot", "Sphere"):
        page.keyboard.press("m")
        dialog.get_by_role("button", name=name).click()
        assert wait_model(page, name)["kind"] == "procedural"

    # A server model: a new evolution on it, like the last one.
    page.keyboard.press("m")
    dialog.get_by_role("button", name="Stanford bunny").click()
    page.wait_for_function("() => window.__shapebreederCollection.model()?.id === 'bunny' && window.__shapebreeder.state().busy === null", timeout=READY_TIMEOUT_MS)
    after = state(page)
    assert after["evolutionId"] != before["evolutionId"] and after["generation"] == 0
    evolution = api(live_server, "GET", f"/api/evolutions/{after['evolutionId']}")
    assert evolution["params"]["model_id"] == "bunny" and evolution["params"]["population"] == 20

    # The Start dialog's evolutions stay on it.
    page.keyboard.press("n")
    page.locator("#start-dialog").get_by_role("button", name="Start evolution").click()
    page.wait_for_function(f"() => window.__shapebreeder.state().evolutionId !== '{after['evolutionId']}' && window.__shapebreeder.state().busy === null", timeout=READY_TIMEOUT_MS)
    assert api(live_server, "GET", f"/api/evolutions/{state(page)['evolutionId']}")["params"]["model_id"] == "bunny"
    no_errors(watched)


def test_a_loaded_model_can_be_shared_and_only_its_sharer_deletes_it(watched: Watched, live_server, tmp_path, browser):
    page = start(watched, live_server)
    data, vertices = torus_obj()
    path = tmp_path / "ring.obj"
    path.write_bytes(data)
    load_file(page, path)
    page.keyboard.press("u")
    dialog = page.get_by_role("dialog", name="Models")
    dialog.wait_for()
    name_field = dialog.get_by_label("Name of the shared model")
    assert name_field.input_value() == "ring"
    name_field.fill("Shared ring")
    with page.expect_response(lambda r: r.url.endswith("/api/models") and r.request.method == "POST") as info:
        dialog.get_by_role("button", name="Share model").click()
    created = info.value.json()
    assert info.value.status == 201 and created["vertex_count"] == vertices
    shared = dialog.locator(".model-choice", has_text="Shared ring")
    shared.wait_for()
    assert "yours" in shared.text_content()
    page.keyboard.press("Escape")
    dialog.wait_for(state="hidden")

    # The server has it as three.js JSON that reads back to the same shape.
    stored = api(live_server, "GET", f"/api/models/{created['id']}")
    assert stored["model"]["metadata"]["type"] == "Object"
    positions = np.array(stored["model"]["geometries"][0]["data"]["attributes"]["position"]["array"]).reshape(-1, 3)
    assert positions.shape == (vertices, 3) and np.abs(positions).max() == pytest.approx(5.0, abs=1e-3)

    # Now on the server, it can be baked onto; another browser cannot delete it.
    assert page.evaluate("window.__shapebreederCollection.model()")["id"] == created["id"]
    other = browser.new_context(viewport={"width": 600, "height": 600}, device_scale_factor=1).new_page()
    try:
        other.goto(live_server + "/#/evolution/" + state(page)["evolutionId"])
        other.wait_for_function("() => window.__shapebreeder !== undefined")
        other.evaluate("window.__shapebreeder.setTime(1.0)")
        other.wait_for_function("() => window.__shapebreeder.ready === true", timeout=READY_TIMEOUT_MS)
        other.keyboard.press("m")
        other.get_by_role("dialog", name="Models").locator(".model-choice", has_text="Shared ring").wait_for()
        assert other.get_by_role("button", name="Delete the shared model Shared ring").count() == 0
    finally:
        other.context.close()
    request = urllib.request.Request(f"{live_server}/api/models/{created['id']}", method="DELETE")
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(request, timeout=30)
    assert refused.value.code == 403

    page.keyboard.press("m")
    dialog.get_by_role("button", name="Delete the shared model Shared ring").click()
    shared.wait_for(state="detached")
    with pytest.raises(urllib.error.HTTPError) as gone:
        urllib.request.urlopen(f"{live_server}/api/models/{created['id']}", timeout=30)
    assert gone.value.code == 404
    no_errors(watched)
