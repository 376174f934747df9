"""DEAP's GP operators, drawing from one evolution's own ``random.Random``.

deap.gp's genHalfAndHalf, cxOnePoint, mutUniform, staticLimit and
tools.selTournament all call the module-level ``random``.  Rather than swap
``deap.gp.random`` for an evolution's generator under a process-wide lock (which
would serialise every request of a threaded server and leave a shared global in
a state that depends on which thread last held it), the few operators we use are
re-written here over DEAP's PrimitiveTree with the same semantics (and, read
side by side, nearly the same lines), taking the generator as an argument.

``make_toolbox`` registers them on a fresh ``base.Toolbox`` per evolution.
"""

from __future__ import annotations

import random
from functools import wraps
from typing import Callable, Sequence

from deap import base, gp

from ..expr.primitives import CONSTANT_RANGE, VARIABLES
from .deap_trees import PRIMITIVE_NODES, VARIABLE_NODES, GenomeTrees, constant
from .params import Params

# The leaf kinds, as DEAP counts them: each variable, and the constant (one
# ephemeral in DEAP's terms).  terminalRatio is DEAP's PrimitiveSet.terminalRatio.
_LEAVES: tuple = tuple(VARIABLE_NODES[name] for name in VARIABLES) + (None,)
TERMINAL_RATIO = len(_LEAVES) / (len(_LEAVES) + len(PRIMITIVE_NODES))
# Depth range of the subtree grown by uniform mutation (DEAP's GP examples).
MUTATION_DEPTH = (0, 2)


def _leaf(rng: random.Random) -> gp.Terminal:
    leaf = rng.choice(_LEAVES)
    return constant(rng.uniform(*CONSTANT_RANGE)) if leaf is None else leaf


def generate(min_: int, max_: int, condition: Callable[[int, int], bool], rng: random.Random) -> list:
    """gp.generate: a prefix list grown from the root until ``condition(height, depth)``."""
    expr: list = []
    height = rng.randint(min_, max_)
    stack = [0]
    while stack:
        depth = stack.pop()
        if condition(height, depth):
            expr.append(_leaf(rng))
        else:
            primitive = rng.choice(PRIMITIVE_NODES)
            expr.append(primitive)
            stack.extend([depth + 1] * primitive.arity)
    return expr


def gen_full(min_: int, max_: int, rng: random.Random) -> list:
    """gp.genFull: every leaf at the same depth."""
    return generate(min_, max_, lambda height, depth: depth == height, rng)


def gen_grow(min_: int, max_: int, rng: random.Random) -> list:
    """gp.genGrow: leaves at any depth from ``min_`` to the drawn height."""

    def condition(height: int, depth: int) -> bool:
        return depth == height or (depth >= min_ and rng.random() < TERMINAL_RATIO)

    return generate(min_, max_, condition, rng)


def gen_half_and_half(min_: int, max_: int, rng: random.Random) -> list:
    """gp.genHalfAndHalf: grow or full, even odds."""
    return rng.choice((gen_grow, gen_full))(min_, max_, rng)


def cx_one_point(tree1: gp.PrimitiveTree, tree2: gp.PrimitiveTree, rng: random.Random):
    """gp.cxOnePoint (untyped): swap the subtrees at one random non-root point of each."""
    if len(tree1) < 2 or len(tree2) < 2:
        return tree1, tree2
    slice1 = tree1.searchSubtree(rng.randrange(1, len(tree1)))
    slice2 = tree2.searchSubtree(rng.randrange(1, len(tree2)))
    tree1[slice1], tree2[slice2] = tree2[slice2], tree1[slice1]
    return tree1, tree2


def mut_uniform(tree: gp.PrimitiveTree, expr: Callable[[], list], rng: random.Random):
    """gp.mutUniform: replace the subtree at a random point by a fresh one."""
    index = rng.randrange(len(tree))
    tree[tree.searchSubtree(index)] = expr()
    return (tree,)


def static_limit(key: Callable, max_value: int, rng: random.Random, clone: Callable):
    """gp.staticLimit: an offspring over ``max_value`` is replaced by a copy of one
    of the operator's arguments (its parents), chosen at random."""

    def decorator(func):
        @wraps(func)
        def wrapper(*args, **kwargs):
            keep = [clone(arg) for arg in args]
            offspring = list(func(*args, **kwargs))
            for index, child in enumerate(offspring):
                if key(child) > max_value:
                    offspring[index] = rng.choice(keep)
            return offspring

        return wrapper

    return decorator


def sel_tournament(fitness: Sequence[float], k: int, tournsize: int, rng: random.Random) -> list[int]:
    """tools.selTournament over indices: ``k`` winners of ``tournsize`` random
    aspirants each (drawn with replacement); the smallest distance wins, the
    first drawn on a tie, as DEAP's ``max`` over minimising fitness."""
    size = len(fitness)
    chosen = []
    randbelow = rng.randrange
    for _ in range(k):
        best = randbelow(size)
        for _ in range(tournsize - 1):
            aspirant = randbelow(size)
            if fitness[aspirant] < fitness[best]:
                best = aspirant
        chosen.append(best)
    return chosen


# --- genomes: one PrimitiveTree per tree of the mode ---------------------------


def clone_genome(genome: GenomeTrees) -> GenomeTrees:
    """A copy sharing the (immutable) node objects, like PrimitiveTree.__deepcopy__."""
    copy = GenomeTrees(gp.PrimitiveTree(tree) for tree in genome)
    if genome.fitness.valid:
        copy.fitness.values = genome.fitness.values
    return copy


def genome_height(genome: GenomeTrees) -> int:
    return max(tree.height for tree in genome)


def mate_genomes(genome1: GenomeTrees, genome2: GenomeTrees, rng: random.Random):
    """One-point crossover of the same-numbered tree of each (axes: one of three)."""
    which = rng.randrange(len(genome1)) if len(genome1) > 1 else 0
    cx_one_point(genome1[which], genome2[which], rng)
    return genome1, genome2


def mutate_genome(genome: GenomeTrees, expr: Callable[[], list], rng: random.Random):
    """Uniform mutation of one tree of the genome."""
    which = rng.randrange(len(genome)) if len(genome) > 1 else 0
    mut_uniform(genome[which], expr, rng)
    return (genome,)


def make_toolbox(params: Params, rng: random.Random) -> base.Toolbox:
    """One evolution's toolbox: DEAP's vocabulary, bound to its own generator."""
    toolbox = base.Toolbox()
    toolbox.register("expr", gen_half_and_half, *params.init_depth, rng=rng)
    toolbox.register("expr_mut", gen_full, *MUTATION_DEPTH, rng=rng)
    toolbox.register("tree", lambda: gp.PrimitiveTree(toolbox.expr()))
    toolbox.register("select", sel_tournament, tournsize=params.tournament, rng=rng)
    toolbox.register("mate", mate_genomes, rng=rng)
    toolbox.register("mutate", mutate_genome, expr=toolbox.expr_mut, rng=rng)
    limit = static_limit(genome_height, params.height_limit, rng, clone_genome)
    toolbox.decorate("mate", limit)
    toolbox.decorate("mutate", limit)
    return toolbox

