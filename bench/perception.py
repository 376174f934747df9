"""Benchmark: what each simulated person can tell along the way to their target.

Run alone: ``.venv/bin/python bench/perception.py`` (the tuning split's targets on
the human, the bunny and Suzanne); ``--split``, ``--models``, ``--targets-per-mode``
and ``--figure-7`` as in bench/simulated_user.py.

For each target T, the cells ``lambda * T`` on the straight way from the undeformed
model (lambda 0) to the target (lambda 1) are at the benchmark's yardstick
``1 - lambda`` exactly.  This prints, per person (bench/people.py), the median
distance that person perceives at each point of that way (1.0: the undeformed
model).  A person whose perceived distance stays near 1 while the yardstick falls
from 1 to 0.3 cannot tell a cell at 0.3 from the rest shape by looking: their
picks carry little about the first 70 % of the way, whatever the strategy shows.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # bench's own modules
import people  # noqa: E402
import simulated_user  # noqa: E402
import targets  # noqa: E402
from shapebreeder.expr.tree import validate_genome  # noqa: E402

LAMBDAS = (0.0, 0.5, 0.7, 0.8, 0.9, 0.95)


def perceived_along(viewer, genome) -> dict[str, list[float]]:
    """For each person, the perceived distance of ``lambda * T`` at each of LAMBDAS."""
    goal = viewer.see(genome)
    out: dict[str, list[float]] = {}
    for name, person in people.PEOPLE.items():
        row = []
        for lam in LAMBDAS:
            cell = people.Seen(np.ascontiguousarray(lam * goal.clamped), lam * goal.raw, True)
            row.append(viewer.perceived(person, cell, goal))
        out[name] = row
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--split", choices=targets.SPLITS, default="tuning")
    parser.add_argument("--models", default="human,bunny,suzanne")
    parser.add_argument("--targets-per-mode", type=int, default=2)
    parser.add_argument("--figure-7", type=int, default=2)
    args = parser.parse_args()
    print(f"split {args.split}; perceived distance (median over targets) of the cell at each yardstick on the")
    print("straight way from the undeformed model to the target\n")
    header = " | ".join(f"{1 - lam:.2f}" for lam in LAMBDAS)
    print(f"| model | person | targets | {header} |")
    print("|---|---|---|" + "---|" * len(LAMBDAS))
    for name in args.models.split(","):
        _, viewer = simulated_user.model(name)
        found = targets.targets(viewer, args.targets_per_mode, args.figure_7, args.split)
        rows = [perceived_along(viewer, validate_genome(t["genome"])) for t in found]
        for person in people.PEOPLE:
            medians = np.median(np.array([row[person] for row in rows]), axis=0)
            print(f"| {name} | {person} | {len(rows)} | " + " | ".join(f"{m:.2f}" for m in medians) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
