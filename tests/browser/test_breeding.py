"""The breeding screen in a real browser: start, pick, Next, Step, Back and branch,
reload, cameras, keys, errors, help, and that 50 generations leak nothing.

Uses the ``browser`` and ``live_server`` fixtures of conftest.py and the page helpers
of test_grid.py. The clock is paused before the first nine arrive (the page's test
hook), so frames are drawn on demand only: software WebGL is slow.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator


import numpy as np
import pytest
from playwright.sync_api import TimeoutError as PlaywrightTimeout
from test_grid import (
    MIN_DIFFERING_FRACTION,
    MIN_DRAWN_FRACTION,
    READY_TIMEOUT_MS,
    Watched,
    differing_fraction,
    drawn_fraction,
    api,
    read_canvas,
    shader_forms,
    start_from_dialog,
    watch,
)

pytestmark = pytest.mark.browser

VIEWPORT = {"width": 600, "height": 600}
# A fixed seed: a random start now and then showed a cell that draws nothing or
# fails for reasons of its own, and a test about another cell failed on it.
FAST = {"population": 20, "seed": 20261220}
IDLE = "() => window.__shapebreeder.ready === true && window.__shapebreeder.state().busy === null"


@pytest.fixture
def watched(browser, live_server) -> Iterator[Watched]:
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    # A refused request is shown on the page; the browser also logs it.
    yield watch(context, also_harmless=("Failed to load resource",))
    context.close()


# --- helpers ------------------------------------------------------------------------


def start(watched: Watched, base_url: str, params: dict = FAST):
    """Open the page, pause the clock, start an evolution from the dialog, wait for it."""
    page = watched.page
    page.goto(base_url + "/")
    page.wait_for_function("() => window.__shapebreeder !== undefined")
    page.evaluate("window.__shapebreeder.setTime(1.0)")
    start_from_dialog(page, params)
    wait_idle(page, 0)
    return page


def wait_idle(page, generation: int | None = None) -> dict:
    """Wait until no request runs (and the page shows ``generation``); return the state."""
    condition = IDLE if generation is None else f"{IDLE} && window.__shapebreeder.state().generation === {generation}"
    page.wait_for_function(condition, timeout=READY_TIMEOUT_MS)
    return state(page)


def state(page) -> dict:
    return page.evaluate("window.__shapebreeder.state()")


def cell_point(page, index: int, dx: float = 0.5, dy: float = 0.4) -> tuple[float, float]:
    """A point in cell ``index`` in page coordinates (default: a little above centre)."""
    canvas = page.locator("#view").bounding_box()
    rect = page.evaluate("window.__shapebreeder.cells()")[index]
    return canvas["x"] + rect["x"] + rect["w"] * dx, canvas["y"] + rect["y"] + rect["h"] * dy


def click_cell(page, index: int) -> None:
    page.mouse.click(*cell_point(page, index))


def picked_cells(page) -> list[int]:
    return page.evaluate("[...document.querySelectorAll('.cell')].flatMap((c, i) => c.classList.contains('picked') ? [i] : [])")


def step_requests(page) -> list[dict]:
    """Record the page's POST .../steps bodies into the returned list as they are sent."""
    sent: list[dict] = []
    page.on(
        "request",
        lambda request: sent.append(json.loads(request.post_data))
        if request.method == "POST" and request.url.endswith("/steps")
        else None,
    )
    return sent


def alter_step_response(page, change) -> None:
    """Let ``change(body)`` edit the body of every step response the page receives."""

    def handle(route) -> None:
        response = route.fetch()
        body = response.json()
        change(body)
        route.fulfill(response=response, body=json.dumps(body))

    page.route("**/api/evolutions/*/steps", handle)


def no_errors(watched: Watched) -> None:
    assert watched.page_errors == []
    assert watched.console_errors == []


# --- the loop ------------------------------------------------------------------------


