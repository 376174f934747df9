"""POST /steps through HTTP and the database, against the engine step alone.

Starts `shapebreeder serve` (gunicorn) on a fresh SQLite file, creates an evolution
(population 100), and times N steps over loopback; then times the engine's own
`step` on the same kind of state in this process.  Prints medians and their ratio
(target: HTTP median within 2x of the engine step).

    .venv/bin/python bench/http_step.py [--quick] [--steps N] [--population P]
"""

from __future__ import annotations

import argparse
import http.client
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "system"))

from servers import Server, request  # noqa: E402

from shapebreeder import evolution  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--steps", type=int, default=40)
    parser.add_argument("--population", type=int, default=100)
    args = parser.parse_args()
    steps = 5 if args.quick else args.steps

    with tempfile.TemporaryDirectory() as folder:
        server = Server(f"sqlite:///{folder}/bench.sqlite3", Path(folder) / "server.log", workers=2)
        try:
            status, body = request(server.url + "/api/evolutions", {"params": {"seed": 1, "population": args.population}})
            assert status == 201, body
            # One kept-alive connection, as a browser would use.
            connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=60)
            http_times = []
            for _ in range(steps):
                pick = body["shown"][0]["id"]
                began = time.perf_counter()
                connection.request("POST", f"/api/evolutions/{body['id']}/steps", json.dumps({"picks": [pick]}),
                                   {"Content-Type": "application/json"})
                response = connection.getresponse()
                body = json.loads(response.read())
                http_times.append(time.perf_counter() - began)
                assert response.status == 200, body
            connection.close()
        finally:
            server.stop()

    state = evolution.start(evolution.Params.from_json({"seed": 1, "population": args.population}))
    engine_times = []
    for _ in range(steps):
        pick = state.shown[0].id
        began = time.perf_counter()
        state = evolution.step(state, [pick])
        engine_times.append(time.perf_counter() - began)

    http_median = statistics.median(http_times)
    engine_median = statistics.median(engine_times)
    print(f"population {args.population}, {steps} steps each")
    print(f"engine step alone:          median {engine_median * 1000:8.2f} ms")
    print(f"POST /steps (HTTP + SQLite): median {http_median * 1000:8.2f} ms  p90 {sorted(http_times)[int(0.9 * (steps - 1))] * 1000:.2f} ms")
    print(f"ratio HTTP / engine: {http_median / engine_median:.2f}x (target <= 2x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
