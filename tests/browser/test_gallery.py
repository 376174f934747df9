"""The public gallery in a real browser: Save with a thumbnail, the gallery's
thumbnails, search, sort and paging, the live preview, Seed and Start from this,
Download and Load perturbation, Export shader and Download mesh, and Delete only
with the owner token; names shown as text, never as HTML.

Uses the ``browser`` and ``live_server`` fixtures of conftest.py and the page
helpers of test_grid.py and test_breeding.py (the clock paused, frames on demand).
"""

from __future__ import annotations

import io
import json
import urllib.error
import urllib.parse
import urllib.request
import uuid

import numpy as np
import pytest
import trimesh
from test_breeding import api, no_errors, start, state, wait_idle, watched  # noqa: F401 (fixture)
from test_grid import READY_TIMEOUT_MS, Watched

pytestmark = pytest.mark.browser

XSS = "<img src=x onerror=alert(1)>"


# --- helpers ------------------------------------------------------------------------


def evolution(page) -> dict:
    """The evolution on show, as the server has it (with genomes)."""
    return page.evaluate("fetch('/api/evolutions/' + window.__shapebreeder.evolutionId).then(r => r.json())")


def posted(page, path_end: str) -> list[dict]:
    """Record the page's POST bodies to URLs ending with ``path_end``, as they are sent."""
    sent: list[dict] = []
    page.on(
        "request",
        lambda request: sent.append(json.loads(request.post_data))
        if request.method == "POST" and request.url.split("?")[0].endswith(path_end)
        else None,
    )
    return sent


def save_picked(page, name: str, note: str = "") -> None:
    """Save the one picked cell from the Save dialog (K) and wait for it to close."""
    page.keyboard.press("k")
    dialog = page.get_by_role("dialog", name="Save to the gallery")
    dialog.wait_for()
    dialog.get_by_label("Name").fill(name)
    dialog.get_by_label("Note").fill(note)
    dialog.get_by_role("button", name="Save", exact=True).click()
    dialog.wait_for(state="hidden", timeout=READY_TIMEOUT_MS)


def test_an_invisible_name_is_refused_in_words_before_any_request_and_a_long_one_fits_its_notice(watched: Watched,
                                                                                                  live_server):
    page = start(watched, live_server)
    saves = posted(page, "/api/perturbations")
    page.keyboard.press("1")
    page.keyboard.press("k")
    dialog = page.get_by_role("dialog", name="Save to the gallery")
    dialog.get_by_label("Name").fill("\u200b\u200b")
    dialog.get_by_role("button", name="Save", exact=True).click()
    assert "invisible character" in dialog.text_content() and saves == []
    dialog.get_by_label("Name").fill("A" * 100)
    dialog.get_by_role("button", name="Save", exact=True).click()
    dialog.wait_for(state="hidden", timeout=READY_TIMEOUT_MS)
    # The notice "Saved “AAAA…”" keeps its close button inside the window.
    close = page.locator("#status .status-close")
    box, width = close.bounding_box(), page.viewport_size["width"]
    assert box is not None and box["x"] + box["width"] <= width
    no_errors(watched)


def open_gallery(page):
    page.keyboard.press("g")
    dialog = page.get_by_role("dialog", name="Gallery")
    dialog.wait_for()
    page.wait_for_function("() => !document.querySelector('.gallery-count').textContent.startsWith('Loading')")
    return dialog


def cards(page) -> list[str]:
    return page.locator(".gallery-card .gallery-name").all_text_contents()


def open_item(page, name: str) -> None:
    page.locator(".gallery-card", has=page.locator(".gallery-name", has_text=name)).first.click()
    page.wait_for_function("() => document.querySelector('.gallery-preview')?.dataset.drawn === 'true'", timeout=READY_TIMEOUT_MS)


