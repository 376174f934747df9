"""Which individuals of the population are shown: ``choose_nine``.

The picks come first (the person's own choices stay in view), then seeds waiting
to be shown, then the best of the rest by fitness, skipping

- dead individuals: not finite at some sample (the shader zeroes a non-finite
  displacement, so those vertices snap back and the surface tears), or moving
  nothing of the shape visibly.  On the model's samples (which have times): at
  no time does ``SURFACE_SHARE`` = 1 % of the surface stray by more than
  ``DEAD_REACH`` = 0.05 from that time's mean displacement -- a rigid
  translation of the whole model, static or moving with time
  (``sin(floor(sin(t)))``), changes nothing of its shape.  On the paper's grid
  (no times): largest |component - its mean| below DEAD_REACH;
- look-alikes: an individual whose displacement differs from one already shown by
  more than ``SAME_BEHAVIOUR`` = 0.05 on less than 1 % of the surface at every
  time (``A + 46 * (A * floor(floor(cos(z))))`` beside ``A`` on the human: a
  few vertices); on the grid, by less than 0.05 at every sample (max-abs).
  The showcase keeps margins: cells it shows are ``APART`` = 0.075 apart, and
  move by ``MOVES`` = 0.075, on ``SHARE_MARGIN`` = 2 % of the samples at least
  (its samples are 1,000 of the vertices, the person sees them all), and on the
  model's samples apart at half of their times at least;
- with a view to check on (``samples.VIEW_TIMES``, strategies measuring over the
  time loop): cells that move visibly at fewer than a quarter of its sixteen
  times, or are apart from a cell shown at fewer than half of them.  The four
  fitness times can each hit a moment -- a spike of log(cos(t)), a step of
  floor(t) -- that the person sees for a blink of the loop.

Why 0.05 for both: models are normalised to a largest extent of 10 units, and a
cell of the grid is about 300 px across, so 0.05 units is 0.5% of the model, about
a pixel (1.5 px if the model fills the cell).  Below that a deformation is
invisible, and two deformations that never differ by more than that at any point
look the same.  Max-abs rather than a mean: two individuals that agree almost
everywhere but differ by a spike do look different.  (The samples are the
fitness samples: the paper grid spans [-10, 10], wider than the model; the
``model`` and ``tree`` methods with a model measure on its vertices.)
"""

from __future__ import annotations

import math
from typing import Iterable

import numpy as np

from .behaviour import Behaviours, Member

DEAD_REACH = 0.05
SAME_BEHAVIOUR = 0.05
# Less than this share of the surface moving (apart) is no visible difference:
# a few vertices of a model a cell draws in 300 px.
SURFACE_SHARE = 0.01
SHARE_MARGIN = 2 * SURFACE_SHARE
# What the showcase asks of two cells it shows: apart by half as much again.
# Its samples are some of the vertices at a few times, the person sees every
# vertex over the whole time loop; with the margin, cells distinct here stay
# distinct at the times and vertices between (bench/simulated_user.py checks on
# its own, denser ones).
APART = 1.5 * SAME_BEHAVIOUR
# Likewise a cell shown moves by half as much again as DEAD_REACH (a cell at
# 0.0500 on the samples was at 0.0499 on every vertex).
MOVES = 1.5 * DEAD_REACH
# On samples at a few times (the model's, the view's), two cells are apart only
# if they are at half of those times at least (``_alike_any``): a difference that
# shows for a moment of the loop (a floor(t) term, say) does not make a cell
# worth a ninth of the screen.  Likewise a cell is live in the view only if it
# moves by MOVES at this share of the view's times at least.
VIEW_LIVE_SHARE = 0.25
# Candidates whose displacements are computed before giving up on the population
# (the engine then shows fresh random individuals instead).
MAX_EXAMINED = 300


