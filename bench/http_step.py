"""The default Next through HTTP, side by side with the paper's prototype step.

Starts `shapebreeder serve` (gunicorn, one worker) on a fresh SQLite file (and on
PostgreSQL with --postgres URL, a scratch database: its schema is dropped), creates
an evolution with the default parameters (guided, population 300, the human), and
then, interleaved round by round in one run, times

- one ``POST /steps`` over loopback (connected before the clock starts): its wall
  time (what a person waits for) and the CPU time the gunicorn worker spent on it (what the server
  pays; read from /proc, the worker serving nothing else);
- one step of the paper's prototype (bench/step.py: DEAP ``gp.compile`` and a Python
  loop over the 10,000 grid points, population 100), wall and CPU time;
- the engine's default step alone, in this process (CPU time).

Prints medians and the ratios (targets: HTTP Next >= 30x cheaper than the prototype,
the engine's default step >= 100x), and the response's size with the share of the GLSL
snippets in it.

    .venv/bin/python bench/http_step.py [--quick] [--rounds N] [--postgres URL]
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import http.client  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "system"))
sys.path.insert(0, str(ROOT / "bench"))

from servers import Server, request, reset_postgres  # noqa: E402
from step import human, prototype_population, prototype_step  # noqa: E402

from shapebreeder import evolution  # noqa: E402

HTTP_TARGET = 30.0
ENGINE_TARGET = 100.0
TICK = os.sysconf("SC_CLK_TCK")


def worker_pids(master: int) -> list[int]:
    try:
        with open(f"/proc/{master}/task/{master}/children") as handle:
            return [int(p) for p in handle.read().split()]
    except OSError:
        return []


def cpu_seconds(pid: int) -> float:
    with open(f"/proc/{pid}/stat") as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


def measure(label: str, url: str, rounds: int, folder: Path, prototype, proto_sample) -> dict:
    server = Server(url, folder / f"{label}.log", workers=1)
    out = {"http_wall": [], "http_cpu": [], "proto_wall": [], "proto_cpu": [], "engine_cpu": [], "bytes": [],
           "glsl": []}
    try:
        (worker,) = worker_pids(server.process.pid)
        status, body = request(server.url + "/api/evolutions", {"params": {"seed": 1}})
        assert status == 201, body
        mesh = human()
        state = evolution.start(evolution.Params.from_json({"seed": 1}), model=mesh)
        pset, toolbox, population = prototype
        for k in range(rounds + 2):  # the first two warm up (model cache, imports)
            pick = body["shown"][k % 3]["id"]
            # A fresh connection each round: the prototype's step outlasts gunicorn's
            # 2 s keep-alive (a browser reconnects the same way after an idle spell).
            connection = http.client.HTTPConnection("127.0.0.1", server.port, timeout=120)
            connection.connect()
            before, began = cpu_seconds(worker), time.perf_counter()
            connection.request("POST", f"/api/evolutions/{body['id']}/steps", json.dumps({"picks": [pick]}),
                               {"Content-Type": "application/json"})
            response = connection.getresponse()
            raw = response.read()
            wall = time.perf_counter() - began
            time.sleep(0.05)  # let the worker's tick-granular CPU count settle
            cpu = cpu_seconds(worker) - before
            assert response.status == 200, raw[:300]
            connection.close()
            body = json.loads(raw)
            began, began_cpu = time.perf_counter(), time.process_time()
            proto = prototype_step(pset, toolbox, population, proto_sample)
            proto_wall, proto_cpu = time.perf_counter() - began, time.process_time() - began_cpu
            began_cpu = time.process_time()
            state = evolution.step(state, [state.shown_ids[k % 3]], model=mesh)
            engine_cpu = time.process_time() - began_cpu
            if k < 2:
                continue
            if proto_sample is not None:  # --quick: the prototype's scaled figure
                proto_wall = proto_cpu = proto["step"]
            for key, value in (("http_wall", wall), ("http_cpu", cpu), ("proto_wall", proto_wall),
                               ("proto_cpu", proto_cpu), ("engine_cpu", engine_cpu), ("bytes", len(raw)),
                               ("glsl", sum(len(i["glsl"].encode()) for i in body["shown"]))):
                out[key].append(value)
    finally:
        server.stop()
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 rounds, the prototype sampled on 10 individuals")
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--postgres", help="also on this scratch PostgreSQL database (its schema is dropped)")
    args = parser.parse_args()
    rounds = 3 if args.quick else args.rounds
    prototype = prototype_population(100, 3 if args.quick else 10)
    targets = [("SQLite", None), *([("PostgreSQL", args.postgres)] if args.postgres else [])]
    missed = []
    with tempfile.TemporaryDirectory() as folder:
        for label, url in targets:
            if url is None:
                url = f"sqlite:///{folder}/http.sqlite3"
            else:
                reset_postgres(url)
            r = measure(label, url, rounds, Path(folder), prototype, 10 if args.quick else None)
            m = {key: statistics.median(values) for key, values in r.items()}
            print(f"\n== {label}: default evolution (guided, population 300, the human), {rounds} rounds, interleaved")
            print(f"{'':34}{'wall ms':>10}{'CPU ms':>10}")
            print(f"{'prototype step (paper, pop 100)':34}{m['proto_wall'] * 1e3:10.1f}{m['proto_cpu'] * 1e3:10.1f}")
            print(f"{'POST /steps (server worker CPU)':34}{m['http_wall'] * 1e3:10.1f}{m['http_cpu'] * 1e3:10.1f}")
            print(f"{'engine default step alone':34}{'':>10}{m['engine_cpu'] * 1e3:10.1f}")
            wall_ratio, cpu_ratio = m["proto_wall"] / m["http_wall"], m["proto_cpu"] / max(m["http_cpu"], 1e-3)
            engine_ratio = m["proto_cpu"] / m["engine_cpu"]
            print(f"HTTP Next vs prototype: {wall_ratio:.1f}x by wall time, {cpu_ratio:.1f}x by CPU "
                  f"(target {HTTP_TARGET:.0f}x); engine step alone: {engine_ratio:.1f}x (target {ENGINE_TARGET:.0f}x)")
            print(f"response: {m['bytes'] / 1e3:.1f} kB, of which the nine GLSL snippets {m['glsl'] / 1e3:.1f} kB")
            if min(wall_ratio, cpu_ratio) < HTTP_TARGET:
                missed.append(f"{label} HTTP {min(wall_ratio, cpu_ratio):.1f}x")
            if engine_ratio < ENGINE_TARGET:
                missed.append(f"engine {engine_ratio:.1f}x")
    print("\ntargets met" if not missed else "\ntargets missed: " + "; ".join(dict.fromkeys(missed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
