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
    # list's own slice assignment: PrimitiveTree.__setitem__ re-checks that a
    # slice is a whole subtree, which searchSubtree guarantees (and costs more
    # than the rest of the operator).
    part1, part2 = tree1[slice1], tree2[slice2]
    list.__setitem__(tree1, slice1, part2)
    list.__setitem__(tree2, slice2, part1)
    return tree1, tree2


def mut_uniform(tree: gp.PrimitiveTree, expr: Callable[[], list], rng: random.Random):
    """gp.mutUniform: replace the subtree at a random point by a fresh one."""
    index = rng.randrange(len(tree))
    list.__setitem__(tree, tree.searchSubtree(index), expr())  # a whole subtree, as above
    return (tree,)


def static_limit(
    children: Sequence, parents: Sequence, height: Callable[[object], int], max_value: int, rng: random.Random
) -> list:
    """gp.staticLimit's rule: a child higher than ``max_value`` is replaced by one
    of the operator's parents (as they were before it ran), chosen at random.

    DEAP's decorator deep-copies every argument before every operator in case a
    child is over the limit; here the parents are forest ids (immutable, free to
    keep) and heights are read from the forest, so the check costs nothing when,
    as usual, no child is over.
    """
    return [rng.choice(parents) if height(child) > max_value else child for child in children]


def sel_tournament(fitness: Sequence[float], k: int, tournsize: int, rng: random.Random) -> list[int]:
    """tools.selTournament over indices: ``k`` winners of ``tournsize`` random
    aspirants each (drawn with replacement); the smallest distance wins, the
    first drawn on a tie, as DEAP's ``max`` over minimising fitness."""
    size = len(fitness)
    chosen = []
    draw = rng.random  # int(random() * size): uniform for any population size here
    for _ in range(k):
        best = int(draw() * size)
        for _ in range(tournsize - 1):
            aspirant = int(draw() * size)
            if fitness[aspirant] < fitness[best]:
                best = aspirant
        chosen.append(best)
    return chosen


# --- genomes: one PrimitiveTree per tree of the mode ---------------------------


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
    # gp.staticLimit on both, applied by the engine to forest ids (see static_limit).
    toolbox.register("limit", static_limit, max_value=params.height_limit, rng=rng)
    return toolbox
