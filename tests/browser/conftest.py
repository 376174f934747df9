"""Browser fixtures: Debian's Chromium through Playwright, and a live server.

A missing /usr/bin/chromium or an unbuilt front end is a failure, never a skip.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

CHROMIUM = os.environ.get("SHAPEBREEDER_CHROMIUM", "/usr/bin/chromium")
STATIC_INDEX = Path(__file__).resolve().parents[2] / "shapebreeder" / "static" / "index.html"
CHROMIUM_ARGS = [
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--no-first-run",
]


@pytest.fixture(scope="session")
def browser():
    if not Path(CHROMIUM).exists():
        pytest.fail(f"Chromium not found at {CHROMIUM}: apt-get install -y chromium")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="session")
def live_server(tmp_path_factory):
    """The real server (Flask dev server, one process) on a free port, fresh SQLite."""
    if not STATIC_INDEX.is_file():
        pytest.fail("the front end is not built (shapebreeder/static/index.html): run `make build`")
    port = _free_port()
    folder = tmp_path_factory.mktemp("live")
    database = folder / "live.sqlite3"
    # A file, not a pipe: a pipe nobody reads fills up and stalls the server.
    log = open(folder / "server.log", "wb")
    # The suite is one client doing many people's clicks, faster as the grid draws
    # faster: at 120 writes a minute (the default then) it was refused (429) in places. The
    # limiter stays on, at a rate no test reaches (tests/system test the limit itself).
    environment = {**os.environ, "SHAPEBREEDER_RATE_LIMIT": "6000/minute"}
    process = subprocess.Popen(
        [sys.executable, "-m", "shapebreeder", "serve", "--dev", "--port", str(port), "--database", f"sqlite:///{database}"],
        stdout=log,
        stderr=subprocess.STDOUT,
        env=environment,
    )
    url = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 60
    while True:
        try:
            with urllib.request.urlopen(url + "/api/health", timeout=2) as response:
                if response.status == 200:
                    break
        except OSError:
            pass
        if process.poll() is not None or time.monotonic() > deadline:
            process.kill()
            output = (folder / "server.log").read_text(errors="replace")
            pytest.fail(f"server did not start:\n{output[-3000:]}")
        time.sleep(0.2)
    yield url
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
    log.close()


def pytest_collection_modifyitems(config, items):
    # Software WebGL on a shared 2-core machine: the history strip draws its pictures
    # between frames, and a timing-sensitive check can catch one in between. A browser
    # test gets two more tries (pytest-rerunfailures); a real fault fails all three.
    for item in items:
        if "tests/browser/" in str(item.fspath) and item.get_closest_marker("flaky") is None:
            item.add_marker(pytest.mark.flaky(reruns=2, reruns_delay=1))