class Showcase:
    """The individuals chosen so far, and the test a newcomer must pass."""

    def __init__(self, behaviours: Behaviours, count: int, view: Behaviours | None = None):
        self.behaviours = behaviours
        self.count = count
        self.view = view
        self.chosen: list[int] = []
        self._members: set[Member] = set()
        self._features = np.empty((0, behaviours.size), dtype=np.float32)
        self._seen = None if view is None else np.empty((0, view.size), dtype=np.float32)
        self.examined = 0

    def __contains__(self, member: Member) -> bool:
        return member in self._members

    @property
    def full(self) -> bool:
        return len(self.chosen) >= self.count

    def force(self, index: int, member: Member) -> None:
        """Show ``member`` whatever it does (a pick, a seed)."""
        self._accept(index, member, self.behaviours.features(member), self._in_view(member)[0])

    def offer(self, index: int, member: Member, reach: float | None = None) -> bool:
        """Show ``member`` if it is live and unlike every one shown; say whether."""
        if self.full:
            return False
        features = self.admissible(member, reach)
        return features is not None and self.take(index, member, features)

    def take(self, index: int, member: Member, features: np.ndarray) -> bool:
        """Show ``member``, found live and distinct on the samples (``features``),
        if the view agrees; say whether."""
        if self.full:
            return False
        seen, live = self._in_view(member)
        if not live or (seen is not None and len(self._seen) and _alike_any(self._seen, seen, self.view)):
            return False
        self._accept(index, member, features, seen)
        return True

    def _in_view(self, member: Member) -> tuple[np.ndarray | None, bool]:
        """(``member``'s features in the view, whether it is live there); (None, True) without a view."""
        if self.view is None:
            return None, True
        clamped, finite = self.view.batch([member])
        moving = int((shape_moving(self.view, clamped)[0] >= SHARE_MARGIN).sum())
        return clamped[0], bool(finite[0]) and moving >= math.ceil(VIEW_LIVE_SHARE * self.view.times)

    def admissible(self, member: Member, reach: float | None = None) -> np.ndarray | None:
        """``member``'s features if it is live and unlike every one shown, else None."""
        if member in self._members or (reach is not None and reach < DEAD_REACH):
            return None
        self.examined += 1
        clamped, finite = self.behaviours.batch([member])
        features = clamped[0]
        if not finite[0] or not live(self.behaviours, clamped)[0]:
            return None
        if len(self._features) and _alike_any(self._features, features, self.behaviours):
            return None
        return features

    @property
    def features(self) -> np.ndarray:
        """Features of the chosen, one row each."""
        return self._features

    def _accept(self, index: int, member: Member, features: np.ndarray, seen: np.ndarray | None) -> None:
        self.chosen.append(index)
        self._members.add(member)
        self._features = np.vstack([self._features, features[None, :]])
        if seen is not None:
            self._seen = np.vstack([self._seen, seen[None, :]])


def _with_forced(
    behaviours: Behaviours,
    members: list[Member],
    forced: Iterable[int],
    count: int,
    view: Behaviours | None,
    offered: Iterable[int] = (),
) -> Showcase:
    """A showcase holding the forced indices first (up to ``count``), then the
    ``offered`` ones that are live and distinct (``Showcase.offer``)."""
    showcase = Showcase(behaviours, count, view)
    for index in forced:
        if showcase.full:
            break
        showcase.force(index, members[index])
    for index in offered:
        showcase.offer(index, members[index])
    return showcase


def choose_nine(
    behaviours: Behaviours,
    members: list[Member],
    forced: Iterable[int],
    ranked: Iterable[int],
    reach: np.ndarray | None,
    count: int = 9,
    view: Behaviours | None = None,
    offered: Iterable[int] = (),
) -> Showcase:
    """Forced indices first (up to ``count``), then the ``offered`` ones if live
    and distinct, then live, distinct ones from ``ranked`` (best first).  The
    result may be short of ``count``: the caller fills it with fresh individuals
    through ``Showcase.offer``.  ``view``: where the showcase checks what it
    shows (see the module's docstring), or None."""
    showcase = _with_forced(behaviours, members, forced, count, view, offered)
    for index in ranked:
        if showcase.full or showcase.examined >= MAX_EXAMINED:
            break
        showcase.offer(index, members[index], None if reach is None else float(reach[index]))
    return showcase


