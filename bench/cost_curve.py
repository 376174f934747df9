"""Benchmark: what a step costs per population, and where the default step's CPU goes.

Run alone: ``.venv/bin/python bench/cost_curve.py`` (``--quick`` for a smoke run;
``--plot docs/cost-per-population.png`` also draws the curve, needs matplotlib:
``pip install -e '.[bench]'``).

For each population: the prototype's step (bench/step.py's DEAP + ``gp.compile`` +
Python loop over the 10,000 grid points), the engine's paper step, and the default
step (``guided`` on the human, after a few picks), CPU time, best of a few, measured
in one run so the ratios are side by side.  Issue 12's targets compare against the
prototype at population 100 (the paper's); the ratio at the same population is
printed beside it.  Then the default step (population 300) split into its phases
(fitness, vary, tidy, fit, extend, simplify, showcase, ...; nested calls count in
their callers too), so a next change starts from where the time is.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import collections  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import step as bench_step  # noqa: E402  (bench/step.py, beside this file)
from shapebreeder.evolution import engine, proposals, step  # noqa: E402

POPULATIONS = (100, 200, 300, 600, 1000)


def best_step(state, mesh, repeats: int) -> float:
    """Best CPU seconds of one step over ``repeats``, picks cycling over three cells."""
    times = []
    for k in range(repeats):
        began = time.process_time()
        step(state, [state.shown_ids[1 + k % 3]], model=mesh)
        times.append(time.process_time() - began)
    return min(times)


def phases(state, mesh, steps: int) -> tuple[float, dict[str, float]]:
    """(CPU seconds per step, seconds per step in each phase) over ``steps`` steps."""
    spent: collections.Counter = collections.Counter()
    originals = []

    def wrap(owner, name, label):
        function = getattr(owner, name)

        def timed(*args, **kwargs):
            began = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                spent[label] += time.process_time() - began

        originals.append((owner, name, function))
        setattr(owner, name, timed)

    run = engine._Run
    for name, label in (("fitness", "fitness (evaluate + score)"), ("vary", "vary (DEAP operators)"),
                        ("tidy", "tidy"), ("simplify", "simplify (tidy + expr.simplify)"),
                        ("showcase", "showcase (the nine)"), ("__init__", "run set-up (samples)")):  # fmt: skip
        wrap(run, name, label)
    wrap(proposals, "fit", "fit constants")
    wrap(proposals, "extend", "additive steps")
    wrap(engine, "Posterior", "posterior set-up")
    wrap(engine, "_state", "state (compact)")
    try:
        began = time.process_time()
        for k in range(steps):
            step(state, [state.shown_ids[1 + k % 3]], model=mesh)
        total = (time.process_time() - began) / steps
    finally:
        for owner, name, function in originals:
            setattr(owner, name, function)
    return total, {label: seconds / steps for label, seconds in spent.items()}


def plot(path: str, rows: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    populations = [r["population"] for r in rows]
    figure, (left, right) = plt.subplots(1, 2, figsize=(10, 5))
    for key, label in (("prototype", "prototype (DEAP, Python loop)"), ("paper", "engine, paper GA"),
                       ("guided", "engine, default (guided, human)")):  # fmt: skip
        left.plot(populations, [r[key] * 1e3 for r in rows], marker="o", label=label)
    left.set_xlabel("population")
    left.set_ylabel("CPU ms per step")
    left.set_yscale("log")
    left.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    left.set_title("CPU per step")
    proto_100 = rows[0]["prototype"] if rows[0]["population"] == 100 else None
    right.plot(populations, [r["prototype"] / r["guided"] for r in rows], marker="o",
               label="default vs prototype, same population")  # fmt: skip
    if proto_100 is not None:
        right.plot(populations, [proto_100 / r["guided"] for r in rows], marker="o",
                   label="default vs prototype at 100 (issue 12)")  # fmt: skip
    right.axhline(100, color="grey", linestyle="--", label="target 100x")
    right.set_yscale("log")
    right.set_xlabel("population")
    right.set_ylabel("times cheaper")
    right.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    right.set_title("ratio")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    print(f"plotted {path}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="populations 100 and 300, fewer repeats")
    parser.add_argument("--plot", help="draw the curve into this PNG (matplotlib)")
    args = parser.parse_args()
    populations = (100, 300) if args.quick else POPULATIONS
    repeats = 2 if args.quick else 7
    growth = 3 if args.quick else 10
    mesh = bench_step.human()
    rows = []
    print("(CPU time; best of %d per population; prototype best of %d)" % (repeats, 1 if args.quick else 2))
    print(f"{'population':>10}{'prototype':>12}{'paper':>10}{'default':>10}{'ratio':>8}{'vs proto 100':>14}")
    for population in populations:
        pset, toolbox, individuals = bench_step.prototype_population(population, growth)
        sample = 10 if args.quick else None
        proto = min(bench_step.prototype_step(pset, toolbox, individuals, sample)["step"]
                    for _ in range(1 if args.quick or population > 300 else 2))  # fmt: skip
        paper_state = bench_step.evolved_state(population, growth)
        paper = best_step(paper_state, None, repeats)
        guided_state = bench_step.evolved_state(population, growth, fitness="guided", model=mesh)
        guided = best_step(guided_state, mesh, repeats)
        rows.append({"population": population, "prototype": proto, "paper": paper, "guided": guided})
        print(f"{population:>10}{proto * 1e3:10.0f}ms{paper * 1e3:8.1f}ms{guided * 1e3:8.1f}ms"
              f"{proto / guided:7.0f}x{rows[0]['prototype'] / guided:13.0f}x")  # fmt: skip
    default = bench_step.evolved_state(300, growth, fitness="guided", model=mesh)
    total, parts = phases(default, mesh, 4 if args.quick else 20)
    print(f"\ndefault step (guided, 300, human): {total * 1e3:.1f} ms CPU; phases (nested ones count in their callers too)")
    for label, seconds in sorted(parts.items(), key=lambda item: -item[1]):
        print(f"  {label:34}{seconds * 1e3:7.1f} ms {seconds / total:6.0%}")
    if args.plot:
        plot(args.plot, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
