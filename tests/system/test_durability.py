"""Nothing acknowledged is lost: SIGKILL mid-stream; two servers on one PostgreSQL."""

from __future__ import annotations

import http.client
import itertools
import sqlite3
import threading
import time

from sqlalchemy import create_engine, text

from servers import Server, request
from shapebreeder.storage.db import normalise_url

GENOME = {"mode": "uniform", "trees": [["sin", "x"]]}


def _alternating_stepper(urls: list[str], evolution_id: str, acknowledged: dict, stop: threading.Event):
    """Steps one evolution, each step on the next server in turn; stops when one dies."""
    status, body = request(f"{urls[0]}/api/evolutions/{evolution_id}")
    for url in itertools.cycle(urls):
        if stop.is_set() or status != 200:
            return
        try:
            status, reply = request(f"{url}/api/evolutions/{evolution_id}/steps",
                                    {"picks": [body["shown"][0]["id"]]}, timeout=20)
        except (OSError, http.client.HTTPException):
            return  # a server died under us: this step was never acknowledged
        if status == 200:
            acknowledged[evolution_id] = reply["generation"]
            body = reply


def _saver(url: str, label: str, saves: dict, stop: threading.Event):
    for i in itertools.count():
        if stop.is_set():
            return
        try:
            status, body = request(url + "/api/perturbations", {"name": f"{label} {i}", "genome": GENOME}, timeout=20)
        except (OSError, http.client.HTTPException):
            return
        if status == 201:
            saves[body["id"]] = body["name"]


def _assert_history_is_whole(database_url: str, evolutions: list[str]) -> None:
    """Every evolution's generations are 0..current, each once: none lost, none doubled."""
    engine = create_engine(normalise_url(database_url))
    with engine.connect() as connection:
        for evolution_id in evolutions:
            current = connection.execute(text("SELECT generation FROM evolutions WHERE id = :e"), {"e": evolution_id}).scalar()
            numbers = list(connection.execute(text(
                "SELECT number FROM generations WHERE evolution_id = :e ORDER BY number"), {"e": evolution_id}).scalars())
            assert numbers == list(range(current + 1)), (evolution_id, current, numbers)
    engine.dispose()


def _stepper(url: str, evolution_id: str, acknowledged: dict, stop: threading.Event):
    status, body = request(f"{url}/api/evolutions/{evolution_id}")
    while not stop.is_set() and status == 200:
        pick = body["shown"][0]["id"]
        try:
            status, reply = request(f"{url}/api/evolutions/{evolution_id}/steps", {"picks": [pick]}, timeout=10)
        except (OSError, http.client.HTTPException):
            return  # the server died under us: this step was never acknowledged
        if status == 200:
            acknowledged[evolution_id] = reply["generation"]
            body = reply


def test_sigkill_loses_no_acknowledged_step_or_save(tmp_path):
    database = f"sqlite:///{tmp_path / 'kill.sqlite3'}"
    server = Server(database, tmp_path / "server.log")
    try:
        evolutions = []
        for seed in range(4):
            status, body = request(server.url + "/api/evolutions", {"params": {"seed": seed, "population": 30}})
            assert status == 201
            evolutions.append(body["id"])
        acknowledged: dict[str, int] = {}
        saves: list[int] = []
        stop = threading.Event()
        threads = [threading.Thread(target=_stepper, args=(server.url, e, acknowledged, stop)) for e in evolutions]

        def saver():
            i = 0
            while not stop.is_set():
                try:
                    status, body = request(server.url + "/api/perturbations",
                                           {"name": f"save {i}", "genome": {"mode": "uniform", "trees": [["sin", "x"]]}}, timeout=10)
                except (OSError, http.client.HTTPException):
                    return
                if status == 201:
                    saves.append(body["id"])
                i += 1

        threads.append(threading.Thread(target=saver))
        for thread in threads:
            thread.start()
        time.sleep(4)
        server.kill()
        stop.set()
        for thread in threads:
            thread.join(timeout=30)
        assert acknowledged and saves, "the load did not get going before the kill"
    finally:
        server.stop()

    connection = sqlite3.connect(tmp_path / "kill.sqlite3")
    assert connection.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    connection.close()

    restarted = Server(database, tmp_path / "server2.log")
    try:
        for evolution_id in evolutions:
            status, body = request(f"{restarted.url}/api/evolutions/{evolution_id}")
            assert status == 200
            # at its last acknowledged generation; a step that ran but whose reply was
            # lost in the kill may have committed one more
            expected = acknowledged.get(evolution_id, 0)
            assert body["generation"] in (expected, expected + 1), (body["generation"], expected)
        for save_id in saves:
            assert request(f"{restarted.url}/api/perturbations/{save_id}")[0] == 200
    finally:
        restarted.stop()
    _assert_history_is_whole(database, evolutions)