def choose_diverse(
    behaviours: Behaviours,
    members: list[Member],
    forced: Iterable[int],
    ranked: Iterable[int],
    reach: np.ndarray | None,
    count: int = 9,
    view: Behaviours | None = None,
    pool: int = 0,
    offered: Iterable[int] = (),
) -> Showcase:
    """Forced indices first, then the ``offered`` ones if live and distinct
    (as ``choose_nine``), then one individual from each cluster of the best
    ``pool`` live, distinct candidates of ``ranked``: the nine show different
    directions, not nine shades of the best.

    Clusters: as many as there are free cells, by k-means over the candidates'
    displacements (farthest-point start away from the forced, a few Lloyd
    rounds); each cluster shows its best-ranked member.  The result may be short
    of ``count``, as with ``choose_nine``.
    """
    showcase = _with_forced(behaviours, members, forced, count, view, offered)
    slots = count - len(showcase.chosen)
    pool = pool or DIVERSE_POOL * max(1, slots)
    candidates: list[int] = []
    rows = np.empty((pool, behaviours.size), dtype=np.float32)
    seen: set[Member] = set()
    ranked = iter(ranked)
    while slots > 0 and len(candidates) < pool and showcase.examined < MAX_EXAMINED:
        batch = []
        for index in ranked:
            member = members[index]
            if member in seen or member in showcase or (reach is not None and reach[index] < DEAD_REACH):
                continue
            seen.add(member)
            batch.append(index)
            if len(batch) == CHUNK:
                break
        if not batch:
            break
        showcase.examined += len(batch)
        clamped, finite = behaviours.batch([members[k] for k in batch])
        moving = finite & live(behaviours, clamped)
        for index, features, ok in zip(batch, clamped, moving):
            if not ok or len(candidates) >= pool:
                continue
            if _alike_any(showcase.features, features, behaviours) or _alike_any(
                rows[: len(candidates)], features, behaviours
            ):
                continue
            rows[len(candidates)] = features
            candidates.append(index)
    rows = rows[: len(candidates)]
    if len(candidates) <= slots:
        for index, features in zip(candidates, rows):
            showcase.take(index, members[index], features)
        return showcase
    points = np.stack(rows).astype(np.float64)
    labels = _clusters(points, showcase.features.astype(np.float64), slots)
    accepted = set()
    for cluster in range(slots):
        for position in np.flatnonzero(labels == cluster):  # ranked order: best first
            if not _alike_any(showcase.features, rows[position], behaviours) and showcase.take(
                candidates[position], members[candidates[position]], rows[position]
            ):
                accepted.add(position)
                break
    for position, index in enumerate(candidates):  # a cluster whose members all looked alike to others
        if showcase.full:
            break
        if position not in accepted and not _alike_any(showcase.features, rows[position], behaviours):
            showcase.take(index, members[index], rows[position])
    return showcase


CHUNK = 32  # candidates evaluated at once


def _components(behaviours: Behaviours, rows: np.ndarray) -> np.ndarray:
    """Rows of features on samples with times as (rows, components, vertices, times)."""
    rows = np.atleast_2d(rows)
    times = behaviours.times
    if behaviours.size == 3 * behaviours.samples.count and behaviours.mode == "normal":
        return rows.reshape(len(rows), -1, times, 3).transpose(0, 3, 1, 2)  # f along normals
    return rows.reshape(len(rows), 3 if behaviours.mode == "axes" else 1, -1, times)


def shape_moving(behaviours: Behaviours, rows: np.ndarray) -> np.ndarray:
    """(rows, times): at each time, the share of the vertices whose displacement
    strays by MOVES or more from that time's mean displacement (the rigid
    translation of the whole model, which changes nothing of its shape).
    Shares and mean are of the surface when the samples have area weights."""
    parts = _components(behaviours, rows)
    weights = behaviours.samples.weights
    if weights is None:
        mean = parts.mean(axis=2, keepdims=True)
    else:  # a small dense region moving does not pull the whole model's mean
        mean = (weights @ parts)[:, :, None, :]  # over the vertices axis; cheaper than parts.mean
    strays = np.abs(parts - mean).max(axis=1) >= MOVES
    return _share_of_vertices(strays, weights)


