"""DEAP's GP operators, drawing from one evolution's own ``random.Random``.

deap.gp's genHalfAndHalf, cxOnePoint, mutUniform, staticLimit and
tools.selTournament all call the module-level ``random``.  Rather than swap
``deap.gp.random`` for an evolution's generator under a process-wide lock (which
would serialise every request of a threaded server and leave a shared global in
a state that depends on which thread last held it), the few operators we use are
re-written here over DEAP's PrimitiveTree with the same semantics (and, read
side by side, nearly the same lines), taking the generator as an argument.

``make_toolbox`` registers them on a fresh ``base.Toolbox`` per evolution.
Beside DEAP's own, two finer mutations (after DEAP's mutEphemeral and
mutNodeReplacement, with a step size): ``mut_constants`` and ``mut_point``.
"""

from __future__ import annotations

import functools
import math
import random
from typing import Callable, Sequence

from deap import base, gp

from ..expr.primitives import CONSTANT_RANGE, VARIABLES
from ..expr.tree import MAX_CONSTANT
from .deap_trees import PRIMITIVE_NODES, VARIABLE_NODES, GenomeTrees, constant
from .forest import CONSTANT, Forest
from .params import Params
from .strategies import PAPER, Strategy

# The leaf kinds, as DEAP counts them: each variable, and the constant (one
# ephemeral in DEAP's terms).  terminalRatio is DEAP's PrimitiveSet.terminalRatio.
_LEAVES: tuple = tuple(VARIABLE_NODES[name] for name in VARIABLES) + (None,)
TERMINAL_RATIO = len(_LEAVES) / (len(_LEAVES) + len(PRIMITIVE_NODES))
# Depth range of the subtree grown by uniform mutation (DEAP's GP examples).
MUTATION_DEPTH = (0, 2)


# A constant's Gaussian step is relative to its size, but never smaller than
# this: 0 must be able to move.
CONSTANT_STEP_FLOOR = 0.1
_PRIMITIVES_BY_ARITY: dict[int, tuple[gp.Primitive, ...]] = {
    arity: tuple(p for p in PRIMITIVE_NODES if p.arity == arity) for arity in {p.arity for p in PRIMITIVE_NODES}
}


def round_constant(value: float, digits: int | None) -> float:
    """``value`` to ``digits`` significant digits (None: unchanged), within the
    language's constant range.  The shortest text of the result is short:
    ``0.37``, not ``0.3712094817``, and reads back as exactly the same number."""
    if type(value) is float and type(digits) is int:
        return _rounded(value, digits)
    return _round_constant(value, digits)


def _round_constant(value: float, digits: int | None) -> float:
    value = max(-MAX_CONSTANT, min(MAX_CONSTANT, value))
    if digits is None or value == 0.0 or not math.isfinite(value):
        return value + 0.0  # no negative zero: "-0.0" reads oddly
    return float(f"{value:.{digits}g}") + 0.0


# A pure function of its arguments, memoised: tidying rounds the same constants
# over and over (formatting is ~1 us a call, 2.6 % of a default step).  Floats
# only: 0.0 and -0.0 share a key and round alike, NaN gives NaN either way.  It holds
# numbers, not any evolution's state.
_rounded = functools.lru_cache(maxsize=1 << 14)(_round_constant)


def _leaf(rng: random.Random, digits: int | None = None) -> gp.Terminal:
    leaf = rng.choice(_LEAVES)
    return constant(round_constant(rng.uniform(*CONSTANT_RANGE), digits)) if leaf is None else leaf


def generate(
    min_: int, max_: int, condition: Callable[[int, int], bool], rng: random.Random, digits: int | None = None
) -> list:
    """gp.generate: a prefix list grown from the root until ``condition(height, depth)``."""
    expr: list = []
    height = rng.randint(min_, max_)
    stack = [0]
    while stack:
        depth = stack.pop()
        if condition(height, depth):
            expr.append(_leaf(rng, digits))
        else:
            primitive = rng.choice(PRIMITIVE_NODES)
            expr.append(primitive)
            stack.extend([depth + 1] * primitive.arity)
    return expr


def gen_full(min_: int, max_: int, rng: random.Random, digits: int | None = None) -> list:
    """gp.genFull: every leaf at the same depth."""
    return generate(min_, max_, lambda height, depth: depth == height, rng, digits)


def gen_grow(min_: int, max_: int, rng: random.Random, digits: int | None = None) -> list:
    """gp.genGrow: leaves at any depth from ``min_`` to the drawn height."""

    def condition(height: int, depth: int) -> bool:
        return depth == height or (depth >= min_ and rng.random() < TERMINAL_RATIO)

    return generate(min_, max_, condition, rng, digits)


def gen_half_and_half(min_: int, max_: int, rng: random.Random, digits: int | None = None) -> list:
    """gp.genHalfAndHalf: grow or full, even odds."""
    return rng.choice((gen_grow, gen_full))(min_, max_, rng, digits)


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


# The two finer mutations work on the forest directly (no PrimitiveTree round
# trip): they touch one node or a few leaves, and in a guided run most offspring
# get one, so converting whole trees would cost more than the mutation.


