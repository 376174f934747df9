"""Benchmark: one generation step of shapebreeder's engine against the paper's way.

Run alone: ``.venv/bin/python bench/step.py`` (``--quick`` for a smoke run).

(a) The prototype way, as the paper describes it: DEAP with ``gp.compile`` to a
    Python function per individual, fitness a Python loop over the 10,000 points
    of the 10 x 10 x 10 x 10 grid (the pick's values precomputed), DEAP's own
    selTournament / varAnd (cxOnePoint, mutUniform, staticLimit 17), and the
    offspring with invalid fitness evaluated the same way.
(b) shapebreeder.evolution.step with ``fitness="paper"``: the same step (score
    the population against the pick, select, vary, score the offspring, choose
    the nine shown);
(c) the guided strategy, ``fitness="guided"`` (docs/evolution.md), as the API
    runs it: on the default human model, after a few picks, so that it has
    rounds to learn from, constants to fit and a step size; at population 100,
    and at the default population 300 (the default step, issue 12's target).

Times are CPU time of this one process (``--wall`` for wall time): on a shared
machine other processes' work inflates the wall clock, not what a step costs.

Both start from a population evolved for a few steps (the first generation's
trees are smaller than later ones).  Every figure is the best of a few repeats:
the machine is shared, and the best run is the one least disturbed.  Also: the
engine's evaluation alone, DEAP's variation alone, a population of 10,000, and
State JSON for that population.
"""

from __future__ import annotations

import os

# One BLAS thread, as the server runs (shapebreeder/__init__.py): set before
# DEAP loads numpy.
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse
import functools
import json
import math
import operator
import random
import sys
import time
from pathlib import Path

from deap import base, creator, gp, tools

from shapebreeder.evolution import Params, State, start, step
from shapebreeder.evolution.engine import _Run
from shapebreeder.evolution.fitness import nearest_pick
from shapebreeder.evolution.strategies import RELATIVE_COST, strategy_for
from shapebreeder.expr.primitives import PROTECTION_EPSILON

STEP_RATIO_TARGET = 100.0
# The guided step does more per individual by design (fitting, additive steps,
# the showcase's whole-loop check); the API budgets it at RELATIVE_COST paper
# steps, and so does this target.
GUIDED_RATIO_TARGET = STEP_RATIO_TARGET / RELATIVE_COST["guided"]
# Issue 12: the default step (guided, population 300) as cheap, relative to the
# prototype, as the paper step.
DEFAULT_RATIO_TARGET = 100.0
EVALUATION_RATIO_TARGET = 150.0
SIMPLIFICATION_TARGET = 0.10  # of a guided step (issue 13)
BIG_STEP_TARGET = 0.6  # seconds, population 10,000
GRID = [-10.0 + 20.0 * k / 9 for k in range(10)]
POINTS = [(x, y, z, t) for x in GRID for y in GRID for z in GRID for t in GRID]
MAX_DISPLACEMENT = 5.0


# CPU time of this process (one thread): what a server pays, and on a shared
# machine far steadier than wall time.  --wall for wall time instead.
clock = time.process_time


def best_of(repeats: int, func) -> float:
    times = []
    for _ in range(repeats):
        began = clock()
        func()
        times.append(clock() - began)
    return min(times)


# --- (a) the prototype ---------------------------------------------------------


def _div(a, b):
    return 1.0 if abs(b) < PROTECTION_EPSILON else a / b


def _log(a):
    return 0.0 if abs(a) < PROTECTION_EPSILON else math.log(abs(a))


def prototype_pset() -> gp.PrimitiveSet:
    pset = gp.PrimitiveSet("prototype", 4)
    for name, func, arity in (
        ("add", operator.add, 2), ("sub", operator.sub, 2), ("mul", operator.mul, 2), ("div", _div, 2),
        ("neg", operator.neg, 1), ("ceil", math.ceil, 1), ("floor", math.floor, 1),
        ("sqrt", lambda a: math.sqrt(abs(a)), 1), ("log", _log, 1), ("sin", math.sin, 1), ("cos", math.cos, 1),
    ):  # fmt: skip
        pset.addPrimitive(func, arity, name=name)
    pset.renameArguments(ARG0="x", ARG1="y", ARG2="z", ARG3="t")
    pset.addEphemeralConstant("bench_constant", functools.partial(random.uniform, -1.0, 1.0))
    return pset