def test_the_start_dialog_sends_the_parameters_and_shows_a_refusal(watched: Watched, live_server):
    params = {"population": 30, "mode": "axes", "crossover": 0.7, "mutation": 0.2, "depth_min": 2, "depth_max": 3,
              "fitness": "tree", "seed": 42}  # fmt: skip
    page = start(watched, live_server, params)
    first_id = state(page)["evolutionId"]
    record = api(live_server, "GET", f"/api/evolutions/{first_id}")["params"]
    assert {k: record[k] for k in ("population", "mode", "crossover", "mutation", "init_depth", "fitness", "seed")} == {
        "population": 30, "mode": "axes", "crossover": 0.7, "mutation": 0.2, "init_depth": [2, 3], "fitness": "tree",
        "seed": 42,
    }  # fmt: skip

    # A second start begins like the first (but with a fresh seed); a refusal is shown in the dialog.
    page.get_by_role("button", name="Start evolution").click()
    dialog = page.get_by_role("dialog", name="Start an evolution")
    assert dialog.get_by_label("Population").input_value() == "30"
    assert dialog.get_by_label("Mode").input_value() == "axes"
    assert dialog.get_by_label("Seed").input_value() == ""
    problem = {"title": "Invalid evolution parameters", "status": 422, "detail": "tournament: must be in 1..30, got 99"}
    page.route("**/api/evolutions", lambda route: route.fulfill(status=422, content_type="application/problem+json",
                                                                body=json.dumps(problem)))  # fmt: skip
    dialog.get_by_role("button", name="Start evolution").click()
    error = dialog.locator("#start-error")
    error.wait_for()
    assert "tournament: must be in 1..30, got 99" in error.text_content()
    dialog.get_by_role("button", name="Cancel").click()
    assert dialog.is_hidden()
    assert state(page)["evolutionId"] == first_id and len(state(page)["shown"]) == 9
    assert watched.page_errors == []


def test_next_breeds_from_two_picks_and_the_picks_survive(watched: Watched, live_server):
    page = start(watched, live_server)
    before = state(page)
    next_button = page.get_by_role("button", name="Next generation")
    assert next_button.is_disabled()
    click_cell(page, 0)
    click_cell(page, 2)
    assert state(page)["picks"] == [before["shown"][0]["id"], before["shown"][2]["id"]]
    assert picked_cells(page) == [0, 2]
    assert page.locator(".cell").nth(0).locator(".cell-badge").is_visible()
    assert page.locator("#pick-hint").text_content().startswith("2 picked")

    sent = step_requests(page)
    next_button.click()
    after = wait_idle(page, 1)
    assert sent == [{"picks": after["picks"], "generations": 1, "expected_version": 1}]
    assert page.locator("#generation").text_content() == "1"

    picked = {individual["id"]: individual["text"] for i, individual in enumerate(before["shown"]) if i in (0, 2)}
    shown = {individual["id"]: individual["text"] for individual in after["shown"]}
    for id_, text in picked.items():
        assert shown.get(id_) == text, f"pick {id_} ({text}) did not survive: {after['shown']}"
    assert sorted(after["picks"]) == sorted(picked)
    assert len(set(shown) - {individual["id"] for individual in before["shown"]}) >= 5, "the nine did not change"
    assert [after["shown"][i]["id"] for i in picked_cells(page)] == after["picks"]
    assert page.locator(".cell-caption").all_text_contents() == [individual["text"] for individual in after["shown"]]
    no_errors(watched)


def test_step_five_shows_progress_and_goes_five_on(watched: Watched, live_server):
    page = start(watched, live_server)
    page.keyboard.press("4")
    pick = state(page)["picks"]
    page.evaluate(
        """() => {
          window.__progress = [];
          new MutationObserver(() => {
            const bar = document.getElementById('progress');
            if (!bar.hidden) window.__progress.push(document.getElementById('progress-text').textContent);
          }).observe(document.getElementById('panel'), { subtree: true, childList: true, characterData: true, attributes: true });
        }"""
    )
    sent = step_requests(page)
    page.get_by_label("Generations to step").fill("5")
    page.get_by_role("button", name="Step generations").click()
    after = wait_idle(page, 5)
    progress = list(dict.fromkeys(page.evaluate("window.__progress")))
    assert progress == [f"{n} of 5 generations" for n in range(6)], progress
    assert [body["picks"] for body in sent] == [pick] * 5
    assert [body["generations"] for body in sent] == [1] * 5
    assert [body["expected_version"] for body in sent] == [1, 2, 3, 4, 5]
    assert page.locator("#progress").is_hidden()
    assert page.locator("#generation").text_content() == "5"
    assert after["picks"] == pick
    no_errors(watched)


