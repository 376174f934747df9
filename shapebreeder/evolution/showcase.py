"""Which individuals of the population are shown: ``choose_nine``.

The picks come first (the person's own choices stay in view), then seeds waiting
to be shown, then the best of the rest by fitness, skipping

- dead individuals: largest |displacement| over the samples below
  ``DEAD_REACH`` = 0.05, or not finite at some sample (the shader zeroes a
  non-finite displacement, so those vertices snap back and the surface tears);
- look-alikes: an individual whose displacement differs from one already shown by
  less than ``SAME_BEHAVIOUR`` = 0.05 at every sample (max-abs difference).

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

from typing import Iterable

import numpy as np

from .behaviour import Behaviours, Member

DEAD_REACH = 0.05
SAME_BEHAVIOUR = 0.05
# Candidates whose displacements are computed before giving up on the population
# (the engine then shows fresh random individuals instead).
MAX_EXAMINED = 300


class Showcase:
    """The individuals chosen so far, and the test a newcomer must pass."""

    def __init__(self, behaviours: Behaviours, count: int):
        self.behaviours = behaviours
        self.count = count
        self.chosen: list[int] = []
        self._members: set[Member] = set()
        self._features = np.empty((0, behaviours.size), dtype=np.float32)
        self.examined = 0

    @property
    def full(self) -> bool:
        return len(self.chosen) >= self.count

    def force(self, index: int, member: Member) -> None:
        """Show ``member`` whatever it does (a pick, a seed)."""
        self._accept(index, member, self.behaviours.features(member))

    def offer(self, index: int, member: Member, reach: float | None = None) -> bool:
        """Show ``member`` if it is live and unlike every one shown; say whether."""
        if self.full or member in self._members:
            return False
        if reach is not None and reach < DEAD_REACH:
            return False
        self.examined += 1
        clamped, finite = self.behaviours.batch([member])
        features = clamped[0]
        if not finite[0] or float(np.abs(features).max(initial=0.0)) < DEAD_REACH:
            return False
        if len(self._features) and float(np.abs(self._features - features).max(axis=1).min()) < SAME_BEHAVIOUR:
            return False
        self._accept(index, member, features)
        return True

    def _accept(self, index: int, member: Member, features: np.ndarray) -> None:
        self.chosen.append(index)
        self._members.add(member)
        self._features = np.vstack([self._features, features[None, :]])


def choose_nine(
    behaviours: Behaviours,
    members: list[Member],
    forced: Iterable[int],
    ranked: Iterable[int],
    reach: np.ndarray | None,
    count: int = 9,
) -> Showcase:
    """Forced indices first (up to ``count``), then live, distinct ones from
    ``ranked`` (best first).  The result may be short of ``count``: the caller
    fills it with fresh individuals through ``Showcase.offer``."""
    showcase = Showcase(behaviours, count)
    for index in forced:
        if showcase.full:
            break
        showcase.force(index, members[index])
    for index in ranked:
        if showcase.full or showcase.examined >= MAX_EXAMINED:
            break
        showcase.offer(index, members[index], None if reach is None else float(reach[index]))
    return showcase
