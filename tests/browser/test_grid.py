"""The grid in a real browser: nine lit, distinct, animated deformations of one model.

Uses the ``browser`` (Debian's Chromium via Playwright) and ``live_server`` fixtures
of tests/browser/conftest.py. Pixels come from the canvas itself (readPixels in the
same task as the render), so captions and overlays do not count as drawn pixels.
"""

from __future__ import annotations

import base64
import itertools
import json
import os
import re
import shutil
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser

VIEWPORT = {"width": 900, "height": 900}
READY_TIMEOUT_MS = 90_000
# Console messages that are not our errors (see shared/BROWSER.md).
HARMLESS_CONSOLE = ("GPU stall due to ReadPixels",)
# A pixel is "drawn" when it is this far (sum of |ΔR|+|ΔG|+|ΔB|) from the background.
DRAWN_THRESHOLD = 24
# The view frames where all nine reach over the whole loop ("Frame the nine"): when one
# of them reaches twice the model's size, the others are drawn at half size; and
# without multisampling (this software rasteriser, renderQuality.ts) a thin limb
# covers fewer pixels. A blank cell is under 0.001.
MIN_DRAWN_FRACTION = 0.003
# Two cells differ when at least this fraction of their pixels differ noticeably.
MIN_DIFFERING_FRACTION = 0.002

READ_CANVAS = """() => {
  const sb = window.__shapebreeder;
  sb.renderOnce();
  const gl = document.getElementById('view').getContext('webgl2');
  const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
  const pixels = new Uint8Array(w * h * 4);
  gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  let text = '';
  for (let i = 0; i < pixels.length; i += 0x8000) {
    text += String.fromCharCode.apply(null, pixels.subarray(i, i + 0x8000));
  }
  return { w, h, data: btoa(text), cells: sb.cells(), background: sb.background };
}"""


@dataclass
class Watched:
    """A page and what went wrong on it."""

    page: object
    page_errors: list[str] = field(default_factory=list)
    console_errors: list[str] = field(default_factory=list)


def watch(context, also_harmless: tuple[str, ...] = ()) -> Watched:
    """A new page in ``context`` that records page errors and console errors that are ours."""
    page = context.new_page()
    result = Watched(page)
    page.on("pageerror", lambda error: result.page_errors.append(str(error)))

    def on_console(message) -> None:
        if message.type != "error" or any(text in message.text for text in HARMLESS_CONSOLE + also_harmless):
            return
        if "favicon" in (message.location or {}).get("url", "") and "404" in message.text:
            return
        result.console_errors.append(f"{message.text} ({message.location})")

    page.on("console", on_console)
    return result


@pytest.fixture
def watched(browser, live_server) -> Iterator[Watched]:
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    yield watch(context)
    context.close()


def open_grid(watched: Watched, base_url: str, hash_: str = "", params: dict | None = None) -> dict:
    """Open the page: with no hash, start an evolution through the Start dialog."""
    page = watched.page
    page.goto(f"{base_url}/{hash_}")
    # Pause the clock before the nine arrive: frames are then drawn on demand only.
    page.wait_for_function("() => window.__shapebreeder !== undefined")
    page.evaluate("window.__shapebreeder.setTime(1.0)")
    if not hash_:
        start_from_dialog(page, params or {})
    page.wait_for_function(
        "() => window.__shapebreeder?.ready === true || !document.getElementById('status')?.hidden "
        "&& document.getElementById('status')?.dataset.kind === 'error'",
        timeout=READY_TIMEOUT_MS,
    )
    status = page.locator("#status")
    assert page.evaluate("window.__shapebreeder.ready"), f"page shows an error: {status.text_content()}"
    page.evaluate("window.__shapebreeder.setTime(1.0)")
    return read_canvas(page)


def start_from_dialog(page, params: dict) -> None:
    """Fill the Start dialog's fields named in ``params`` (by their form names) and start."""
    dialog = page.locator("#start-dialog")
    dialog.wait_for(state="visible", timeout=READY_TIMEOUT_MS)
    for name, value in params.items():
        field = dialog.locator(f"[name='{name}']")
        if field.evaluate("e => e.tagName") == "SELECT":
            field.select_option(str(value))
        else:
            field.fill(str(value))
    dialog.get_by_role("button", name="Start evolution").click()


