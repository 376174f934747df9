"""The interactive GA: ``start`` a run, ``step`` it with the person's picks, ``seed`` it.

Each call rebuilds its toolbox and its ``random.Random`` from the state it is given
(never the global ``random``), so a run is reproducible from its seed and its
picks, and two runs never share anything.  Calls never modify their input state.
"""

from __future__ import annotations

import random
from typing import Any, Sequence

import numpy as np

from ..expr.tree import Genome, MODES
from .behaviour import Behaviours, Member
from .deap_trees import GenomeTrees, TreeConverter
from .errors import InvalidModel, InvalidParams, InvalidPick, InvalidSeed
from .fitness import nearest_pick
from .forest import Forest
from .operators import make_toolbox
from .params import Params
from .samples import samples_for
from .showcase import Showcase, choose_nine
from .state import State

MAX_GENERATIONS = 1000
# Fresh random individuals tried when the population cannot fill the showcase.
MAX_FRESH_TRIES = 500


class _Run:
    """One call's working set: generator, toolbox, forest, behaviours."""

    def __init__(self, params: Params, forest: Forest, random_state: tuple | None, model: Any):
        self.params = params
        self.width = MODES[params.mode]
        self.rng = random.Random(params.seed)
        if random_state is not None:
            self.rng.setstate(random_state)
        self.toolbox = make_toolbox(params, self.rng)
        self.forest = forest
        self.converter = TreeConverter(forest)
        samples = samples_for(params, _checked_model(model))
        self.behaviours = Behaviours(forest, samples, params.mode, params.max_displacement)

    def fresh_member(self) -> Member:
        return tuple(self.converter.root(self.toolbox.tree()) for _ in range(self.width))

    def vary(self, parents: list[Member]) -> list[Member]:
        """DEAP's varAnd: pairs cross with probability ``crossover``, then each
        mutates with probability ``mutation``; untouched ones are copies.  Every
        operator's children go through the static height limit."""
        toolbox, rng, converter = self.toolbox, self.rng, self.converter
        heights = self.forest.heights
        height = lambda member: max(heights[root] for root in member)  # noqa: E731
        offspring = list(parents)

        def genome(member: Member) -> GenomeTrees:
            return GenomeTrees(converter.primitive_tree(root) for root in member)

        def roots(trees: GenomeTrees) -> Member:
            return tuple(converter.root(tree) for tree in trees)

        for k in range(1, len(offspring), 2):
            if rng.random() < self.params.crossover:
                pair = offspring[k - 1], offspring[k]
                children = [roots(g) for g in toolbox.mate(genome(pair[0]), genome(pair[1]))]
                offspring[k - 1], offspring[k] = toolbox.limit(children, pair, height)
        for k in range(len(offspring)):
            if rng.random() < self.params.mutation:
                parent = offspring[k]
                (child,) = [roots(g) for g in toolbox.mutate(genome(parent))]
                (offspring[k],) = toolbox.limit([child], [parent], height)
        return offspring

    def showcase(self, members: list[Member], forced: list[int], ranked: Sequence[int], reach) -> Showcase:
        return choose_nine(self.behaviours, members, forced, ranked, reach, self.params.shown)

    def fill(
        self, showcase: Showcase, members: list[Member], ids: list[str], replaceable: list[int], next_id: int
    ) -> int:
        """Fresh random live individuals in place of the worst ``replaceable`` until
        the showcase is full; return the next free id number."""
        tries = 0
        while not showcase.full and replaceable and tries < MAX_FRESH_TRIES:
            tries += 1
            member = self.fresh_member()
            index = replaceable[-1]
            if showcase.offer(index, member):
                replaceable.pop()
                members[index] = member
                ids[index] = str(next_id)
                next_id += 1
        return next_id


def start(params: Params, model: Any = None) -> State:
    """Generation 0: a random (half-and-half) population, and nine shown that differ."""
    if not isinstance(params, Params):
        raise InvalidParams("params", "expected Params (use Params.from_json)")
    run = _Run(params, Forest(), None, model)
    members = [run.fresh_member() for _ in range(params.population)]
    ids = [str(n) for n in range(params.population)]
    # Generation 0 has no fitness: the population is in random order already.
    showcase = run.showcase(members, [], range(len(members)), None)
    replaceable = [k for k in range(len(members)) if k not in set(showcase.chosen)]
    next_id = run.fill(showcase, members, ids, replaceable, len(members))
    return _state(run, 0, members, ids, showcase, next_id, [], [])


