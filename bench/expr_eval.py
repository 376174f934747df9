"""Benchmark: the paper's prototype evaluation against shapebreeder's numpy evaluator.

Run alone: ``.venv/bin/python bench/expr_eval.py`` (``--quick`` for a smoke run).

A seeded DEAP population over the same primitive set as shapebreeder.expr
(half-and-half, depth 1-4, constants in [-1, 1), then ten generations of one-point
crossover and uniform mutation under a static height limit of 17) is evaluated
over the paper's sample grid, 10 x 10 x 10 x 10 values of x, y, z, t over
[-10, 10].  Selection is random, so sizes drift rather than bloat and the
population stays diverse: the hard case for us, since selection by similarity
to a pick concentrates a population on shared subtrees, which we evaluate once.

(a) the prototype way: ``gp.compile`` to a lambda, and a Python loop over the
    10,000 points, with the protected functions as plain Python;
(b) shapebreeder.expr.numeric, on the same points (a fresh evaluator each run).

Both must give the same numbers.  Then a population of 10,000 such trees is
evaluated with our evaluator (each tree's squared distance to a reference, which
is what fitness needs).  Every figure is the best of several repeats: the
machine is shared, and the best run is the one least disturbed by neighbours.
"""

from __future__ import annotations

import argparse
import functools
import itertools
import math
import operator
import random
import sys
import time
from dataclasses import dataclass

import numpy as np
from deap import algorithms, base, creator, gp, tools

from shapebreeder.expr.numeric import DEFAULT_MAX_DISPLACEMENT, Evaluator, clamp_displacement, grid_variables
from shapebreeder.expr.primitives import PROTECTION_EPSILON, SATURATION

RATIO_TARGET = 150.0
POPULATION_TIME_TARGET = 0.3  # seconds for 10,000 trees


# --- the prototype: protected functions as plain Python -----------------------
# The same protections as primitives.py: div gives 1.0 where |b| < epsilon, log
# 0.0 where |a| < epsilon, sqrt and log take |a|, products and quotients
# saturate at ±SATURATION (so on finite points nothing is ever inf or nan).


def saturate(value):
    return SATURATION if value > SATURATION else (-SATURATION if value < -SATURATION else value)


def mul(a, b):
    return saturate(a * b)


def protected_div(a, b):
    return 1.0 if abs(b) < PROTECTION_EPSILON else saturate(a / b)


def protected_log(a):
    a = abs(a)
    return 0.0 if a < PROTECTION_EPSILON else math.log(a)


def protected_sqrt(a):
    return math.sqrt(abs(a))


def ceil(a):
    return float(math.ceil(a))  # math.ceil gives an int; numpy a float


def floor(a):
    return float(math.floor(a))


def primitive_set() -> gp.PrimitiveSet:
    """DEAP's primitive set with the names of shapebreeder.expr's table."""
    pset = gp.PrimitiveSet("main", 4)
    pset.renameArguments(ARG0="x", ARG1="y", ARG2="z", ARG3="t")
    for function, arity, name in (
        (operator.add, 2, "add"),
        (operator.sub, 2, "sub"),
        (mul, 2, "mul"),
        (protected_div, 2, "div"),
        (operator.neg, 1, "neg"),
        (ceil, 1, "ceil"),
        (floor, 1, "floor"),
        (protected_sqrt, 1, "sqrt"),
        (protected_log, 1, "log"),
        (math.sin, 1, "sin"),
        (math.cos, 1, "cos"),
    ):
        pset.addPrimitive(function, arity, name=name)
    # DEAP draws ephemerals from the global random module, which evolve() seeds.
    pset.addEphemeralConstant("bench_constant", functools.partial(random.uniform, -1.0, 1.0))
    return pset


def evolve(pset: gp.PrimitiveSet, population: int, generations: int, seed: int) -> list[gp.PrimitiveTree]:
    """A seeded population varied by crossover and mutation (random selection)."""
    if not hasattr(creator, "BenchFitness"):
        creator.create("BenchFitness", base.Fitness, weights=(-1.0,))
        creator.create("BenchIndividual", gp.PrimitiveTree, fitness=creator.BenchFitness)
    toolbox = base.Toolbox()
    toolbox.register("expr", gp.genHalfAndHalf, pset=pset, min_=1, max_=4)
    toolbox.register("individual", tools.initIterate, creator.BenchIndividual, toolbox.expr)
    toolbox.register("mate", gp.cxOnePoint)
    toolbox.register("expr_mut", gp.genFull, min_=0, max_=2)
    toolbox.register("mutate", gp.mutUniform, expr=toolbox.expr_mut, pset=pset)
    height = operator.attrgetter("height")
    toolbox.decorate("mate", gp.staticLimit(key=height, max_value=17))
    toolbox.decorate("mutate", gp.staticLimit(key=height, max_value=17))
    random.seed(seed)
    pop = [toolbox.individual() for _ in range(population)]
    for _ in range(generations):
        pop = algorithms.varAnd(tools.selRandom(pop, len(pop)), toolbox, cxpb=0.5, mutpb=0.2)
    return pop


def to_nested(tree: gp.PrimitiveTree) -> list | str | float:
    """DEAP's prefix list -> our nested-array tree (iterative: no recursion)."""
    root: list = []
    # Each open list waits for this many more children.
    stack: list[list] = [[root, 1]]
    for node in tree:
        if isinstance(node, gp.Primitive):
            item: list | str | float = [node.name]
        elif isinstance(node.value, str):
            item = node.value
        else:
            item = float(node.value)
        parent = stack[-1]
        parent[0].append(item)
        parent[1] -= 1
        while stack and stack[-1][1] == 0:
            stack.pop()
        if isinstance(item, list):
            stack.append([item, node.arity])
    return root[0]


