"""Benchmark: the breeding screen's grid against plain three.js, and Next generation.

Run alone: ``.venv/bin/python bench/render.py`` (``--quick`` for a smoke run).
Needs the built front end (``cd web && npm run build``) and /usr/bin/chromium.

In one headless Chromium (software WebGL, shared/BROWSER.md's flags), against a
server this script starts on a fresh SQLite database, with one evolution (seed 1) on
the default model (the human):

(a) frames per second of web/bench.html: plain three.js drawing the same mesh nine
    times in the same viewports, one material with a fixed trivial displacement;
(b) frames per second of the app's grid animating that evolution's nine, with each
    of the nine displacements replaced by (a)'s trivial one plus a different tiny
    constant, so the nine stay nine programs: the app's own cost (nine programs,
    compile checks, visibility queries, overlays, panel) on the same pixels as (a).
    The ratio (b) / (a) is the figure with the target (>= 0.8);
(c) the same grid with the evolution's own nine, for information: a random shape
    that covers more of its cell costs more pixels on a software rasteriser;
(d) "Next generation" to the new nine on screen, split into the request, the shader
    compile and the first frame (the page's own performance.now() marks, exposed
    as window.__shapebreeder.timings).
(e) with ``--generations N``: the grid with the nine of other evolutions (seed 1
    too) bred N generations by seeded people picking at random (``--evolutions``,
    default 3: one random picker breeds one family of shapes, and how many pixels
    that family covers decides much of the figure), against (c) at generation 0:
    trees grow with the picks, and so does the vertex shader's work. Frames are
    counted once the history strip has drawn its pictures (STRIP_DRAWN).
(f) with ``--generations N``: (e) against (c) on the same pixels: each of the nine
    computes its own shader for every vertex (what depends on time; the rest once per
    nine, glsl.split), but its displacement is multiplied by a
    uniform the page leaves at 0, so every cell draws the rest pose. (e) / (c) is
    what a person sees; (f) is the shaders' share of it, apart from the bred shapes'
    pixels (a software rasteriser pays for every pixel a long streak covers).

The machine may be shared: each figure is the median of a few rounds, and the
rounds alternate (a), (b), (c) (and (e)) so that a change in load hits all three alike.
The server serves only / and /assets/, so bench.html (built beside index.html) is
handed to the browser from disk by Playwright; its scripts come from the server.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
STATIC = ROOT / "shapebreeder" / "static"
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = [
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
]
VIEWPORT = {"width": 900, "height": 900}
RATIO_TARGET = 0.8
# The first tree's function, one line or with locals (glsl.tree_function): its body has no braces.
SB_F0 = re.compile(r"(float sb_f0\(float x, float y, float z, float t\) \{)[^}]*\}")
# The line that scales the displacement (glsl.displacement_function).
SCALED = "vec3 d = sb_amplitude * "

FRAMES = "(hooks) => window[hooks].frames"
# The history strip draws a picture for each generation in view, through the grid's
# renderer, one per task after the page opens (ui/historyStrip.ts): seconds of
# compiles and read-backs at generation 30, none at 0. Frames are counted after it.
STRIP_DRAWN = """() => {
  const strip = document.getElementById('history');
  if (strip === null) return true;
  const box = strip.getBoundingClientRect();
  return [...strip.querySelectorAll('.history-tile:not(.latest)')].every((tile) => {
    const r = tile.getBoundingClientRect();
    return !(r.right > box.left && r.left < box.right) || tile.querySelector('.history-blank') === null;
  });
}"""
CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def gpu_processes() -> list[int]:
    """Chromium's GPU processes: where SwiftShader draws, on the CPU."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                command = (entry / "cmdline").read_bytes()
            except OSError:
                continue
            if b"chrom" in command and b"--type=gpu-process" in command:
                found.append(int(entry.name))
    return found


def cpu_seconds(pids: list[int]) -> float:
    total = 0.0
    for pid in pids:
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        total += (int(fields[11]) + int(fields[12])) / CLOCK_TICKS  # utime + stime
    return total


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(folder: Path) -> tuple[subprocess.Popen, str]:
    port = free_port()
    log = open(folder / "server.log", "wb")
    process = subprocess.Popen(
        [sys.executable, "-m", "shapebreeder", "serve", "--dev", "--port", str(port),
         "--database", f"sqlite:///{folder / 'bench.sqlite3'}"],
        stdout=log, stderr=subprocess.STDOUT, cwd=ROOT,
    )  # fmt: skip
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            with urllib.request.urlopen(url + "/api/health", timeout=2):
                return process, url
        except OSError:
            if process.poll() is not None or time.monotonic() > deadline:
                process.kill()
                sys.exit("server did not start:\n" + (folder / "server.log").read_text(errors="replace")[-2000:])
            time.sleep(0.2)


