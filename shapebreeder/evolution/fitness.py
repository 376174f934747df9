"""Similarity of every individual to the person's picks: its fitness.

Fitness is a distance to the NEAREST pick (smaller is better), so several picks
pull the population towards each of them rather than towards their average.

- ``paper``: least-squares distance of clamped displacements over the paper's
  10 x 10 x 10 x 10 grid of x, y, z, t in [-10, 10];
- ``model``: the same over the model's own vertices at t = 0, 1.5 and 3 (the grid
  when no model is given);
- ``tree``: Zhang-Shasha tree edit distance (``zss``) between the trees; past
  EDIT_DISTANCE_NODES² (the product of the two trees' sizes) its lower bound from
  the trees' labels, since Zhang-Shasha in Python takes seconds a pair of large
  trees (6 s for two of 255 nodes) and a step would hold a worker for hours.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import zss

from .behaviour import Behaviours, Member
from .forest import CONSTANT, Forest
from .work import check as check_work

# zss on two full binary trees of 31 nodes takes about 15 ms, of 63 about 170 ms.
EDIT_DISTANCE_NODES = 32


def nearest_pick(
    method: str, behaviours: Behaviours, members: Sequence[Member], picks: Sequence[Member]
) -> tuple[np.ndarray, np.ndarray | None]:
    """(distance of each member to its nearest pick, reach or None).

    ``reach`` is each member's largest |displacement| (-1 if not finite at some
    sample), measured on the way for the behaviour methods; ``tree`` does not
    evaluate the population, so it returns None and the showcase measures the few
    it shows.
    """
    if method == "tree":
        return tree_distances(behaviours.forest, members, picks), None
    return behaviours.scan(members, picks)


def tree_distances(forest: Forest, members: Sequence[Member], picks: Sequence[Member]) -> np.ndarray:
    """Edit distance to the nearest pick, summed over the trees of a genome.

    Renaming a node costs 1, except between two constants, where it costs their
    difference (capped at 1): nudging a constant is a smaller change than
    swapping a sin for a cos.  Identical members are measured once.
    """
    nodes = forest.nodes

    def children(ident: int) -> list[int]:
        key = nodes[ident]
        return [] if len(key) == 1 or key[0] == CONSTANT else list(key[1:])

    def label(ident: int):
        key = nodes[ident]
        return key if key[0] == CONSTANT else key[0]

    def label_distance(a, b) -> float:
        if a == b:
            return 0.0
        if isinstance(a, tuple) and isinstance(b, tuple):
            return min(1.0, abs(a[1] - b[1]))
        return 1.0

    memo: dict[tuple[int, int], float] = {}
    sizes = forest.sizes

    def edit(a: int, b: int) -> float:
        if a == b:
            return 0.0
        found = memo.get((a, b))
        if found is None:
            if sizes[a] * sizes[b] <= EDIT_DISTANCE_NODES**2:
                found = float(zss.simple_distance(a, b, children, label, label_distance))
            else:
                found = label_bound(forest, a, b)
            memo[(a, b)] = found
        return found

    cache: dict[Member, float] = {}
    out = np.empty(len(members))
    for index, member in enumerate(members):
        check_work()
        value = cache.get(member)
        if value is None:
            value = cache[member] = min(sum(edit(a, b) for a, b in zip(member, pick)) for pick in picks)
        out[index] = value
    return out


def label_bound(forest: Forest, a: int, b: int) -> float:
    """A lower bound of the edit distance between two trees, in time linear in
    their sizes: half the L1 difference of their label counts (a rename changes
    two counts by one, an insertion or a deletion one), constants one label."""
    counts: dict[str, int] = {}
    for root, sign in ((a, 1), (b, -1)):
        stack = [root]
        while stack:
            key = forest.nodes[stack.pop()]
            name = key[0]
            counts[name] = counts.get(name, 0) + sign
            if len(key) > 1 and name != CONSTANT:
                stack.extend(key[1:])
    return sum(abs(c) for c in counts.values()) / 2.0