def canvas_size(page) -> tuple[int, int]:
    return tuple(page.evaluate("(() => { const c = document.getElementById('view'); return [c.clientWidth, c.clientHeight]; })()"))


def read_canvas(page) -> dict:
    shot = page.evaluate(READ_CANVAS)
    raw = np.frombuffer(base64.b64decode(shot["data"]), dtype=np.uint8)
    # readPixels starts at the bottom row; flip to the top-left origin of cells().
    image = raw.reshape(shot["h"], shot["w"], 4)[::-1, :, :3].astype(np.int16)
    crops = [image[c["y"] : c["y"] + c["h"], c["x"] : c["x"] + c["w"]] for c in shot["cells"]]
    return {"image": image, "cells": crops, "rects": shot["cells"], "background": np.array(shot["background"])}


def drawn_fraction(crop: np.ndarray, background: np.ndarray) -> float:
    return float((np.abs(crop - background).sum(axis=-1) > DRAWN_THRESHOLD).mean())


def differing_fraction(a: np.ndarray, b: np.ndarray) -> float:
    h, w = min(a.shape[0], b.shape[0]), min(a.shape[1], b.shape[1])
    return float((np.abs(a[:h, :w] - b[:h, :w]).sum(axis=-1) > DRAWN_THRESHOLD).mean())


def save_screenshot(page, tmp_path: Path) -> Path:
    path = tmp_path / "grid.png"
    page.screenshot(path=str(path))
    # SHAPEBREEDER_SCREENSHOT=/tmp/grid.png keeps a copy to look at.
    if target := os.environ.get("SHAPEBREEDER_SCREENSHOT"):
        shutil.copyfile(path, target)
    return path


def api(base_url: str, method: str, path: str, body: dict | None = None) -> dict:
    """The server's JSON answer to one request (the tests' own client)."""
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(base_url + path, data=data, method=method, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=120) as response:
        return json.load(response)


def shader_forms(individual: dict) -> list[dict]:
    """The parts of a shown individual that carry GLSL: itself, and its split when it
    has one (the grid draws the split, and the whole when the split fails)."""
    return [individual] + ([individual["split"]] if individual.get("split") else [])


def first_cell_as(text: str, whole: bool = False):
    """A route handler for the new evolution's POST: its first cell becomes ``text``
    (a uniform displacement), as the server would send it, framed as the rest pose.
    ``whole``: every cell without its split (drawn as the whole shader)."""
    from shapebreeder.api.evolutions import GRID_BOUNDS
    from shapebreeder.expr import glsl, validate_genome
    from shapebreeder.expr.parse import parse
    from shapebreeder.expr.tree import genome_text

    genome = validate_genome({"mode": "uniform", "trees": [parse(text)]})

    def handler(route) -> None:
        if route.request.method != "POST":
            return route.continue_()
        response = route.fetch()
        body = response.json()
        cut = glsl.split(genome, GRID_BOUNDS)
        body["shown"][0].update(genome=genome.to_json(), text=genome_text(genome), glsl=glsl.three_snippet(genome, GRID_BOUNDS),
                                split=None if cut is None else {"prepass": cut.prepass, "glsl": cut.snippet, "values": len(cut.terms)},
                                extent=None)
        if whole:
            for individual in body["shown"]:
                individual["split"] = None
        route.fulfill(response=response, body=json.dumps(body))

    return handler


