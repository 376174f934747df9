"""Offspring that the paper's operators would not make, for the guided strategy.

- ``fit``: structural offspring (and a few fresh immigrants) get their constants
  fitted to the pick by least squares (tuning.py), so the person judges a new
  structure, not a bad scale;
- ``extend``: additive steps ``pick + c * g`` whose sign and size the remembered
  rounds choose (forward stagewise regression by comparisons);
- ``visible_members``: a first population drawn towards visible, well-scaled
  displacements.

Each takes the engine's working set (``engine._Run``: forest, behaviours,
generator, toolbox) as ``run``.
"""

from __future__ import annotations

import math

import numpy as np

from .behaviour import Member
from .forest import CONSTANT
from .guidance import Posterior
from .operators import round_constant
from .showcase import DEAD_REACH
from .tuning import affine_fits, assemble, fit_constants, fitted_member, unwrap

# The first population of a visible start: candidates drawn per accepted one at
# most, evaluated this many at a time; the share of samples that may clamp.
VISIBLE_TRIES = 20
GENTLE_SHARE = 1 / 3  # of them scaled down by a factor drawn from GENTLE_SCALE
GENTLE_SCALE = (0.15, 0.5)
VISIBLE_BATCH = 64
CLAMPED_SHARE = 0.1
# Fresh individuals fitted to the pick each generation (strategies fitting constants).
IMMIGRANTS = 8
FITTED_KEPT = 16  # candidates whose fit is built and measured, the most promising
# Mode axes: the closest offspring whose trees one assembled member chooses from.
ASSEMBLED_FROM = 40
# Additive steps (strategies with ``additive``): fresh terms tried, terms taken
# from the offspring, signed multiples of the step length tried per term, and
# how many of the best join the offspring.  Steps are relative to the pick's
# displacement, never below VISIBLE_SPREAD model units root mean square.
EXTEND_TERMS = 24
EXTEND_BORROWED = 8
EXTEND_FACTORS = (-2.0, -1.0, -0.5, 0.5, 1.0, 2.0)
EXTENDED = 16
EXTEND_PRODUCTS = 0.4  # the share of terms that multiply the pick (pick * g)
# Node budgets: an additive step makes a tree of at most EXTEND_MAX_NODES (an
# equation a person can still read; the language allows 500), and a product
# term repeats the pick, so only a pick of at most PRODUCT_MAX_NODES gets one.
EXTEND_MAX_NODES = 150
PRODUCT_MAX_NODES = 60
VISIBLE_SPREAD = 0.2
SINGLE_AXIS_SHARE = 0.5  # of fresh members in mode axes: one component moving (rooted_member)
# Offspring fitted by Gauss-Newton per generation (the best after the affine fit).
GAUSS_NEWTON_FITS = 1


def fit(run, offspring: list[Member], reshaped: list[bool], picks: list[Member]) -> list[Member]:
    """Constants fitted to the (first) pick: offspring
    that changed shape, and IMMIGRANTS fresh individuals, each get a scale
    and an offset per tree (kept where closer); the closest few then get
    Gauss-Newton steps on all their constants; immigrants replace the worst
    offspring they beat.  In mode axes one more member takes the best tree
    for each component (tuning.assemble)."""
    behaviours, digits = run.behaviours, run.strategy.digits
    reference = behaviours.features(picks[0]).astype(np.float64)

    def distances(ms: list[Member]) -> np.ndarray:
        rows = behaviours.batch(ms)[0]
        return np.einsum("ij,ij->i", rows, rows) - 2.0 * (rows @ reference) + float(reference @ reference)

    pick_set = set(picks)
    todo = [m for m in dict.fromkeys(m for m, changed in zip(offspring, reshaped) if changed) if m not in pick_set]
    immigrants = [m for m in dict.fromkeys(rooted_member(run) for _ in range(IMMIGRANTS)) if m not in pick_set]
    candidates = todo + [m for m in immigrants if m not in set(todo)]
    if not candidates:
        return offspring
    scales = [[] for _ in candidates]
    explained = np.zeros(len(candidates))
    for component in range(run.width):
        roots = [m[component] for m in candidates]
        inner = [unwrap(run.forest, r) for r in roots]
        a, b, _, part = affine_fits(behaviours, inner, reference, component, run.width)
        explained += part
        for k in range(len(candidates)):
            scales[k].append((a[k], b[k]))
    # Only the most promising are built and measured: the fit predicts them.
    promising = np.argsort(-explained, kind="stable")[:FITTED_KEPT].tolist()
    candidates = [candidates[k] for k in promising]
    fitted = run.tidy([fitted_member(behaviours, candidates[j], scales[k], digits) for j, k in enumerate(promising)])
    before, after = distances(candidates), distances(fitted)
    best = {}
    for member, new, old, fresh in zip(candidates, fitted, before, after):
        fits = run.fits(new)
        best[member] = (new, fresh) if fits and fresh < old else (member, old)
    for member in sorted(best, key=lambda m: best[m][1])[:GAUSS_NEWTON_FITS]:
        current, gap = best[member]
        tuned = run.tidy([fit_constants(behaviours, current, reference, digits)])[0]
        if run.fits(tuned):
            best[member] = (tuned, gap)
    out = [best[m][0] if m in best else m for m in offspring]
    # Immigrants in place of the worst offspring they beat.
    incoming = sorted((best[m][1], best[m][0]) for m in immigrants if m in best)
    if incoming:
        current = distances(out)
        worst = np.argsort(current)[::-1]
        for (gap, member), slot in zip(incoming, worst):
            if gap < current[slot]:
                out[slot] = member
    if run.width > 1:
        closest = [out[k] for k in np.argsort(distances(out))[:ASSEMBLED_FROM]]
        assembled = assemble(behaviours, closest + picks, reference, digits)
        if assembled is not None and run.fits(assembled):
            out[int(np.argmax(distances(out)))] = run.tidy([assembled])[0]
    return out