def test_a_long_step_can_be_cancelled_between_requests(watched: Watched, live_server):
    page = start(watched, live_server)
    page.keyboard.press("1")
    # Click Cancel from the page as soon as the first request is answered.
    page.evaluate(
        """() => new MutationObserver((_, observer) => {
          if (/^50 of 1000/.test(document.getElementById('progress-text').textContent)) {
            document.getElementById('cancel').click();
            observer.disconnect();
          }
        }).observe(document.getElementById('panel'), { subtree: true, childList: true, characterData: true })"""
    )
    sent = step_requests(page)
    page.get_by_label("Generations to step").fill("1000")
    page.keyboard.press("Shift+Enter")
    after = wait_idle(page)
    assert [body["generations"] for body in sent] == [50] * len(sent)
    assert len(sent) in (1, 2), sent
    assert after["generation"] == 50 * len(sent)
    assert re.search(rf"Stopped after {after['generation']} of 1000 generations", page.locator("#status").text_content())
    no_errors(watched)


def test_keys_one_to_nine_pick_and_enter_breeds(watched: Watched, live_server):
    page = start(watched, live_server)
    before = state(page)
    page.locator("#view").focus()
    for key in "259":
        page.keyboard.press(key)
    page.keyboard.press("5")
    ids = [before["shown"][i]["id"] for i in (1, 8)]
    assert state(page)["picks"] == ids
    assert picked_cells(page) == [1, 8]
    page.keyboard.press("Enter")
    after = wait_idle(page, 1)
    assert sorted(after["picks"]) == sorted(ids)
    no_errors(watched)


def test_without_a_pick_breeding_is_disabled_and_says_why(watched: Watched, live_server):
    page = start(watched, live_server)
    sent = step_requests(page)
    for name in ("Next generation", "Step generations"):
        button = page.get_by_role("button", name=name)
        assert button.is_disabled()
        assert "Pick at least one" in button.get_attribute("title")
    assert "Pick at least one" in page.locator("#pick-hint").text_content()
    page.keyboard.press("Enter")
    page.wait_for_timeout(200)
    assert sent == [] and state(page)["generation"] == 0
    page.keyboard.press("3")
    assert page.get_by_role("button", name="Next generation").is_enabled()
    no_errors(watched)


def test_a_double_enter_sends_one_step(watched: Watched, live_server):
    page = start(watched, live_server)
    page.keyboard.press("1")
    sent = step_requests(page)
    # Two presses in one task: the second comes while the first request runs.
    page.evaluate(
        "() => { for (let i = 0; i < 2; i++) window.dispatchEvent(new KeyboardEvent('keydown', { key: 'Enter', bubbles: true })); }"
    )
    wait_idle(page, 1)
    page.get_by_role("button", name="Next generation").dblclick()
    wait_idle(page, 2)
    page.wait_for_timeout(300)
    assert len(sent) == 2, sent
    assert state(page)["generation"] == 2
    no_errors(watched)


def test_reload_and_another_browser_resume_the_same_generation_and_nine(watched: Watched, live_server, browser):
    page = start(watched, live_server)
    page.keyboard.press("2")
    page.keyboard.press("Enter")
    wait_idle(page, 1)
    page.keyboard.press("Enter")
    before = wait_idle(page, 2)
    cells = read_canvas(page)["cells"]
    url = page.url
    assert url.endswith(f"#/evolution/{before['evolutionId']}")

    page.reload()
    page.wait_for_function("() => window.__shapebreeder !== undefined")
    page.evaluate("window.__shapebreeder.setTime(1.0)")
    again = wait_idle(page, 2)
    assert again["evolutionId"] == before["evolutionId"]
    assert again["shown"] == before["shown"]
    assert again["picks"] == before["picks"], "a reload keeps the picks (sessionStorage)"
    # Cell by cell (see test_keys_orbit_and_zoom_all_nine: the strip's pictures share the renderer).
    assert all(differing_fraction(a, b) < MIN_DIFFERING_FRACTION for a, b in zip(cells, read_canvas(page)["cells"]))

    other = browser.new_context(viewport=VIEWPORT, device_scale_factor=1).new_page()
    try:
        other.goto(url)
        other.wait_for_function("() => window.__shapebreeder !== undefined")
        other.evaluate("window.__shapebreeder.setTime(1.0)")
        elsewhere = wait_idle(other, 2)
        assert elsewhere["shown"] == before["shown"]
        assert other.locator(".cell-caption").all_text_contents() == [i["text"] for i in before["shown"]]
    finally:
        other.context.close()
    no_errors(watched)


