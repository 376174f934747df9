"""The interactive GA: ``start`` a run, ``step`` it with the person's picks, ``seed`` it.

Each call rebuilds its toolbox and its ``random.Random`` from the state it is given
(never the global ``random``), so a run is reproducible from its seed and its
picks, and two runs never share anything.  Calls never modify their input state.
"""

from __future__ import annotations

import random
from typing import Any, Sequence

import numpy as np

from ..expr.tree import MAX_NODES, Genome, MODES
from .behaviour import BATCH, Behaviours, Member
from .deap_trees import GenomeTrees, TreeConverter
from .errors import InvalidModel, InvalidParams, InvalidPick, InvalidSeed, StalePick
from .fitness import nearest_pick
from .guidance import Posterior
from .forest import Forest
from .operators import make_toolbox
from . import proposals
from .params import Params
from .samples import samples_for, view_samples_for
from .showcase import Showcase, choose_diverse, choose_nine
from .state import Round, State
from .strategies import Strategy, strategy_for
from .tidy import Tidy, check_points
from .work import check as check_work

MAX_GENERATIONS = 1000
# Fresh random individuals tried when the population cannot fill the showcase.
MAX_FRESH_TRIES = 500
# Step size (strategies with fine mutation): where it starts, how it follows the
# picks, its bounds.
INITIAL_STEP = 0.5
STEP_SHRINK = 0.6  # the same pick again: nothing shown was better
STEP_GROW = 1.5  # a new pick: steps of this size work
STEP_RANGE = (0.03, 1.0)
STEP_RESTART = 0.6
# Of the offspring that subtree mutation leaves alone: the share given a constant
# mutation, and a point mutation (fine mutation only).
CONSTANT_SHARE = 0.45
POINT_SHARE = 0.25
# Earlier picks that survive unchanged (strategies that remember rounds).
EARLIER_PICKS = 4