def prototype_values(trees: list[gp.PrimitiveTree], pset: gp.PrimitiveSet, axis: np.ndarray) -> list[list[float]]:
    """The paper's way: compile each tree to a lambda and loop over the points."""
    points = list(itertools.product(axis.tolist(), repeat=4))  # x, y, z, t, in C order
    values = []
    for tree in trees:
        function = gp.compile(tree, pset)
        values.append([function(x, y, z, t) for x, y, z, t in points])
    return values


@dataclass
class Timing:
    """Best wall-clock and best CPU seconds over some repeats.

    CPU time leaves out the time the process waited for a core, so on a shared
    machine it is the steadier of the two; the targets are judged on wall time.
    """

    wall: float
    cpu: float
    repeats: int

    def __str__(self) -> str:
        unit, scale = ("ms", 1e3) if self.wall < 1.0 else ("s", 1.0)
        return f"{self.wall * scale:8.2f} {unit} (CPU {self.cpu * scale:.2f} {unit}), best of {self.repeats}"


def best_of(repeats: int, run):
    """(Timing, result of the last run)."""
    wall = cpu = math.inf
    result = None
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = run()
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return Timing(wall, cpu, repeats), result


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a fast smoke run with small sizes")
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args(argv)
    compared = 20 if args.quick else 100
    population = 1_000 if args.quick else 10_000
    prototype_repeats = 1 if args.quick else 5
    repeats = 3 if args.quick else 20

    pset = primitive_set()
    axis = np.linspace(-10.0, 10.0, 10)
    variables = grid_variables(10, -10.0, 10.0)

    # (a) and (b) side by side: the same trees, the same 10,000 points, float64.
    deap_trees = evolve(pset, 100, 10, args.seed)[:compared]
    trees = [to_nested(tree) for tree in deap_trees]
    print(f"{len(trees)} trees ({describe(deap_trees)}), 10 x 10 x 10 x 10 points over [-10, 10]")
    prototype, expected = best_of(prototype_repeats, lambda: prototype_values(deap_trees, pset, axis))
    # A fresh evaluator every run: no cache carried from one repeat to the next.
    ours, values = best_of(repeats, lambda: Evaluator(variables, np.float64).evaluate_many(trees))
    expected = np.asarray(expected, dtype=np.float64).reshape(values.shape)
    difference = check(expected, values)
    ratio = prototype.wall / ours.wall
    print(f"  (a) prototype, gp.compile + Python loop  {prototype}")
    print(f"  (b) shapebreeder numeric, float64        {ours}")
    print(f"      ratio {ratio:.0f}x (CPU {prototype.cpu / ours.cpu:.0f}x; target >= {RATIO_TARGET:.0f}x: "
          f"{verdict(ratio >= RATIO_TARGET, args.quick)}); same numbers: yes (largest difference {difference:.1e})")
    float32, _ = best_of(repeats, lambda: Evaluator(variables, np.float32).evaluate_many(trees))
    print(f"      float32, as the shader computes:     {float32}")

    # A whole population: every tree's squared distance to a pick, as fitness
    # needs it; a fresh evaluator every run, the pick given as a tree.
    big_deap = evolve(pset, population, 10, args.seed + 1)
    big = [to_nested(tree) for tree in big_deap]
    print(f"{population} trees ({describe(big_deap)}): squared distance of each to one pick")
    for dtype in (np.float64, np.float32):
        timing, distances = best_of(repeats, functools.partial(population_distances, big, variables, dtype))
        check_distances(big, distances, variables, dtype, sample=50 if args.quick else 200)
        met = timing.wall < POPULATION_TIME_TARGET
        print(f"  {np.dtype(dtype).name}: {timing}  (target < {POPULATION_TIME_TARGET} s for 10,000: "
              f"{verdict(met, args.quick)})")
    return 0


def verdict(met: bool, quick: bool) -> str:
    return "not judged with --quick" if quick else ("met" if met else "missed")


def describe(trees: list[gp.PrimitiveTree]) -> str:
    sizes = [len(tree) for tree in trees]
    heights = [tree.height for tree in trees]
    return f"mean size {np.mean(sizes):.1f} nodes, largest {max(sizes)}, mean height {np.mean(heights):.1f}"


def population_distances(trees, variables, dtype) -> np.ndarray:
    evaluator = Evaluator(variables, dtype)
    return evaluator.squared_distances(trees, [trees[0]])


def check(expected: np.ndarray, ours: np.ndarray) -> float:
    """Raw values agree, and so do the clamped displacements; the largest difference."""
    np.testing.assert_allclose(ours, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(
        clamp_displacement(ours, 1.0, DEFAULT_MAX_DISPLACEMENT),
        clamp_displacement(expected, 1.0, DEFAULT_MAX_DISPLACEMENT),
        rtol=1e-12,
        atol=1e-12,
    )
    return float(np.max(np.abs(ours - expected)))


def check_distances(trees, distances, variables, dtype, sample: int) -> None:
    """The population figure is of real work: spot-check it tree by tree, point by point."""
    reference = Evaluator(variables, dtype).clamped(trees[0]).astype(np.float64)
    assert distances.shape == (len(trees), 1) and distances[0, 0] == 0.0
    rng = random.Random(0)
    for index in rng.sample(range(len(trees)), min(sample, len(trees))):
        alone = Evaluator(variables, dtype).clamped(trees[index]).astype(np.float64)
        expected = float(np.sum((alone - reference) ** 2))
        assert math.isclose(distances[index, 0], expected, rel_tol=1e-9, abs_tol=1e-9), (index, expected)


if __name__ == "__main__":
    sys.exit(main())
