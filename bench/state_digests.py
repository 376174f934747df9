"""Digests of engine states, to tell whether a change to the engine is bit-identical.

Run before and after a change, then compare the two files byte for byte:

    .venv/bin/python bench/state_digests.py /tmp/before.json
    # ... the change ...
    .venv/bin/python bench/state_digests.py /tmp/after.json
    cmp /tmp/before.json /tmp/after.json && echo bit-identical

18 runs on the human: guided at population 300 and 60, the paper's GA at 100; modes
uniform, axes and normal; two seeds; 8 steps each, with one- and two-pick rounds and
one 3-generation step.  Each state's JSON (keys sorted) is hashed (SHA-256).  A
change that keeps every digest needs no simulated-person run (docs/evolution.md);
one that changes them does (bench/simulated_user.py, same seeds before and after).
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import hashlib  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from step import human  # noqa: E402  (bench/step.py, beside this file)
from shapebreeder.evolution import Params, start, step  # noqa: E402

RUNS = [(fitness, population, mode, seed) for fitness, population in (("guided", 300), ("guided", 60), ("paper", 100))
        for mode in ("uniform", "axes", "normal") for seed in (1, 2)]  # fmt: skip
STEPS = 8


def digests() -> dict[str, list[str]]:
    mesh = human()
    out = {}
    for fitness, population, mode, seed in RUNS:
        params = Params.from_json({"population": population, "seed": seed, "fitness": fitness, "mode": mode})
        state = start(params, model=mesh)
        texts = [json.dumps(state.to_json(), sort_keys=True)]
        for k in range(STEPS):
            picks = [state.shown_ids[(k * 3 + seed) % len(state.shown_ids)]]
            if k % 4 == 3:
                picks.append(state.shown_ids[(k + 5) % len(state.shown_ids)])
            state = step(state, picks, generations=3 if k == 5 else 1, model=mesh)
            texts.append(json.dumps(state.to_json(), sort_keys=True))
        out[f"{fitness}-{population}-{mode}-{seed}"] = [hashlib.sha256(t.encode()).hexdigest() for t in texts]
    return out


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    result = digests()
    Path(sys.argv[1]).write_text(json.dumps(result, indent=1) + "\n")
    print(f"{len(result)} runs, {sum(len(v) for v in result.values())} states -> {sys.argv[1]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
