"""Take the README's two screenshots of the running app: a desktop and a phone.

    .venv/bin/python scripts/screenshots.py        # writes docs/screenshots/{desktop,phone}.png

Starts the real server on a free port with a fresh SQLite database, breeds a few
generations with a fixed seed (so the history strip has pictures), and photographs the
page in Debian's Chromium (SHAPEBREEDER_CHROMIUM, default /usr/bin/chromium) at
1200 x 750 and, as a 390 x 844 touch phone, with the clock paused at one moment.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import sync_playwright

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "screenshots"
CHROMIUM = os.environ.get("SHAPEBREEDER_CHROMIUM", "/usr/bin/chromium")
SIZES = {
    "desktop": {"viewport": {"width": 1200, "height": 750}},
    "phone": {"viewport": {"width": 390, "height": 844}, "has_touch": True, "is_mobile": True},
}
SEED = 20261217


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def call(base: str, method: str, path: str, body: dict | None = None) -> dict:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(base + path, data=data, method=method, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=60) as response:
        return json.load(response)


def serve(folder: Path) -> tuple[subprocess.Popen, str]:
    port = free_port()
    database = f"sqlite:///{folder / 'screenshots.sqlite3'}"
    process = subprocess.Popen([sys.executable, "-m", "shapebreeder", "serve", "--dev", "--port", str(port), "--database", database],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(base + "/api/health", timeout=2):
                return process, base
        except OSError:
            time.sleep(0.2)
    process.kill()
    raise SystemExit("the server did not start")


def breed(base: str) -> str:
    """An evolution a few generations on, picks in each, and the latest picked once."""
    evolution = call(base, "POST", "/api/evolutions", {"params": {"population": 60, "seed": SEED}})
    current = evolution
    for k in range(5):
        picks = [current["shown"][k % 9]["id"], current["shown"][(k + 4) % 9]["id"]][: 1 + k % 2]
        current = call(base, "POST", f"/api/evolutions/{evolution['id']}/steps", {"picks": picks})
    return evolution["id"]


def main() -> None:
    if not Path(CHROMIUM).exists():
        raise SystemExit(f"Chromium not found at {CHROMIUM}")
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as folder:
        process, base = serve(Path(folder))
        try:
            evolution_id = breed(base)
            with sync_playwright() as playwright:
                browser = playwright.chromium.launch(executable_path=CHROMIUM, args=["--disable-background-networking", "--no-first-run"])
                for name, options in SIZES.items():
                    page = browser.new_page(device_scale_factor=1, **options)
                    page.goto(f"{base}/#/evolution/{evolution_id}")
                    page.wait_for_function("() => window.__shapebreeder?.ready === true", timeout=120_000)
                    page.evaluate("window.__shapebreeder.setTime(2.0)")
                    # The strip draws its pictures after the grid, one per task.
                    page.wait_for_function("() => document.querySelectorAll('#history canvas').length >= 5", timeout=120_000)
                    page.evaluate("window.__shapebreeder.renderOnce()")
                    page.screenshot(path=str(OUT / f"{name}.png"))
                    page.close()
                browser.close()
        finally:
            process.terminate()
            process.wait(timeout=10)
    for name in SIZES:
        print(OUT / f"{name}.png", (OUT / f"{name}.png").stat().st_size, "bytes")


if __name__ == "__main__":
    main()