def create_evolution(url: str) -> str:
    request = urllib.request.Request(
        url + "/api/evolutions", method="POST", data=json.dumps({"params": {"seed": 1}}).encode(),
        headers={"Content-Type": "application/json"},
    )  # fmt: skip
    with urllib.request.urlopen(request, timeout=60) as response:
        return json.load(response)["id"]


def api(url: str, method: str, path: str, body: dict | None = None) -> dict:
    request = urllib.request.Request(url + path, method=method, data=None if body is None else json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})  # fmt: skip
    with urllib.request.urlopen(request, timeout=120) as response:
        return json.load(response)


def breed(url: str, evolution_id: str, generations: int, seed: int = 1) -> None:
    """Step the evolution ``generations`` times, one generation per step, each
    time picking one of the nine at random (a seeded person): its trees grow
    with the picks as a person's do."""
    rng = random.Random(seed)
    for _ in range(generations):
        shown = api(url, "GET", f"/api/evolutions/{evolution_id}")["shown"]
        api(url, "POST", f"/api/evolutions/{evolution_id}/steps", {"picks": [rng.choice(shown)["id"]], "generations": 1})


def operations(url: str, evolution_id: str) -> list[tuple[int, int]]:
    """GLSL operations per vertex of each of the nine shown (glsl.operations): the
    whole tree's, and what the grid computes every frame (the split's, glsl.split)."""
    from shapebreeder.expr import glsl

    shown = api(url, "GET", f"/api/evolutions/{evolution_id}")["shown"]
    return [(glsl.operations(i["glsl"]), glsl.operations((i.get("split") or i)["glsl"])) for i in shown]


def describe_operations(ops: list[tuple[int, int]]) -> str:
    whole, frame = [w for w, _ in ops], [f for _, f in ops]
    return (f"GLSL operations per vertex, median {statistics.median(whole):.0f} (max {max(whole)}), "
            f"per frame {statistics.median(frame):.0f} (max {max(frame)})")


def answer_changed(route, change) -> None:
    """Answer a GET of the evolution with ``change(i, individual)`` done to each of the nine."""
    if route.request.method != "GET":
        return route.continue_()
    response = route.fetch()
    body = response.json()
    for i, individual in enumerate(body["shown"]):
        change(i, individual)
    route.fulfill(response=response, body=json.dumps(body))


def trivial_nine(route) -> None:
    """Each displacement made (a)'s trivial one."""

    def change(i: int, individual: dict) -> None:
        individual["glsl"], count = SB_F0.subn(rf"\g<1> return 0.3 * sin(y + t) + {i + 1}.0e-6; }}", individual["glsl"])
        assert count == 1, individual["glsl"]
        individual["split"] = None  # (a)'s displacement has no time-free part

    answer_changed(route, change)


def still_nine(route) -> None:
    """Each displacement multiplied by a uniform that nothing sets (WebGL starts it
    at 0): the tree is still computed for every vertex, since the compiler cannot
    know the factor, but every cell is the rest pose, framed as the rest pose (no
    extents), so both generations draw the same pixels."""

    def change(_: int, individual: dict) -> None:
        for form in (individual, individual.get("split") or {}):  # the split is what the grid draws
            if "glsl" in form:
                assert form["glsl"].count(SCALED) == 1, form["glsl"]
                form["glsl"] = "uniform float sbZero;\n" + form["glsl"].replace(SCALED, "vec3 d = sbZero * sb_amplitude * ")
        individual["extent"] = None

    answer_changed(route, change)


def app_page(browser, url: str, evolution_id: str, scale: float, trivial: bool = False, still: bool = False):
    """``scale``: device pixels per CSS pixel; below 1 the same page is drawn on a
    fraction of the pixels (fill shrinks with its square, the vertex work stays).
    ``still``: the nine's own trees, drawn in the rest pose (still_nine)."""
    page = browser.new_page(viewport=VIEWPORT, device_scale_factor=scale)
    if trivial or still:
        page.route(f"**/api/evolutions/{evolution_id}", trivial_nine if trivial else still_nine)
    page.goto(f"{url}/#/evolution/{evolution_id}")
    page.wait_for_function("() => window.__shapebreeder.ready === true", timeout=120_000)
    return page