class _Run:
    """One call's working set: generator, toolbox, forest, behaviours."""

    def __init__(
        self, params: Params, forest: Forest, random_state: int | tuple | None, model: Any, strategy: Strategy,
        unsimplified_from: int | None = None,
    ):  # fmt: skip
        self.params = params
        self.strategy = strategy
        self.width = MODES[params.mode]
        if isinstance(random_state, int):
            self.rng = random.Random(random_state)
        else:
            self.rng = random.Random(params.seed)
            if random_state is not None:  # states stored before the seed chain: the whole generator
                self.rng.setstate(random_state)
        self.toolbox = make_toolbox(params, self.rng, strategy)
        self.forest = forest
        self.converter = TreeConverter(forest)
        model = _checked_model(model)
        self.behaviours = Behaviours(forest, samples_for(strategy, model), params.mode, params.max_displacement)
        view = view_samples_for(strategy, model)
        self.view = None if view is None else Behaviours(forest, view, params.mode, params.max_displacement)
        self._tidy: Tidy | None = None
        # What earlier steps stored was tidied then (offspring and additive steps
        # are tidied when born), and simplified, but for the members not used yet
        # (State.unsimplified_from).
        self._tidy_below = len(forest)
        self._simplified_below = len(forest) if unsimplified_from is None else unsimplified_from
        self._scores: dict[Member, tuple[float, float]] = {}
        self._simplified: dict[Member, Member] = {}  # this call's simplifications (and what they gave)

    def fresh_member(self) -> Member:
        return tuple(self.converter.root(self.toolbox.tree()) for _ in range(self.width))

    def vary(self, parents: list[Member], step_size: float = INITIAL_STEP) -> tuple[list[Member], list[bool]]:
        """DEAP's varAnd: pairs cross with probability ``crossover``, then each
        mutates with probability ``mutation``; untouched ones are copies.  Every
        operator's children go through the static height limit.

        With fine mutation, of those subtree mutation leaves alone, a share gets a
        constant mutation of ``step_size`` and a share a point mutation.  Also
        returns which offspring changed shape (crossover, subtree or point)."""
        toolbox, rng, converter = self.toolbox, self.rng, self.converter
        heights = self.forest.heights
        sizes, limit = self.forest.sizes, self.params.height_limit
        # Over MAX_NODES counts as over the height limit: staticLimit's rule then
        # keeps a parent (a tree may be at most 17 high and 500 nodes big).
        budget = self.strategy.parsimony or MAX_NODES * self.width
        height = lambda member: (max(heights[r] if sizes[r] <= MAX_NODES else limit + 1 for r in member)  # noqa: E731
                                 if sum(sizes[r] for r in member) <= budget else limit + 1)  # fmt: skip
        offspring = list(parents)
        reshaped = [False] * len(offspring)
        self.changed = [False] * len(offspring)
        fine = self.strategy.fine_mutation

        def genome(member: Member) -> GenomeTrees:
            return GenomeTrees(converter.primitive_tree(root) for root in member)

        def roots(trees: GenomeTrees) -> Member:
            return tuple(converter.root(tree) for tree in trees)

        for k in range(1, len(offspring), 2):
            if rng.random() < self.params.crossover:
                pair = offspring[k - 1], offspring[k]
                children = [roots(g) for g in toolbox.mate(genome(pair[0]), genome(pair[1]))]
                offspring[k - 1], offspring[k] = toolbox.limit(children, pair, height)
                reshaped[k - 1] = reshaped[k] = True
        for k in range(len(offspring)):
            check_work()
            draw = rng.random()
            parent = offspring[k]
            if draw < self.params.mutation:
                (child,) = [roots(g) for g in toolbox.mutate(genome(parent))]
                reshaped[k] = True
            elif not fine:
                continue
            elif draw < self.params.mutation + CONSTANT_SHARE:
                child = toolbox.mutate_constants(self.forest, parent, step_size)
            elif draw < self.params.mutation + CONSTANT_SHARE + POINT_SHARE:
                child = toolbox.mutate_point(self.forest, parent)
                reshaped[k] = True
            else:
                continue
            (offspring[k],) = toolbox.limit([child], [parent], height)
            self.changed[k] = True
        self.changed = [a or b for a, b in zip(self.changed, reshaped)]
        return offspring, reshaped

    def fits(self, member: Member, max_nodes: int = MAX_NODES) -> bool:
        """Within the height limit, the language's node limit (tree.MAX_NODES)
        per tree, and the strategy's parsimony for all trees together."""
        heights, sizes, limit = self.forest.heights, self.forest.sizes, self.params.height_limit
        if self.strategy.parsimony is not None and sum(sizes[r] for r in member) > self.strategy.parsimony:
            return False
        return all(heights[r] <= limit and sizes[r] <= max_nodes for r in member)

    def tidy(self, members: list[Member], changed: list[bool] | None = None) -> list[Member]:
        """Constants folded and merged (tidy.py) when the strategy rounds
        constants; only the ``changed`` ones (all without it): parents are tidy."""
        if self.strategy.digits is None:
            return members
        if self._tidy is None:
            self._tidy = Tidy(self.forest, self.strategy.digits, self._tidy_below, check_points(self.behaviours.samples),
                              self._simplified_below)  # fmt: skip
        out = []
        for k, member in enumerate(members):
            check_work()
            if changed is not None and not changed[k]:
                out.append(member)
                continue
            tidied = self._tidy.member(member)
            out.append(tidied if self.fits(tidied) else member)
        return out

    def simplify(self, members: list[Member]) -> list[Member]:
        """Members tidied and simplified (tidy.py, expr/simplify.py), so what is
        bred and shown is the short form; only nodes not simplified yet are looked
        at, each member once a call.  Simplification keeps the shape (checked), so
        this may follow measuring."""
        if self.strategy.digits is None or not self.strategy.simplify:
            return members
        self.tidy([])  # makes self._tidy
        assert self._tidy is not None
        done, out = self._simplified, []
        for member in members:
            simplified = done.get(member)
            if simplified is None:
                check_work()
                simplified = self._tidy.simplified(member)
                simplified = simplified if self.fits(simplified) else member
                done[member] = done[simplified] = simplified
                self._tidy.settle(simplified)
            out.append(simplified)
        return out

    @property
    def lazy(self) -> bool:
        """Whether members are simplified when first bred from or shown (State.unsimplified_from)."""
        return self.strategy.digits is not None and self.strategy.simplify

    def simplified_as(self, member: Member) -> Member:
        """``member`` as this call simplified it (itself if it did not)."""
        return self._simplified.get(member, member)

    def is_simplified(self, member: Member) -> bool:
        return member in self._simplified or all(root < self._simplified_below for root in member)

    def fitness(
        self, members: list[Member], picks: list[Member], posterior: Posterior | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """(each member's score, smaller better; reach or None): with remembered
        rounds, the negative log posterior of being the target (guidance.py);
        else the distance to the nearest pick, as fitness.nearest_pick."""
        if posterior is None or not posterior.ready or self.strategy.distance != "behaviour":
            return nearest_pick(self.strategy.distance, self.behaviours, members, picks)
        scores = self._scores
        todo = [m for m in dict.fromkeys(members) if m not in scores]
        for begin in range(0, len(todo), BATCH):
            chunk = todo[begin : begin + BATCH]
            features, finite = self.behaviours.batch(chunk)
            reach = np.where(finite, np.abs(features).max(axis=1, initial=0.0), -1.0)
            for member, score, r in zip(chunk, posterior.scores(features), reach):
                scores[member] = (float(score), float(r))
        pairs = [scores[m] for m in members]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])

    def showcase(
        self, members: list[Member], forced: list[int], ranked: Sequence[int], reach, offered: Sequence[int] = ()
    ) -> Showcase:
        choose = choose_diverse if self.strategy.showcase == "diverse" else choose_nine
        return choose(self.behaviours, members, forced, ranked, reach, self.params.shown, self.view, offered=offered)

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