def extend(run, offspring: list[Member], picks: list[Member], posterior: Posterior | None, size: float):
    """Additive steps from the pick: ``pick + c * g`` for fresh small trees g
    (and the population's own trees), c chosen among a few signed sizes by
    what all the remembered rounds say (the posterior), the step's length
    ``size`` times the size of the pick's displacement.  Displacements add, so
    this is forward stagewise regression by comparisons: each pick keeps the
    term that brought the shape closer.  The best EXTENDED replace the offspring
    the posterior likes least."""
    forest, behaviours, rng = run.forest, run.behaviours, run.rng
    pick = picks[0]
    ready = posterior is not None and posterior.ready
    if ready:
        extent = posterior.extent
    else:
        features = behaviours.features(pick)
        extent = max(float(features @ features), VISIBLE_SPREAD**2 * behaviours.size)
    length = size * math.sqrt(extent)  # relative to the pick's own displacement
    terms = list(dict.fromkeys(run.converter.root(run.toolbox.tree()) for _ in range(EXTEND_TERMS)))
    pool = [root for member in offspring for root in member]
    terms += [pool[rng.randrange(len(pool))] for _ in range(EXTEND_BORROWED)] if pool else []
    limit = run.params.height_limit
    proposals: list[Member] = []
    for term in terms:
        component = rng.randrange(run.width)
        base = pick[component]
        product = rng.random() < EXTEND_PRODUCTS
        fresh = term
        product = product and forest.nodes[base][0] != CONSTANT and forest.sizes[base] <= PRODUCT_MAX_NODES
        if product:
            # pick * (1 + c g): a term that scales the pick where g is large.
            term = forest.node(("mul", base, term))
        if max(forest.heights[base], forest.heights[term] + 1) + 1 > limit:
            continue
        values = behaviours.tree_values(term)
        norm = float(np.sqrt(values @ values))
        if not norm > 1e-9:
            continue
        unit = length / norm * (math.sqrt(run.width) if run.width > 1 else 1.0)
        factors = EXTEND_FACTORS if ready else (rng.choice((-1.0, 1.0)) * rng.choice(EXTEND_FACTORS[3:]),)
        for factor in factors:
            c = round_constant(unit * factor, run.strategy.digits)
            if c == 0.0:
                continue
            if product:  # written pick * (c g + 1), not pick + c (pick g): the pick once
                scaled = forest.node(("mul", forest.node((CONSTANT, c)), fresh))
                root = forest.node(("mul", base, forest.node(("add", scaled, forest.node((CONSTANT, 1.0))))))
            else:
                root = forest.node(("add", base, forest.node(("mul", forest.node((CONSTANT, c)), term))))
            proposals.append(pick[:component] + (root,) + pick[component + 1 :])
    if run.strategy.parsimony is not None:
        proposals += dropped_terms(forest, pick)
    proposals = [m for m in dict.fromkeys(run.tidy(proposals)) if run.fits(m, EXTEND_MAX_NODES)]
    if not proposals:
        return offspring
    if ready:
        scores, _ = run.fitness(proposals, picks, posterior)
        chosen = [proposals[k] for k in np.argsort(scores, kind="stable")[:EXTENDED]]
    else:
        chosen = proposals[:EXTENDED]
    out = list(offspring)
    if ready:
        current, _ = run.fitness(out, picks, posterior)
        slots = np.argsort(-current, kind="stable")[: len(chosen)]
    else:
        slots = rng.sample(range(len(out)), min(len(chosen), len(out)))
    for slot, member in zip(slots, chosen):
        out[int(slot)] = member
    return out


