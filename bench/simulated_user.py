"""Benchmark: how many clicks a simulated person needs to reach the shape they want.

Run alone: ``.venv/bin/python bench/simulated_user.py`` (the paper's GA against
the default; ``--ablation`` for one ingredient at a time; ``--configs a,b`` for
some configurations only; ``--quick`` for a smoke run of a few targets).

The simulated user has a target genome the GA never sees.  Each generation they
pick the one of the nine shown whose displacement on the default human (every
vertex, at several times) is closest to the target's; one pick in ten is a random
cell instead (people are inconsistent).  Each pick is one step of one generation,
through the same calls the API makes (``start``, ``step`` with the evolution's
model mesh, and the State's JSON round trip between requests).

Distance = RMS difference of the two clamped displacement fields (expr.numeric's
``displacement`` with the run's max_displacement) / the target's own RMS
displacement: 1.0 is no better than showing the undeformed model, 0 the target.

Targets: random genomes of depth 2-4 in each mode (uniform, axes, normal), drawn
by this file's own generator (not the engine's), rejecting the dead (as below)
and the mostly clamped (more than half of the displacement components at
±max_displacement) -- nobody aims for those -- plus the paper's Figure 7
equations in mode uniform; each run with several seeds.

Reported per configuration: the median distance of the closest of the nine shown
after 10, 20 and 30 picks; the share of runs that showed a cell within 0.3 of the
target within 30 picks; the share of shown cells that are dead or duplicates by
the showcase's definitions (dead: not finite, largest |displacement| < 0.05, or
a static rigid shift, every displacement vector within 0.05 of their mean;
duplicate: max-abs difference from another cell of the same nine < 0.05),
measured here on the human's vertices, independently of the engine; and the
mean time of one step.
"""

from __future__ import annotations

import os

# One thread per worker process: the runs are spread over the cores already.
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import multiprocessing  # noqa: E402
import random  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from shapebreeder import meshes  # noqa: E402
from shapebreeder.evolution import Params, State, start, step  # noqa: E402
from shapebreeder.evolution.strategies import STRATEGIES, Strategy  # noqa: E402
from shapebreeder.expr import numeric  # noqa: E402
from shapebreeder.expr.parse import parse  # noqa: E402
from shapebreeder.expr.primitives import CONSTANT_RANGE, PRIMITIVES, VARIABLES  # noqa: E402
from shapebreeder.expr.tree import Genome, MODES, depth, genome_text, validate_genome  # noqa: E402

HUMAN = Path(__file__).resolve().parent.parent / "shapebreeder" / "models" / "human.json"
PICKS = 30
CHECKPOINTS = (10, 20, 30)
RANDOM_PICK = 0.1
CLOSE = 0.3
# The front end loops time over [-10, 10]: eight times spread over that loop.
USER_TIMES = tuple(-8.75 + 2.5 * k for k in range(8))
DEAD_REACH = 0.05  # the showcase's definitions, restated: this file measures on its own
SAME_BEHAVIOUR = 0.05
MOSTLY_CLAMPED = 0.5
TARGETS_PER_MODE = 12
SEEDS = 3
TARGET_SEED = 20240601
FIGURE_7 = ("sin(x)", "sin(x) * sin(y)", "ceil(y)", "sin(cos(z - y))", "sin(y)", "sin(y * time)", "x / (x + z)", "x / z")

P = STRATEGIES["paper"]
PAPER_RUN = {"fitness": "paper", "population": 100}  # the paper's configuration
# name -> (the run's params beside mode and seed, the Strategy the engine is
# handed instead of the one params' fitness names, or None).  The ablation adds
# one ingredient at a time to the paper's GA, ending at the default (guided).
_STEPS = [
    ("loop", dict(samples="loop")),
    ("+diverse", dict(showcase="diverse")),
    ("+fine", dict(fine_mutation=True, digits=3)),
    ("+adaptive", dict(adaptive_step=True)),
    ("+fit", dict(fit_constants=True)),
    ("+visible", dict(visible_start=True)),
    ("+history", dict(history=6, bred_share=0.5)),
    ("+additive", dict(additive=True)),
]
CONFIGS: dict[str, tuple[dict, Strategy | None]] = {
    "paper": (PAPER_RUN, None),
    "model": ({**PAPER_RUN, "fitness": "model"}, None),
    "tree": ({**PAPER_RUN, "fitness": "tree"}, None),
}
_strategy = P
for _name, _changes in _STEPS:
    _strategy = _strategy.with_(**_changes)
    CONFIGS[_name] = (PAPER_RUN, _strategy)