def start(params: Params, model: Any = None, strategy: Strategy | None = None) -> State:
    """Generation 0: a random (half-and-half) population, and nine shown that differ.

    ``strategy`` (tests and benchmarks) overrides the one ``params.fitness`` names.
    """
    if not isinstance(params, Params):
        raise InvalidParams("params", "expected Params (use Params.from_json)")
    strategy = strategy or strategy_for(params.fitness)
    run = _Run(params, Forest(), None, model, strategy)
    if strategy.visible_start:
        members = proposals.visible_members(run, params.population)
    else:
        members = [run.fresh_member() for _ in range(params.population)]
    # Folded and rounded from the first generation on (strategies with digits):
    # "0.84", not "sin(-floor(-0.847))".
    members = run.simplify(run.tidy(members))
    ids = [str(n) for n in range(params.population)]
    # Generation 0 has no fitness: the population is in random order already.
    showcase = run.showcase(members, [], range(len(members)), None)
    replaceable = [k for k in range(len(members)) if k not in set(showcase.chosen)]
    next_id = run.fill(showcase, members, ids, replaceable, len(members))
    for k, member in zip(showcase.chosen, run.simplify([members[k] for k in showcase.chosen])):
        members[k] = member  # a fresh one filled in, too
    return _state(run, 0, members, ids, showcase, next_id, [], [], None, [])


