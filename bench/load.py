"""Load: simulated people breeding at once against `shapebreeder serve` (gunicorn, 2 workers).

Each user, over and over until the time is up: starts an evolution, steps it 20 times
picking one to three of the nine, saves one of the nine to the gallery, browses the
gallery (a page, the next page, a search), and seeds the evolution with a saved
perturbation.  Prints requests/s, p50 and p99 per endpoint, errors (must be 0), and
acknowledged saves against the saves found in the database afterwards (must be equal).
Runs on SQLite and, when a PostgreSQL URL is given (--postgres, default
SHAPEBREEDER_TEST_POSTGRES_URL; the database is emptied), on PostgreSQL.

Loopback only; bounded by --seconds and a cap on requests per user.

    .venv/bin/python bench/load.py [--quick] [--users 20] [--seconds 60] [--postgres URL | --no-postgres]

People per core (``--people 10,20,40``): one gunicorn worker, and that many simulated
people, each with an evolution of the default parameters, pressing Next (one pick)
5 s after the last nine arrived, for --seconds at each count.  Prints, per count, the
Next p50 and p99, the worker's CPU time per Next and the share of a core it used, and
the largest count served with p99 < 1 s.  On a machine shared with other work the
worker may get less than a core: the CPU per Next gives the count a whole core serves
(5 s / CPU per Next, at full use).
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import random
import statistics
import sys
import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path

from sqlalchemy import create_engine, select, text

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "system"))

from servers import Server, reset_postgres  # noqa: E402

from shapebreeder.storage.db import normalise_url  # noqa: E402
from shapebreeder.storage.tables import Evolution, Perturbation  # noqa: E402

STEPS_PER_EVOLUTION = 20
MAX_REQUESTS_PER_USER = 5_000


class User(threading.Thread):
    """One person at the grid, on one kept-alive connection."""

    def __init__(self, number: int, port: int, deadline: float, results: "Results"):
        super().__init__(daemon=True)
        self.rng = random.Random(number)
        self.number, self.port, self.deadline, self.results = number, port, deadline, results
        self.connection = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
        self.requests = 0

    def call(self, kind: str, method: str, path: str, body: dict | None = None) -> dict | None:
        self.requests += 1
        began = time.perf_counter()
        try:
            headers = {"Content-Type": "application/json"} if body is not None else {}
            self.connection.request(method, path, json.dumps(body) if body is not None else None, headers)
            response = self.connection.getresponse()
            data = response.read()
            status = response.status
        except (OSError, http.client.HTTPException) as error:
            self.connection.close()
            self.connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=120)
            self.results.error(kind, f"{type(error).__name__}: {error}")
            return None
        self.results.timing(kind, time.perf_counter() - began)
        if not 200 <= status < 300:
            self.results.error(kind, f"{status}: {data[:200]!r}")
            return None
        return json.loads(data) if data else {}

    def more(self) -> bool:
        return time.monotonic() < self.deadline and self.requests < MAX_REQUESTS_PER_USER

    def run(self) -> None:
        while self.more():
            evolution = self.call("POST /evolutions", "POST", "/api/evolutions",
                                  {"params": {"seed": self.rng.randrange(2**31)}})
            if evolution is None:
                continue
            url = f"/api/evolutions/{evolution['id']}"
            for _ in range(STEPS_PER_EVOLUTION):
                if not self.more():
                    break
                picks = [i["id"] for i in self.rng.sample(evolution["shown"], self.rng.randint(1, 3))]
                stepped = self.call("POST /steps", "POST", url + "/steps", {"picks": picks})
                if stepped is None:
                    break
                evolution = stepped
                self.results.stepped(evolution["id"], evolution["generation"])
            if not self.more():
                break
            chosen = self.rng.choice(evolution["shown"])
            saved = self.call("POST /perturbations", "POST", "/api/perturbations",
                              {"name": f"user {self.number} gen {evolution['generation']}", "genome": chosen["genome"]})
            if saved is not None:
                self.results.saved(saved["id"])
            page = self.call("GET /perturbations", "GET", "/api/perturbations?limit=24")
            if page and page.get("next"):
                self.call("GET /perturbations (page 2)", "GET", f"/api/perturbations?limit=24&cursor={page['next']}")
            self.call("GET /perturbations?q=", "GET", f"/api/perturbations?limit=24&q=user+{self.rng.randrange(20)}")
            if page and page["items"]:
                seed = self.rng.choice(page["items"])["id"]
                seeded = self.call("POST /seeds", "POST", url + "/seeds", {"perturbation_id": seed})
                if seeded is not None:
                    self.results.stepped(seeded["id"], seeded["generation"])
        self.connection.close()


class Results:
    def __init__(self):
        self.lock = threading.Lock()
        self.times: dict[str, list[float]] = defaultdict(list)
        self.errors: dict[str, list[str]] = defaultdict(list)
        self.saves: list[int] = []
        self.generations: dict[str, int] = {}

    def timing(self, kind, seconds):
        with self.lock:
            self.times[kind].append(seconds * 1000)

    def error(self, kind, message):
        with self.lock:
            self.errors[kind].append(message)

    def saved(self, ident):
        with self.lock:
            self.saves.append(ident)

    def stepped(self, evolution_id, generation):
        with self.lock:
            self.generations[evolution_id] = max(generation, self.generations.get(evolution_id, 0))


def percentile(values: list[float], fraction: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(fraction * (len(ordered) - 1))))]


def run(label: str, url: str, users: int, seconds: float, folder: Path) -> bool:
    server = Server(url, folder / f"{label}.log", workers=2)
    results = Results()
    try:
        deadline = time.monotonic() + seconds
        threads = [User(n, server.port, deadline, results) for n in range(users)]
        began = time.perf_counter()
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(timeout=seconds + 180)
        elapsed = time.perf_counter() - began
    finally:
        server.stop()

    engine = create_engine(normalise_url(url))
    with engine.connect() as connection:
        found = set(connection.execute(select(Perturbation.id)).scalars())
        generations = dict(connection.execute(select(Evolution.id, Evolution.generation)).all())
        if engine.dialect.name == "sqlite":
            integrity = connection.execute(text("PRAGMA integrity_check")).scalar()
        else:
            integrity = "ok"
    engine.dispose()

    total = sum(len(v) for v in results.times.values())
    errors = sum(len(v) for v in results.errors.values())
    print(f"\n== {label}: {users} users for {seconds:.0f} s against gunicorn (2 workers, gthread)")
    print(f"{total:,} requests in {elapsed:.1f} s = {total / elapsed:,.1f} requests/s; errors: {errors}")
    print(f"{'endpoint':28} {'count':>7} {'p50 ms':>9} {'p99 ms':>9}")
    for kind in sorted(results.times):
        values = results.times[kind]
        print(f"{kind:28} {len(values):7} {statistics.median(values):9.1f} {percentile(values, 0.99):9.1f}")
    for kind, messages in results.errors.items():
        print(f"  errors on {kind}: {len(messages)}, e.g. {messages[0]}")
    acknowledged = set(results.saves)
    lost_saves = acknowledged - found
    behind = {e: g for e, g in results.generations.items() if generations.get(e, -1) < g}
    print(f"saves acknowledged: {len(acknowledged)}, found afterwards: {len(found & acknowledged)} "
          f"(rows in the gallery: {len(found)}); lost: {len(lost_saves)}")
    print(f"evolutions stepped: {len(results.generations)}, any behind its last acknowledged generation: {len(behind)}; "
          f"integrity_check: {integrity}")
    return errors == 0 and not lost_saves and len(found) == len(acknowledged) and not behind and integrity == "ok"


THINK = 5.0  # seconds between one nine arriving and the next Next
P99_TARGET = 1.0


class Person(threading.Thread):
    """One person pressing Next every THINK seconds on one default evolution."""

    def __init__(self, number: int, port: int, start_at: float, deadline: float, results: "Results"):
        super().__init__(daemon=True)
        self.rng = random.Random(number)
        self.port, self.start_at, self.deadline, self.results = port, start_at, deadline, results
        self.number = number

    def run(self) -> None:
        user = User(self.number, self.port, self.deadline, self.results)
        evolution = user.call("POST /evolutions", "POST", "/api/evolutions", {"params": {"seed": self.number}})
        time.sleep(max(0.0, self.start_at - time.monotonic()))
        while evolution is not None and time.monotonic() < self.deadline:
            pick = self.rng.choice(evolution["shown"])["id"]
            # A new connection per Next, as a browser after 5 s idle (gunicorn keeps
            # an idle connection 2 s).
            user.connection.close()
            user.connection = http.client.HTTPConnection("127.0.0.1", self.port, timeout=120)
            began = time.monotonic()
            stepped = user.call("Next", "POST", f"/api/evolutions/{evolution['id']}/steps", {"picks": [pick]})
            if stepped is not None:
                evolution = stepped
                if began >= self.start_at:
                    self.results.stepped(evolution["id"], evolution["generation"])
            time.sleep(THINK)
        user.connection.close()


def _worker_cpu(master: int) -> float:
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    with open(f"/proc/{master}/task/{master}/children") as handle:
        for pid in handle.read().split():
            with open(f"/proc/{pid}/stat") as stat:
                fields = stat.read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
    return total


def people_per_core(label: str, url: str, counts: list[int], seconds: float, folder: Path) -> int:
    """The largest count of people one worker serves with Next p99 < 1 s (0 if none)."""
    print(f"\n== {label}: people pressing Next every {THINK:.0f} s, one gunicorn worker, {seconds:.0f} s per count")
    print(f"{'people':>7}{'Nexts':>7}{'p50 ms':>9}{'p99 ms':>9}{'CPU ms/Next':>13}{'core used':>11}{'errors':>8}")
    best = 0
    per_next = []
    for count in counts:
        if url.startswith("postgresql"):
            reset_postgres(url)
        server = Server(url if not url.startswith("sqlite") else f"sqlite:///{folder}/people-{count}.sqlite3",
                        folder / f"{label}-people-{count}.log", workers=1)
        results = Results()
        try:
            # Evolutions are made first; the measured window starts once they are.
            start_at = time.monotonic() + 2.0 + 0.5 * count
            deadline = start_at + seconds
            people = [Person(n, server.port, start_at + THINK * n / count, deadline, results) for n in range(count)]
            for person in people:
                person.start()
            time.sleep(max(0.0, start_at - time.monotonic()))
            cpu_before, wall_before = _worker_cpu(server.process.pid), time.monotonic()
            for person in people:
                person.join(timeout=seconds + 0.5 * count + 120)
            cpu, wall = _worker_cpu(server.process.pid) - cpu_before, time.monotonic() - wall_before
        finally:
            server.stop()
        measured = results.times.get("Next", [])
        errors = sum(len(v) for v in results.errors.values())
        nexts = len(measured)
        if not nexts:
            print(f"{count:7}{0:7}  (no Next answered)")
            continue
        p50, p99 = statistics.median(measured), percentile(measured, 0.99)
        cpu_per_next = cpu / nexts
        per_next.append(cpu_per_next)
        print(f"{count:7}{nexts:7}{p50:9.0f}{p99:9.0f}{cpu_per_next * 1e3:13.0f}{cpu / wall:10.0%}{errors:8}")
        for kind, messages in results.errors.items():
            print(f"  errors on {kind}: {len(messages)}, e.g. {messages[0]}")
        if p99 < P99_TARGET * 1000 and errors == 0:
            best = count
    if per_next:
        cpu_per_next = statistics.median(per_next)
        print(f"largest count with p99 < {P99_TARGET:.0f} s: {best}; CPU per Next {cpu_per_next * 1e3:.0f} ms, "
              f"so a whole core at full use serves {THINK / cpu_per_next:.0f} people")
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 users for 10 s")
    parser.add_argument("--users", type=int, default=20)
    parser.add_argument("--seconds", type=float, default=60)
    parser.add_argument("--postgres", default=os.environ.get("SHAPEBREEDER_TEST_POSTGRES_URL", ""),
                        help="a scratch PostgreSQL database (it is emptied)")
    parser.add_argument("--no-postgres", action="store_true")
    parser.add_argument("--people", help="people per core: comma-separated counts of people, e.g. 10,20,40")
    args = parser.parse_args()
    if args.people:
        counts = [int(c) for c in args.people.split(",")]
        with tempfile.TemporaryDirectory() as folder:
            people_per_core("SQLite", "sqlite", counts, args.seconds, Path(folder))
            if args.postgres and not args.no_postgres:
                people_per_core("PostgreSQL", args.postgres, counts, args.seconds, Path(folder))
        return 0
    users, seconds = (5, 10.0) if args.quick else (args.users, args.seconds)
    ok = True
    with tempfile.TemporaryDirectory() as folder:
        ok &= run("SQLite", f"sqlite:///{folder}/load.sqlite3", users, seconds, Path(folder))
        if args.postgres and not args.no_postgres:
            reset_postgres(args.postgres)
            ok &= run("PostgreSQL", args.postgres, users, seconds, Path(folder))
        else:
            print("\n(PostgreSQL skipped: give --postgres URL or set SHAPEBREEDER_TEST_POSTGRES_URL)")
    print("\nPASS: no errors, every acknowledged save and step found" if ok else "\nFAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