def prototype_values(func) -> list[float]:
    out = []
    for point in POINTS:
        try:
            value = float(func(*point))
        except (OverflowError, ValueError, ZeroDivisionError):
            value = 0.0
        if not math.isfinite(value):
            value = 0.0
        out.append(max(-MAX_DISPLACEMENT, min(MAX_DISPLACEMENT, value)))
    return out


def prototype_fitness(individual, pset, pick_values) -> tuple[float]:
    values = prototype_values(gp.compile(individual, pset))
    return (3.0 * sum((a - b) ** 2 for a, b in zip(values, pick_values)),)


def prototype_toolbox(pset):
    if not hasattr(creator, "BenchFitness"):
        creator.create("BenchFitness", base.Fitness, weights=(-1.0,))
        creator.create("BenchTree", gp.PrimitiveTree, fitness=creator.BenchFitness)
    toolbox = base.Toolbox()
    toolbox.register("expr", gp.genHalfAndHalf, pset=pset, min_=1, max_=4)
    toolbox.register("individual", tools.initIterate, creator.BenchTree, toolbox.expr)
    toolbox.register("select", tools.selTournament, tournsize=3)
    toolbox.register("mate", gp.cxOnePoint)
    toolbox.register("expr_mut", gp.genFull, min_=0, max_=2)
    toolbox.register("mutate", gp.mutUniform, expr=toolbox.expr_mut, pset=pset)
    limit = gp.staticLimit(key=operator.attrgetter("height"), max_value=17)
    toolbox.decorate("mate", limit)
    toolbox.decorate("mutate", limit)
    return toolbox


def prototype_population(size: int, steps: int):
    from deap import algorithms

    random.seed(7)
    pset = prototype_pset()
    toolbox = prototype_toolbox(pset)
    population = [toolbox.individual() for _ in range(size)]
    for _ in range(steps):  # grow the trees to later-generation sizes (random selection)
        population = algorithms.varAnd(population, toolbox, 0.5, 0.1)
    return pset, toolbox, population


def prototype_step(pset, toolbox, population, sample: int | None) -> dict:
    """One step, timed.  With ``sample``, only that many individuals per
    evaluation round are really evaluated, and their time is scaled up to the
    whole round (for --quick)."""
    from deap import algorithms

    pick = population[0]
    pick_values = prototype_values(gp.compile(pick, pset))
    spent = {"measured": 0.0, "scaled": 0.0}

    def evaluate(individuals) -> float:
        todo = [ind for ind in individuals if not ind.fitness.valid]
        run = todo if sample is None else todo[:sample]
        began = clock()
        for ind in run:
            ind.fitness.values = prototype_fitness(ind, pset, pick_values)
        took = clock() - began
        for ind in todo[len(run) :]:
            ind.fitness.values = (1.0,)
        spent["measured"] += took
        spent["scaled"] += took * len(todo) / max(1, len(run))
        return took * len(todo) / max(1, len(run))

    for ind in population:
        del ind.fitness.values
    began = clock()
    population_evaluation = evaluate(population)
    # The pick survives; the rest are bred from the whole population.
    offspring = algorithms.varAnd(toolbox.select(population, len(population) - 1), toolbox, 0.5, 0.1)
    evaluate(offspring)
    wall = clock() - began
    return {"step": wall - spent["measured"] + spent["scaled"], "population_evaluation": population_evaluation}


# --- (b) the engine ------------------------------------------------------------