def step(
    state: State, picks: Sequence[str], generations: int = 1, model: Any = None, strategy: Strategy | None = None,
    rejects: Sequence[str] = (),
) -> State:
    """Breed ``generations`` generations against the same ``picks`` (ids on show);
    ``rejects`` (ids on show, not picked) are the cells marked "not like this",
    remembered with the round as evidence against (guidance.py).

    Fitness is the distance to the nearest pick; picks (and seeds waiting to be
    shown) survive unchanged; the rest are bred by tournament selection, one-point
    crossover and mutation under the static height limit (strategies.py says
    which mutations, and what else: fitted constants, the showcase).
    ``strategy`` (tests and benchmarks) overrides the one ``params.fitness`` names.
    """
    if isinstance(generations, bool) or not isinstance(generations, int) or not 1 <= generations <= MAX_GENERATIONS:
        raise InvalidParams("generations", f"must be an integer in 1..{MAX_GENERATIONS}")
    picks = _checked_picks(state, picks)
    rejects = _checked_rejects(state, picks, rejects)
    params = state.params
    strategy = strategy or strategy_for(params.fitness)
    run = _Run(params, state.forest.copy(), state.random_state, model, strategy, state.unsimplified_from)
    index = {ident: k for k, ident in enumerate(state.ids)}
    forced_ids = list(dict.fromkeys(picks + state.pending_seeds))
    pick_members = [state.members[index[i]] for i in picks]
    # The blend cell of the last nine picked: the person took back part of the step.
    taken_back = bool(strategy.blend) and _blend_cell(run, state.rounds, strategy.blend) in pick_members
    step_size, rounds = _guidance(strategy, state, picks, pick_members, index, taken_back, rejects)
    size = INITIAL_STEP if step_size is None else step_size
    posterior = Posterior(run.behaviours, rounds, size) if strategy.history else None
    # Earlier picks survive too when the picks are remembered (not forced on show:
    # they are shown again if the estimate says so, after a slip of the hand).
    keep_ids = forced_ids + (_earlier_picks(state, rounds, set(forced_ids)) if strategy.history else [])
    keep = [state.members[index[i]] for i in keep_ids]
    members, ids = list(state.members), list(state.ids)
    next_id = state.next_id
    for _ in range(generations):
        check_work()
        fitness, _ = run.fitness(members, pick_members, posterior)
        count = max(0, params.population - len(keep))
        bred = count if strategy.bred_share >= 1 else max(1, round(count * strategy.bred_share))
        # The rest survive unchanged, the best first (a steady-state GA when bred < count).
        kept = set(keep_ids)
        survivors = [k for k in np.argsort(fitness, kind="stable").tolist() if ids[k] not in kept][: count - bred]
        # Simplified when first bred from (so what is bred is the short form), not
        # when born: most offspring are never bred from nor shown.
        parents = run.simplify([members[k] for k in run.toolbox.select(fitness.tolist(), bred)])
        offspring, reshaped = run.vary(parents, size)
        offspring = run.tidy(offspring, run.changed)
        if strategy.fit_constants:
            offspring = proposals.fit(run, offspring, reshaped, pick_members)
        if strategy.additive:
            offspring = proposals.extend(run, offspring, pick_members, posterior, size)
        if not run.lazy:
            offspring = run.simplify(offspring)
        members = keep + [run.simplified_as(members[k]) for k in survivors] + offspring
        ids = keep_ids + [ids[k] for k in survivors] + [str(n) for n in range(next_id, next_id + bred)]
        next_id += bred
    offered = []
    blended = _blend_cell(run, rounds, strategy.blend) if strategy.blend else None
    if blended is not None:
        if blended in members:
            offered = [members.index(blended)]
        else:  # in place of the member the search likes least
            fitness, _ = run.fitness(members, pick_members, posterior)
            worst = max(range(len(keep_ids), len(members)), key=lambda k: (fitness[k], k))
            members[worst], ids[worst] = blended, str(next_id)
            next_id += 1
            offered = [worst]
    fitness, reach = run.fitness(members, pick_members, posterior)
    forced = list(range(len(forced_ids)))
    ranked = [k for k in np.argsort(fitness, kind="stable").tolist() if k >= len(forced)]
    if strategy.history and len(keep_ids) > len(forced_ids) and len(rounds) > 1:
        # The pick before this one heads the rest (so it stays in view unless it
        # looks like a pick): one slip of the hand is one click to undo.
        previous = keep_ids.index(keep_ids[len(forced_ids)])
        if members[previous] in rounds[-2].picks:
            ranked = [previous] + [k for k in ranked if k != previous]
    showcase = run.showcase(members, forced, ranked, reach, [k for k in offered if k not in forced])
    shown_set = set(showcase.chosen)
    replaceable = [k for k in ranked if k not in shown_set]
    next_id = run.fill(showcase, members, ids, replaceable, next_id)
    for k, member in zip(showcase.chosen, run.simplify([members[k] for k in showcase.chosen])):
        members[k] = member  # what is shown is simplified (the same shape: checked)
    shown_ids = {ids[k] for k in showcase.chosen}
    pending = [i for i in state.pending_seeds if i not in shown_ids]
    history = state.history + [{"generation": state.generation, "picks": picks, "generations": generations}]
    return _state(
        run, state.generation + generations, members, ids, showcase, next_id, pending, history, step_size, rounds
    )