CONFIGS["+population 300"] = ({"population": 300}, _strategy)
CONFIGS["guided"] = ({}, None)  # the defaults: fitness guided, population 300
ABLATION = ("paper", *(name for name, _ in _STEPS), "+population 300")
DEFAULT_CONFIGS = ("paper", "guided")


def human() -> meshes.Mesh:
    """The default model as the API hands it to the engine."""
    return meshes.fitness_mesh(HUMAN.read_text())


class Viewer:
    """What the person sees: clamped displacements on the human at USER_TIMES."""

    def __init__(self, mesh: meshes.Mesh, max_displacement: float):
        self.points = np.asarray(mesh.vertices, dtype=np.float32)
        self.normals = np.asarray(mesh.normals, dtype=np.float32)
        self.t = np.asarray(USER_TIMES, dtype=np.float32).reshape(-1, 1)
        self.max_displacement = max_displacement

    def field(self, genome: Genome) -> tuple[np.ndarray, bool]:
        """(displacement, shape (times, vertices, 3); whether finite everywhere)."""
        variables = {"x": self.points[:, 0], "y": self.points[:, 1], "z": self.points[:, 2], "t": self.t}
        evaluator = numeric.Evaluator(variables, np.float32)
        finite = all(bool(np.isfinite(evaluator.evaluate(tree)).all()) for tree in genome.trees)
        value = numeric.displacement(
            genome, self.points, self.t, self.normals, max_displacement=self.max_displacement,
            dtype=np.float32, evaluator=evaluator,
        )  # fmt: skip
        return value, finite