def evolved_state(population: int, steps: int, seed: int = 7, fitness: str = "paper", model=None) -> State:
    state = start(Params.from_json({"population": population, "seed": seed, "fitness": fitness}), model=model)
    for _ in range(steps):
        state = step(state, [state.shown_ids[1]], model=model)
    return state


def engine_breakdown(state: State, repeats: int, model=None) -> dict:
    pick = [state.shown_ids[1]]
    whole = best_of(repeats, lambda: step(state, pick, model=model))
    members = state.members
    pick_member = [state.members[state.ids.index(pick[0])]]
    strategy = strategy_for(state.params.fitness)

    def evaluation():
        run = _Run(state.params, state.forest.copy(), state.random_state, model, strategy)
        nearest_pick("behaviour", run.behaviours, members, pick_member)

    def variation():
        run = _Run(state.params, state.forest.copy(), state.random_state, model, strategy)
        fitness = list(range(len(members)))
        run.vary([members[k] for k in run.toolbox.select(fitness, len(members) - 1)])

    return {"step": whole, "evaluation": best_of(repeats, evaluation), "variation": best_of(repeats, variation)}


def simplification_share(state: State, mesh, repeats: int) -> float:
    """The share of a guided step spent tidying and simplifying the new members
    (engine._Run.simplify), over ``repeats`` steps timed whole and in part."""
    spent = [0.0]
    simplify = _Run.simplify

    def timed(run, members):
        began = time.perf_counter()
        try:
            return simplify(run, members)
        finally:
            spent[0] += time.perf_counter() - began

    _Run.simplify = timed
    try:
        began = time.perf_counter()
        for _ in range(repeats):
            step(state, [state.shown_ids[1]], model=mesh)
        whole = time.perf_counter() - began
    finally:
        _Run.simplify = simplify
    return spent[0] / whole


