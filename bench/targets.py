"""Targets and seeds of the benchmark, in two splits that share nothing.

- ``tuning``: random genomes drawn from TUNING_SEED and the paper's Figure 7
  equations as printed; run seeds from 1000.  Constants are chosen on this split
  only (and on the tuning models, bench/surfaces.py).
- ``held-out``: random genomes drawn from HELD_OUT_SEED and Figure 7 *kinds*
  with other variables and constants (``sin(1.7 * z)`` for ``sin(x)``,
  ``z / (z + y)`` for ``x / (x + z)``, none equal to the printed one); run seeds
  from 500,000.  Never looked at while tuning: the figures in docs/evolution.md.

Random genomes: depth 2-4 in each mode (uniform, axes, normal), drawn by this
file's own generator (not the engine's), uniform over the primitive table;
the dead (the issue's rules, people.Viewer.dead) and the mostly clamped (more
than half of the displacement components at the clamp) are rejected -- nobody
aims for those.  Targets are drawn and judged on each model.
"""

from __future__ import annotations

import random

import numpy as np

from shapebreeder.expr.parse import parse
from shapebreeder.expr.primitives import CONSTANT_RANGE, PRIMITIVES, VARIABLES
from shapebreeder.expr.tree import MODES, depth, validate_genome

TUNING_SEED = 20240601
HELD_OUT_SEED = 20261217
SPLITS = ("tuning", "held-out")
RUN_SEED = {"tuning": 1000, "held-out": 500_000}
MOSTLY_CLAMPED = 0.5
FIGURE_7 = ("sin(x)", "sin(x) * sin(y)", "ceil(y)", "sin(cos(z - y))", "sin(y)", "sin(y * time)", "x / (x + z)", "x / z")
# The same eight as kinds: u, v distinct variables, a a constant.
FIGURE_7_KINDS = ("sin({a} * {u})", "sin({u}) * sin({v})", "ceil({a} * {u})", "sin(cos({u} - {v}))",
                  "sin({a} * {u})", "sin({u} * time)", "{u} / ({u} + {v})", "{u} / {v}")  # fmt: skip
KINDS = (*MODES, "fig7")


def random_tree(rng: random.Random, height: int, full: bool) -> list | str | float:
    """A tree of depth at most ``height`` (exactly, when ``full``), uniform over the
    primitive table; leaves uniform over x, y, z, t and a constant in [-1, 1)."""
    leaves = len(VARIABLES) + 1
    if height == 0 or (not full and rng.random() < leaves / (leaves + len(PRIMITIVES))):
        k = rng.randrange(leaves)
        return VARIABLES[k] if k < len(VARIABLES) else rng.uniform(*CONSTANT_RANGE)
    primitive = PRIMITIVES[rng.choice(sorted(PRIMITIVES))]
    return [primitive.name, *(random_tree(rng, height - 1, full) for _ in range(primitive.arity))]


def acceptable(viewer, genome) -> bool:
    seen = viewer.see(genome)
    if viewer.dead(seen):
        return False
    clamped = np.abs(seen.clamped) >= viewer.max_displacement * (1 - 1e-6)
    return float(clamped.mean()) <= MOSTLY_CLAMPED


def figure_7_variant(rng: random.Random, k: int) -> str:
    """Figure 7's ``k``-th equation as a kind: other variables, another constant."""
    while True:
        u, v = rng.sample(("x", "y", "z"), 2)
        text = FIGURE_7_KINDS[k].format(u=u, v=v, a=f"{rng.uniform(0.5, 2.0):.2f}")
        if text.replace(" ", "") != FIGURE_7[k].replace(" ", ""):
            return text


def targets(viewer, per_mode: int, figure_7: int, split: str = "tuning") -> list[dict]:
    """Random targets of depth 2-4 per mode, then ``figure_7`` of Figure 7's (as
    printed for tuning, as kinds held out), each {"name", "genome", "kind"}."""
    seed = TUNING_SEED if split == "tuning" else HELD_OUT_SEED
    out = []
    for mode, width in MODES.items():
        rng = random.Random(f"{seed} {mode}")  # per mode: fewer targets are a prefix of more
        found = 0
        while found < per_mode:
            height = rng.choice((2, 3, 4))
            trees = [random_tree(rng, height, rng.random() < 0.5) for _ in range(width)]
            if max(depth(tree) for tree in trees) < 2:
                continue
            genome = validate_genome({"mode": mode, "trees": trees})
            if acceptable(viewer, genome):
                out.append({"name": f"{mode} {found + 1}", "genome": genome.to_json(), "kind": mode})
                found += 1
    rng = random.Random(f"{seed} fig7")
    for k in range(min(figure_7, len(FIGURE_7))):
        text = FIGURE_7[k] if split == "tuning" else figure_7_variant(rng, k)
        if split != "tuning":
            for _ in range(20):  # a kind drawn dead or clamped on this model: draw again
                if acceptable(viewer, validate_genome({"mode": "uniform", "trees": [parse(text)]})):
                    break
                text = figure_7_variant(rng, k)
        out.append({"name": f"fig7 {text}", "genome": {"mode": "uniform", "trees": [parse(text)]}, "kind": "fig7"})
    return out


def run_seed(split: str, target_number: int, seed: int) -> int:
    return RUN_SEED[split] + 17 * target_number + seed