def mut_constants(forest: Forest, root: int, sigma: float, rng: random.Random, digits: int | None = None) -> int:
    """Small Gaussian steps on the constants of the tree at ``root`` (after
    gp.mutEphemeral's "all"): each constant leaf moves with even odds, at least
    one always, by N(0, sigma * max(|c|, CONSTANT_STEP_FLOOR)).  Nothing but
    constants changes; a tree without constants is returned as it was."""
    nodes = forest.nodes
    counts = forest.constant_counts  # shared by every mutation in the request

    def constants_in(ident: int) -> int:
        found = counts.get(ident)
        if found is None:
            key = nodes[ident]
            if key[0] == CONSTANT:
                found = 1
            elif len(key) == 1:
                found = 0
            else:
                found = sum(constants_in(child) for child in key[1:])
            counts[ident] = found
        return found

    total = constants_in(root)
    if not total:
        return root
    chosen = {k for k in range(total) if rng.random() < 0.5} or {rng.randrange(total)}
    moves = {}
    for k in sorted(chosen):
        moves[k] = rng.gauss(0.0, 1.0)
    seen = [0]  # constant leaves passed, in prefix order

    def rebuild(ident: int) -> int:
        key = nodes[ident]
        if key[0] == CONSTANT:
            k = seen[0]
            seen[0] += 1
            if k not in moves:
                return ident
            value = key[1]
            moved = value + moves[k] * sigma * max(abs(value), CONSTANT_STEP_FLOOR)
            return forest.node((CONSTANT, round_constant(moved, digits)))
        if len(key) == 1:
            return ident
        children = []
        for child in key[1:]:
            inside = constants_in(child)
            if any(seen[0] <= k < seen[0] + inside for k in moves):
                children.append(rebuild(child))
            else:
                seen[0] += inside
                children.append(child)
        return forest.node((key[0], *children))

    return rebuild(root)


def mut_point(forest: Forest, root: int, rng: random.Random, digits: int | None = None) -> int:
    """One node of the tree at ``root`` replaced by another of the same arity
    (after gp.mutNodeReplacement): a function by another function on the same
    arguments, a leaf by another leaf.  The shape of the tree stays as it was."""
    nodes, sizes = forest.nodes, forest.sizes
    index = rng.randrange(sizes[root])
    path: list[tuple[int, int]] = []  # (node, which child) down to the chosen node
    ident = root
    while index:
        index -= 1
        key = nodes[ident]
        for position, child in enumerate(key[1:], 1):
            if index < sizes[child]:
                path.append((ident, position))
                ident = child
                break
            index -= sizes[child]
    key = nodes[ident]
    if len(key) > 1 and key[0] != CONSTANT:
        others = [p.name for p in _PRIMITIVES_BY_ARITY[len(key) - 1] if p.name != key[0]]
        replaced = forest.node((rng.choice(others), *key[1:])) if others else ident
    else:
        leaf = _leaf(rng, digits)
        value = leaf.value
        replaced = forest.node((value,) if isinstance(value, str) else (CONSTANT, float(value)))
    for parent, position in reversed(path):
        key = list(forest.nodes[parent])
        key[position] = replaced
        replaced = forest.node(tuple(key))
    return replaced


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


def mutate_member_constants(
    forest: Forest, member: tuple[int, ...], sigma: float, rng: random.Random, digits: int | None = None
) -> tuple[int, ...]:
    """Constant mutation of one tree of a member (the first with constants, from a random start)."""
    width = len(member)
    first = rng.randrange(width) if width > 1 else 0
    for which in [(first + k) % width for k in range(width)]:
        moved = mut_constants(forest, member[which], sigma, rng, digits)
        if moved != member[which]:
            return member[:which] + (moved,) + member[which + 1 :]
    return member


def mutate_member_point(
    forest: Forest, member: tuple[int, ...], rng: random.Random, digits: int | None = None
) -> tuple[int, ...]:
    """Point mutation of one tree of a member."""
    which = rng.randrange(len(member)) if len(member) > 1 else 0
    return member[:which] + (mut_point(forest, member[which], rng, digits),) + member[which + 1 :]


def make_toolbox(params: Params, rng: random.Random, strategy: Strategy = PAPER) -> base.Toolbox:
    """One evolution's toolbox: DEAP's vocabulary, bound to its own generator.

    ``mutate_constants(forest, member, sigma)`` and ``mutate_point(forest,
    member)`` work on forest members (see mut_constants); the rest on
    PrimitiveTrees as DEAP's do."""
    digits = strategy.digits
    toolbox = base.Toolbox()
    toolbox.register("expr", gen_half_and_half, *params.init_depth, rng=rng, digits=digits)
    toolbox.register("expr_mut", gen_full, *MUTATION_DEPTH, rng=rng, digits=digits)
    toolbox.register("tree", lambda: gp.PrimitiveTree(toolbox.expr()))
    toolbox.register("select", sel_tournament, tournsize=params.tournament, rng=rng)
    toolbox.register("mate", mate_genomes, rng=rng)
    toolbox.register("mutate", mutate_genome, expr=toolbox.expr_mut, rng=rng)
    toolbox.register("mutate_constants", mutate_member_constants, rng=rng, digits=digits)
    toolbox.register("mutate_point", mutate_member_point, rng=rng, digits=digits)
    # gp.staticLimit on both, applied by the engine to forest ids (see static_limit).
    toolbox.register("limit", static_limit, max_value=params.height_limit, rng=rng)
    return toolbox