def plain_page(browser, url: str, width: int, height: int, scale: float):
    page = browser.new_page(viewport=VIEWPORT, device_scale_factor=scale)
    html = (STATIC / "bench.html").read_text()
    page.route("**/bench.html*", lambda route: route.fulfill(body=html, content_type="text/html"))
    page.goto(f"{url}/bench.html?width={width}&height={height}")
    page.wait_for_function("() => window.__bench.ready === true || window.__bench.error !== null", timeout=120_000)
    error = page.evaluate("window.__bench.error")
    if error:
        sys.exit(f"bench.html failed: {error}")
    return page


def fps(page, hooks: str, warmup: float, seconds: float) -> tuple[float, float]:
    """(frames per second, CPU ms of the GPU process per frame): on a shared machine the
    first moves with the load, the second much less (it is the work a frame costs)."""
    if hooks == "__shapebreeder":
        page.wait_for_timeout(500)  # the strip's tiles are observed after the nine arrive
        page.wait_for_function(STRIP_DRAWN, timeout=120_000)
    page.wait_for_timeout(warmup * 1000)
    pids = gpu_processes()
    frames0, cpu0, t0 = page.evaluate(FRAMES, hooks), cpu_seconds(pids), time.monotonic()
    page.wait_for_timeout(seconds * 1000)
    frames1, cpu1, t1 = page.evaluate(FRAMES, hooks), cpu_seconds(pids), time.monotonic()
    frames = max(1, frames1 - frames0)
    return frames / (t1 - t0), 1000 * (cpu1 - cpu0) / frames