def test_two_servers_on_one_postgres(tmp_path, request_postgres_url):
    url = request_postgres_url
    first = Server(url, tmp_path / "a.log")
    second = Server(url, tmp_path / "b.log")
    try:
        status, body = request(first.url + "/api/evolutions", {"params": {"seed": 1, "population": 200}})
        assert status == 201
        evolution_id = body["id"]
        # alternately: each server sees the other's step
        for generation, server in enumerate([first, second, first, second], start=1):
            status, current = request(f"{server.url}/api/evolutions/{evolution_id}")
            status, stepped = request(f"{server.url}/api/evolutions/{evolution_id}/steps",
                                      {"picks": [current["shown"][0]["id"]]})
            assert status == 200 and stepped["generation"] == generation
        # concurrently, on the same version: one success and one 409, round after round.
        # Deterministic whatever the timing: both name the version they read, so the
        # second to arrive either finds it moved (409 at once) or loses the write (409).
        for round_ in range(3):
            status, current = request(f"{first.url}/api/evolutions/{evolution_id}")
            results = []
            barrier = threading.Barrier(2)

            def step(server):
                barrier.wait()
                results.append(request(f"{server.url}/api/evolutions/{evolution_id}/steps",
                                       {"picks": [current["shown"][0]["id"]], "generations": 3,
                                        "expected_version": current["version"]})[0])

            threads = [threading.Thread(target=step, args=(s,)) for s in (first, second)]
            for thread in threads:
                thread.start()
            for thread in threads:
                thread.join()
            assert sorted(results) == [200, 409], (round_, results)
            status, final = request(f"{second.url}/api/evolutions/{evolution_id}")
            assert final["generation"] == 4 + 3 * (round_ + 1) and final["version"] == current["version"] + 1
    finally:
        first.stop()
        second.stop()


def test_two_servers_on_postgres_split_load_then_sigkill(tmp_path, request_postgres_url):
    url = request_postgres_url
    servers = [Server(url, tmp_path / "a.log"), Server(url, tmp_path / "b.log")]
    urls = [server.url for server in servers]
    try:
        evolutions = []
        for seed in range(4):
            status, body = request(urls[seed % 2] + "/api/evolutions", {"params": {"seed": seed, "population": 30}})
            assert status == 201
            evolutions.append(body["id"])
        acknowledged: dict[str, int] = {}
        saves: dict[int, str] = {}
        stop = threading.Event()
        threads = [threading.Thread(target=_alternating_stepper, args=(urls[i % 2:] + urls[:i % 2], e, acknowledged, stop))
                   for i, e in enumerate(evolutions)]
        threads += [threading.Thread(target=_saver, args=(u, f"via {n}", saves, stop)) for n, u in enumerate(urls)]
        for thread in threads:
            thread.start()
        time.sleep(4)
        servers[0].kill()  # mid-load; the other server goes on
        time.sleep(1)
        stop.set()
        for thread in threads:
            thread.join(timeout=60)
        assert len(acknowledged) == len(evolutions) and len({n.split()[1] for n in saves.values()}) == 2, \
            "the load did not reach both servers before the kill"
        servers[0] = Server(url, tmp_path / "a2.log")
        for server in servers:
            for evolution_id in evolutions:
                status, body = request(f"{server.url}/api/evolutions/{evolution_id}")
                expected = acknowledged[evolution_id]
                assert status == 200 and body["generation"] in (expected, expected + 1), (body["generation"], expected)
            for save_id, name in saves.items():
                status, body = request(f"{server.url}/api/perturbations/{save_id}")
                assert status == 200 and body["name"] == name
    finally:
        for server in servers:
            server.stop()
    _assert_history_is_whole(url, evolutions)
