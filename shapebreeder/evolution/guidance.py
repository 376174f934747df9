"""Where the person is heading: scoring candidates by all the picks so far.

Each round the person saw some cells and picked one.  Read that as a choice
model (multinomial logit): a cell s is picked with probability proportional to
exp(-|s - T|^2 / tau), T the displacement they are after.  ``Posterior`` scores
a candidate c by how probable c is as T: the likelihood of every remembered
round's choice were T = c (older rounds discounted: people change their minds),
mixed with a SLIP chance of a random pick so that one slip of the hand costs a
bounded amount, times a Gaussian prior around the latest picks whose width is
the engine's step size.  A cell marked "not like this" is read the same way,
as the person's choice of the farthest of the cells not picked (the sign of
the distances reversed): a candidate like it becomes improbable.

Read as fitness, this is the paper's "distance to the pick" (the prior) plus
"closer to what was picked than to what was passed over, in every round" (the
likelihood): a candidate that resembles a cell the person turned down ranks
low even if it is near the pick, and after a slip the earlier picks still rank
high.

(The most probable T itself was tried as the target for fitting constants: it
lies almost exactly on the latest pick, because the pick already explains the
latest round best, so the engine fits to the pick.)
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .behaviour import Behaviours, Member
from .state import Round

TEMPERATURE = 0.2  # tau, as a fraction of the latest round's median squared distance
DISCOUNT = 0.8  # weight of a round per round of age


VISIBLE_STEP = 0.2  # model units, root mean square: the smallest scale of a step
SLIP = 0.1  # chance that a pick is not the person's choice (a random cell)
RECENT_PICKS = 3


class Posterior:
    """Negative log posterior of "this displacement is the target" (see above).

    The prior is centred on the nearest of the RECENT_PICKS latest picks; its
    width is ``step_size`` times the size of the latest pick's displacement
    (``extent``, squared; never below the latest round's typical squared gap
    from the pick to the other cells, nor a VISIBLE_STEP), so the step size says
    how far from what was picked, relatively, a proposal may go.  ``ready`` is False without
    a round to learn from (then the engine scores by distance to the pick).
    """

    def __init__(self, behaviours: Behaviours, rounds: Sequence[Round], step_size: float):
        rounds = [r for r in rounds if r.picks and r.others]
        self.behaviours = behaviours
        self.ready = bool(rounds)
        if not self.ready:
            return
        members: list[Member] = list(dict.fromkeys(m for r in rounds for m in r.members()))
        position = {m: k for k, m in enumerate(members)}
        self.cells = behaviours.batch(members)[0]
        self.squares = np.einsum("ij,ij->i", self.cells, self.cells).astype(np.float64)
        latest_pick = position[rounds[-1].picks[0]]
        gaps = self._distances(self.cells[[latest_pick]])[0]
        scale = float(np.median(gaps[[position[m] for m in rounds[-1].others]]))
        # Never below a visible step: when every cell shown barely moves the
        # model, proposals must still move it (or the search dies out at zero).
        self.scale = max(scale, VISIBLE_STEP**2 * behaviours.size)
        self.tau = TEMPERATURE * self.scale
        # The prior's width is relative to the pick's own displacement, not to
        # the gaps in the latest round: those are the last steps' lengths, and a
        # width drawn from them could only shrink, round after round, until the
        # nine are shades of one shape and the search stalls far from the target.
        self.extent = max(float(self.squares[latest_pick]), self.scale)
        self.width = 2.0 * step_size**2 * self.extent
        self.choices = []  # (weight, cells with the chosen one first, sign: 1 picked as closest, -1 marked unlike)
        for age, r in enumerate(reversed(rounds)):
            shown = [position[m] for m in r.others]
            for pick in r.picks:
                self.choices.append((DISCOUNT**age, np.array([position[pick], *shown]), 1))
            # "Not like this": the marked cell read as the farthest of the cells not picked.
            for reject in r.rejected:
                rest = [position[m] for m in r.others if m != reject]
                if rest:
                    self.choices.append((DISCOUNT**age, np.array([position[reject], *rest]), -1))
        recent = [position[p] for r in rounds[-RECENT_PICKS:] for p in r.picks]
        self.recent = np.array(list(dict.fromkeys(recent)))
        # Choices with as many cells are scored together (one set of numpy calls
        # per size, not per round); their terms are then summed in self.choices'
        # order, so the scores are the same, bit for bit.
        sizes: dict[tuple[int, int], list[np.ndarray]] = {}
        self._order = []
        for weight, cells, sign in self.choices:
            group = sizes.setdefault((len(cells), sign), [])
            self._order.append((weight, list(sizes).index((len(cells), sign)), len(group)))
            group.append(cells)
        self._groups = [(count, sign, np.stack(cells)) for (count, sign), cells in sizes.items()]

    def _distances(self, features: np.ndarray) -> np.ndarray:
        own = np.einsum("ij,ij->i", features, features).astype(np.float64)
        cross = (features @ self.cells.T).astype(np.float64)
        return np.maximum(own[:, None] + self.squares[None, :] - 2.0 * cross, 0.0)

    def scores(self, features: np.ndarray) -> np.ndarray:
        """Negative log posterior (up to a constant) of each row of ``features``."""
        gaps = self._distances(features)
        out = gaps[:, self.recent].min(axis=1) / self.width
        logs = []
        for count, sign, cells in self._groups:  # cells: (choices, count), the chosen one first
            u = gaps[:, cells] / (-self.tau if sign > 0 else self.tau)
            top = u.max(axis=2, keepdims=True)
            log_choice = u[:, :, 0] - (top[:, :, 0] + np.log(np.exp(u - top).sum(axis=2)))
            logs.append(np.log((1 - SLIP) * np.exp(log_choice) + SLIP / count))
        for weight, group, column in self._order:
            out -= weight * logs[group][:, column]
        return out