def next_generation_timings(page, count: int) -> list[dict]:
    page.locator("#view").focus()
    page.keyboard.press("1")
    for _ in range(count):
        before = page.evaluate("window.__shapebreeder.timings.length")
        page.keyboard.press("Enter")
        page.wait_for_function(f"() => window.__shapebreeder.timings.length > {before}", timeout=120_000)
        # Let a few ordinary frames pass, as between a person's presses.
        page.wait_for_timeout(500)
    return page.evaluate("(n) => window.__shapebreeder.timings.slice(-n)", count)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run: one short round")
    parser.add_argument("--generations", type=int, default=0,
                        help="a long run: also (e), a second evolution bred this many generations, against (c)")
    parser.add_argument("--evolutions", type=int, default=3,
                        help="with --generations: (e) and (f) over this many evolutions, bred by pickers seeded 1..N")
    parser.add_argument("--scale", type=float, default=1.0,
                        help="device pixels per CSS pixel (e.g. 0.25: a sixteenth of the pixels, the same vertices)")
    parser.add_argument("--seconds", type=float, default=None,
                        help="frames counted over this long per figure and round (default 6): at 1-2 frames/s, "
                             "6 s is 6-12 frames, so one frame more or less is 10 %%")
    parser.add_argument("--rounds", type=int, default=None, help="rounds of (a), (b), (c), (e) (default 3, 1 with --quick)")
    args = parser.parse_args()
    rounds, warmup, seconds, presses = (1, 1.0, 2.0, 2) if args.quick else (3, 2.0, 6.0, 10)
    rounds = args.rounds or rounds
    seconds = args.seconds or seconds
    for needed in (STATIC / "index.html", STATIC / "bench.html"):
        if not needed.is_file():
            sys.exit(f"{needed} is missing: run `cd web && npm run build`")

    figures: dict[str, list[float]] = {"plain": [], "app": [], "app_own": [], "long": [], "still_own": [], "still_long": []}
    with tempfile.TemporaryDirectory() as folder:
        server, url = start_server(Path(folder))
        try:
            evolution_id = create_evolution(url)
            long_ids = [create_evolution(url) for _ in range(args.evolutions)] if args.generations else []
            for picker, long_id in enumerate(long_ids, start=1):
                breed(url, long_id, args.generations, seed=picker)
            ops = {"own": operations(url, evolution_id), "long": [n for i in long_ids for n in operations(url, i)]}
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                probe = app_page(browser, url, evolution_id, args.scale)
                size = probe.evaluate("(() => { const c = document.getElementById('view'); return [c.clientWidth, c.clientHeight]; })()")
                renderer = probe.evaluate(
                    "(() => { const gl = document.getElementById('view').getContext('webgl2');"
                    " const info = gl.getExtension('WEBGL_debug_renderer_info');"
                    " return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER); })()"
                )
                probe.close()
                for _ in range(rounds):
                    page = plain_page(browser, url, size[0], size[1], args.scale)
                    figures["plain"].append(fps(page, "__bench", warmup, seconds))
                    page.close()
                    page = app_page(browser, url, evolution_id, args.scale, trivial=True)
                    figures["app"].append(fps(page, "__shapebreeder", warmup, seconds))
                    page.close()
                    page = app_page(browser, url, evolution_id, args.scale)
                    figures["app_own"].append(fps(page, "__shapebreeder", warmup, seconds))
                    page.close()
                    for k, long_id in enumerate(long_ids):
                        page = app_page(browser, url, long_id, args.scale)
                        figure = fps(page, "__shapebreeder", warmup, seconds)
                        figures["long"].append(figure)
                        figures.setdefault(f"long {k}", []).append(figure)
                        page.close()
                    for key, which in [("still_own", evolution_id)] * bool(long_ids) + [("still_long", i) for i in long_ids]:
                        page = app_page(browser, url, which, args.scale, still=True)
                        figures[key].append(fps(page, "__shapebreeder", warmup, seconds))
                        page.close()
                page = app_page(browser, url, evolution_id, args.scale)
                timings = next_generation_timings(page, presses)
                page.close()
                browser.close()
        finally:
            server.terminate()
            server.wait(timeout=10)

    def rate(key: str) -> float:
        return statistics.median(f[0] for f in figures[key])

    def ms(key: str) -> float:
        return statistics.median(f[1] for f in figures[key])

    def cost(key: str) -> str:
        return f"{ms(key):5.0f} ms"

    plain, app, own = rate("plain"), rate("app"), rate("app_own")
    ratio = app / plain if plain > 0 else float("nan")
    print(f"renderer: {renderer}")
    print(f"canvas: {size[0]} x {size[1]} CSS px at {args.scale:g} device px each, the human, nine cells; "
          f"median of {rounds} round(s); frames/s, then the GPU process's CPU time per frame (SwiftShader "
          f"draws on the CPU: the steadier figure on a shared machine)")
    print(f"(a) plain three.js, one trivial displacement:     {plain:6.2f} frames/s  {cost('plain')}")
    print(f"(b) app grid, nine programs of that displacement:  {app:6.2f} frames/s  {cost('app')}")
    print(f"    ratio (b) / (a): {ratio:5.2f}   target >= {RATIO_TARGET}: {'met' if ratio >= RATIO_TARGET else 'NOT MET'}")
    print(f"(c) app grid, the evolution's own nine:            {own:6.2f} frames/s  {cost('app_own')}   "
          f"({own / plain:4.2f} of (a)); {describe_operations(ops['own'])}")
    if figures["long"]:
        long = rate("long")
        work = ms("app_own") / ms("long")
        each = ", ".join(f"{rate(f'long {k}') / own:4.2f}" for k in range(len(long_ids)))
        print(f"(e) app grid, {len(long_ids)} other evolutions' own nine at generation {args.generations}: "
              f"{long:6.2f} frames/s  {cost('long')}   ({long / own:4.2f} of (c)'s frames/s at generation 0, "
              f"target >= 0.9: {'met' if long >= 0.9 * own else 'NOT MET'}; {work:4.2f} of its CPU per frame, "
              f"inverted; each evolution {each}); {describe_operations(ops['long'])}")
        still_own, still_long = rate("still_own"), rate("still_long")
        print(f"(f) the same on the same pixels (each cell computes its tree, draws the rest pose): "
              f"generation 0 {still_own:6.2f} frames/s {cost('still_own')}, generation {args.generations} "
              f"{still_long:6.2f} frames/s {cost('still_long')}   ({still_long / still_own:4.2f}; the rest of (e)'s "
              f"loss is the bred shapes' pixels)")
    print(f"(d) Next generation to the new nine on screen, {len(timings)} presses, ms (median, min-max):")
    for phase in ("request", "compile", "frame", "total"):
        values = [t[phase] for t in timings]
        print(f"    {phase:8s} {statistics.median(values):6.0f}   {min(values):5.0f}-{max(values):5.0f}")


if __name__ == "__main__":
    main()