def _earlier_picks(state: State, rounds: list[Round], exclude: set[str]) -> list[str]:
    """Ids of up to EARLIER_PICKS distinct earlier picks still in the population, newest first."""
    where = {}
    for ident, member in zip(state.ids, state.members):
        where.setdefault(member, ident)
    out: list[str] = []
    for r in reversed(rounds[:-1]):
        for member in r.picks:
            ident = where.get(member)
            if ident is not None and ident not in exclude and ident not in out:
                out.append(ident)
    return out[:EARLIER_PICKS]


def _blend_cell(run: _Run, rounds: Sequence[Round], r: float) -> Member | None:
    """The cell between the latest pick and the latest other one before it
    (``Strategy.blend``), or None."""
    if not rounds:
        return None
    after = rounds[-1].picks[0]
    before = next((r_.picks[0] for r_ in reversed(rounds[:-1]) if r_.picks[0] != after), None)
    return None if before is None else proposals.blend(run, before, after, r)


def _guidance(
    strategy: Strategy, state: State, picks: list[str], pick_members: list[Member], index: dict,
    taken_back: bool = False, rejects: Sequence[str] = (),
):  # fmt: skip
    """(step size for this step, the rounds remembered after it); ``index``:
    the state's ids to their positions.  ``taken_back``: the person picked the
    blend cell (a smaller last step), which shrinks the step as picking the same
    again does.

    The step size shrinks when the person picks again what they picked last time
    (nothing shown was better: the steps were too big) and grows when they pick
    something new, within STEP_RANGE.  Picked again at the smallest step, the
    search is stuck where no small change helps: the step jumps to STEP_RESTART
    (the nine then show bolder changes again)."""
    size = INITIAL_STEP if state.step_size is None else state.step_size
    if strategy.adaptive_step and state.rounds:
        again = taken_back or any(member in state.rounds[-1].picks for member in pick_members)
        if again and not taken_back and size <= STEP_RANGE[0]:
            size = STEP_RESTART
        else:
            size = min(max(size * (STEP_SHRINK if again else STEP_GROW), STEP_RANGE[0]), STEP_RANGE[1])
    keep = max(strategy.history, 1 if strategy.adaptive_step else 0)
    if not keep:
        return (size if strategy.fine_mutation else None), []
    others = tuple(state.members[index[i]] for i in state.shown_ids if i not in picks)
    # A marked cell whose genome is also a pick's (two ids, one shape) is no evidence.
    marked = (state.members[index[i]] for i in rejects)
    rejected = tuple(dict.fromkeys(m for m in marked if m not in pick_members))
    rounds = (state.rounds + [Round(tuple(pick_members), others, rejected)])[-keep:]
    return (size if strategy.fine_mutation else None), rounds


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
            raise InvalidSeed(f"a genome of mode {genome.mode} cannot join an evolution of mode {params.mode}")
    if len(state.pending_seeds) >= params.population // 2:
        raise InvalidSeed("too many seeds waiting to be shown; step first")
    forest = state.forest.copy()
    member = tuple(forest.add(tree) for tree in trees)
    height = max(forest.heights[root] for root in member)
    if height > params.height_limit:
        # It would stay in the population past the limit the run's own trees keep.
        raise InvalidSeed(f"the genome is {height} deep; this evolution's trees are at most "
                          f"{params.height_limit} deep (its height_limit)")
    ident = str(state.next_id)
    pending = state.pending_seeds + [ident]
    seeds_first = pending[: params.shown]
    shown = seeds_first + [i for i in state.shown_ids if i not in pending][: params.shown - len(seeds_first)]
    return State(
        params, state.generation, forest, state.ids + [ident], state.members + [member],
        shown, state.random_state, state.next_id + 1, pending, list(state.history),
        state.step_size, list(state.rounds), state.unsimplified_from,
    )  # fmt: skip