def blend(run, before: Member, after: Member, r: float) -> Member | None:
    """``(1 - r) * before + r * after``, tree by tree (trees equal in both kept),
    tidied and simplified; None when it is either of them or does not fit the
    budget (simplification shrinks a blend of a step to the step's own size:
    ``0.5 * A + 0.5 * (A + c g)`` is ``A + 0.5 c g``)."""
    if before == after:
        return None
    forest, digits = run.forest, run.strategy.digits
    weights = [forest.node((CONSTANT, round_constant(w, digits))) for w in (1.0 - r, r)]
    roots = []
    for a, b in zip(before, after):
        if a == b:
            roots.append(a)
            continue
        parts = [forest.node(("mul", w, root)) for w, root in zip(weights, (a, b))]
        roots.append(forest.node(("add", *parts)))
    member = run.simplify(run.tidy([tuple(roots)]))[0]
    if member in (before, after) or not run.fits(member, EXTEND_MAX_NODES):
        return None
    return member


def dropped_terms(forest, pick: Member) -> list[Member]:
    """The pick with one term of one tree's top sum dropped (a backward step:
    with a node budget, a shrinking path the remembered rounds may prefer)."""
    out: list[Member] = []
    for component, root in enumerate(pick):
        terms: list[tuple[bool, int]] = []  # (negated, term), left to right
        node = root
        while forest.nodes[node][0] in ("add", "sub"):
            name, left, right = forest.nodes[node]
            terms.append((name == "sub", right))
            node = left
        terms.append((False, node))
        terms.reverse()
        if len(terms) < 2:
            continue
        for drop in range(len(terms)):
            kept = [t for k, t in enumerate(terms) if k != drop]
            negated, first = kept[0]
            tree = forest.node(("neg", first)) if negated else first
            for negated, term in kept[1:]:
                tree = forest.node(("sub" if negated else "add", tree, term))
            out.append(pick[:component] + (tree,) + pick[component + 1 :])
    return out


def visible_members(run, count: int) -> list[Member]:
    """``count`` fresh individuals drawn towards visible, well-scaled
    displacements: half get a sin or cos at the root (the paper: it keeps the
    shape recognisable), and only those that change the shape visibly and stay
    mostly inside the clamp are kept (fresh random ones if too few are)."""
    out: list[Member] = []
    tries = 0
    while len(out) < count and tries < VISIBLE_TRIES * count:
        batch = [rooted_member(run) for _ in range(VISIBLE_BATCH)]
        tries += len(batch)
        clamped, finite = run.behaviours.batch(batch)
        motion = run.behaviours.motion(clamped)
        for member, features, ok, moves in zip(batch, clamped, finite, motion):
            if ok and moves >= 2 * DEAD_REACH and _well_scaled(features, run.params.max_displacement) \
                    and len(out) < count:
                out.append(member)
    return out + [run.fresh_member() for _ in range(count - len(out))]


def rooted_member(run) -> Member:
    roots = []
    for _ in range(run.width):
        root = run.converter.root(run.toolbox.tree())
        draw = run.rng.random()
        if draw < 0.5 and run.forest.heights[root] < run.params.height_limit:
            root = run.forest.node(("sin" if draw < 0.25 else "cos", root))
        roots.append(root)
    if run.width > 1 and run.rng.random() < SINGLE_AXIS_SHARE:
        # One component moving, the others still: in mode axes a cell that moves
        # the model along one axis only, so a pick says which axis.
        keep = run.rng.randrange(run.width)
        still = run.forest.node((CONSTANT, 0.0))
        roots = [root if k == keep else still for k, root in enumerate(roots)]
    if run.rng.random() < GENTLE_SHARE:
        # A gentle version: a person may want the shape only a little deformed.
        scale = run.forest.node((CONSTANT, round_constant(run.rng.uniform(*GENTLE_SCALE), 2)))
        roots = [run.forest.node(("mul", scale, root)) if run.forest.heights[root] < run.params.height_limit
                 else root for root in roots]  # fmt: skip
    return tuple(roots)


def _well_scaled(features: np.ndarray, limit: float) -> bool:
    """On screen: clamped at no more than CLAMPED_SHARE of the samples."""
    return float(np.mean(np.abs(features) >= limit)) <= CLAMPED_SHARE
