"""A gallery that grows: 100,000 perturbations and 1,000 models, then list, search, page.

Seeds a fresh database with bulk inserts, then times gallery requests through the app
(in-process, the whole Flask + SQLAlchemy path, no network) and prints p50/p99 per kind
of request and the query plans (EXPLAIN QUERY PLAN / EXPLAIN ANALYZE) of list, search
and page 2.  Target: every p99 under 50 ms.  Runs on SQLite and, when a PostgreSQL URL
is given (--postgres, default SHAPEBREEDER_TEST_POSTGRES_URL), on PostgreSQL too.

The PostgreSQL database is emptied first (its public schema is dropped): give it a
scratch database, never one whose data you want.

    .venv/bin/python bench/gallery.py [--quick] [--perturbations N] [--postgres URL | --no-postgres]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import random
import statistics
import sys
import tempfile
import time
from datetime import datetime, timedelta, timezone
from pathlib import Path

from sqlalchemy import event, insert, text

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "system"))

from shapebreeder.api import create_app  # noqa: E402
from shapebreeder.expr.primitives import PRIMITIVES  # noqa: E402
from shapebreeder.expr.tree import Genome, genome_text  # noqa: E402
from shapebreeder.storage.tables import Model, Perturbation, Thumbnail  # noqa: E402
from servers import reset_postgres  # noqa: E402

TARGET_P99_MS = 50.0
ADJECTIVES = ("wobbly", "spiky", "twisted", "melting", "breathing", "rippled", "folded", "lumpy", "shivering",
              "swirling", "crumpled", "bulging", "wavy", "jagged", "puffy", "stretched")
NOUNS = ("bunny", "head", "blob", "monkey", "wave", "storm", "flower", "coral", "crystal", "cloud", "knot", "spiral")
RARE_WORD = "quetzal"  # in one name in a thousand
# Trigrams cannot answer a needle under 3 characters: one that matches little scans the
# whole table (an index of search_text on SQLite, the heap on PostgreSQL).  Measured and
# printed, but outside the 50 ms target.
OUTSIDE_TARGET = "search 2 chars absent (qj)*"
TETRA = json.dumps({"type": "BufferGeometry", "data": {
    "attributes": {"position": {"itemSize": 3, "type": "Float32Array", "array": [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]}},
    "index": {"type": "Uint16Array", "array": [0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3]}}})
PNG = b"\x89PNG\r\n\x1a\n" + bytes(range(256)) * 48  # about 12 KB, as a real thumbnail


def random_tree(rng: random.Random, depth: int):
    if depth == 0 or rng.random() < 0.3:
        return rng.choice(["x", "y", "z", "t"]) if rng.random() < 0.7 else round(rng.uniform(-1, 1), 3)
    name = rng.choice(list(PRIMITIVES))
    return [name, *(random_tree(rng, depth - 1) for _ in range(PRIMITIVES[name].arity))]


def seed_database(app, perturbations: int, models: int, thumbnails_every: int) -> float:
    """Bulk-insert the rows; return the seconds it took."""
    rng = random.Random(7)
    database = app.extensions["shapebreeder.database"]
    began = time.perf_counter()
    start = datetime(2026, 1, 1, tzinfo=timezone.utc)
    token_hash = hashlib.sha256(b"bench").hexdigest()
    with database.engine.begin() as connection:
        connection.execute(insert(Model.__table__), [
            {"id": f"mbench{i:05d}", "name": f"{rng.choice(ADJECTIVES)} model {i}", "geometry": TETRA,
             "vertex_count": 4, "sample": False, "owner_token_hash": token_hash,
             "created_at": start + timedelta(minutes=i)} for i in range(models)])
    batch = []
    for i in range(perturbations):
        genome = Genome("uniform", (random_tree(rng, 5),))
        name = f"{rng.choice(ADJECTIVES)} {rng.choice(NOUNS)} {i}"
        if i % 1000 == 500:
            name += f" {RARE_WORD}"
        note = "" if i % 3 else f"bred from {rng.choice(NOUNS)}"
        eq = genome_text(genome)
        batch.append({"name": name, "note": note, "genome": genome.to_json(), "text": eq,
                      "search_text": f"{name}\n{note}\n{eq}".lower(), "model_id": "human", "parent_id": None,
                      "has_thumbnail": i % thumbnails_every == 0, "owner_token_hash": token_hash,
                      # a save every ~20 s, some in the same second (ties are broken by id)
                      "created_at": start + timedelta(seconds=i * 20 - (i % 7 == 0))})
        if len(batch) == 5000 or i == perturbations - 1:
            with database.engine.begin() as connection:
                connection.execute(insert(Perturbation.__table__), batch)
                ids = [row for row in connection.execute(text(
                    "SELECT id FROM perturbations WHERE has_thumbnail ORDER BY id DESC LIMIT :n"),
                    {"n": sum(1 for b in batch if b["has_thumbnail"])}).scalars()]
                connection.execute(insert(Thumbnail.__table__), [{"perturbation_id": ident, "png": PNG} for ident in ids])
            batch = []
    with database.engine.begin() as connection:
        connection.execute(text("ANALYZE"))
    return time.perf_counter() - began


def percentile(values: list[float], fraction: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(round(fraction * (len(ordered) - 1))))]


def measure(client, repeats: int) -> dict[str, list[float]]:
    first = client.get("/api/perturbations?limit=24").get_json()
    page2 = first["next"]
    deep = first
    for _ in range(40):  # page 41: keyset pages cost the same however deep
        deep = client.get(f"/api/perturbations?limit=24&cursor={deep['next']}").get_json()
    kinds = {
        "list newest": "/api/perturbations?limit=24",
        "list oldest": "/api/perturbations?limit=24&sort=oldest",
        "page 2": f"/api/perturbations?limit=24&cursor={page2}",
        "page 42": f"/api/perturbations?limit=24&cursor={deep['next']}",
        "search common (sin)": "/api/perturbations?limit=24&q=sin",
        "search word (spiral)": "/api/perturbations?limit=24&q=spiral",
        f"search rare ({RARE_WORD})": f"/api/perturbations?limit=24&q={RARE_WORD}",
        "search absent (zzzz)": "/api/perturbations?limit=24&q=zzzz",
        "search 1 char (x)": "/api/perturbations?limit=24&q=x",
        "search 2 chars (ng)": "/api/perturbations?limit=24&q=ng",
        OUTSIDE_TARGET: "/api/perturbations?limit=24&q=qj",
        "search page 2 (spiral)": None,
        "models": "/api/models?limit=50",
    }
    spiral = client.get("/api/perturbations?limit=24&q=spiral").get_json()
    kinds["search page 2 (spiral)"] = f"/api/perturbations?limit=24&q=spiral&cursor={spiral['next']}"
    times: dict[str, list[float]] = {kind: [] for kind in kinds}
    for _ in range(repeats):
        for kind, url in kinds.items():
            began = time.perf_counter()
            response = client.get(url)
            times[kind].append((time.perf_counter() - began) * 1000)
            assert response.status_code == 200, (url, response.get_data(as_text=True)[:300])
    return times


def query_plans(app, client) -> dict[str, list[str]]:
    """The plan of every statement that list, search and page 2 send, as the app sends it."""
    database = app.extensions["shapebreeder.database"]
    captured: list[tuple[str, object]] = []

    def capture(_conn, _cursor, statement, parameters, _context, _many):
        if "perturbation" in statement:
            captured.append((statement, parameters))

    first = client.get("/api/perturbations?limit=24").get_json()
    spiral = client.get("/api/perturbations?limit=24&q=spiral").get_json()
    plans = {}
    for kind, url in [("list", "/api/perturbations?limit=24"),
                      ("search common (spiral)", "/api/perturbations?limit=24&q=spiral"),
                      (f"search rare ({RARE_WORD})", f"/api/perturbations?limit=24&q={RARE_WORD}"),
                      ("page 2", f"/api/perturbations?limit=24&cursor={first['next']}"),
                      ("search page 2", f"/api/perturbations?limit=24&q=spiral&cursor={spiral['next']}")]:
        captured.clear()
        event.listen(database.engine, "before_cursor_execute", capture)
        client.get(url)
        event.remove(database.engine, "before_cursor_execute", capture)
        for number, (statement, parameters) in enumerate(captured, start=1):
            with database.engine.connect() as connection:
                cursor = connection.connection.driver_connection.cursor()
                if database.is_sqlite:
                    cursor.execute("EXPLAIN QUERY PLAN " + statement, parameters)
                    lines = [row[3] for row in cursor.fetchall()]
                else:
                    cursor.execute("EXPLAIN (ANALYZE, COSTS OFF, BUFFERS OFF) " + statement, parameters)
                    lines = [row[0] for row in cursor.fetchall()]
                cursor.close()
            short = " ".join(statement.split())
            plans[f"{kind}, statement {number}: {short[:110]}{'...' if len(short) > 110 else ''}"] = lines
    return plans


def run(label: str, url: str, perturbations: int, models: int, repeats: int) -> bool:
    app = create_app({"DATABASE_URL": url, "RATE_LIMIT": "off"})
    client = app.test_client()
    seconds = seed_database(app, perturbations, models, thumbnails_every=10)
    print(f"\n== {label}: seeded {perturbations:,} perturbations and {models:,} models in {seconds:.1f} s "
          f"({perturbations / seconds:,.0f} rows/s)")
    for _ in range(3):
        measure(client, 1)  # warm the caches and the plans
    times = measure(client, repeats)
    ok = True
    print(f"{'request':28} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8}")
    for kind, values in times.items():
        p99 = percentile(values, 0.99)
        if kind != OUTSIDE_TARGET:
            ok &= p99 < TARGET_P99_MS
        flag = "" if p99 < TARGET_P99_MS or kind == OUTSIDE_TARGET else "   <-- over the target"
        print(f"{kind:28} {statistics.median(values):8.2f} {p99:8.2f} {max(values):8.2f}{flag}")
    for kind, plan in query_plans(app, client).items():
        print(f"-- plan: {kind}")
        for line in plan:
            print(f"     {line}")
    body = client.get("/api/perturbations?q=sin").get_json()
    print(f"search 'sin': total={body['total']} exact={body.get('total_is_exact', True)}")
    print("* outside the target: a needle under 3 characters that matches little scans the table")
    app.extensions["shapebreeder.database"].dispose()
    return ok


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10,000 perturbations, fewer repeats")
    parser.add_argument("--perturbations", type=int, default=100_000)
    parser.add_argument("--models", type=int, default=1_000)
    parser.add_argument("--repeats", type=int, default=200)
    parser.add_argument("--postgres", default=os.environ.get("SHAPEBREEDER_TEST_POSTGRES_URL", ""),
                        help="a scratch PostgreSQL database (it is emptied)")
    parser.add_argument("--no-postgres", action="store_true")
    args = parser.parse_args()
    perturbations, repeats = (10_000, 30) if args.quick else (args.perturbations, args.repeats)
    ok = True
    with tempfile.TemporaryDirectory() as folder:
        ok &= run("SQLite", f"sqlite:///{folder}/gallery.sqlite3", perturbations, args.models, repeats)
    if args.postgres and not args.no_postgres:
        reset_postgres(args.postgres)
        ok &= run("PostgreSQL", args.postgres, perturbations, args.models, repeats)
    else:
        print("\n(PostgreSQL skipped: give --postgres URL or set SHAPEBREEDER_TEST_POSTGRES_URL)")
    if args.quick:
        print(f"\n(quick run: {repeats} repeats make p99 the maximum; the {TARGET_P99_MS:.0f} ms target is for the full run)")
        return 0
    print(f"\nPASS: every p99 under {TARGET_P99_MS:.0f} ms" if ok else f"\nFAIL: some p99 at or over {TARGET_P99_MS:.0f} ms")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