def test_back_shows_the_history_and_breeding_from_it_branches(watched: Watched, live_server):
    page = start(watched, live_server)
    old_id = state(page)["evolutionId"]
    page.keyboard.press("1")
    page.keyboard.press("Enter")
    wait_idle(page, 1)
    page.keyboard.press("Enter")
    wait_idle(page, 2)

    page.get_by_role("button", name="Back").click()
    back = wait_idle(page, 1)
    history = api(live_server, "GET", f"/api/evolutions/{old_id}/generations/1")
    assert [i["id"] for i in back["shown"]] == [i["id"] for i in history["shown"]]
    assert back["picks"] == history["picks"], "Back shows the picks made there"
    assert page.evaluate("location.hash") == f"#/evolution/{old_id}/generation/1"
    assert page.locator("#generation-note").is_visible()
    page.keyboard.press("Backspace")
    wait_idle(page, 0)
    assert page.get_by_role("button", name="Back").is_disabled()
    page.keyboard.press("f")
    wait_idle(page, 1)

    page.keyboard.press("9")
    page.keyboard.press("Enter")
    branched = wait_idle(page, 2)
    new_id = branched["evolutionId"]
    assert new_id != old_id
    assert page.evaluate("location.hash") == f"#/evolution/{new_id}"
    assert branched["latest"] == 2
    record = api(live_server, "GET", f"/api/evolutions/{new_id}")
    assert record["branched_from"] == old_id and record["generation"] == 2
    assert api(live_server, "GET", f"/api/evolutions/{old_id}")["generation"] == 2, "the old evolution is untouched"
    assert "Branched from generation 1" in page.locator("#status").text_content()
    # The browser's Back goes to the evolution it branched from, Forward to the branch,
    # and neither adds an entry (found from outside: after a branch, Back alternated
    # between the two runs for ever and Forward did nothing).
    entries = page.evaluate("history.length")
    page.go_back()
    page.wait_for_function(f"() => window.__shapebreeder.state().evolutionId === '{old_id}'")
    wait_idle(page, 1)
    assert page.evaluate("history.length") == entries
    page.go_forward()
    page.wait_for_function(f"() => window.__shapebreeder.state().evolutionId === '{new_id}'")
    wait_idle(page, 2)
    assert page.evaluate("location.hash") == f"#/evolution/{new_id}" and page.evaluate("history.length") == entries
    page.go_back()
    page.wait_for_function(f"() => window.__shapebreeder.state().evolutionId === '{old_id}'")
    no_errors(watched)


def test_a_failed_step_is_explained_and_leaves_the_screen_usable(watched: Watched, live_server):
    page = start(watched, live_server)
    page.keyboard.press("1")
    page.keyboard.press("3")
    before = state(page)
    problem = {"type": "about:blank", "title": "Invalid pick", "status": 422, "detail": "'zz' is not an individual on show"}
    page.route(
        "**/api/evolutions/*/steps",
        lambda route: route.fulfill(status=422, content_type="application/problem+json", body=json.dumps(problem)),
    )
    page.keyboard.press("Enter")
    page.locator("#status[data-kind='error']").wait_for()
    assert "Invalid pick: 'zz' is not an individual on show" in page.locator("#status").text_content()
    after = wait_idle(page, 0)
    assert after["picks"] == before["picks"] and after["shown"] == before["shown"]
    assert page.get_by_role("button", name="Next generation").is_enabled()
    page.unroute("**/api/evolutions/*/steps")
    page.get_by_role("button", name="Next generation").click()
    wait_idle(page, 1)
    assert page.locator("#status").is_hidden()
    assert watched.page_errors == []