def image_drawn_fraction(page, selector: str) -> float:
    """How much of an <img> or <canvas> differs from the cells' background colour."""
    return page.evaluate(
        """async ([selector, background]) => {
          const source = document.querySelector(selector);
          if (source instanceof HTMLImageElement) await source.decode();
          const canvas = document.createElement('canvas');
          canvas.width = source.naturalWidth ?? source.width;
          canvas.height = source.naturalHeight ?? source.height;
          const context = canvas.getContext('2d');
          context.drawImage(source, 0, 0);
          const data = context.getImageData(0, 0, canvas.width, canvas.height).data;
          let drawn = 0;
          for (let i = 0; i < data.length; i += 4) {
            const d = Math.abs(data[i] - background[0]) + Math.abs(data[i + 1] - background[1]) + Math.abs(data[i + 2] - background[2]);
            if (d > 24) drawn++;
          }
          return drawn / (data.length / 4);
        }""",
        [selector, page.evaluate("window.__shapebreeder.background")],
    )


def create_perturbation(base_url: str, name: str, text: str, note: str = "") -> dict:
    genome = api(base_url, "POST", "/api/expressions/parse", {"text": text, "mode": "uniform"})["genome"]
    return api(base_url, "POST", "/api/perturbations", {"name": name, "note": note, "genome": genome})


def status_code(base_url: str, method: str, path: str, token: str | None = None) -> int:
    headers = {} if token is None else {"Authorization": f"Bearer {token}"}
    request = urllib.request.Request(base_url + path, method=method, headers=headers)
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status
    except urllib.error.HTTPError as error:
        return error.code


# --- save, the gallery, seed -------------------------------------------------------------


def test_save_puts_it_in_the_gallery_with_its_thumbnail_and_seed_brings_it_back(watched: Watched, live_server):
    page = start(watched, live_server)
    alerts: list[str] = []
    page.on("dialog", lambda dialog: (alerts.append(dialog.message), dialog.dismiss()))
    saves = posted(page, "/api/perturbations")
    first = evolution(page)["shown"][0]

    save = page.get_by_role("button", name="Save…")
    assert save.get_attribute("aria-disabled") == "true", "Save needs exactly one pick"
    save.click(force=True)  # (Playwright waits for aria-disabled to clear) says why where a touch screen shows it
    assert "Pick the shape first" in page.locator("#status").text_content()
    assert page.get_by_role("dialog", name="Save to the gallery").is_hidden()
    page.keyboard.press("1")
    assert save.get_attribute("aria-disabled") == "false"
    save_picked(page, XSS, note="<b>bold?</b>\nsecond line")
    body = saves[0]
    assert body["genome"] == first["genome"]
    assert body["model_id"] == "human" and body["parent_id"] is None
    assert body["thumbnail"].startswith("data:image/png;base64,")
    assert f"Saved “{XSS}”" in page.locator("#status").text_content()

    open_gallery(page)
    assert cards(page)[0] == XSS, "the newest first, the name as text"
    assert page.locator(".gallery-card img").first.evaluate("i => i.decode().then(() => i.naturalWidth)") > 0
    assert image_drawn_fraction(page, ".gallery-card img") > 0.02, "the thumbnail shows the shape"
    assert page.locator(".gallery-name img, .gallery-note b, .gallery-title img").count() == 0
    assert page.locator(".gallery-card .gallery-equation").first.text_content() == first["text"]
    assert page.locator(".gallery-card .gallery-meta").first.text_content() == "Human (MakeHuman, CC0) · yours"

    open_item(page, XSS)
    assert page.locator(".gallery-title").text_content() == XSS
    assert page.locator(".gallery-note").text_content() == "<b>bold?</b>\nsecond line"
    assert image_drawn_fraction(page, ".gallery-preview") > 0.02, "the live preview shows the shape"
    page.get_by_role("button", name="← All perturbations").click()
    page.keyboard.press("Escape")
    page.get_by_role("dialog", name="Gallery").wait_for(state="hidden")

    # Breed it away, then seed it back: it is on show at once, first of the nine.
    page.keyboard.press("1")
    page.keyboard.press("2")
    ids = [s["id"] for s in state(page)["shown"]]
    assert state(page)["picks"] == [ids[1]], (state(page), page.evaluate("document.activeElement.outerHTML.slice(0, 120)"))
    page.get_by_role("button", name="Next generation").click()
    wait_idle(page, 1)
    open_gallery(page)
    open_item(page, XSS)
    page.keyboard.press("s")  # Seed evolution
    page.get_by_role("dialog", name="Gallery").wait_for(state="hidden", timeout=READY_TIMEOUT_MS)
    now = evolution(page)
    assert now["generation"] == 1
    assert now["shown"][0]["genome"] == first["genome"]
    assert state(page)["shown"][0]["text"] == first["text"]
    assert "it is in cell 1" in page.locator("#status").text_content()

    # Saved again from the seeded cell, it names its parent (the lineage). The pick
    # made before the seed stays picked, one cell on: unpick it.
    page.keyboard.press("1")
    page.keyboard.press("2")
    assert state(page)["picks"] == [str(now["shown"][0]["id"])]
    save_picked(page, "child of the first")
    assert saves[-1]["parent_id"] == body_id(live_server, XSS)
    assert alerts == [], "no script ran from a name"
    no_errors(watched)