def _state(
    run: _Run, generation, members, ids, showcase: Showcase, next_id, pending, history, step_size, rounds
) -> State:
    # Keep only the nodes the population (and the remembered rounds) reach: the
    # state's JSON stays small.
    remembered = [m for r in rounds for m in r.members()]
    simplified, raw = [], []
    for member in members + remembered:
        (simplified if not run.lazy or run.is_simplified(member) else raw).append(member)
    # The simplified members' nodes first, then what only the others reach: their
    # nodes are the ones to look at when they are first used (State.unsimplified_from).
    forest, mapping, boundary = run.forest.compact_split((r for m in simplified for r in m), (r for m in raw for r in m))
    unsimplified_from = boundary if run.lazy else None
    remap = lambda member: tuple(mapping[r] for r in member)  # noqa: E731
    members = [remap(member) for member in members]
    rounds = [Round(tuple(map(remap, r.picks)), tuple(map(remap, r.others)), tuple(map(remap, r.rejected)))
              for r in rounds]
    shown_ids = [ids[k] for k in showcase.chosen]
    # The next call's generator is seeded from this one's: 8 bytes of state to
    # store per generation, not the Mersenne Twister's 2.5 KB, and still one
    # reproducible stream from the evolution's seed and its picks.
    next_seed = run.rng.getrandbits(63)
    return State(
        run.params, generation, forest, ids, members, shown_ids, next_seed, next_id, pending, history,
        step_size, rounds, unsimplified_from,
    )  # fmt: skip


def _not_on_show(state: State, ident) -> InvalidPick:
    """StalePick for an id this evolution gave out (ids count up from 0) that is no
    longer on show, InvalidPick for one it never gave."""
    given = (isinstance(ident, str) and 0 < len(ident) <= 20 and ident.isascii() and ident.isdigit()
             and ident == str(int(ident)) and int(ident) < state.next_id)
    if given:
        return StalePick(f"{ident!r} is no longer on show: the nine changed since they were read "
                         f"(a seed, or a step from another tab or from someone else with this run's address)")
    return InvalidPick(f"{str(ident)[:40]!r} is not an individual on show")


def _checked_picks(state: State, picks: Sequence[str]) -> list[str]:
    if isinstance(picks, (str, bytes)) or not isinstance(picks, Sequence):
        raise InvalidPick("picks must be a list of individual ids")
    pickable = set(state.shown_ids) | set(state.pending_seeds)
    out = []
    for pick in picks:
        if not isinstance(pick, str) or pick not in pickable:
            raise _not_on_show(state, pick)
        if pick not in out:
            out.append(pick)
    if not out:
        raise InvalidPick("pick at least one individual")
    return out


def _checked_rejects(state: State, picks: list[str], rejects: Sequence[str]) -> list[str]:
    """Cells marked "not like this": on show, not picked, each once."""
    if isinstance(rejects, (str, bytes)) or not isinstance(rejects, Sequence):
        raise InvalidPick("rejects must be a list of individual ids")
    out = []
    for reject in rejects:
        if not isinstance(reject, str) or reject not in state.shown_ids:
            raise _not_on_show(state, reject)
        if reject in picks:
            raise InvalidPick(f"{reject!r} is both picked and marked not like this")
        if reject not in out:
            out.append(reject)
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
