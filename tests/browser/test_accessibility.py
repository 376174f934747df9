"""Accessibility in a real browser: axe-core (npm, web/node_modules) on the page and in
every dialog finds no serious or critical violation; every control is reachable by
keyboard, and the focus stays inside an open dialog.

Uses the fixtures of conftest.py and the page helpers of test_breeding.py and test_view.py.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from test_breeding import FAST, api, click_cell, no_errors, state, wait_idle, watched  # noqa: F401 (fixture)
from test_view import open_evolution

pytestmark = pytest.mark.browser

AXE = Path(__file__).resolve().parents[2] / "web" / "node_modules" / "axe-core" / "axe.min.js"
GRAVE = ("serious", "critical")


def axe_violations(page, context: str = "document") -> list[str]:
    """Serious and critical axe-core violations in ``context`` (a selector or the document)."""
    if not AXE.is_file():
        pytest.fail(f"axe-core is not installed ({AXE}): run `cd web && npm ci`")
    if not page.evaluate("typeof window.axe !== 'undefined'"):
        # Through the DevTools protocol, so the page's CSP (no inline script) stays as it is.
        page.evaluate("(source) => { (0, eval)(source); return typeof window.axe; }", AXE.read_text())
    results = page.evaluate(
        """async (context) => {
          const root = context === 'document' ? document : document.querySelector(context);
          const result = await axe.run(root, { resultTypes: ['violations'] });
          return result.violations.map(v => ({ id: v.id, impact: v.impact, nodes: v.nodes.map(n => n.target.join(' ')), why: v.nodes[0]?.any[0]?.message ?? v.nodes[0]?.failureSummary ?? '' }));
        }""",
        context,
    )
    return [f"{v['id']} ({v['impact']}) at {', '.join(v['nodes'][:4])}: {v['why']}" for v in results if v["impact"] in GRAVE]


def open_dialog(page, key: str, name: str):
    page.keyboard.press(key)
    dialog = page.get_by_role("dialog", name=name)
    dialog.wait_for()
    return dialog


def close_dialog(page, dialog) -> None:
    page.keyboard.press("Escape")
    dialog.wait_for(state="hidden")


def test_axe_finds_nothing_serious_on_the_page_or_in_any_dialog(watched, live_server):
    page = watched.page
    genome = {"mode": "uniform", "trees": [["sin", "y"]]}
    parent = api(live_server, "POST", "/api/perturbations", {"name": "parent", "genome": genome})
    api(live_server, "POST", "/api/perturbations", {"name": "child", "genome": genome, "parent_id": parent["id"]})
    evolution = api(live_server, "POST", "/api/evolutions", {"params": FAST})
    api(live_server, "POST", f"/api/evolutions/{evolution['id']}/steps", {"picks": [evolution["shown"][0]["id"]]})
    open_evolution(page, live_server, evolution["id"])
    page.wait_for_function("() => document.querySelector('#history canvas') !== null", timeout=60_000)
    found = {"page": axe_violations(page)}

    dialog = open_dialog(page, "n", "Start an evolution")
    found["start"] = axe_violations(page)
    close_dialog(page, dialog)
    dialog = open_dialog(page, "?", "Keyboard and mouse")
    found["help"] = axe_violations(page)
    page.keyboard.press("?")
    dialog.wait_for(state="hidden")

    click_cell(page, 0)
    dialog = open_dialog(page, "k", "Save to the gallery")
    found["save"] = axe_violations(page)
    close_dialog(page, dialog)
    dialog = open_dialog(page, "e", "Export")
    found["export"] = axe_violations(page)
    close_dialog(page, dialog)
    dialog = open_dialog(page, "m", "Models")
    found["models"] = axe_violations(page)
    close_dialog(page, dialog)
    dialog = open_dialog(page, "g", "Gallery")
    page.wait_for_function("() => document.querySelectorAll('.gallery-lineage-step').length > 0", timeout=60_000)
    found["gallery"] = axe_violations(page)
    page.locator(".gallery-card", has=page.locator(".gallery-name", has_text="child")).first.click()
    page.wait_for_function("() => document.querySelector('.gallery-preview')?.dataset.drawn === 'true'", timeout=60_000)
    found["gallery item"] = axe_violations(page)
    close_dialog(page, dialog)
    bad = {where: v for where, v in found.items() if v}
    assert bad == {}, "\n".join(f"{where}: {v}" for where, v in bad.items())
    no_errors(watched)


FOCUSED = """() => {
  const a = document.activeElement;
  if (a === null || a === document.body) return null;
  return { id: a.id, tag: a.tagName, text: (a.getAttribute('aria-label') ?? a.textContent ?? '').trim().slice(0, 40),
           dialog: a.closest('dialog[open]')?.id ?? null };
}"""

CONTROLS = """() => [...document.querySelectorAll('#panel button, #panel input, #panel select, #view')]
  .filter(e => !e.disabled && e.offsetParent !== null && e.getAttribute('tabindex') !== '-1').map(e => e.id || e.textContent.trim())"""


def tab_through(page, presses: int, backwards: bool = False) -> list:
    seen = []
    for _ in range(presses):
        page.keyboard.press("Shift+Tab" if backwards else "Tab")
        seen.append(page.evaluate(FOCUSED))
    return seen


def test_every_control_is_reachable_by_keyboard_and_dialogs_keep_the_focus(watched, live_server):
    page = watched.page
    evolution = api(live_server, "POST", "/api/evolutions", {"params": FAST})
    api(live_server, "POST", f"/api/evolutions/{evolution['id']}/steps", {"picks": [evolution["shown"][0]["id"]]})
    open_evolution(page, live_server, evolution["id"])
    page.wait_for_function("() => document.querySelector('#history canvas') !== null", timeout=60_000)

    # Tab from the top reaches every enabled control of the panel, the grid and the history.
    controls = page.evaluate(CONTROLS)
    seen = tab_through(page, len(controls) + 12)
    reached = {f["id"] or f["text"] for f in seen if f is not None}
    missing = [c for c in controls if c not in reached]
    assert missing == [], f"not reached by Tab: {missing}"
    history_stops = [f for f in seen if f is not None and f["text"].startswith(("now", "Generation"))]
    assert history_stops, "the history strip is one stop in the tab order"
    # Arrows move along the strip, Enter goes there.
    page.locator("#history button[aria-current='step']").focus()
    page.keyboard.press("ArrowLeft")
    assert "Generation 0" in page.evaluate(FOCUSED)["text"] or page.evaluate("document.activeElement.dataset.generation") == "0"
    page.keyboard.press("Enter")
    wait_idle(page)
    assert state(page)["generation"] == 0
    # Space on a focused button presses it (and is not the page's Play/Pause).
    page.locator("#play").focus()
    playing = state(page)["playing"]
    page.keyboard.press("Space")
    assert state(page)["playing"] is not playing

    # Generation 0 shows its pick (cell 1) again: Save and Export take it.
    if state(page)["picks"] == []:
        click_cell(page, 0)
    assert len(state(page)["picks"]) == 1
    for key, name in (("n", "Start an evolution"), ("?", "Keyboard and mouse"), ("k", "Save to the gallery"),
                      ("e", "Export"), ("m", "Models"), ("g", "Gallery")):
        page.locator("#view").focus()
        page.keyboard.press(key)
        dialog = page.get_by_role("dialog", name=name)
        dialog.wait_for()
        dialog_id = dialog.get_attribute("id")
        for focused in tab_through(page, 8) + tab_through(page, 4, backwards=True):
            assert focused is not None and focused["dialog"] == dialog_id, f"{name}: the focus left the dialog for {focused}"
        page.keyboard.press("?" if key == "?" else "Escape")
        dialog.wait_for(state="hidden")
    no_errors(watched)