def rms(field: np.ndarray) -> float:
    """Root mean square length of the displacement vectors."""
    flat = field.reshape(-1)
    return float(np.sqrt(np.dot(flat, flat) / (flat.size // 3)))


def dead(field: np.ndarray, finite: bool) -> bool:
    """Not finite somewhere, or moving nothing visibly: largest |displacement|
    below DEAD_REACH, or a static rigid shift (every displacement vector within
    DEAD_REACH of their mean: the model moves, its shape does not change)."""
    if not finite or float(np.abs(field).max()) < DEAD_REACH:
        return True
    return float(np.abs(field - field.mean(axis=(0, 1))).max()) < DEAD_REACH


def looks_alike(a: np.ndarray, b: np.ndarray) -> bool:
    """The showcase's look-alike rule: max-abs difference below SAME_BEHAVIOUR."""
    difference = (a - b).reshape(-1)
    # max|d| >= the root mean square of d: a cheap dot product settles most pairs.
    if np.dot(difference, difference) >= SAME_BEHAVIOUR**2 * difference.size:
        return False
    return float(np.abs(difference).max()) < SAME_BEHAVIOUR


# --- targets ---------------------------------------------------------------------


def random_tree(rng: random.Random, height: int, full: bool) -> list | str | float:
    """A tree of depth at most ``height`` (exactly, when ``full``), uniform over the
    primitive table; leaves uniform over x, y, z, t and a constant in [-1, 1)."""
    leaves = len(VARIABLES) + 1
    if height == 0 or (not full and rng.random() < leaves / (leaves + len(PRIMITIVES))):
        k = rng.randrange(leaves)
        return VARIABLES[k] if k < len(VARIABLES) else rng.uniform(*CONSTANT_RANGE)
    primitive = PRIMITIVES[rng.choice(sorted(PRIMITIVES))]
    return [primitive.name, *(random_tree(rng, height - 1, full) for _ in range(primitive.arity))]


def acceptable(viewer: Viewer, genome: Genome) -> bool:
    field, finite = viewer.field(genome)
    if dead(field, finite):
        return False
    clamped = np.abs(field) >= viewer.max_displacement * (1 - 1e-6)
    return float(clamped.mean()) <= MOSTLY_CLAMPED


def targets(viewer: Viewer, per_mode: int, figure_7: int) -> list[dict]:
    """Random targets of depth 2-4 per mode (dead and mostly clamped rejected),
    then the first ``figure_7`` of the paper's Figure 7 equations."""
    out = []
    for mode, width in MODES.items():
        rng = random.Random(f"{TARGET_SEED} {mode}")  # per mode: fewer targets are a prefix of more
        found = 0
        while found < per_mode:
            height = rng.choice((2, 3, 4))
            trees = [random_tree(rng, height, rng.random() < 0.5) for _ in range(width)]
            if max(depth(tree) for tree in trees) < 2:
                continue
            genome = validate_genome({"mode": mode, "trees": trees})
            if acceptable(viewer, genome):
                out.append({"name": f"{mode} {found + 1}", "genome": genome.to_json()})
                found += 1
    for text in FIGURE_7[:figure_7]:
        out.append({"name": f"fig7 {text}", "genome": {"mode": "uniform", "trees": [parse(text)]}})
    return out


KINDS = (*MODES, "fig7")


def kind(name: str, mode: str) -> str:
    """The kind of a target (by its name and mode): the mode, or fig7 for the
    paper's Figure 7 equations."""
    return "fig7" if name.startswith("fig7") else mode


# --- one run -------------------------------------------------------------------------


@dataclass
class Job:
    config: str
    target: dict
    seed: int
    picks: int


_MESH: meshes.Mesh | None = None


def _mesh() -> meshes.Mesh:
    global _MESH
    if _MESH is None:
        _MESH = human()
    return _MESH


def run(job: Job) -> dict:
    """One simulated person chasing one target: the closest shown after each pick."""
    mesh = _mesh()
    settings, strategy = CONFIGS[job.config]
    target = validate_genome(job.target["genome"])
    params = Params.from_json({**settings, "mode": target.mode, "seed": job.seed})
    viewer = Viewer(mesh, params.max_displacement)
    goal, _ = viewer.field(target)
    scale = rms(goal)
    user = random.Random(job.seed * 7919 + 1)
    closest, dead_cells, duplicates, cells, seconds = [], 0, 0, 0, 0.0
    offenders: list[str] = []  # the dead and duplicate cells' equations, for whoever chases them
    seen: dict[str, tuple[np.ndarray, bool]] = {}  # the last nine's fields, by genome

    began = time.process_time()
    state = start(params, model=mesh, strategy=strategy)
    seconds += time.process_time() - began
    for k in range(job.picks + 1):
        now: dict[str, tuple[np.ndarray, bool]] = {}
        fields, distances = [], []
        for individual in state.shown:
            key = json.dumps(individual.genome.to_json())
            field, finite = now[key] = seen.get(key) or now.get(key) or viewer.field(individual.genome)
            cells += 1
            if dead(field, finite):
                dead_cells += 1
                offenders.append(f"dead at pick {k}: {genome_text(individual.genome)}")
            elif any(looks_alike(field, other) for other in fields):
                duplicates += 1
                offenders.append(f"duplicate at pick {k}: {genome_text(individual.genome)}")
            fields.append(field)
            distances.append(rms(field - goal) / scale)
        seen = now
        closest.append(min(distances))
        if k == job.picks:
            break
        if user.random() < RANDOM_PICK:
            choice = user.randrange(len(distances))
        else:
            choice = int(np.argmin(distances))
        # Between requests the state lives only as JSON, as in the API.
        state = State.from_json(json.loads(json.dumps(state.to_json())))
        began = time.process_time()
        state = step(state, [state.shown_ids[choice]], 1, model=mesh, strategy=strategy)
        seconds += time.process_time() - began
    best = validate_genome(state.shown[int(np.argmin(distances))].genome.to_json())
    return {
        "config": job.config, "target": job.target["name"], "mode": target.mode, "seed": job.seed,
        "closest": closest, "dead": dead_cells, "duplicates": duplicates, "cells": cells,
        "seconds": seconds, "steps": job.picks + 1, "best": genome_text(best), "offenders": offenders,
    }  # fmt: skip


# --- the table --------------------------------------------------------------------


def _by_config(results: list[dict], configs: list[str]):
    """(name, its runs) for each configuration that has runs, in ``configs`` order."""
    for name in configs:
        mine = [r for r in results if r["config"] == name]
        if mine:
            yield name, mine


def summarise(results: list[dict], configs: list[str], picks: int) -> str:
    checkpoints = [c for c in CHECKPOINTS if c <= picks] or [picks]
    head = f"{'configuration':24}" + "".join(f"{'@' + str(c):>7}" for c in checkpoints)
    head += f"{'<0.3':>7}{'dead':>7}{'dupl':>7}{'ms/step':>9}"
    lines = [head, "-" * len(head)]
    for name, mine in _by_config(results, configs):
        row = f"{name:24}"
        for c in checkpoints:
            row += f"{np.median([r['closest'][c] for r in mine]):7.3f}"
        reached = np.mean([min(r["closest"][: picks + 1]) <= CLOSE for r in mine])
        cells = sum(r["cells"] for r in mine)
        row += f"{reached:7.0%}{sum(r['dead'] for r in mine) / cells:7.1%}"
        row += f"{sum(r['duplicates'] for r in mine) / cells:7.1%}"
        row += f"{1e3 * sum(r['seconds'] for r in mine) / sum(r['steps'] for r in mine):9.1f}"
        lines.append(row)
    return "\n".join(lines)


def by_mode(results: list[dict], configs: list[str], picks: int) -> str:
    groups = KINDS
    head = f"{'median after ' + str(picks) + ' picks':24}" + "".join(f"{g:>9}" for g in groups)
    lines = [head, "-" * len(head)]
    for name, mine in _by_config(results, configs):
        row = f"{name:24}"
        for group in groups:
            part = [r for r in mine if kind(r["target"], r["mode"]) == group]
            row += f"{np.median([r['closest'][picks] for r in part]):9.3f}" if part else f"{'-':>9}"
        lines.append(row)
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: a few targets, one seed, 10 picks")
    parser.add_argument("--configs", default=",".join(DEFAULT_CONFIGS), help="comma-separated: " + ", ".join(CONFIGS))
    parser.add_argument("--ablation", action="store_true", help="the ablation's configurations: " + ", ".join(ABLATION))
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--targets-per-mode", type=int, help=f"random targets per mode (default {TARGETS_PER_MODE})")
    parser.add_argument("--seeds", type=int, help=f"runs per target (default {SEEDS})")
    parser.add_argument("--json", help="also write every run's result to this file")
    parser.add_argument("--model", type=Path, help="another model's JSON (default: the human, shapebreeder/models)")
    parser.add_argument("--kinds", help="only these kinds of target, comma-separated: " + ", ".join(KINDS))
    args = parser.parse_args()
    if args.model is not None:
        global HUMAN  # read by human(); worker processes fork with it
        HUMAN = args.model
    configs = list(ABLATION) if args.ablation else [c for c in args.configs.split(",") if c]
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown:
        parser.error(f"unknown configuration(s): {', '.join(unknown)}")
    per_mode, figure_7, seeds, picks = (1, 2, 1, 10) if args.quick else (TARGETS_PER_MODE, len(FIGURE_7), SEEDS, PICKS)
    per_mode = per_mode if args.targets_per_mode is None else args.targets_per_mode
    seeds = seeds if args.seeds is None else args.seeds
    chosen = targets(Viewer(human(), Params().max_displacement), per_mode, figure_7)
    jobs = [Job(c, t, 1000 + 17 * k + s, picks) for c in configs for k, t in enumerate(chosen) for s in range(seeds)]
    if args.kinds:  # after numbering, so each run keeps its seed from the whole set
        kinds = set(args.kinds.split(","))
        if kinds - set(KINDS):
            parser.error(f"unknown kind(s): {', '.join(sorted(kinds - set(KINDS)))}")
        jobs = [job for job in jobs if kind(job.target["name"], job.target["genome"]["mode"]) in kinds]
    print(f"{len(chosen)} targets x {seeds} seed(s) x {len(configs)} configuration(s)"
          f"{' (kinds ' + args.kinds + ')' if args.kinds else ''}: {len(jobs)} runs, {picks} picks each, "
          f"{args.processes} processes")  # fmt: skip
    began = time.perf_counter()
    if args.processes > 1:
        with multiprocessing.get_context("fork").Pool(args.processes) as pool:
            results = list(pool.imap_unordered(run, jobs, chunksize=1))
    else:
        results = [run(job) for job in jobs]
    print(summarise(results, configs, picks))
    print()
    print(by_mode(results, configs, picks))
    print(f"\n{time.perf_counter() - began:.0f} s in all")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
