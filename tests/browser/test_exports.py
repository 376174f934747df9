"""Exports in a real browser: the Export dialog lists every file with what it is for and
which program opens it, states each file's size (and a print's folded faces) before it is
saved; the loop recorded as WebM and GIF (ffprobe counts the frames of one loop); and
three.js's GLTFLoader plays the animated GLB: frame k is the numpy bake at that t.
"""

from __future__ import annotations

import json
import re
import subprocess
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from consumers import need
from test_breeding import no_errors, start, state, watched  # noqa: F401 (fixture)
from test_grid import first_cell_as
from test_gallery import create_perturbation, open_gallery, open_item
from test_grid import READY_TIMEOUT_MS, Watched

from shapebreeder.bake import bake
from shapebreeder.export import glb_animation
from shapebreeder.expr import validate_genome
from shapebreeder.meshes import parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

pytestmark = pytest.mark.browser

THREE = Path(__file__).resolve().parents[2] / "web" / "node_modules" / "three"
FORMATS = ["glb", "obj", "glb-animation", "stl", "3mf", "webm", "gif"]


def open_export_for(page, live_server, name: str, text: str):
    create_perturbation(live_server, name, text)
    open_gallery(page)
    open_item(page, name)
    page.keyboard.press("e")
    dialog = page.get_by_role("dialog", name="Export")
    dialog.wait_for()
    return dialog


def make(page, dialog, fmt: str, timeout: float = READY_TIMEOUT_MS):
    dialog.locator(f"button[data-format='{fmt}']", has_text="Make").click()
    save = dialog.locator(f"button[data-format='{fmt}']", has_text="Save")
    save.wait_for(timeout=timeout)
    return save


def test_the_dialog_lists_every_file_and_states_its_size_and_folds(watched: Watched, live_server, tmp_path):
    page = start(watched, live_server)
    page.evaluate("window.__shapebreeder.setTime(3.0)")
    # (1, 1, 1) * -1.5 (x + y + z): a squash through the plane x + y + z = 0 turns faces over.
    dialog = open_export_for(page, live_server, "folds", "-1.5 * (x + y + z)")
    rows = dialog.locator(".export-file")
    assert rows.evaluate_all("rows => rows.map(r => r.dataset.format)") == FORMATS
    for text in rows.all_text_contents():
        assert any(program in text for program in ("Blender", "slicer", "PrusaSlicer", "VLC", "viewer")), text

    save = make(page, dialog, "3mf")
    label = save.text_content()
    with page.expect_download() as info:
        save.click()
    data = info.value.path().read_bytes()
    size = f"{len(data) / 1e3:.1f} KB" if len(data) < 1e6 else f"{len(data) / 1e6:.2f} MB"
    assert label == f"Save {info.value.suggested_filename} ({size})", label
    item = json.load(urllib.request.urlopen(f"{live_server}/api/perturbations?q=folds"))["items"][0]
    with urllib.request.urlopen(f"{live_server}/api/perturbations/{item['id']}/bake?format=3mf&t=3&model=human") as r:
        folded = int(r.headers["X-Shapebreeder-Folded-Faces"])
    assert folded > 0
    warning = dialog.locator(".export-file[data-format='3mf'] .export-file-warning")
    assert warning.is_visible() and f"{folded:,} faces fold through" in warning.text_content()

    make(page, dialog, "glb-animation")
    row_state = dialog.locator(".export-file[data-format='glb-animation'] .export-file-state").text_content()
    # The human at the default frames; nothing moves in t here, so one still target holds it.
    assert "KB" in row_state and "one loop, 61 frames in 1 morph target" in row_state, row_state
    page.screenshot(path=str(tmp_path / "export-dialog.png"))
    no_errors(watched)


@pytest.mark.parametrize("fmt, fps", [("webm", 2), ("gif", 1)])
def test_one_loop_recorded_from_the_grid_and_solo(watched: Watched, live_server, tmp_path, fmt, fps):
    ffprobe = need("ffprobe")
    # A random first nine may have no cell that moves visibly at 240 pixels (log(t)
    # creeps): make the first one a wave, so the loop's frames must differ.
    watched.page.route("**/api/evolutions", first_cell_as("1.5 * sin(y + t)"))
    page = start(watched, live_server)
    page.evaluate(f"window.__shapebreederCollection.setRecording({{ fps: {fps}, maxSize: 240 }})")
    if fmt == "gif":  # the solo view of a cell that moves in t
        moving = [i for i, cell in enumerate(state(page)["shown"]) if re.search(r"\bt\b", cell["text"])]
        assert moving, state(page)["shown"]
        page.keyboard.press(f"Shift+{moving[0] + 1}")
        page.wait_for_function(f"() => window.__shapebreeder.state().solo === {moving[0]}")
    page.keyboard.press("1")
    page.keyboard.press("e")
    dialog = page.get_by_role("dialog", name="Export")
    dialog.wait_for()
    save = make(page, dialog, fmt, timeout=180_000)
    with page.expect_download() as info:
        save.click()
    path = tmp_path / info.value.suggested_filename
    info.value.save_as(path)
    assert path.name.endswith(f"-{'grid' if fmt == 'webm' else 'solo'}-loop.{fmt}"), path.name
    probe = json.loads(subprocess.run(
        [ffprobe, "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=codec_name,width,height,nb_read_frames", "-show_entries", "format=duration", "-of", "json", str(path)],
        capture_output=True, text=True, timeout=120, check=True).stdout)
    stream = probe["streams"][0]
    # One loop: 20 s of the 1x clock, at fps frames a second.
    assert int(stream["nb_read_frames"]) == 20 * fps
    assert stream["codec_name"] == ("vp8" if fmt == "webm" else "gif")
    assert max(int(stream["width"]), int(stream["height"])) == 240
    assert float(probe["format"]["duration"]) == pytest.approx(20.0, abs=0.6)
    # The frames move: the first and some later one differ (any later one: a cell's
    # motion may come back near where it started at one moment of the loop).
    raw = subprocess.run([need("ffmpeg"), "-v", "error", "-i", str(path), "-vsync", "0", "-f", "rawvideo",
                          "-pix_fmt", "gray", "-"], capture_output=True, timeout=120, check=True).stdout
    frames = np.frombuffer(raw, np.uint8).reshape(20 * fps, -1).astype(int)
    changed = max(np.count_nonzero(np.abs(frames[0] - later) > 16) for later in frames[1:])
    assert changed > 0.002 * frames[0].size
    no_errors(watched)


