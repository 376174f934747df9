"""The page on a phone: a 390 x 844 touch screen (Playwright's has_touch, is_mobile).

Tap to pick, Next and Step; one finger orbits all nine, two pinch-zoom all nine (touches
through the DevTools protocol, as a phone's touch screen sends them); every dialog fits
the screen; nothing lies off screen sideways; a tap on a cut equation shows it whole.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from test_breeding import FAST, api, state, wait_idle
from test_grid import Watched, watch
from test_view import assert_nine_alike, open_evolution, view

pytestmark = pytest.mark.browser

PHONE = {"width": 390, "height": 844}


@pytest.fixture
def phone(browser, live_server) -> Iterator[Watched]:
    context = browser.new_context(viewport=PHONE, device_scale_factor=1, has_touch=True, is_mobile=True)
    yield watch(context)
    context.close()


def cell_centre(page, index: int) -> tuple[float, float]:
    canvas = page.locator("#view").bounding_box()
    rect = page.evaluate("window.__shapebreeder.cells()")[index]
    return canvas["x"] + rect["x"] + rect["w"] / 2, canvas["y"] + rect["y"] + rect["h"] * 0.4


def touch(page, moves: list[list[tuple[float, float]]]) -> None:
    """One gesture: ``moves`` is a list of frames, each the touch points' positions."""
    client = page.context.new_cdp_session(page)
    points = lambda frame: [{"x": x, "y": y, "id": i} for i, (x, y) in enumerate(frame)]  # noqa: E731
    client.send("Input.dispatchTouchEvent", {"type": "touchStart", "touchPoints": points(moves[0])})
    for frame in moves[1:]:
        client.send("Input.dispatchTouchEvent", {"type": "touchMove", "touchPoints": points(frame)})
    client.send("Input.dispatchTouchEvent", {"type": "touchEnd", "touchPoints": []})
    client.detach()


def off_screen(page) -> list[str]:
    return page.evaluate("""() => [...document.querySelectorAll('body *')].filter(e => {
        if (e.offsetParent === null && getComputedStyle(e).position !== 'fixed') return false;
        if (e.closest('#history') && e.id !== 'history') return false;  // the strip scrolls
        const r = e.getBoundingClientRect();
        return r.width > 0 && (r.right > innerWidth + 0.5 || r.left < -0.5);
      }).map(e => e.id || e.className || e.tagName).slice(0, 10)""")


def test_tap_next_and_step_on_a_phone(phone, live_server):
    page = phone.page
    evolution = api(live_server, "POST", "/api/evolutions", {"params": FAST})
    open_evolution(page, live_server, evolution["id"])
    assert page.evaluate("[document.documentElement.scrollWidth, innerWidth]") == [390, 390]
    assert off_screen(page) == []
    page.touchscreen.tap(*cell_centre(page, 4))
    assert state(page)["picks"] == [str(evolution["shown"][4]["id"])]
    page.locator("#next").tap()
    wait_idle(page, 1)
    # The pick survives into the new nine, still picked; a tap on another picks that too.
    shown = [i["id"] for i in state(page)["shown"]]
    kept = state(page)["picks"]
    other = next(i for i, id_ in enumerate(shown) if id_ not in kept)
    page.touchscreen.tap(*cell_centre(page, other))
    assert state(page)["picks"] == [*kept, shown[other]]
    page.locator("#step-count").fill("2")
    page.locator("#step").tap()
    wait_idle(page, 3)
    assert page.evaluate("document.documentElement.scrollWidth") <= 390
    assert phone.page_errors == [] and phone.console_errors == []


def test_one_finger_orbits_and_two_pinch_zoom_all_nine(phone, live_server):
    page = phone.page
    evolution = api(live_server, "POST", "/api/evolutions", {"params": FAST})
    open_evolution(page, live_server, evolution["id"])
    before = view(page)
    x, y = cell_centre(page, 4)
    touch(page, [[(x + dx, y)] for dx in range(0, 80, 8)])
    orbited = view(page)
    assert orbited["moved"] is True and state(page)["picks"] == [], "a drag is not a tap"
    assert_nine_alike(orbited)
    assert not np.allclose(orbited["position"], before["position"])
    distance = lambda pose: np.linalg.norm(np.subtract(pose["position"], pose["target"]))  # noqa: E731
    assert distance(orbited) == pytest.approx(distance(before), rel=1e-6), "an orbit keeps the distance"

    touch(page, [[(x - d, y), (x + d, y)] for d in range(10, 90, 8)])
    pinched = view(page)
    assert_nine_alike(pinched)
    assert distance(pinched) < distance(orbited) * 0.8, "spreading two fingers zooms all nine in"
    assert phone.page_errors == [] and phone.console_errors == []


def test_dialogs_fit_a_phone_and_a_tap_shows_a_whole_equation(phone, live_server):
    page = phone.page
    genome = {"mode": "uniform", "trees": [["add", ["mul", 0.125, ["sin", ["add", "x", "t"]]], ["mul", 0.25, ["cos", ["mul", "y", "z"]]]]]}
    evolution = api(live_server, "POST", "/api/evolutions", {"params": FAST, "seed_genome": genome})
    open_evolution(page, live_server, evolution["id"])
    long_cell = next(i for i, ind in enumerate(evolution["shown"]) if len(ind["text"]) > 30)
    caption = page.locator(".cell-caption").nth(long_cell)
    assert caption.evaluate("c => c.scrollWidth > c.clientWidth"), "the equation is cut on a phone"
    caption.tap()
    assert caption.evaluate("c => c.scrollWidth <= c.clientWidth && c.scrollHeight <= c.clientHeight + 1"), "shown whole"
    assert caption.evaluate("c => c.getBoundingClientRect().right <= innerWidth")
    caption.tap()
    assert caption.evaluate("c => c.scrollWidth > c.clientWidth"), "a second tap cuts it again"
    assert state(page)["picks"] == [], "a tap on the equation is not a pick"

    page.touchscreen.tap(*cell_centre(page, 0))
    assert len(state(page)["picks"]) == 1
    for opener, name in (("#start", "Start an evolution"), ("#help-button", "Keyboard and mouse"),
                         ("text=Save…", "Save to the gallery"), ("text=Export…", "Export"),
                         ("text=Models…", "Models"), ("text=Gallery", "Gallery")):
        page.locator(opener).first.tap()
        dialog = page.get_by_role("dialog", name=name)
        dialog.wait_for()
        box = dialog.bounding_box()
        assert box["x"] >= 0 and box["y"] >= 0, (name, box)
        assert box["x"] + box["width"] <= PHONE["width"] and box["y"] + box["height"] <= PHONE["height"], (name, box)
        assert page.evaluate("document.documentElement.scrollWidth") <= PHONE["width"], name
        assert dialog.evaluate("d => d.scrollWidth <= d.clientWidth"), f"{name} scrolls sideways"
        # Every control inside the window and of a usable size (found from outside: the
        # gallery's search box was 45 px wide, Export's "Unreal" tab off the edge).
        for control in dialog.locator("[role=tab], input[type=search]").all():
            where = control.bounding_box()
            assert where is not None and where["x"] + where["width"] <= PHONE["width"], (name, where)
            assert where["width"] >= 44, (name, where)
        if name == "Gallery":
            assert dialog.locator("input[type=search]").bounding_box()["width"] >= 200
        page.keyboard.press("Escape")
        dialog.wait_for(state="hidden")
    assert phone.page_errors == [] and phone.console_errors == []
