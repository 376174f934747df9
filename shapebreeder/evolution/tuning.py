"""Fitting an individual's constants to a reference displacement by least squares.

A structural change (a new subtree, another function at a node) usually lands far
from the pick only because its constants are wrong for the new shape.  Fitting
them to the pick makes the change comparable: the person then judges the
structure, not a bad scale.

- ``affine_fits`` and ``fitted_member``: each tree g becomes a g + b, a and b in
  closed form for many trees at once (an existing ``a * g + b`` at the root is
  re-fitted, not wrapped again: ``unwrap``);
- ``fit_constants``: a few Levenberg-Marquardt (damped Gauss-Newton) steps on all
  the member's constants, the Jacobian by finite differences.

Both work on clamped displacements, as fitness does; ``fit_constants`` returns
the input member when fitting does not bring it closer (the engine compares the
affine fits itself, a generation at once).  Fitted constants are rounded to the
run's significant digits.
"""

from __future__ import annotations

import math

import numpy as np

from ..expr.tree import MAX_DEPTH, Tree
from .behaviour import Behaviours, Member
from .forest import CONSTANT
from .operators import round_constant

MAX_FITTED_CONSTANTS = 8  # more and the finite-difference Jacobian costs too much
MAX_SCALE = 100.0
INVISIBLE_OFFSET = 1e-3  # model units: a fitted offset below this is rounding noise
DAMPING = 1e-3


def fit_constants(
    behaviours: Behaviours, member: Member, reference: np.ndarray, digits: int | None, steps: int = 2
) -> Member:
    """A few damped Gauss-Newton steps on every constant of ``member`` towards
    ``reference``; ``member`` itself if none helps (or it has no constants, or
    more than MAX_FITTED_CONSTANTS)."""
    forest = behaviours.forest
    trees = [forest.tree(root) for root in member]
    values = [v for tree in trees for v in _constants(tree)]
    if not values or len(values) > MAX_FITTED_CONSTANTS:
        return member
    current = np.array(values)
    residual = _features(behaviours, member) - reference
    cost = float(residual @ residual)
    best = member
    damping = DAMPING
    for _ in range(steps):
        # Every column of the finite-difference Jacobian in one batch.
        steps_h = np.array([1e-3 * max(abs(v), 0.1) for v in current])
        moved = [_rebuild(forest, trees, current + np.eye(current.size)[k] * steps_h[k]) for k in range(current.size)]
        columns = behaviours.batch(moved)[0].astype(np.float64)
        jacobian = ((columns - reference - residual) / steps_h[:, None]).T
        normal = jacobian.T @ jacobian
        gradient = jacobian.T @ residual
        improved = False
        for _ in range(3):
            try:
                delta = np.linalg.solve(normal + damping * np.diag(np.diag(normal) + 1e-12), -gradient)
            except np.linalg.LinAlgError:
                break
            trial = np.array([round_constant(float(v), digits) for v in current + delta])
            if not np.isfinite(trial).all():
                break
            candidate = _rebuild(forest, trees, trial)
            trial_residual = _features(behaviours, candidate) - reference
            trial_cost = float(trial_residual @ trial_residual)
            if trial_cost < cost:
                current, residual, cost, best = trial, trial_residual, trial_cost, candidate
                damping = max(damping / 10, 1e-6)
                improved = True
                break
            damping *= 10
        if not improved:
            break
    return best


# --- helpers ------------------------------------------------------------------------


def _features(behaviours: Behaviours, member: Member) -> np.ndarray:
    return behaviours.batch([member])[0][0].astype(np.float64)


def unwrap(forest, root: int) -> int:
    """g of a root ``a * g + b``, ``a * g`` or ``g + b`` (constants a, b); else the root."""
    nodes = forest.nodes
    key = nodes[root]
    if key[0] == "add" and nodes[key[2]][0] == CONSTANT:
        root, key = key[1], nodes[key[1]]
    if key[0] == "mul" and nodes[key[1]][0] == CONSTANT and nodes[key[2]][0] != CONSTANT:
        root = key[2]
    return root


def _wrap(forest, inner: int, a: float, b: float, reach: float = math.inf) -> int:
    """a * inner + b; a term that moves nothing visibly (|a| times ``reach``, the
    largest |inner|, below INVISIBLE_OFFSET) is dropped: ``0.75``, not
    ``-1.7e-17 * sin(x) + 0.75``."""
    if abs(b) < INVISIBLE_OFFSET:
        b = 0.0
    if a == 0.0 or abs(a) * reach < INVISIBLE_OFFSET:
        return forest.node((CONSTANT, b))
    root = inner
    if a != 1.0:
        root = forest.node(("mul", forest.node((CONSTANT, a)), root))
    if b != 0.0:
        root = forest.node(("add", root, forest.node((CONSTANT, b))))
    return root