def _share_of_vertices(flags: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """``flags.mean(axis=1)`` of booleans (rows, vertices, times), bit for bit:
    counted by a float32 product with ones (exact below 2**24) and divided in
    float64 as numpy's mean does.  The boolean mean along a strided axis was
    about a tenth of a default step (profiled, issue 12).  With ``weights`` (the
    samples' shares of the surface, samples.area_weights): the share of the
    surface, as a person sees it.  Without them, a model of fewer vertices
    than the samples counted each vertex once, and a band of small dense
    vertices (2 % of them, under 1 % of the area) made two cells "apart"
    that a person cannot tell apart."""
    if weights is not None:
        return (weights @ flags.astype(np.float32)).astype(np.float64)
    vertices = flags.shape[1]
    counts = np.ones(vertices, dtype=np.float32) @ flags.astype(np.float32)
    return counts.astype(np.float64) / vertices


def live(behaviours: Behaviours, rows: np.ndarray) -> np.ndarray:
    """For each row: whether it changes the shape visibly somewhere.  On samples
    with times, SHARE_MARGIN of the vertices at one time at least
    (``shape_moving``); on the grid, by MOVES at one sample at least
    (``Behaviours.motion``, a static shift being no change)."""
    if behaviours.times is None:
        return behaviours.motion(rows) >= MOVES
    return shape_moving(behaviours, rows).max(axis=1) >= SHARE_MARGIN


def _alike_any(shown: np.ndarray, features: np.ndarray, behaviours: Behaviours) -> bool:
    """Whether some row of ``shown`` is a look-alike of ``features``.  On samples
    with times: apart (by APART, on SHARE_MARGIN of the vertices) at fewer than
    half of the times.  On the grid: nowhere APART (max-abs difference); there a
    root-mean-square difference of at least APART rules a row out at the cost of
    a dot product (with a margin for float32 rounding), the rest are compared
    exactly."""
    if not len(shown):
        return False
    times = behaviours.times
    if times is not None:
        gaps = shown - features
        np.abs(gaps, out=gaps)
        parts = _components(behaviours, gaps)
        differs = (parts[:, 0] if parts.shape[1] == 1 else parts.max(axis=1)) >= APART
        apart = (_share_of_vertices(differs, behaviours.samples.weights) >= SHARE_MARGIN).sum(axis=1)
        return bool((apart < math.ceil(times / 2)).any())
    squares = np.einsum("ij,ij->i", shown, shown) - 2.0 * (shown @ features) + float(features @ features)
    close = squares < APART**2 * features.size * 1.01 + 1e-3
    return bool(close.any()) and float(np.abs(shown[close] - features).max(axis=1).min()) < APART


DIVERSE_POOL = 3  # candidates per free cell
LLOYD_ROUNDS = 4


def _clusters(points: np.ndarray, anchors: np.ndarray, k: int) -> np.ndarray:
    """k-means labels of ``points``: farthest-point start (from ``anchors``, the
    cells already shown, and from each other), then Lloyd rounds."""
    squares = np.einsum("ij,ij->i", points, points)

    def distances(centres: np.ndarray) -> np.ndarray:
        cross = np.einsum("ij,kj->ik", points, centres)
        return np.maximum(squares[:, None] - 2 * cross + np.einsum("ij,ij->i", centres, centres)[None, :], 0.0)

    nearest = distances(anchors).min(axis=1) if len(anchors) else np.full(len(points), np.inf)
    chosen = []
    for _ in range(k):
        # The first pick with no anchors: the best-ranked candidate.
        pick = int(np.argmax(nearest)) if np.isfinite(nearest).any() else 0
        chosen.append(pick)
        nearest = np.minimum(nearest, distances(points[pick : pick + 1])[:, 0])
        nearest[chosen] = -1.0
    centres = points[chosen]
    labels = distances(centres).argmin(axis=1)
    for _ in range(LLOYD_ROUNDS):
        for cluster in range(k):
            mine = labels == cluster
            if mine.any():
                centres[cluster] = points[mine].mean(axis=0)
        fresh = distances(centres).argmin(axis=1)
        if np.array_equal(fresh, labels):
            break
        labels = fresh
    return labels