def step(state: State, picks: Sequence[str], generations: int = 1, model: Any = None) -> State:
    """Breed ``generations`` generations against the same ``picks`` (ids on show).

    Fitness is the distance to the nearest pick; picks (and seeds waiting to be
    shown) survive unchanged; the rest are bred by tournament selection, one-point
    crossover and uniform mutation under the static height limit.
    """
    if isinstance(generations, bool) or not isinstance(generations, int) or not 1 <= generations <= MAX_GENERATIONS:
        raise InvalidParams("generations", f"must be an integer in 1..{MAX_GENERATIONS}")
    picks = _checked_picks(state, picks)
    params = state.params
    run = _Run(params, state.forest.copy(), state.random_state, model)
    index = {ident: k for k, ident in enumerate(state.ids)}
    keep_ids = list(dict.fromkeys(picks + state.pending_seeds))
    keep = [state.members[index[i]] for i in keep_ids]
    pick_members = keep[: len(picks)]
    members, ids = list(state.members), list(state.ids)
    next_id = state.next_id
    for _ in range(generations):
        fitness, _ = nearest_pick(params.fitness, run.behaviours, members, pick_members)
        count = max(0, params.population - len(keep))
        parents = [members[k] for k in run.toolbox.select(fitness.tolist(), count)]
        members = keep + run.vary(parents)
        ids = keep_ids + [str(n) for n in range(next_id, next_id + count)]
        next_id += count
    fitness, reach = nearest_pick(params.fitness, run.behaviours, members, pick_members)
    forced = list(range(len(keep)))
    ranked = [k for k in np.argsort(fitness, kind="stable").tolist() if k >= len(keep)]
    showcase = run.showcase(members, forced, ranked, reach)
    shown_set = set(showcase.chosen)
    replaceable = [k for k in ranked if k not in shown_set]
    next_id = run.fill(showcase, members, ids, replaceable, next_id)
    shown_ids = {ids[k] for k in showcase.chosen}
    pending = [i for i in state.pending_seeds if i not in shown_ids]
    history = state.history + [{"generation": state.generation, "picks": picks, "generations": generations}]
    return _state(run, state.generation + generations, members, ids, showcase, next_id, pending, history)


def seed(state: State, genome: Genome) -> State:
    """Put ``genome`` into the population and on show at once (seeds first, the
    last of the nine making room), and again in the next step's nine after the
    picks, whether or not it is picked; it survives that step unchanged.

    A uniform genome joins an axes run as (f, f, f), the same deformation; any
    other mode mismatch raises InvalidSeed.
    """
    params = state.params
    if not isinstance(genome, Genome):
        raise InvalidSeed("expected a validated expr Genome")
    trees = genome.trees
    if genome.mode != params.mode:
        if genome.mode == "uniform" and params.mode == "axes":
            trees = trees * 3
        else:
            raise InvalidSeed(f"a {genome.mode} genome cannot join a {params.mode} evolution")
    if len(state.pending_seeds) >= params.population // 2:
        raise InvalidSeed("too many seeds waiting to be shown; step first")
    forest = state.forest.copy()
    member = tuple(forest.add(tree) for tree in trees)
    ident = str(state.next_id)
    pending = state.pending_seeds + [ident]
    seeds_first = pending[: params.shown]
    shown = seeds_first + [i for i in state.shown_ids if i not in pending][: params.shown - len(seeds_first)]
    return State(
        params, state.generation, forest, state.ids + [ident], state.members + [member],
        shown, state.random_state, state.next_id + 1, pending, list(state.history),
    )  # fmt: skip


def _state(run: _Run, generation, members, ids, showcase: Showcase, next_id, pending, history) -> State:
    # Keep only the nodes the population reaches: the state's JSON stays small.
    forest, mapping = run.forest.compact(root for member in members for root in member)
    members = [tuple(mapping[r] for r in member) for member in members]
    shown_ids = [ids[k] for k in showcase.chosen]
    return State(run.params, generation, forest, ids, members, shown_ids, run.rng.getstate(), next_id, pending, history)


def _checked_picks(state: State, picks: Sequence[str]) -> list[str]:
    if isinstance(picks, (str, bytes)) or not isinstance(picks, Sequence):
        raise InvalidPick("picks must be a list of individual ids")
    pickable = set(state.shown_ids) | set(state.pending_seeds)
    out = []
    for pick in picks:
        if not isinstance(pick, str) or pick not in pickable:
            raise InvalidPick(f"{str(pick)[:40]!r} is not an individual on show")
        if pick not in out:
            out.append(pick)
    if not out:
        raise InvalidPick("pick at least one individual")
    return out


def _checked_model(model: Any) -> Any:
    if model is None:
        return None
    try:
        vertices = np.asarray(model.vertices, dtype=np.float64)
        normals = getattr(model, "normals", None)
        if normals is not None:
            normals = np.asarray(normals, dtype=np.float64)
    except (AttributeError, TypeError, ValueError):
        raise InvalidModel("model must have vertices (and normals) as (N, 3) arrays") from None
    if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.isfinite(vertices).all():
        raise InvalidModel("model vertices must be a finite (N, 3) array")
    if normals is not None and (normals.shape != vertices.shape or not np.isfinite(normals).all()):
        raise InvalidModel("model normals must be a finite array shaped like its vertices")
    return model
