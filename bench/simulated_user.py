"""Benchmark: how many clicks simulated people need to reach the shape they want.

Run alone: ``.venv/bin/python bench/simulated_user.py`` (the paper's GA against
the default on the tuning split, the human, every person); ``--split held-out
--models all`` for the figures in docs/evolution.md; ``--ablation`` for one
ingredient at a time; ``--configs a,b``, ``--models a,b``, ``--people a,b`` for
some only; ``--quick`` for a smoke run.

A simulated person (bench/people.py: four of them, differing in the moments of
the loop they judge, the distance they perceive, how often they slip, whether
they pick two cells) has a target genome the GA never sees.  Each generation
they pick among the nine shown; each pick is one step of one generation,
through the same calls the API makes (``start``, ``step`` with the evolution's
model mesh, and the State's JSON round trip between requests).

Models (bench/surfaces.py): the human, the bunny and Suzanne (tuning), and the
teapot, torus knot, sphere, a low-poly rook and a rigged creature (never tuned
on); what the person sees is sampled by surface area.  Targets and seeds come in
two splits, tuning and held-out (bench/targets.py).

Every run is measured by one yardstick whatever the person perceives: the
area-weighted RMS difference of the clamped displacements over the whole time
loop divided by the target's own (1.0: no better than the undeformed model).
Reported: the median of the closest shown cell after 10, 20 and 30 picks; the
share of runs with a cell within 0.3 by pick 10 and by pick 30; the share of
shown cells that are dead or duplicates by the issue's rules (people.Viewer,
on its own points and times, independently of the engine); CPU per step.
"""

from __future__ import annotations

import os

# One thread per worker process: the runs are spread over the cores already.
for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import multiprocessing  # noqa: E402
import random  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))  # bench's own modules, however this file is loaded
import people  # noqa: E402  (bench/, beside this file)
import surfaces  # noqa: E402
import targets  # noqa: E402
from shapebreeder.evolution import Params, State, start, step  # noqa: E402
from shapebreeder.evolution.strategies import STRATEGIES, Strategy  # noqa: E402
from shapebreeder.expr import glsl  # noqa: E402
from shapebreeder.expr.simplify import simplify_genome  # noqa: E402
from shapebreeder.expr.tree import Genome, genome_text, validate_genome  # noqa: E402

PICKS = 30
CHECKPOINTS = (10, 20, 30)
CLOSE = 0.3
EQUATIONS_AT = 20  # the pick after which the nine shown equations are measured
TARGETS_PER_MODE = 4
FIGURE_7_COUNT = 4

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
# The default with the engine's samples strided by index, not spread by area (the
# model without its vertices' areas, as before issue 11).
CONFIGS["guided-by-index"] = ({}, None)
BY_INDEX = {"guided-by-index"}
# The default with another node budget (issue 13: how short the search keeps the
# equations), and without the engine's simplification (stepping stones: PySR's
# warning that simplifying at every step can cost the search).
for _budget in (28, 30, 32):
    CONFIGS[f"guided parsimony {_budget}"] = ({}, STRATEGIES["guided"].with_(parsimony=_budget))
CONFIGS["guided unsimplified"] = ({}, STRATEGIES["guided"].with_(simplify=False))
# The default with a cell between the pick and the pick before it in each nine
# (issue 11: a way back for a person whose pick said little).
CONFIGS["guided blend"] = ({}, STRATEGIES["guided"].with_(blend=0.5))
# The default at smaller populations (issue 12: a step's cost against what it buys).
for _population in (150, 200):
    CONFIGS[f"guided population {_population}"] = ({"population": _population}, None)
# The default, with each person also marking the cell they like least "not like this".
CONFIGS["guided marks"] = ({}, None)
MARKING = {"guided marks"}
ABLATION = ("paper", *(name for name, _ in _STEPS), "+population 300")
DEFAULT_CONFIGS = ("paper", "guided")

_MODELS: dict[str, tuple] = {}  # name -> (engine mesh, Viewer), per process


def model(name: str) -> tuple:
    """(the mesh the API hands the engine, the person's Viewer) of a model."""
    if name not in _MODELS:
        _MODELS[name] = (surfaces.engine_mesh(name), people.Viewer(surfaces.surface(name), Params().max_displacement))
    return _MODELS[name]


# --- one run -------------------------------------------------------------------------


@dataclass
class Job:
    config: str
    model: str
    person: str
    split: str
    target: dict
    seed: int
    picks: int