def body_id(base_url: str, name: str) -> int:
    items = api(base_url, "GET", "/api/perturbations?" + urllib.parse.urlencode({"q": name, "limit": 100}))["items"]
    return next(item["id"] for item in items if item["name"] == name)


def test_search_sort_and_more_pages(watched: Watched, live_server):
    tag = uuid.uuid4().hex[:8]
    made = [create_perturbation(live_server, f"{tag} wave {i:02d}", f"sin(y * {i + 2}.5) + t") for i in range(27)]
    create_perturbation(live_server, f"{tag} odd one", "cos(x * 0.91357)")
    page = start(watched, live_server)
    lists = []
    page.on("request", lambda r: lists.append(r.url) if "/api/perturbations?" in r.url else None)
    open_gallery(page)

    search = page.get_by_role("searchbox", name="Search the gallery by name or equation")
    search.press_sequentially(f"{tag} wave", delay=20)
    page.wait_for_function(f"() => document.querySelector('.gallery-count').textContent.includes('matching “{tag} wave”')")
    typed = [url for url in lists if f"q={tag}" in url]
    assert len(typed) <= 2, f"the search waits for typing to pause: {typed}"
    assert page.locator(".gallery-count").text_content() == f"27 matching “{tag} wave”"
    # A page of 24, then scrolling to the end (or Load more) brings the rest.
    page.wait_for_function("() => document.querySelectorAll('.gallery-card').length >= 24")
    # Scrolled by script: the observer may already have loaded the rest (and hidden the
    # button) when the first page's end was in view, which a locator scroll would wait on.
    page.evaluate("() => document.querySelector('.gallery-more').scrollIntoView()")
    page.wait_for_function("() => document.querySelectorAll('.gallery-card').length === 27", timeout=READY_TIMEOUT_MS)
    assert cards(page)[0] == f"{tag} wave 26" and page.locator(".gallery-more").is_hidden()

    page.get_by_role("combobox", name="Order").select_option("oldest")
    page.wait_for_function(f"() => document.querySelector('.gallery-card .gallery-name')?.textContent === '{tag} wave 00'")

    # The equation's text is searched too.
    # A constant no other test's shapes carry (a whole suite saves many random ones).
    search.fill("0.91357")
    page.wait_for_function(f"() => [...document.querySelectorAll('.gallery-name')].map(e => e.textContent).join('|') === '{tag} odd one'")
    search.fill(f"{tag} nothing like this")
    page.wait_for_function("() => document.querySelector('.gallery-empty')?.hidden === false")
    assert "Nothing matches" in page.locator(".gallery-empty").text_content()
    assert len(made) == 27
    no_errors(watched)