def test_nine_distinct_lit_cells_sharing_one_geometry(watched: Watched, live_server, tmp_path):
    # A fixed seed: the engine judges look-alikes on the paper's sample grid, so an
    # unlucky random start can show two cells that look alike on the model itself.
    frame = open_grid(watched, live_server, params={"seed": 20261213})
    page = watched.page
    save_screenshot(page, tmp_path)

    rects = frame["rects"]
    width, height = canvas_size(page)
    # The panel sits above the grid in a square window, the history strip below it;
    # the grid takes the rest.
    strip = page.evaluate("document.getElementById('history').getBoundingClientRect().height")
    assert 50 <= strip <= 90, strip
    assert width == 900 and 600 <= height < 900 - strip, (width, height)
    assert len(rects) == 9
    assert all(r["w"] >= 290 and r["h"] >= height // 3 - 4 for r in rects), rects
    assert rects[0]["x"] == 0 and rects[0]["y"] == 0
    assert rects[8]["x"] + rects[8]["w"] == width and rects[8]["y"] + rects[8]["h"] == height

    fractions = [drawn_fraction(crop, frame["background"]) for crop in frame["cells"]]
    assert all(f > MIN_DRAWN_FRACTION for f in fractions), f"drawn fraction per cell: {fractions}"
    for (i, a), (j, b) in itertools.combinations(enumerate(frame["cells"]), 2):
        assert differing_fraction(a, b) > MIN_DIFFERING_FRACTION, f"cells {i + 1} and {j + 1} look the same"

    # A re-render at the same time is the same frame.
    again = read_canvas(page)
    assert np.array_equal(frame["image"], again["image"])

    evolution_id = page.evaluate("window.__shapebreeder.evolutionId")
    assert page.evaluate("location.hash") == f"#/evolution/{evolution_id}"
    evolution = page.evaluate(f"fetch('/api/evolutions/{evolution_id}').then(r => r.json())")
    captions = page.locator(".cell-caption").all_text_contents()
    assert captions == [individual["text"] for individual in evolution["shown"]]

    info = page.evaluate("window.__shapebreeder.info()")
    assert info["models"] == 1  # a cell's copy of the geometry adds only its time-free attribute
    split = [individual["split"] for individual in evolution["shown"] if individual["split"] is not None]
    # One copy per split cell, and the model's own while some cell (or the history strip) draws it.
    assert info["split"] == len(split) and len(split) <= info["geometries"] <= 1 + len(split)
    drawn = {(individual["split"] or individual)["glsl"] for individual in evolution["shown"]}
    assert info["programs"] == len(drawn)
    assert page.locator(".cell-error:visible").count() == 0
    assert watched.page_errors == []
    assert watched.console_errors == []


def test_a_software_rasteriser_draws_without_multisampling(browser, live_server):
    """Headless Chromium here draws WebGL on the CPU (SwiftShader), where 4x
    multisampling costs most of each frame: the page asks who draws and makes its
    context without it, at one device pixel per pixel even on a dense screen (a
    GPU keeps both)."""
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=2)
    watched = watch(context)
    page = watched.page
    open_grid(watched, live_server)
    assert page.evaluate("devicePixelRatio") == 2
    renderer = page.evaluate(
        "(() => { const gl = document.createElement('canvas').getContext('webgl2');"
        " const info = gl.getExtension('WEBGL_debug_renderer_info');"
        " return gl.getParameter(info.UNMASKED_RENDERER_WEBGL); })()"
    )
    assert "SwiftShader" in renderer  # shared/BROWSER.md's flags: this is what CI draws with
    quality = page.evaluate("window.__shapebreeder.info()")["quality"]
    assert quality["renderer"] == renderer
    assert quality["antialias"] is False and quality["multisampled"] is False
    assert quality["pixelRatio"] == 1
    # Diffuse shading: the standard material's specular term costs every covered pixel.
    assert quality["shading"] == "lambert"
    assert page.evaluate("window.__shapebreeder.info().materials") == ["MeshLambertMaterial"]
    # Drawn all the same: nine lit cells, no errors.
    frame = read_canvas(page)
    background = np.array(page.evaluate("window.__shapebreeder.background"), dtype=np.uint8)
    assert all(drawn_fraction(cell, background) > MIN_DRAWN_FRACTION for cell in frame["cells"])
    assert watched.page_errors == []
    context.close()