def human():
    from shapebreeder import meshes

    path = Path(__file__).resolve().parent.parent / "shapebreeder" / "models" / "human.json"
    return meshes.fitness_mesh(path.read_text())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smoke run: sampled prototype, fewer repeats")
    parser.add_argument("--wall", action="store_true", help="time by the wall clock, not this process's CPU time")
    args = parser.parse_args()
    global clock
    clock = time.perf_counter if args.wall else time.process_time
    repeats = 2 if args.quick else 7
    growth = 3 if args.quick else 10

    pset, toolbox, population = prototype_population(100, growth)
    sample = 10 if args.quick else None
    runs = [prototype_step(pset, toolbox, population, sample) for _ in range(1 if args.quick else 2)]
    proto = {key: min(run[key] for run in runs) for key in runs[0]}
    state = evolved_state(100, growth)
    ours = engine_breakdown(state, repeats)
    sizes = [sum(state.forest.sizes[r] for r in m) for m in state.members]
    print(f"population 100, mean tree size {sum(sizes) / len(sizes):.1f} nodes (engine), "
          f"{sum(len(i) for i in population) / len(population):.1f} (prototype)")  # fmt: skip
    if args.quick:
        print("(--quick: the prototype's evaluations are timed on 10 individuals and scaled)")
    print(f"({'wall' if args.wall else 'CPU'} time; best of {repeats})")
    print(f"{'':28}{'prototype':>12}{'engine':>12}{'ratio':>10}")
    step_ratio = proto["step"] / ours["step"]
    eval_ratio = proto["population_evaluation"] / ours["evaluation"]
    print(f"{'paper step':28}{proto['step'] * 1e3:10.1f}ms{ours['step'] * 1e3:10.2f}ms{step_ratio:9.0f}x")
    print(f"{'evaluation of population':28}{proto['population_evaluation'] * 1e3:10.1f}ms"
          f"{ours['evaluation'] * 1e3:10.2f}ms{eval_ratio:9.0f}x")  # fmt: skip
    print(f"{'variation (select + vary)':28}{'':>12}{ours['variation'] * 1e3:10.2f}ms"
          f"{ours['variation'] / ours['step']:9.0%} of step")  # fmt: skip

    mesh = human()
    guided = evolved_state(100, growth, fitness="guided", model=mesh)
    guided_step = best_of(repeats, lambda: step(guided, [guided.shown_ids[1]], model=mesh))
    guided_ratio = proto["step"] / guided_step
    print(f"{'guided step (human model)':28}{proto['step'] * 1e3:10.1f}ms{guided_step * 1e3:10.2f}ms"
          f"{guided_ratio:9.0f}x")  # fmt: skip
    # The default as the API runs it: Params' defaults (guided, population 300).
    default = evolved_state(300, growth, fitness="guided", model=mesh)

    # The share moves with the state (which trees the ten steps grew): the states
    # above (seed 7) and two more seeds, at the guided step's population and the default's.
    more_seeds = () if args.quick else (8, 9)
    simplification: dict[int, float] = {}
    for population, states in ((100, [guided]), (300, [default])):
        states += [evolved_state(population, growth, seed=seed, fitness="guided", model=mesh) for seed in more_seeds]
        shares = [simplification_share(state, mesh, repeats) for state in states]
        mean = sum(shares) / len(shares)
        simplification[population] = mean
        label = "  of it, simplification" if population == 100 else "  at population 300"
        spent = f"{mean * guided_step * 1e3:10.2f}ms" if population == 100 else f"{'':>12}"
        print(f"{label:28}{'':>12}{spent}{mean:9.0%}  (target <= {SIMPLIFICATION_TARGET:.0%}; {len(states)} state(s), "
              f"{min(shares):.0%}-{max(shares):.0%})")

    default_step = best_of(repeats, lambda: step(default, [default.shown_ids[1]], model=mesh))
    default_ratio = proto["step"] / default_step
    print(f"{'default step (guided, 300)':28}{proto['step'] * 1e3:10.1f}ms{default_step * 1e3:10.2f}ms"
          f"{default_ratio:9.0f}x")  # fmt: skip

    big = evolved_state(10_000, 1 if args.quick else 3)
    big_times = engine_breakdown(big, 1 if args.quick else 3)
    print(f"population 10,000: step {big_times['step']:.3f} s (target < {BIG_STEP_TARGET} s), "
          f"evaluation {big_times['evaluation']:.3f} s, variation {big_times['variation']:.3f} s, "
          f"{len(big.forest)} distinct nodes")  # fmt: skip
    text = json.dumps(big.to_json())
    dump = best_of(repeats, lambda: json.dumps(big.to_json()))
    load = best_of(repeats, lambda: State.from_json(json.loads(text)))
    print(f"State JSON, population 10,000: {len(text) / 1e6:.2f} MB, to_json+dumps {dump * 1e3:.1f} ms, "
          f"loads+from_json {load * 1e3:.1f} ms")  # fmt: skip

    failed = []
    if step_ratio < STEP_RATIO_TARGET:
        failed.append(f"whole step {step_ratio:.0f}x < {STEP_RATIO_TARGET:.0f}x")
    if guided_ratio < GUIDED_RATIO_TARGET:
        failed.append(f"guided step {guided_ratio:.0f}x < {GUIDED_RATIO_TARGET:.0f}x")
    if default_ratio < DEFAULT_RATIO_TARGET:
        failed.append(f"default step {default_ratio:.0f}x < {DEFAULT_RATIO_TARGET:.0f}x")
    if eval_ratio < EVALUATION_RATIO_TARGET:
        failed.append(f"evaluation {eval_ratio:.0f}x < {EVALUATION_RATIO_TARGET:.0f}x")
    for population, share in simplification.items():
        if share > SIMPLIFICATION_TARGET:
            failed.append(f"simplification {share:.0%} of a step at population {population} > {SIMPLIFICATION_TARGET:.0%}")
    if big_times["step"] > BIG_STEP_TARGET:
        failed.append(f"10,000 step {big_times['step']:.2f} s > {BIG_STEP_TARGET} s")
    print("targets met" if not failed else "targets missed: " + "; ".join(failed))
    return 0


if __name__ == "__main__":
    sys.exit(main())