def run(job: Job) -> dict:
    """One simulated person chasing one target: the closest shown (by the
    yardstick) after each pick, and the cells that break the issue's rules."""
    mesh, viewer = model(job.model)
    if job.config in BY_INDEX:
        mesh = dataclasses.replace(mesh, areas=None)
    person = people.PEOPLE[job.person]
    settings, strategy = CONFIGS[job.config]
    target = validate_genome(job.target["genome"])
    params = Params.from_json({**settings, "mode": target.mode, "seed": job.seed})
    goal = viewer.see(target)
    user = random.Random(job.seed * 7919 + 1)
    closest, dead_cells, duplicates, cells, seconds = [], 0, 0, 0, 0.0
    felt: list[float] = []  # the closest by the person's own distance, after each pick
    chars: list[int] = []
    texts: list[str] = []
    ops: list[int] = []
    offenders: list[str] = []  # the dead and duplicate cells' equations, for whoever chases them
    seen: dict[str, people.Seen] = {}  # the last nine, by genome

    began = time.process_time()
    state = start(params, model=mesh, strategy=strategy)
    seconds += time.process_time() - began
    for k in range(job.picks + 1):
        now: dict[str, people.Seen] = {}
        shown: list[people.Seen] = []
        yardstick, perceived = [], []
        for individual in state.shown:
            key = json.dumps(individual.genome.to_json())
            cell = now[key] = seen.get(key) or now.get(key) or viewer.see(individual.genome)
            cells += 1
            if viewer.dead(cell):
                dead_cells += 1
                offenders.append(f"dead at pick {k}: {genome_text(individual.genome)}")
            elif any(viewer.duplicate(cell, other) for other in shown):
                duplicates += 1
                offenders.append(f"duplicate at pick {k}: {genome_text(individual.genome)}")
            shown.append(cell)
            yardstick.append(viewer.yardstick(cell, goal))
            perceived.append(viewer.perceived(person, cell, goal))
        seen = now
        closest.append(min(yardstick))
        felt.append(min(perceived))
        if k == EQUATIONS_AT:  # what the person reads, and what the GPU computes, of the nine
            texts = [shown_text(i.genome) for i in state.shown]
            chars = [len(text) for text in texts]
            ops = [glsl.operations(glsl.displacement_function(shown_genome(i.genome))) for i in state.shown]
        if k == job.picks:
            break
        choice = person.choose(perceived, user)
        marked = person.mark(perceived, choice, user) if job.config in MARKING else []
        # Between requests the state lives only as JSON, as in the API.
        state = State.from_json(json.loads(json.dumps(state.to_json())))
        began = time.process_time()
        state = step(state, [state.shown_ids[c] for c in choice], 1, model=mesh, strategy=strategy,
                     rejects=[state.shown_ids[c] for c in marked])
        seconds += time.process_time() - began
    best = validate_genome(state.shown[int(np.argmin(yardstick))].genome.to_json())
    return {
        "config": job.config, "model": job.model, "person": job.person, "split": job.split,
        "target": job.target["name"], "kind": job.target["kind"], "mode": target.mode, "seed": job.seed,
        "closest": closest, "felt": felt, "dead": dead_cells, "duplicates": duplicates, "cells": cells,
        "seconds": seconds, "steps": job.picks + 1, "best": genome_text(best), "offenders": offenders,
        "chars": chars, "ops": ops, "equations": texts,
    }  # fmt: skip


# --- the tables (markdown) ----------------------------------------------------------


def _groups(results: list[dict], keys: tuple[str, ...], orders: dict[str, list]):
    """(values of ``keys``, their runs) for each combination that has runs, in ``orders``."""
    combos: list[tuple] = [()]
    for key in keys:
        combos = [c + (v,) for c in combos for v in orders[key]]
    for combo in combos:
        mine = [r for r in results if all(r[k] == v for k, v in zip(keys, combo))]
        if mine:
            yield combo, mine


def _within(mine: list[dict], pick: int) -> float:
    return float(np.mean([min(r["closest"][: pick + 1]) <= CLOSE for r in mine]))


def _median(mine: list[dict], pick: int) -> float:
    return float(np.median([r["closest"][min(pick, len(r["closest"]) - 1)] for r in mine]))


