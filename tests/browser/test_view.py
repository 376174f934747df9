"""The person's view in a real browser: the nine framed by where they reach.

Uses the fixtures of conftest.py and the page helpers of test_breeding.py.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from test_breeding import FAST, api, cell_point, click_cell, no_errors, state, wait_idle, watched  # noqa: F401

pytestmark = pytest.mark.browser

# A shift of 30 on every axis, clamped to max_displacement: the pick leaves its cell
# unless the view follows it.
SHIFTED = {"mode": "uniform", "trees": [30.0]}


def open_evolution(page, base_url: str, evolution_id: str) -> dict:
    page.goto(f"{base_url}/#/evolution/{evolution_id}")
    page.wait_for_function("() => window.__shapebreeder !== undefined")
    page.evaluate("window.__shapebreeder.setTime(1.0)")
    return wait_idle(page)


def view(page) -> dict:
    page.evaluate("window.__shapebreeder.renderOnce()")
    return page.evaluate("window.__shapebreeder.view()")


def union_centre(shown: list[dict]) -> np.ndarray:
    low = np.min([i["extent"]["low"] for i in shown], axis=0)
    high = np.max([i["extent"]["high"] for i in shown], axis=0)
    return (low + high) / 2


def assert_nine_alike(pose: dict) -> None:
    cameras = np.array(pose["cameras"])
    assert cameras.shape == (9, 8)
    assert np.all(cameras == cameras[0]), "all nine cameras share one view"
    assert np.allclose(cameras[0][:3], pose["position"])


def test_the_view_frames_where_the_nine_reach_and_follows_new_generations(watched, live_server):
    page = watched.page
    evolution = api(live_server, "POST", "/api/evolutions", {
        "params": {**FAST, "seed": 4, "max_displacement": 8}, "seed_genome": SHIFTED})
    open_evolution(page, live_server, evolution["id"])
    first = view(page)
    centre = union_centre(evolution["shown"])
    assert np.allclose(first["target"], centre, atol=1e-3), (first["target"], centre)
    # The shift pulls the centre away from the model's own (the origin).
    assert np.linalg.norm(centre) > 1.0
    assert first["moved"] is False
    assert_nine_alike(first)

    # A pick (a click) is not a move: the next generation is framed anew.
    click_cell(page, 0)
    assert view(page)["moved"] is False
    page.keyboard.press("Enter")
    wait_idle(page, 1)
    latest = api(live_server, "GET", f"/api/evolutions/{evolution['id']}")
    second = view(page)
    assert np.allclose(second["target"], union_centre(latest["shown"]), atol=1e-3)

    # After a drag the person's view stays across a generation, until Z frames it.
    x, y = cell_point(page, 4)
    page.mouse.move(x, y)
    page.mouse.down()
    page.mouse.move(x + 50, y + 20, steps=5)
    page.mouse.up()
    dragged = view(page)
    assert dragged["moved"] is True and dragged["position"] != second["position"]
    assert_nine_alike(dragged)
    click_cell(page, 1)
    page.keyboard.press("Enter")
    wait_idle(page, 2)
    kept = view(page)
    assert kept["position"] == dragged["position"] and kept["target"] == dragged["target"]
    page.keyboard.press("z")
    framed = view(page)
    latest = api(live_server, "GET", f"/api/evolutions/{evolution['id']}")
    assert framed["moved"] is False
    assert np.allclose(framed["target"], union_centre(latest["shown"]), atol=1e-3)
    # Z keeps the direction the person turned to, and only fits the distance.
    turned = np.subtract(dragged["position"], dragged["target"])
    now = np.subtract(framed["position"], framed["target"])
    assert np.allclose(turned / np.linalg.norm(turned), now / np.linalg.norm(now), atol=1e-6)

    # The button does the same, and the help lists the key.
    page.keyboard.press("ArrowLeft")
    assert view(page)["moved"] is True
    page.get_by_role("button", name="Frame nine").click()
    assert view(page)["moved"] is False
    page.keyboard.press("?")
    assert "Frame the nine" in page.locator("#help-dialog").inner_text()
    no_errors(watched)


# --- the history strip ----------------------------------------------------------------


def tiles(page) -> list[dict]:
    return page.evaluate("""[...document.querySelectorAll('#history button')].map(b => ({
        fork: b.classList.contains('history-fork'), generation: b.dataset.generation === undefined ? null : Number(b.dataset.generation),
        evolution: b.dataset.evolution ?? null, current: b.getAttribute('aria-current') === 'step',
        picture: b.querySelector('canvas') !== null,
        label: b.getAttribute('aria-label') ?? [...b.childNodes].filter(n => n.getAttribute?.('aria-hidden') !== 'true').map(n => n.textContent).join('').trim()}))""")


def wait_pictures(page, count: int) -> None:
    page.wait_for_function(f"() => document.querySelectorAll('#history canvas.history-picture').length >= {count}", timeout=60_000)


def test_the_history_strip_shows_each_generations_picks_and_a_branch_as_a_fork(watched, live_server):
    page = watched.page
    root = api(live_server, "POST", "/api/evolutions", {"params": {**FAST, "seed": 8}})
    current = root
    for k in range(3):
        picks = [current["shown"][k]["id"]] + ([current["shown"][k + 1]["id"]] if k == 1 else [])
        current = api(live_server, "POST", f"/api/evolutions/{root['id']}/steps", {"picks": picks})
    branch = api(live_server, "POST", f"/api/evolutions/{root['id']}/branches", {"generation": 2})
    api(live_server, "POST", f"/api/evolutions/{branch['id']}/steps", {"picks": [branch["shown"][5]["id"]]})
    open_evolution(page, live_server, branch["id"])
    wait_pictures(page, 3)
    strip = tiles(page)
    # Oldest first: the parent's 0 and 1, the fork, the branch's 2 and its latest 3.
    assert [t["fork"] for t in strip] == [False, False, True, False, False]
    assert [t["generation"] for t in strip if not t["fork"]] == [0, 1, 2, 3]
    assert [t["evolution"] for t in strip if not t["fork"]] == [root["id"]] * 2 + [branch["id"]] * 2
    assert [t["picture"] for t in strip] == [True, True, False, True, False], "a picture per generation with picks"
    assert strip[-1]["current"] and "latest" in strip[-1]["label"]
    history = api(live_server, "GET", f"/api/evolutions/{root['id']}/generations/1")
    picked = [i["text"] for i in history["shown"] if i["id"] in history["picks"]]
    assert strip[1]["label"] == "Generation 1: picked " + "; ".join(picked)
    assert page.locator("#history .history-more").first.text_content() == "+1"

    # Pictures are drawn once: marked ones stay as they are when the strip changes.
    page.evaluate("document.querySelectorAll('#history canvas').forEach(c => c.dataset.mark = 'kept')")
    frames = page.evaluate("window.__shapebreeder.state().generation")
    # Until the parent's lineage answers, the branch's strip is on screen: not to be clicked (found from outside).
    held = []
    page.route("**/api/evolutions/*/generations", held.append)
    page.locator("#history button[data-generation='0']").click()
    page.wait_for_function("() => document.querySelector('#history .history-list').inert")
    for _ in range(200):  # the held request reaches its handler while the page is waited on
        if held:
            break
        page.wait_for_timeout(50)
    assert held, "the lineage was asked for"
    assert page.locator("#history .history-list.stale").count() == 1
    for route in held:
        route.continue_()
    page.unroute("**/api/evolutions/*/generations", held.append)
    wait_idle(page)
    page.wait_for_function("() => !document.querySelector('#history .history-list').inert")
    assert state(page)["evolutionId"] == root["id"] and state(page)["generation"] == 0
    strip = tiles(page)
    assert [t["generation"] for t in strip] == [0, 1, 2, 3], "the parent's own line, no fork"
    assert strip[0]["current"]
    # Drawn again, a tile keeps its "+1" (it had been on the newest-drawn tile only: found from outside).
    assert page.locator(f"#history button[data-evolution='{root['id']}'][data-generation='1'] .history-more").all_text_contents() == ["+1"]
    page.locator("#history button[data-generation='2']").click()
    wait_idle(page)
    assert state(page)["generation"] == 2 and frames == 3
    # From the keyboard: the focus stays on the tile now on show (found from outside:
    # it fell to the page, so the next Tab started again from the top).
    page.locator("#history button[data-generation='2']").focus()
    page.keyboard.press("ArrowLeft")
    page.keyboard.press("Enter")
    page.wait_for_function("() => window.__shapebreeder.state().generation === 1")
    wait_idle(page)
    page.wait_for_function("() => document.activeElement?.matches(\"#history button[data-generation='1']\")")
    page.goto(f"{live_server}/#/evolution/{branch['id']}")
    wait_idle(page)
    page.locator("#history .history-fork").click()
    wait_idle(page)
    assert state(page)["evolutionId"] == root["id"] and state(page)["generation"] == 3
    no_errors(watched)


def test_the_grid_keeps_its_size_while_the_history_loads(watched, live_server):
    """The strip holds its height from the first nine on: a slow lineage answer
    (held back 1.5 s here) must not shrink the grid under a first look or click."""
    page = watched.page
    evolution = api(live_server, "POST", "/api/evolutions", {"params": {**FAST, "seed": 10}})
    current = evolution
    for _ in range(3):
        current = api(live_server, "POST", f"/api/evolutions/{evolution['id']}/steps", {"picks": [current["shown"][0]["id"]]})

    def slow(route):
        time.sleep(1.5)
        route.continue_()

    page.route(f"**/api/evolutions/{evolution['id']}/generations", slow)
    size = "(() => { const c = document.getElementById('view'); const h = document.getElementById('history');" \
           " return [c.clientWidth, c.clientHeight, h.hidden, h.offsetHeight]; })()"
    page.goto(f"{live_server}/#/evolution/{evolution['id']}")
    page.wait_for_function("() => window.__shapebreeder !== undefined && window.__shapebreeder.ready === true")
    first = page.evaluate(size)
    assert first[2] is False, "the strip is shown with the first nine"
    wait_pictures(page, 2)
    assert len(tiles(page)) == 4
    assert page.evaluate(size) == first, "the grid and the strip kept their sizes"
    no_errors(watched)


def test_a_long_run_scrolls_and_draws_only_what_is_in_view(watched, live_server):
    page = watched.page
    evolution = api(live_server, "POST", "/api/evolutions", {"params": {**FAST, "seed": 9}})
    current = evolution
    for _ in range(40):
        current = api(live_server, "POST", f"/api/evolutions/{evolution['id']}/steps", {"picks": [current["shown"][0]["id"]]})
    open_evolution(page, live_server, evolution["id"])
    wait_pictures(page, 3)
    page.wait_for_timeout(1500)
    scroll = page.evaluate("(() => { const h = document.getElementById('history'); return [h.scrollWidth, h.clientWidth, h.scrollLeft]; })()")
    assert scroll[0] > scroll[1] * 2, "forty tiles do not fit: the strip scrolls"
    assert scroll[2] >= scroll[0] - scroll[1] - 2, "scrolled to the newest, last"
    assert len(tiles(page)) == 41
    drawn = page.locator("#history canvas").count()
    assert 3 <= drawn < 30, f"{drawn} pictures drawn: only those near the view"
    page.evaluate("document.getElementById('history').scrollLeft = 0")
    page.wait_for_function("() => document.querySelector('#history button[data-generation=\"0\"] canvas') !== null", timeout=60_000)
    assert page.locator("#history canvas").count() > drawn
    no_errors(watched)


def test_a_gallery_card_shows_its_lineage(watched, live_server):
    page = watched.page
    genome = {"mode": "uniform", "trees": [["sin", "y"]]}
    grand = api(live_server, "POST", "/api/perturbations", {"name": "grandparent", "genome": genome})
    parent = api(live_server, "POST", "/api/perturbations", {"name": "parent", "genome": genome, "parent_id": grand["id"]})
    api(live_server, "POST", "/api/perturbations", {"name": "child", "genome": genome, "parent_id": parent["id"]})
    open_evolution(page, live_server, api(live_server, "POST", "/api/evolutions", {"params": FAST})["id"])
    page.keyboard.press("g")
    card = page.locator(".gallery-card", has=page.locator(".gallery-name", has_text="child")).first
    card.wait_for()
    lineage = card.locator(".gallery-lineage")
    page.wait_for_function("() => [...document.querySelectorAll('.gallery-lineage')].some(l => l.querySelectorAll('.gallery-lineage-step').length === 2)", timeout=60_000)
    steps = lineage.locator(".gallery-lineage-step")
    assert steps.count() == 2
    assert [steps.nth(i).get_attribute("title") for i in range(2)] == [f"#{grand['id']} grandparent", f"#{parent['id']} parent"]
    no_errors(watched)


def test_a_short_window_scrolls_rather_than_squeezing_the_nine(watched, live_server):
    # Found from outside: at 500 x 400 the stacked controls left the grid 32 px high.
    page = watched.page
    evolution = api(live_server, "POST", "/api/evolutions", {"params": {**FAST, "seed": 12}})
    page.set_viewport_size({"width": 500, "height": 400})
    open_evolution(page, live_server, evolution["id"])
    wait_idle(page)
    height, scroll = page.evaluate("[document.getElementById('view').clientHeight, document.documentElement.scrollHeight]")
    assert height >= 200 and scroll > 400, (height, scroll)
    no_errors(watched)
