"""Bytes per generation in the database: a 30-pick session on the human.

Runs the default evolution (guided, population 300, the human) through the API on
SQLite (and on PostgreSQL with ``--postgres URL``, a scratch database: its schema
is dropped), 30 picks of a simulated person (one of the nine at random, seeded),
then reads the rows back: each generation's stored payload (state + shown + picks)
as stored now (the current generation whole, earlier ones as deltas,
storage/history.py) against the same states stored whole, as before.  Also checks
that every generation reads back as it was shown.

    .venv/bin/python bench/history_size.py [--quick] [--picks 30] [--postgres URL]
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import tempfile
import time

from sqlalchemy import create_engine, select, text

from shapebreeder.api import create_app
from shapebreeder.storage import evolutions as store
from shapebreeder.storage.db import normalise_url
from shapebreeder.storage.tables import Generation

TARGET = 8 * 1024  # bytes per generation, median (issue 12)


def _json_bytes(value) -> int:
    return len(json.dumps(value, separators=(",", ":")).encode())


def session(url: str, picks: int, seed: int) -> dict:
    app = create_app({"DATABASE_URL": url, "TESTING": True, "RATE_LIMIT": "off"})
    client = app.test_client()
    body = client.post("/api/evolutions", json={"params": {"seed": seed}}).get_json()
    seen = [body]
    rng = random.Random(seed)
    began = time.perf_counter()
    for _ in range(picks):
        pick = rng.choice(seen[-1]["shown"])["id"]
        response = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": [pick]})
        assert response.status_code == 200, response.get_json()
        seen.append(response.get_json())
    stepping = time.perf_counter() - began
    database = app.extensions["shapebreeder.database"]
    with database.session() as s:
        rows = s.execute(select(Generation).where(Generation.evolution_id == body["id"])
                         .order_by(Generation.number)).scalars().all()
        now = [len(r.state) + _json_bytes(r.shown) + _json_bytes(r.picks) for r in rows]
    began = time.perf_counter()
    before = []
    for number, shown in enumerate(seen):
        read = client.get(f"/api/evolutions/{body['id']}/generations/{number}").get_json()
        assert read["shown"] == shown["shown"], f"generation {number} reads back differently"
        state = store.load_generation(database, body["id"], number).state
        full_shown = [{"id": i["id"], "genome": i["genome"]} for i in shown["shown"]]
        before.append(len(store.pack(state)) + _json_bytes(full_shown) + _json_bytes(read["picks"]))
    reading = time.perf_counter() - began
    database.dispose()
    return {"now": now, "before": before, "step_s": stepping / picks, "read_s": reading / len(seen)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: 8 picks")
    parser.add_argument("--picks", type=int, default=30)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--postgres", help="a scratch PostgreSQL database URL (its schema is dropped)")
    args = parser.parse_args()
    if args.quick:
        args.picks = 8
    targets = []
    with tempfile.TemporaryDirectory() as folder:
        targets.append(("SQLite", f"sqlite:///{folder}/history.sqlite3"))
        if args.postgres:
            engine = create_engine(normalise_url(args.postgres), isolation_level="AUTOCOMMIT")
            with engine.connect() as connection:
                connection.execute(text("DROP SCHEMA IF EXISTS public CASCADE"))
                connection.execute(text("CREATE SCHEMA public"))
            engine.dispose()
            targets.append(("PostgreSQL", args.postgres))
        failed = False
        print(f"{args.picks} picks, default evolution on the human; bytes per generation (state + shown + picks)")
        print(f"{'':12}{'median now':>12}{'mean now':>10}{'median before':>15}{'ratio':>8}{'read ms':>9}")
        for name, url in targets:
            r = session(url, args.picks, args.seed)
            median_now, median_before = statistics.median(r["now"]), statistics.median(r["before"])
            print(f"{name:12}{median_now:12.0f}{statistics.mean(r['now']):10.0f}{median_before:15.0f}"
                  f"{median_before / median_now:7.1f}x{r['read_s'] * 1e3:9.1f}")
            failed |= median_now > TARGET
    print(f"target: median <= {TARGET} bytes per generation: " + ("missed" if failed else "met"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