def test_a_step_made_elsewhere_reloads_and_says_so(watched: Watched, live_server):
    page = start(watched, live_server)
    evolution = api(live_server, "GET", f"/api/evolutions/{state(page)['evolutionId']}")
    page.keyboard.press("1")
    # Another tab moves the evolution on; this page's step is then stale (409).
    api(live_server, "POST", f"/api/evolutions/{evolution['id']}/steps", {"picks": [evolution["shown"][0]["id"]], "generations": 3})
    page.keyboard.press("Enter")
    after = wait_idle(page, 3)
    assert "changed elsewhere" in page.locator("#status[data-kind='error']").text_content()
    assert [i["id"] for i in after["shown"]] == [i["id"] for i in api(live_server, "GET", f"/api/evolutions/{evolution['id']}")["shown"]]
    page.keyboard.press("Enter")
    wait_idle(page, 4)
    assert watched.page_errors == []


# --- cells ----------------------------------------------------------------------------


def test_a_shader_that_fails_to_compile_is_reported_in_its_cell(watched: Watched, live_server):
    page = start(watched, live_server)

    def break_cell_six(body) -> None:
        # Both forms: the grid draws the whole when its split fails (glsl.split).
        for form in shader_forms(body["shown"][5]):
            form["glsl"] += "\nvec3 sb_broken() { return undefined_name; }\n"

    alter_step_response(page, break_cell_six)
    page.keyboard.press("1")
    page.keyboard.press("Enter")
    wait_idle(page, 1)
    errors = page.locator(".cell-error")
    assert [errors.nth(i).is_visible() for i in range(9)] == [i == 5 for i in range(9)]
    assert "did not compile" in errors.nth(5).text_content() and "undefined_name" in errors.nth(5).text_content()
    frame = read_canvas(page)
    fractions = [drawn_fraction(crop, frame["background"]) for crop in frame["cells"]]
    assert fractions[5] < 0.001 and all(f > MIN_DRAWN_FRACTION for i, f in enumerate(fractions) if i != 5), fractions
    # The next generation has no broken shader: the message goes with it.
    page.unroute("**/api/evolutions/*/steps")
    page.keyboard.press("Enter")
    wait_idle(page, 2)
    assert page.locator(".cell-error:visible").count() == 0
    no_errors(watched)


def test_a_shape_that_collapses_to_nothing_says_so_in_its_cell(watched: Watched, live_server):
    page = start(watched, live_server)

    def collapse_cell_three(body) -> None:
        # Every vertex moved onto the origin: nothing left to draw.
        for form in shader_forms(body["shown"][2]):
            form["glsl"], count = re.subn(r"vec3 d = .*?;\n", "vec3 d = -p;\n", form["glsl"], count=1)
            assert count == 1

    alter_step_response(page, collapse_cell_three)
    page.keyboard.press("1")
    page.keyboard.press("Enter")
    wait_idle(page, 1)
    note = page.locator(".cell").nth(2).locator(".cell-note")
    note.wait_for(state="visible", timeout=20_000)
    assert "Nothing to see" in note.text_content()
    frame = read_canvas(page)
    blank = [drawn_fraction(crop, frame["background"]) == 0 for crop in frame["cells"]]
    assert blank[2]
    assert [page.locator(".cell").nth(i).locator(".cell-note").is_visible() for i in range(9)] == blank
    no_errors(watched)


def test_the_equation_can_be_copied(watched: Watched, live_server):
    page = start(watched, live_server)
    page.context.grant_permissions(["clipboard-read", "clipboard-write"])
    text = state(page)["shown"][1]["text"]
    page.get_by_role("button", name="Copy the equation of cell 2").click()
    assert page.evaluate("navigator.clipboard.readText()") == text
    assert page.locator(".cell").nth(1).locator(".cell-copy").text_content() == "Copied"
    assert page.locator(".cell-caption").nth(1).get_attribute("title") == text
    no_errors(watched)