def test_time_moves_the_cells_that_use_it(watched: Watched, live_server):
    page = watched.page

    # A random first generation may not use t at all: make cell 1 use it.
    page.route("**/api/evolutions", first_cell_as("sin(y + t)"))
    before = open_grid(watched, live_server)
    page.evaluate("() => window.__shapebreeder.setTime(2.5)")
    after = read_canvas(page)
    texts = page.locator(".cell-caption").all_text_contents()
    for i, (a, b) in enumerate(zip(before["cells"], after["cells"])):
        if i == 0:
            assert differing_fraction(a, b) > MIN_DIFFERING_FRACTION, "cell 1 did not move with t"
        elif not re.search(r"\bt\b", texts[i]):
            assert np.array_equal(a, b), f"cell {i + 1} ({texts[i]}) moved without t"
    assert watched.page_errors == []


def test_hash_reopens_the_same_evolution(watched: Watched, live_server):
    first = open_grid(watched, live_server)
    page = watched.page
    evolution_id = page.evaluate("window.__shapebreeder.evolutionId")
    captions = page.locator(".cell-caption").all_text_contents()
    page.reload()
    again = open_grid(watched, live_server, f"#/evolution/{evolution_id}")
    assert page.evaluate("window.__shapebreeder.evolutionId") == evolution_id
    assert page.locator(".cell-caption").all_text_contents() == captions
    assert np.array_equal(first["image"], again["image"])
    assert watched.page_errors == []
    assert watched.console_errors == []


def test_unknown_evolution_shows_a_readable_error(watched: Watched, live_server):
    page = watched.page
    page.goto(f"{live_server}/#/evolution/no-such-evolution")
    status = page.locator("#status[data-kind='error']")
    status.wait_for(state="visible", timeout=READY_TIMEOUT_MS)
    assert "404" in status.text_content()
    assert page.evaluate("window.__shapebreeder.ready") is False
    assert watched.page_errors == []


def test_a_broken_shader_is_reported_in_its_cell_only(watched: Watched, live_server):
    page = watched.page

    def break_cell_five(route) -> None:
        if route.request.method != "POST":
            return route.continue_()
        response = route.fetch()
        body = response.json()
        for form in shader_forms(body["shown"][4]):
            form["glsl"] += "\nvec3 sb_broken() { return undefined_name; }\n"
        route.fulfill(response=response, body=json.dumps(body))

    page.route("**/api/evolutions", break_cell_five)
    frame = open_grid(watched, live_server)
    errors = page.locator(".cell-error")
    assert errors.nth(4).is_visible()
    assert "did not compile" in errors.nth(4).text_content()
    assert "undefined_name" in errors.nth(4).text_content()
    assert [errors.nth(i).is_visible() for i in range(9)].count(True) == 1
    fractions = [drawn_fraction(crop, frame["background"]) for crop in frame["cells"]]
    assert fractions[4] < 0.001, fractions
    assert all(f > MIN_DRAWN_FRACTION for i, f in enumerate(fractions) if i != 4), fractions
    assert watched.page_errors == []
    assert watched.console_errors == []


def test_grid_follows_the_window_size(watched: Watched, live_server):
    open_grid(watched, live_server)
    page = watched.page
    # Wider than tall: the panel moves beside the grid, the history strip below it.
    page.set_viewport_size({"width": 900, "height": 420})
    page.wait_for_function("() => document.getElementById('history').getBoundingClientRect().top"
                           " === window.__shapebreeder.cells()[8]?.y + window.__shapebreeder.cells()[8]?.h")
    strip = page.evaluate("document.getElementById('history').getBoundingClientRect().height")
    frame = read_canvas(page)
    width, height = canvas_size(page)
    assert height == 420 - strip and 600 <= width < 900, (width, height, strip)
    assert frame["image"].shape[:2] == (height, width)
    rects = frame["rects"]
    assert rects[8]["x"] + rects[8]["w"] == width
    assert all(abs(r["w"] - (width - 4) / 3) <= 1 and abs(r["h"] - (height - 4) / 3) <= 1 for r in rects), rects
    canvas = page.locator("#view").bounding_box()
    overlay = page.locator(".cell").nth(4).bounding_box()
    assert (overlay["x"] - canvas["x"], overlay["y"] - canvas["y"], overlay["width"], overlay["height"]) == (
        rects[4]["x"], rects[4]["y"], rects[4]["w"], rects[4]["h"]
    )
    fractions = [drawn_fraction(crop, frame["background"]) for crop in frame["cells"]]
    assert all(f > MIN_DRAWN_FRACTION for f in fractions), fractions
    assert watched.page_errors == []


