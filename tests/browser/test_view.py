"""The person's view in a real browser: the nine framed by where they reach.

Uses the fixtures of conftest.py and the page helpers of test_breeding.py.
"""

from __future__ import annotations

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