# --- cameras and view ------------------------------------------------------------------


# After R the shared view is reset and framed at once; the nine cameras follow it at the next frame.
CAMERAS_FOLLOW = """() => { const v = window.__shapebreeder.view();
  return v.cameras.every((c) => [0, 1, 2].every((k) => Math.abs(c[k] - v.position[k]) < 1e-9)); }"""
CANVAS_SIZE = "() => { const c = document.getElementById('view'); return [c.width, c.height]; }"


def reset_view(page) -> None:
    page.keyboard.press("r")
    page.wait_for_function(CAMERAS_FOLLOW)
    page.evaluate("() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)))")


def test_a_drag_in_one_cell_turns_all_nine_and_picks_nothing(watched: Watched, live_server):
    page = start(watched, live_server)
    first = read_canvas(page)
    x, y = cell_point(page, 4)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 60, y + 10, steps=6)
    page.mouse.up()
    turned = read_canvas(page)
    for i, (a, b) in enumerate(zip(first["cells"], turned["cells"])):
        assert differing_fraction(a, b) > MIN_DIFFERING_FRACTION, f"cell {i + 1} did not turn"
    assert state(page)["picks"] == [], "the end of a drag is not a pick"

    # Wheel zooms all nine; R resets to the first view exactly.
    page.mouse.move(*cell_point(page, 0))
    page.mouse.wheel(0, -300)
    zoomed = read_canvas(page)
    assert all(differing_fraction(a, b) > MIN_DIFFERING_FRACTION for a, b in zip(turned["cells"], zoomed["cells"]))
    reset_view(page)
    assert all(differing_fraction(a, b) < MIN_DIFFERING_FRACTION for a, b in zip(first["cells"], read_canvas(page)["cells"]))
    no_errors(watched)


def test_keys_orbit_and_zoom_all_nine(watched: Watched, live_server):
    page = start(watched, live_server)
    first = read_canvas(page)
    size = page.evaluate(CANVAS_SIZE)
    pose = page.evaluate("window.__shapebreeder.view()")
    distance = lambda pose: np.linalg.norm(np.subtract(pose["position"], pose["target"]))  # noqa: E731
    for key in ("ArrowLeft", "w", "+", "-"):
        # Three presses, as a person holds a key: one step turns a small shape by a few
        # pixels, and without multisampling (renderQuality.ts) fewer of them change.
        for _ in range(3):
            page.keyboard.press(key)
        moved = read_canvas(page)
        # + comes closer and - goes back (found from outside: they were the wrong way round).
        if key == "+":
            assert distance(page.evaluate("window.__shapebreeder.view()")) < distance(pose) * 0.9
        if key == "-":
            assert distance(page.evaluate("window.__shapebreeder.view()")) > distance(pose) * 1.1
        assert all(differing_fraction(a, b) > MIN_DIFFERING_FRACTION for a, b in zip(first["cells"], moved["cells"])), key
        reset_view(page)
        now = page.evaluate("window.__shapebreeder.view()")
        assert np.allclose(now["position"], pose["position"]) and np.allclose(now["target"], pose["target"]), key
    # Back where it started: the same pose, and no cell apart by a visible step (not bit
    # for bit: the history strip's pictures are drawn by the same renderer between frames).
    back = read_canvas(page)
    # The grid kept its size: the history strip holds its height from the first nine on.
    assert page.evaluate(CANVAS_SIZE) == size
    assert all(differing_fraction(a, b) < MIN_DIFFERING_FRACTION for a, b in zip(first["cells"], back["cells"]))
    no_errors(watched)