def test_delete_only_with_the_owner_token(watched: Watched, live_server, browser):
    page = start(watched, live_server)
    page.keyboard.press("3")
    name = f"mine {uuid.uuid4().hex[:6]}"
    save_picked(page, name)
    item_id = body_id(live_server, name)

    # Another browser (no token): no Delete button, and the server refuses.
    other = browser.new_context(viewport={"width": 600, "height": 600}, device_scale_factor=1).new_page()
    try:
        other.goto(live_server + "/#/evolution/" + state(page)["evolutionId"])
        other.wait_for_function("() => window.__shapebreeder !== undefined")
        other.evaluate("window.__shapebreeder.setTime(1.0)")
        other.wait_for_function("() => window.__shapebreeder.ready === true", timeout=READY_TIMEOUT_MS)
        open_gallery(other)
        assert other.locator(".gallery-yours").count() == 0
        open_item(other, name)
        assert other.get_by_role("button", name="Seed evolution").is_visible()
        assert other.get_by_role("button", name="Delete").count() == 0
    finally:
        other.context.close()
    assert status_code(live_server, "DELETE", f"/api/perturbations/{item_id}") == 403
    assert status_code(live_server, "DELETE", f"/api/perturbations/{item_id}", token="not-the-token") == 403

    # Its owner deletes it (a second click confirms).
    open_gallery(page)
    open_item(page, name)
    delete = page.get_by_role("button", name="Delete")
    delete.click()
    page.get_by_role("button", name="Really delete?").click()
    page.wait_for_function("() => !document.querySelector('.gallery-list-view').hidden")
    assert name not in cards(page)
    assert status_code(live_server, "GET", f"/api/perturbations/{item_id}") == 404
    token_left = page.evaluate("localStorage.getItem('shapebreeder:owner-tokens:perturbations')")
    assert str(item_id) not in json.loads(token_left or "{}")
    no_errors(watched)


# --- files: download, load, start from this ---------------------------------------------


def test_download_load_perturbation_and_start_from_this(watched: Watched, live_server, tmp_path):
    made = create_perturbation(live_server, f"downloadable {uuid.uuid4().hex[:6]}", "sin(x * t) * 0.5")
    page = start(watched, live_server)
    open_gallery(page)
    open_item(page, made["name"])
    with page.expect_download() as info:
        page.get_by_role("button", name="Download", exact=True).click()
    path = tmp_path / info.value.suggested_filename
    info.value.save_as(path)
    data = json.loads(path.read_text())
    assert data == {"name": made["name"], "genome": made["genome"], "text": made["text"]}
    assert path.suffix == ".json"

    # Start from this: a new evolution, seeded with it.
    before = state(page)["evolutionId"]
    page.get_by_role("button", name="Start from this").click()
    page.get_by_role("dialog", name="Gallery").wait_for(state="hidden", timeout=READY_TIMEOUT_MS)
    started = evolution(page)
    assert started["id"] != before and started["generation"] == 0
    assert started["shown"][0]["genome"] == made["genome"]
    assert started["params"]["population"] == 20, "like the evolution before"

    # Breed it away, then load the downloaded file back into the nine.
    page.keyboard.press("2")
    page.keyboard.press("Enter")
    wait_idle(page, 1)
    page.set_input_files("#perturbation-file", str(path))
    page.wait_for_function(
        "t => window.__shapebreeder.state().busy === null && window.__shapebreeder.state().shown[0].text === t", arg=made["text"],
        timeout=READY_TIMEOUT_MS,
    )
    assert f"Loaded “{made['name']}”" in page.locator("#status").text_content()

    # A file with an invalid genome is refused with the server's reason; the nine stay.
    shown = state(page)["shown"]
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"name": "bad", "genome": {"mode": "uniform", "trees": [["nope", "x"]]}}))
    page.set_input_files("#perturbation-file", str(bad))
    page.wait_for_function("() => document.getElementById('status').dataset.kind === 'error'")
    message = page.locator("#status").text_content()
    assert "“bad.json” was not taken" in message and "nope" in message, message
    assert state(page)["shown"] == shown
    not_json = tmp_path / "notes.json"
    not_json.write_text("this is not json")
    page.set_input_files("#perturbation-file", str(not_json))
    page.wait_for_function("() => document.getElementById('status').textContent.includes('notes.json')")
    assert "is not a perturbation file" in page.locator("#status").text_content()
    no_errors(watched)