def test_gltfloader_plays_the_animated_glb(browser, live_server):
    """three's GLTFLoader and AnimationMixer, from web/node_modules, on a page of their own."""
    genome = {"mode": "axes", "trees": [["sin", ["mul", "y", "t"]], ["mul", 0.3, ["cos", "t"]],
                                         ["mul", "x", ["sin", ["mul", 0.5, "t"]]]]}
    request = urllib.request.Request(f"{live_server}/api/bakes", method="POST", headers={"Content-Type": "application/json"},
                                     data=json.dumps({"genome": genome, "model": "bunny", "format": "glb-animation",
                                                      "frames": 21}).encode())
    data = urllib.request.urlopen(request).read()
    page = browser.new_page()
    files = {"/three.module.js": THREE / "build" / "three.module.js", "/three.core.js": THREE / "build" / "three.core.js"}

    def serve(route):
        path = "/" + route.request.url.split("/", 3)[3]
        if path == "/":
            body, kind = PAGE.encode(), "text/html"
        elif path == "/loop.glb":
            body, kind = data, "model/gltf-binary"
        elif path in files:
            body, kind = files[path].read_bytes(), "text/javascript"
        elif path.startswith("/addons/"):
            body, kind = (THREE / "examples" / "jsm" / path.removeprefix("/addons/")).read_bytes(), "text/javascript"
        else:
            return route.fulfill(status=404)
        route.fulfill(body=body, content_type=kind)

    page.route("http://three.test/**", serve)
    page.goto("http://three.test/")
    page.wait_for_function("() => window.ready === true || window.failed", timeout=60_000)
    assert page.evaluate("window.failed ?? null") is None
    mesh = parse_model(json.loads((SAMPLES_DIR / "bunny.json").read_text()))
    for k in (0, 5, 13, 20):
        seconds = 20 * k / 20
        positions = np.array(page.evaluate(f"window.positionsAt({seconds})")).reshape(-1, 3)
        expected = bake(validate_genome(genome), mesh, t=glb_animation.frame_times(21)[k]).vertices
        np.testing.assert_allclose(positions, expected, atol=2e-3, err_msg=f"frame {k}")
    page.close()


PAGE = """<!doctype html><script type="importmap">{"imports": {"three": "/three.module.js", "three/addons/": "/addons/"}}</script>
<script type="module">
import { AnimationMixer, LoopOnce, Vector3 } from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
try {
  const gltf = await new GLTFLoader().loadAsync('/loop.glb');
  const mesh = gltf.scene.getObjectByProperty('isMesh', true);
  const mixer = new AnimationMixer(gltf.scene);
  const action = mixer.clipAction(gltf.animations[0]);
  // Played once and held, so time 20 s shows the last frame (LoopRepeat shows frame 0 there).
  action.setLoop(LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  // The vertices three draws at file time s: the mixer sets the morph influences,
  // getVertexPosition applies them (as the vertex shader does).
  window.positionsAt = (seconds) => {
    mixer.setTime(seconds);
    const out = [], v = new Vector3();
    for (let i = 0; i < mesh.geometry.attributes.position.count; i++) {
      mesh.getVertexPosition(i, v);
      out.push(v.x, v.y, v.z);
    }
    return out;
  };
  window.ready = true;
} catch (error) {
  window.failed = String(error);
}
</script>"""


def test_gallery_cards_play_a_short_loop_on_hover(watched: Watched, live_server):
    create_perturbation(live_server, "hover wave", "sin(y * 2 + t) * 0.8")
    page = start(watched, live_server)
    open_gallery(page)
    card = page.locator(".gallery-card", has=page.locator(".gallery-name", has_text="hover wave")).first
    card.hover()
    page.wait_for_function("() => Number(document.querySelector('.gallery-hover')?.dataset.frames ?? 0) >= 2",
                           timeout=READY_TIMEOUT_MS)
    first = page.evaluate("document.querySelector('.gallery-hover').toDataURL()")
    page.wait_for_function("f => document.querySelector('.gallery-hover').toDataURL() !== f", arg=first,
                           timeout=READY_TIMEOUT_MS)
    page.mouse.move(0, 0)
    page.wait_for_function("() => document.querySelector('.gallery-hover') === null")
    assert card.locator("img.gallery-thumb, .gallery-thumb.none").count() == 1
    no_errors(watched)