def test_a_double_click_shows_one_cell_alone_and_escape_returns(watched: Watched, live_server):
    page = start(watched, live_server)
    width, height = page.evaluate("[document.getElementById('view').clientWidth, document.getElementById('view').clientHeight]")
    # Under load a software-rendered frame can hold the page past the double click's
    # window; a person would click again, and so does the test (three tries at most).
    for _ in range(3):
        page.mouse.dblclick(*cell_point(page, 4))
        try:
            page.wait_for_function("() => window.__shapebreeder.state().solo === 4", timeout=8000)
            break
        except PlaywrightTimeout:
            if state(page)["picks"]:
                click_cell(page, 4)  # a lone click picked it: take the pick back
    page.wait_for_function("() => window.__shapebreeder.state().solo === 4")
    cells = page.evaluate("window.__shapebreeder.cells()")
    assert cells[4] == {"x": 0, "y": 0, "w": width, "h": height}
    assert all(c["w"] == 0 for i, c in enumerate(cells) if i != 4)
    assert state(page)["picks"] == [], "a double-click leaves the pick as it was"
    assert page.get_by_role("button", name="Show all nine").is_visible()
    assert page.locator(".cell:visible").count() == 1
    frame = read_canvas(page)
    assert drawn_fraction(frame["cells"][4], frame["background"]) > MIN_DRAWN_FRACTION
    page.keyboard.press("Escape")
    page.wait_for_function("() => window.__shapebreeder.state().solo === null")
    assert page.locator(".cell:visible").count() == 9
    no_errors(watched)


def test_play_speed_time_and_amplitude(watched: Watched, live_server):
    page = start(watched, live_server)
    assert state(page)["playing"] is False
    page.get_by_role("button", name="Play").click()
    assert state(page)["playing"] is True
    page.keyboard.press("Space")
    assert state(page)["playing"] is False
    assert page.get_by_role("button", name="Play").is_visible()

    page.get_by_label("Speed").fill("2")
    assert page.locator("#speed-value").text_content() == "2.00×"
    page.get_by_label("Time").fill("3.5")
    assert page.locator("#time-value").text_content() == "3.5 s"

    # Amplitude 0: no displacement at all, so all nine are the same model.
    page.get_by_label("Amplitude").fill("0")
    flat = read_canvas(page)
    alike = [c for c in flat["cells"] if c.shape == flat["cells"][0].shape]
    assert len(alike) >= 2 and all(differing_fraction(alike[0], c) < 0.001 for c in alike[1:])
    page.get_by_label("Amplitude").fill("1")
    deformed = read_canvas(page)
    assert any(differing_fraction(a, b) > MIN_DIFFERING_FRACTION for a, b in zip(flat["cells"], deformed["cells"]))
    no_errors(watched)


# --- help and names -----------------------------------------------------------------------


def test_help_opens_with_question_mark_and_lists_the_shortcuts(watched: Watched, live_server):
    page = start(watched, live_server)
    page.keyboard.press("?")
    dialog = page.get_by_role("dialog", name="Keyboard and mouse")
    dialog.wait_for()
    text = dialog.text_content()
    for expected in ("Next generation", "Back to the previous generation", "Play or pause", "Orbit all nine",
                     "Reset the view", "That cell alone", "Right-drag", "Enter", "Backspace", "Esc"):  # fmt: skip
        assert expected in text, expected
    assert dialog.locator("kbd").count() >= 25
    page.keyboard.press("?")
    assert dialog.is_hidden()
    page.get_by_role("button", name="Help").click()
    dialog.wait_for()
    page.keyboard.press("Escape")
    assert dialog.is_hidden()
    no_errors(watched)


def test_every_control_has_an_accessible_name(watched: Watched, live_server):
    page = start(watched, live_server)
    for name in ("Start evolution", "Next generation", "Step generations", "Back", "Forward", "Play",
                 "Reset view", "Help"):  # fmt: skip
        assert page.get_by_role("button", name=name, exact=True).count() == 1, name
    for name in ("Speed", "Time", "Amplitude"):
        assert page.get_by_role("slider", name=name).count() == 1, name
    assert page.get_by_role("spinbutton", name="Generations to step").count() == 1
    unnamed = page.evaluate(
        """() => [...document.querySelectorAll('button, input, select')].filter((e) => {
          const labelled = (e.labels && [...e.labels].some((l) => l.textContent.trim()))
            || (e.getAttribute('aria-label') || '').trim() || (e.tagName === 'BUTTON' && e.textContent.trim());
          return !labelled;
        }).map((e) => e.outerHTML.slice(0, 80))"""
    )
    assert unnamed == []
    no_errors(watched)