# --- export ----------------------------------------------------------------------------


def test_export_shader_of_an_unsaved_shape_in_every_language(watched: Watched, live_server, tmp_path):
    page = start(watched, live_server)
    page.keyboard.press("4")
    page.keyboard.press("e")
    dialog = page.get_by_role("dialog", name="Export")
    dialog.wait_for()
    # Not saved: exported from its genome all the same (POST /api/shaders).
    assert "not saved" in dialog.text_content()
    code = dialog.locator(".export-code code")
    page.wait_for_function("() => document.querySelector('.export-code code').textContent.includes('sb_displacement')")
    assert "onBeforeCompile" in code.text_content()
    expected = {"GLSL ES 3.00": ("#version 300 es", "perturbation.vert"), "Godot 4": ("shader_type spatial", "perturbation.gdshader"),
                "Unity": ("ShapebreederPerturbation_float", "ShapebreederPerturbation.hlsl"),
                "Unreal": ("TransformLocalVectorToWorld", "perturbation-unreal-custom-node.hlsl")}
    for tab, (marker, filename) in expected.items():
        dialog.get_by_role("tab", name=tab).click()
        page.wait_for_function("m => document.querySelector('.export-code code').textContent.includes(m)", arg=marker)
        with page.expect_download() as info:
            dialog.get_by_role("button", name=f"Download {filename}").click()
        assert info.value.suggested_filename == filename
        saved = tmp_path / filename
        info.value.save_as(saved)
        assert saved.read_text() == code.text_content()
    # Saved, the same dialog exports the gallery's copy.
    page.keyboard.press("Escape")
    save_picked(page, "exported")
    page.keyboard.press("e")
    dialog.wait_for()
    assert "exported" in dialog.locator(".export-subject").text_content() and "not saved" not in dialog.text_content()
    page.wait_for_function("() => document.querySelector('.export-code code').textContent.includes('sb_displacement')")

    # Deleted from the gallery (by whoever), the shape on screen still exports, from its
    # equation: by the gone entry's id it had been a 404 and an empty box (found from outside).
    item_id = body_id(live_server, "exported")
    token = page.evaluate("JSON.parse(localStorage.getItem('shapebreeder:owner-tokens:perturbations'))")[str(item_id)]
    urllib.request.urlopen(urllib.request.Request(f"{live_server}/api/perturbations/{item_id}", method="DELETE",
                                                  headers={"Authorization": f"Bearer {token}"})).close()
    page.keyboard.press("Escape")
    page.reload()
    page.wait_for_function("() => window.__shapebreeder !== undefined")
    wait_idle(page)
    page.wait_for_function("() => window.__shapebreeder.state().picks.length === 1")
    page.keyboard.press("e")
    dialog.wait_for()
    page.wait_for_function("() => document.querySelector('.export-code code').textContent.includes('sb_displacement')")
    no_errors(watched)