def _constants(tree: Tree) -> list[float]:
    out, stack = [], [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, list):
            stack.extend(reversed(node[1:]))
        elif not isinstance(node, str):
            out.append(float(node))
    return out


def _replace_constants(tree: Tree, values) -> Tree:
    if isinstance(tree, list):
        return [tree[0], *(_replace_constants(child, values) for child in tree[1:])]
    if isinstance(tree, str):
        return tree
    return float(next(values))


def _rebuild(forest, trees: list[Tree], values: np.ndarray) -> Member:
    it = iter(values.tolist())
    return tuple(forest.add(_replace_constants(tree, it)) for tree in trees)


def affine_fits(
    behaviours: Behaviours, roots, reference: np.ndarray, component: int = 0, width: int = 1, values=None
):
    """For each tree of ``roots`` as component ``component`` of a ``width``-tree
    member: (a, b, gain, explained), a g + b the least-squares fit to
    ``reference``, gain how much it lowers the squared distance against g as it
    is, and explained how much it lowers it against no displacement at all (so
    the fitted distances rank by -explained).  Vectorised over the trees; exact
    where nothing clamps (past the clamp a fit may be no closer, so callers
    compare)."""
    if values is None:
        values = behaviours.tree_matrix(roots).astype(np.float64)  # (trees, count)
    count = behaviours.samples.count
    normals = behaviours.samples.normals
    if behaviours.mode == "normal" and normals is not None:
        along = np.broadcast_to(normals, (*behaviours.samples.shape, 3)).reshape(-1, 3).astype(np.float64)
        weight = (along**2).sum(axis=1)
        projected = (along * reference.reshape(-1, 3)).sum(axis=1)  # n . t per sample
    else:
        weight = np.ones(count)
        projected = reference[component * count : (component + 1) * count] if width > 1 else reference
    ff = (values * values) @ weight
    f1 = values @ weight
    one = float(weight.sum())
    ft = values @ projected
    t1 = float(projected.sum())
    determinant = ff * one - f1 * f1
    ok = determinant > 1e-9 * np.maximum(ff * one, 1e-30)
    safe = np.where(ok, determinant, 1.0)
    a = np.where(ok, (ft * one - f1 * t1) / safe, 1.0)
    b = np.where(ok, (ff * t1 - f1 * ft) / safe, 0.0)
    explained = np.where(ok, a * ft + b * t1, 0.0)
    gain = np.where(ok, explained - (2 * ft - ff), 0.0)
    a = np.clip(a, -MAX_SCALE, MAX_SCALE)
    b = np.clip(b, -behaviours.max_displacement, behaviours.max_displacement)
    return a, b, gain, explained


def fitted_member(behaviours: Behaviours, member: Member, scales, digits: int | None) -> Member:
    """``member`` with tree k replaced by a_k g_k + b_k (``scales`` = [(a, b)])."""
    forest = behaviours.forest
    return tuple(
        _wrap(forest, inner, round_constant(float(a), digits), round_constant(float(b), digits),
              behaviours.tree_reach(inner))
        for inner, (a, b) in zip((unwrap(forest, root) for root in member), scales)
    )


def assemble(behaviours: Behaviours, members, reference: np.ndarray, digits: int | None) -> Member | None:
    """Mode axes: a member made of the best tree for each component.

    The distance of an axes displacement is the sum of its three components', so
    the population's best x, y and z need not be in one individual.  Every
    distinct tree of ``members`` is fitted (a g + b) to each component of
    ``reference``; each component takes the closest.  None for other modes.
    """
    if behaviours.mode != "axes" or not members:
        return None
    forest = behaviours.forest
    trees = list(dict.fromkeys(unwrap(forest, root) for member in members for root in member))
    chosen = []
    values = behaviours.tree_matrix(trees).astype(np.float64)
    count = behaviours.samples.count
    for component in range(3):
        a, b, _, _ = affine_fits(behaviours, trees, reference, component, 3, values)
        target = reference[component * count : (component + 1) * count]
        residual = ((a[:, None] * values + b[:, None] - target) ** 2).sum(axis=1)
        best = int(np.argmin(residual))
        chosen.append(_wrap(forest, trees[best], round_constant(float(a[best]), digits),
                            round_constant(float(b[best]), digits), behaviours.tree_reach(trees[best])))  # fmt: skip
    member = tuple(chosen)
    return member if max(forest.heights[r] for r in member) <= MAX_DEPTH else None