def test_cells_split_at_time_draw_what_whole_shaders_draw(browser, live_server):
    """The grid computes a cell's time-free parts once per nine (glsl.split, a
    transform-feedback prepass: rendering/prepass.ts) and reads them per frame: the
    same frames, at several times, as a page given only the whole shaders."""
    evolution_id = api(live_server, "POST", "/api/evolutions", {"params": {"seed": 20261222}})["id"]
    for _ in range(8):  # bred a little: the nine grow time-free parts
        shown = api(live_server, "GET", f"/api/evolutions/{evolution_id}")["shown"]
        api(live_server, "POST", f"/api/evolutions/{evolution_id}/steps", {"picks": [shown[0]["id"]], "generations": 1})
    shown = api(live_server, "GET", f"/api/evolutions/{evolution_id}")["shown"]
    assert sum(individual["split"] is not None for individual in shown) >= 5

    def whole_only(route) -> None:
        if route.request.method != "GET":
            return route.continue_()
        response = route.fetch()
        body = response.json()
        for individual in body["shown"]:
            individual["split"] = None
        route.fulfill(response=response, body=json.dumps(body))

    pages = []
    for strip in (False, True):
        context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
        watched = watch(context)
        if strip:
            watched.page.route(f"**/api/evolutions/{evolution_id}", whole_only)
        open_grid(watched, live_server, f"#/evolution/{evolution_id}")
        pages.append((context, watched))
    (_, split), (_, whole) = pages
    assert split.page.evaluate("window.__shapebreeder.info()")["split"] == sum(i["split"] is not None for i in shown)
    assert whole.page.evaluate("window.__shapebreeder.info()")["split"] == 0
    for t in (0.0, 1.7, 6.3):
        frames = []
        for watched in (split, whole):
            watched.page.evaluate(f"window.__shapebreeder.setTime({t})")
            frames.append(read_canvas(watched.page))
        for i, (a, b) in enumerate(zip(frames[0]["cells"], frames[1]["cells"])):
            assert drawn_fraction(a, frames[0]["background"]) > MIN_DRAWN_FRACTION, f"cell {i + 1} at t = {t} is blank"
            assert differing_fraction(a, b) < 0.0005, f"cell {i + 1} at t = {t}: the split draws another shape"
    for context, watched in pages:
        assert watched.page_errors == [] and watched.console_errors == []
        context.close()


def test_a_cell_with_three_time_free_parts_draws_as_its_whole_shader(browser, live_server):
    """Three parts in sbStatic's x, y and z (a cell's attribute holds only those):
    cell 1 split and whole, the same nine around it (a seeded start), at two times."""
    text = "sin(x * y) * cos(t) + floor(z) * t + sqrt(x + z) * sin(t)"
    frames = {}
    for whole in (False, True):
        context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
        watched = watch(context)
        watched.page.route("**/api/evolutions", first_cell_as(text, whole=whole))
        open_grid(watched, live_server, params={"seed": 20261222})
        info = watched.page.evaluate("window.__shapebreeder.info()")
        assert (info["split"] == 0) == whole
        frames[whole] = []
        for t in (0.5, 4.2):
            watched.page.evaluate(f"window.__shapebreeder.setTime({t})")
            frames[whole].append(read_canvas(watched.page))
        assert watched.page_errors == [] and watched.console_errors == []
        context.close()
    for split, whole in zip(frames[False], frames[True]):
        assert drawn_fraction(split["cells"][0], split["background"]) > MIN_DRAWN_FRACTION
        assert differing_fraction(split["cells"][0], whole["cells"][0]) < 0.0005