def test_download_mesh_opens_in_gltfloader_and_trimesh(watched: Watched, live_server, tmp_path):
    page = start(watched, live_server)
    page.evaluate("window.__shapebreeder.setTime(2.5)")
    page.keyboard.press("5")
    save_picked(page, "to bake")
    item_id = body_id(live_server, "to bake")
    with page.expect_download() as info:
        page.keyboard.press("x")
    glb = tmp_path / "baked.glb"
    info.value.save_as(glb)
    assert info.value.suggested_filename.endswith("-human-t2.5.glb")

    # trimesh reads it: the human's vertices, displaced as the server bakes it at t = 2.5.
    mesh = trimesh.load(io.BytesIO(glb.read_bytes()), file_type="glb", force="mesh", process=False)
    assert len(mesh.vertices) == 13524 and len(mesh.faces) == 27036
    reference = urllib.request.urlopen(f"{live_server}/api/perturbations/{item_id}/bake?model=human&t=2.5&format=json").read()
    positions = np.array(json.loads(reference)["data"]["attributes"]["position"]["array"]).reshape(-1, 3)
    assert np.allclose(np.asarray(mesh.vertices), positions, atol=1e-4)

    # three's GLTFLoader reads it too: loaded as a model file, it is shown in all nine.
    page.set_input_files("#model-file", str(glb))
    page.wait_for_function("() => window.__shapebreederCollection.model()?.name === 'baked.glb'", timeout=READY_TIMEOUT_MS)
    assert page.evaluate("window.__shapebreederCollection.model().vertices") <= 13524

    # OBJ from the export dialog, for trimesh as well.
    page.keyboard.press("e")
    dialog = page.get_by_role("dialog", name="Export")
    dialog.wait_for()
    assert "share this model first" in dialog.text_content(), "a file model on show cannot be baked by the server"
    page.keyboard.press("Escape")
    dialog.wait_for(state="hidden")
    page.keyboard.press("m")
    page.get_by_role("dialog", name="Models").get_by_role("button", name="Human (MakeHuman, CC0)").click()
    page.wait_for_function("() => window.__shapebreederCollection.model()?.id === 'human'", timeout=READY_TIMEOUT_MS)
    page.keyboard.press("e")
    dialog.wait_for()
    dialog.get_by_role("button", name="Make .obj").click()
    with page.expect_download() as info:
        dialog.locator("button[data-format='obj']", has_text="Save").click()
    obj = trimesh.load(io.BytesIO(info.value.path().read_bytes()), file_type="obj", force="mesh", process=False)
    assert len(obj.faces) == 27036
    no_errors(watched)


# --- names and keys -----------------------------------------------------------------------

UNNAMED = """() => [...document.querySelectorAll('dialog[open] button, dialog[open] input, dialog[open] select, #panel button')]
  .filter((e) => {
    const labelled = (e.labels && [...e.labels].some((l) => l.textContent.trim()))
      || (e.getAttribute('aria-label') || '').trim() || (e.tagName === 'BUTTON' && e.textContent.trim());
    return !labelled;
  }).map((e) => e.outerHTML.slice(0, 80))"""


def test_every_control_is_named_and_its_keys_are_in_the_help(watched: Watched, live_server):
    create_perturbation(live_server, "for the keys", "x * 0.5")
    page = start(watched, live_server)
    keys = {"Save…": "K", "Export…": "E", "Models…": "M", "Load model…": "O", "Gallery": "G", "Load perturbation…": "L"}
    for name, key in keys.items():
        control = page.get_by_role("button", name=name, exact=True)
        assert control.count() == 1, name
        assert control.get_attribute("aria-keyshortcuts") == key, name
    page.keyboard.press("?")
    help_text = page.get_by_role("dialog", name="Keyboard and mouse").text_content()
    for expected in ("Save the picked shape to the gallery", "Export its shader", "Download its mesh", "The gallery",
                     "Load a perturbation .json", "Pick a model", "Load a model file", "Share the model on show",
                     "In the gallery", "Seed the evolution with the item on show", "Copy the code"):  # fmt: skip
        assert expected in help_text, expected
    page.keyboard.press("?")

    page.keyboard.press("1")
    for open_key, title in (("g", "Gallery"), ("m", "Models"), ("k", "Save to the gallery"), ("e", "Export")):
        page.keyboard.press(open_key)
        dialog = page.get_by_role("dialog", name=title)
        try:
            dialog.wait_for(timeout=10_000)
        except Exception as error:
            where = page.evaluate("[document.activeElement.outerHTML.slice(0, 100), [...document.querySelectorAll('dialog[open]')].map((d) => d.id)]")
            raise AssertionError(f"{open_key} did not open {title}: focus and open dialogs {where}, errors {watched.page_errors} {watched.console_errors}, status {page.locator('#status').text_content()}") from error
        if title == "Gallery":
            open_item(page, "for the keys")
        assert page.evaluate(UNNAMED) == [], title
        page.keyboard.press("Escape")
        dialog.wait_for(state="hidden")
    no_errors(watched)