# --- leaks ------------------------------------------------------------------------------


def test_fifty_generations_keep_programs_and_geometries_bounded(watched: Watched, live_server):
    watched.page.set_viewport_size({"width": 400, "height": 400})  # fewer pixels: faster frames
    page = start(watched, live_server)
    page.keyboard.press("1")
    counts = []
    for generation in range(1, 51):
        page.keyboard.press("Enter")
        wait_idle(page, generation)
        if generation % 10 == 0:
            counts.append(page.evaluate("window.__shapebreeder.info()"))
    # The model's geometry and at most one copy per cell (its time-free attribute), sharing one model's buffers.
    assert all(c["geometries"] <= 10 and c["models"] == 1 for c in counts), counts
    assert all(c["programs"] <= 9 for c in counts), counts
    shown = {i["id"] for i in state(page)["shown"]}
    assert len(shown) == 9
    no_errors(watched)


def test_a_cell_marked_not_like_this_goes_with_the_next_step(watched: Watched, live_server):
    page = start(watched, live_server)
    before = state(page)
    ids = [individual["id"] for individual in before["shown"]]
    marks = page.get_by_role("button", name=re.compile(r"^Not like this: cell \d$"))
    assert marks.count() == 9
    page.get_by_role("button", name="Not like this: cell 4").click()
    assert state(page)["rejects"] == [ids[3]]
    assert page.get_by_role("button", name="Not like this: cell 4").get_attribute("aria-pressed") == "true"
    assert "rejected" in (page.locator(".cell").nth(3).get_attribute("class") or "")
    # From the keyboard: V, then the cell's number; a marked cell picked loses its mark.
    page.locator("#view").focus()
    page.keyboard.press("v")
    page.keyboard.press("7")
    assert state(page)["rejects"] == [ids[3], ids[6]] and state(page)["picks"] == []
    page.keyboard.press("7")  # without V first: a pick, which takes the mark away
    assert state(page)["picks"] == [ids[6]] and state(page)["rejects"] == [ids[3]]
    assert page.get_by_role("button", name="Not like this: cell 7").get_attribute("aria-pressed") == "false"
    page.keyboard.press("1")
    assert "away from the one marked not like this" in page.locator("#pick-hint").text_content()
    sent = step_requests(page)
    page.keyboard.press("Enter")
    after = wait_idle(page, 1)
    assert sent == [{"picks": [ids[6], ids[0]], "rejects": [ids[3]], "generations": 1, "expected_version": 1}]
    assert after["rejects"] == [] and not page.locator(".cell.rejected").count()
    # The server kept the mark as the round's evidence (the API's own test reads the state).
    assert after["picks"] == [ids[6], ids[0]]
    page.keyboard.press("?")
    dialog = page.get_by_role("dialog", name="Keyboard and mouse")
    dialog.wait_for()
    assert "not like this" in (dialog.text_content() or "")
    no_errors(watched)


def test_the_bare_address_offers_to_go_on_with_the_last_run(watched: Watched, live_server):
    # Found from outside: a person who closed the tab could only get back through a
    # link they may not have kept.
    page = start(watched, live_server)
    first = state(page)["evolutionId"]
    page.keyboard.press("1")
    page.keyboard.press("Enter")
    wait_idle(page, 1)
    page.goto(live_server + "/")
    page.wait_for_function("() => window.__shapebreeder !== undefined")
    dialog = page.get_by_role("dialog", name="Start an evolution")
    dialog.wait_for()
    resume = dialog.get_by_role("button", name="Go on with your last run")
    assert "generation 1" in dialog.text_content()
    resume.click()
    dialog.wait_for(state="hidden")
    resumed = wait_idle(page, 1)
    assert resumed["evolutionId"] == first and page.evaluate("location.hash") == f"#/evolution/{first}"
    # With a run on show, the dialog (N) starts a new one and offers nothing to resume.
    page.keyboard.press("n")
    dialog.wait_for()
    assert resume.is_hidden()
    no_errors(watched)