def table(results: list[dict], keys: tuple[str, ...], orders: dict[str, list], picks: int) -> str:
    """One row per combination of ``keys``: medians, reach, dead and duplicate cells, CPU."""
    checkpoints = [c for c in CHECKPOINTS if c <= picks] or [picks]
    head = [*keys, "runs", *(f"median @{c}" for c in checkpoints), "<0.3 by 10", f"<0.3 by {picks}",
            "dead", "duplicate", "ms/step"]  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for combo, mine in _groups(results, keys, orders):
        cells = sum(r["cells"] for r in mine)
        row = [*map(str, combo), str(len(mine)), *(f"{_median(mine, c):.3f}" for c in checkpoints),
               f"{_within(mine, 10):.0%}", f"{_within(mine, picks):.0%}",
               f"{sum(r['dead'] for r in mine)} of {cells}", f"{sum(r['duplicates'] for r in mine)} of {cells}",
               f"{1e3 * sum(r['seconds'] for r in mine) / sum(r['steps'] for r in mine):.0f}"]  # fmt: skip
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def goals(results: list[dict], orders: dict[str, list], picks: int, config: str = "guided") -> str:
    """The issue's goals, model by model and person by person: ``config`` against the paper."""
    head = ["model", "person", "runs", "paper @20", f"{config} @20", "ratio", "<0.3 by 10", f"<0.3 by {picks}", "met"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    rows = list(_groups(results, ("model", "person"), orders))
    if len(orders["person"]) > 1:  # and each model over every person
        rows += [((name, "every person"), mine) for (name,), mine in _groups(results, ("model",), orders)]
    for (name, person), mine in rows:
        ours = [r for r in mine if r["config"] == config]
        paper = [r for r in mine if r["config"] == "paper"]
        if not ours:
            continue
        ratio = _median(ours, 20) / _median(paper, 20) if paper and _median(paper, 20) > 0 else float("nan")
        if name == "human":
            met = _within(ours, 10) >= 0.5 and _median(ours, 20) <= 0.15 and _within(ours, picks) >= 0.8
        else:
            met = ratio <= 0.4 and _within(ours, picks) >= 0.6
        row = [name, person, str(len(ours)), f"{_median(paper, 20):.3f}" if paper else "-",
               f"{_median(ours, 20):.3f}", f"{ratio:.2f}", f"{_within(ours, 10):.0%}", f"{_within(ours, picks):.0%}",
               "yes" if met else "no"]  # fmt: skip
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def shown_genome(genome: Genome) -> Genome:
    """The genome as the API shows and exports it (api/evolutions.py: simplified)."""
    return simplify_genome(genome)


def shown_text(genome: Genome) -> str:
    return genome_text(shown_genome(genome))


def equations(results: list[dict], orders: dict[str, list]) -> str:
    """The nine shown equations' length and GLSL operations per vertex after EQUATIONS_AT picks."""
    head = ["config", "cells", "characters, median", "max", "operations per vertex, median", "max"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for (config,), mine in _groups(results, ("config",), orders):
        chars = [c for r in mine for c in r.get("chars", [])]
        ops = [c for r in mine for c in r.get("ops", [])]
        if chars:
            row = [config, str(len(chars)), f"{np.median(chars):.0f}", str(max(chars)), f"{np.median(ops):.0f}",
                   str(max(ops))]  # fmt: skip
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def complete(results: list[dict]) -> list[dict]:
    """The runs of the (model, target, person, seed) that every configuration of
    ``results`` ran (a run cut short compares like with like)."""
    configs = {r["config"] for r in results}
    key = lambda r: (r["model"], r["target"], r["person"], r["seed"])  # noqa: E731
    done: dict[tuple, set] = {}
    for r in results:
        done.setdefault(key(r), set()).add(r["config"])
    return [r for r in results if done[key(r)] == configs]


class _Serial:
    """The pool's imap_unordered in this process."""

    def __enter__(self):
        return self

    def __exit__(self, *_):
        return False

    def imap_unordered(self, function, jobs, chunksize=1):
        return map(function, jobs)


def _names(text: str, known, what: str, parser) -> list[str]:
    chosen = list(known) if text == "all" else [n for n in text.split(",") if n]
    unknown = [n for n in chosen if n not in known]
    if unknown:
        parser.error(f"unknown {what}: {', '.join(unknown)} (known: {', '.join(known)})")
    return chosen


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: a few targets, one seed, 10 picks")
    parser.add_argument("--split", choices=targets.SPLITS, default="tuning",
                        help="targets and seeds: tuning (default) or held-out (the figures; never tune on it)")
    parser.add_argument("--configs", default=",".join(DEFAULT_CONFIGS), help="comma-separated: " + ", ".join(CONFIGS))
    parser.add_argument("--ablation", action="store_true", help="the ablation's configurations: " + ", ".join(ABLATION))
    parser.add_argument("--models", default="human", help="comma-separated or all: " + ", ".join(surfaces.MODELS))
    parser.add_argument("--people", default="all", help="comma-separated or all: " + ", ".join(people.PEOPLE))
    parser.add_argument("--processes", type=int, default=2)
    parser.add_argument("--targets-per-mode", type=int, help=f"random targets per mode (default {TARGETS_PER_MODE})")
    parser.add_argument("--figure-7", type=int, help=f"Figure 7 targets (default {FIGURE_7_COUNT})")
    parser.add_argument("--seeds", type=int, default=1, help="runs per target and person (default 1)")
    parser.add_argument("--people-per-target", type=int,
                        help="each target chased by this many of the people, in turn (default: every one)")
    parser.add_argument("--picks", type=int, default=PICKS)
    parser.add_argument("--json", help="also write every run's result to this file (and, as they come, to FILEl)")
    parser.add_argument("--tables", help="only print the tables of the results in this file (--json's, or its l)")
    parser.add_argument("--kinds", help="only these kinds of target, comma-separated: " + ", ".join(targets.KINDS))
    args = parser.parse_args()
    if args.tables:
        text = Path(args.tables).read_text()
        results = json.loads(text) if args.tables.endswith(".json") else [json.loads(x) for x in text.splitlines() if x]
        results = complete(results)
        _print_tables(results, args, [c for c in CONFIGS if any(r["config"] == c for r in results)],
                      [m for m in surfaces.MODELS if any(r["model"] == m for r in results)],
                      [p for p in people.PEOPLE if any(r["person"] == p for r in results)],
                      max(len(r["closest"]) for r in results) - 1)  # fmt: skip
        return 0
    configs = list(ABLATION) if args.ablation else _names(args.configs, CONFIGS, "configuration", parser)
    models = _names(args.models, surfaces.MODELS, "model", parser)
    persons = _names(args.people, people.PEOPLE, "person", parser)
    per_mode, figure_7, picks = (1, 1, 10) if args.quick else (TARGETS_PER_MODE, FIGURE_7_COUNT, args.picks)
    per_mode = per_mode if args.targets_per_mode is None else args.targets_per_mode
    figure_7 = figure_7 if args.figure_7 is None else args.figure_7
    kinds = set(args.kinds.split(",")) if args.kinds else set(targets.KINDS)
    if kinds - set(targets.KINDS):
        parser.error(f"unknown kind(s): {', '.join(sorted(kinds - set(targets.KINDS)))}")
    jobs = []
    for name in models:
        chosen = targets.targets(model(name)[1], per_mode, figure_7, args.split)
        for k, target in enumerate(chosen):
            if target["kind"] not in kinds:  # after numbering: each run keeps its seed from the whole set
                continue
            share = len(persons) if args.people_per_target is None else min(args.people_per_target, len(persons))
            for person in (persons[(k + j) % len(persons)] for j in range(share)):
                for s in range(args.seeds):
                    seed = targets.run_seed(args.split, k, s * len(people.PEOPLE) + list(people.PEOPLE).index(person))
                    order = (k, s, persons.index(person), models.index(name))
                    jobs += [(order + (n,), Job(c, name, person, args.split, target, seed, picks))
                             for n, c in enumerate(configs)]
    print(f"split {args.split}: {len(models)} model(s) x {len(persons)} person(s) x {len(configs)} configuration(s), "
          f"{len(jobs)} runs, {picks} picks each, {args.processes} processes")  # fmt: skip
    began = time.perf_counter()
    # In a fixed random order of (model, target, person), each one's configurations
    # side by side: a run cut short has compared the configurations on a random
    # part of the set.
    triples = sorted({order[:-1] for order, _ in jobs})
    random.Random(0).shuffle(triples)
    rank = {triple: n for n, triple in enumerate(triples)}
    jobs = [job for _, job in sorted(jobs, key=lambda pair: (rank[pair[0][:-1]], pair[0][-1]))]
    results = []
    # Each run's result as it comes (one JSON a line), so that a run cut short still says something.
    lines = open(args.json + "l", "w") if args.json else None  # noqa: SIM115
    with multiprocessing.get_context("fork").Pool(args.processes) if args.processes > 1 else _Serial() as pool:
        for result in pool.imap_unordered(run, jobs, chunksize=1):
            results.append(result)
            if lines:
                lines.write(json.dumps(result) + "\n")
                lines.flush()
    if lines:
        lines.close()
    _print_tables(results, args, configs, models, persons, picks)
    print(f"\n{time.perf_counter() - began:.0f} s in all")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


def _print_tables(results, args, configs, models, persons, picks) -> None:
    orders = {"config": configs, "model": models, "person": persons, "kind": list(targets.KINDS)}
    split = sorted({r["split"] for r in results})
    print(f"\nAll runs ({', '.join(split)} split):\n\n{table(results, ('config',), orders, picks)}")
    print(f"\nBy model:\n\n{table(results, ('model', 'config'), orders, picks)}")
    print(f"\nBy person:\n\n{table(results, ('person', 'config'), orders, picks)}")
    print(f"\nBy kind of target:\n\n{table(results, ('kind', 'config'), orders, picks)}")
    print(f"\nThe nine shown after {EQUATIONS_AT} picks:\n\n{equations(results, orders)}")
    if "paper" in configs:
        for config in (c for c in configs if c != "paper"):
            print(f"\nGoals, {config} (ratio: median @20 / the paper's):\n\n{goals(results, orders, picks, config)}")


if __name__ == "__main__":
    sys.exit(main())
