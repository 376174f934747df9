"""Simulated people: what they look at, how they compare, how often they slip.

A person looks at the nine cells over some moments of the time loop and picks
the cell closest to the shape they have in mind by the distance they perceive;
now and then a random cell instead (a slip), and sometimes the two closest
cells.  ``PEOPLE`` differ in each of those (the issue's list):

| person | moments of the loop | distance perceived | slips | two cells |
|---|---|---|---|---|
| loop | the whole loop (20 times) | RMS of the clamped displacement (today's person) | 1 in 10 | never |
| glance | a few seconds (t in [-1.5, 1.5], 4 times) | RMS of the unclamped displacement | 1 in 10 | 1 pick in 4 |
| still | one frozen instant (t = 3.5) | share of the surface apart by more than a visible step | 1 in 4 | never |
| hasty | the whole loop, 5 times | share of the surface apart | 1 in 4 | 1 pick in 4 |

Whatever the person perceives, the benchmark measures every run with one
yardstick (``Viewer.yardstick``): the area-weighted RMS difference of the
clamped displacements over the whole loop divided by the target's own, so
rows compare.  ``Viewer`` also judges the cells by the issue's rules (``dead``,
``duplicate``), on its own points and times, independently of the engine.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

import numpy as np

from shapebreeder.expr import numeric
from shapebreeder.expr.tree import Genome

# The front end loops time over [-10, 10]: twenty times spread over that loop,
# between the engine's own (samples.LOOP_TIMES, samples.VIEW_TIMES).
TIMES = tuple(-9.5 + k for k in range(20))
VISIBLE = 0.05  # the showcase's visible step (0.5 % of the model, about a pixel)
SURFACE_SHARE = 0.01  # the issue: under 1 % of the surface apart is no difference
PERCEIVED = 0.1  # the step the "share" people notice: 1 % of the model, 3 px
UNCLAMPED_CAP = 1e4  # keeps squares finite; no person sees past the screen anyway


@dataclass(frozen=True)
class Person:
    name: str
    times: tuple[int, ...]  # indices into TIMES
    distance: str  # "clamped", "unclamped" or "share"
    slip: float  # the chance that a pick is a random cell
    pair: float  # the chance that a pick is the two closest cells

    def choose(self, distances: list[float], rng: random.Random) -> list[int]:
        """The cells picked, by the person's own ``distances`` of the nine."""
        if rng.random() < self.slip:
            return [rng.randrange(len(distances))]
        order = [int(k) for k in np.argsort(distances, kind="stable")]
        return order[:2] if len(order) > 1 and rng.random() < self.pair else order[:1]


    def mark(self, distances: list[float], picked: list[int], rng: random.Random) -> list[int]:
        """The cell marked "not like this": the farthest by the person's own
        ``distances`` of those not picked (a random one on a slip)."""
        rest = [k for k in range(len(distances)) if k not in picked]
        if not rest:
            return []
        if rng.random() < self.slip:
            return [rng.choice(rest)]
        return [max(rest, key=lambda k: (distances[k], -k))]


def _near(value: float) -> int:
    return min(range(len(TIMES)), key=lambda k: abs(TIMES[k] - value))


PEOPLE = {
    "loop": Person("loop", tuple(range(len(TIMES))), "clamped", 0.1, 0.0),
    "glance": Person("glance", tuple(_near(v) for v in (-1.5, -0.5, 0.5, 1.5)), "unclamped", 0.1, 0.25),
    "still": Person("still", (_near(3.5),), "share", 0.25, 0.0),
    "hasty": Person("hasty", tuple(range(0, len(TIMES), 4)), "share", 0.25, 0.25),
}


@dataclass
class Seen:
    """One genome as the person sees it: displacements (times, points, 3),
    clamped and unclamped, and whether finite everywhere; whether dead, once asked."""

    clamped: np.ndarray
    raw: np.ndarray
    finite: bool
    is_dead: bool | None = None


class Viewer:
    """A surface (bench/surfaces.py) at TIMES, with the run's clamp."""

    def __init__(self, surface, max_displacement: float):
        self.surface = surface
        self.points = surface.points
        self.weights = surface.weights.astype(np.float64)
        self.t = np.asarray(TIMES, dtype=np.float32).reshape(-1, 1)
        self.max_displacement = max_displacement

    def see(self, genome: Genome) -> Seen:
        variables = {"x": self.points[:, 0], "y": self.points[:, 1], "z": self.points[:, 2], "t": self.t}
        evaluator = numeric.Evaluator(variables, np.float32)
        with np.errstate(all="ignore"):
            raw = numeric.displacement(
                genome, self.points, self.t, self.surface.normals, max_displacement=np.inf,
                dtype=np.float32, evaluator=evaluator,
            )  # fmt: skip
            finite = all(bool(np.isfinite(evaluator.evaluate(tree)).all()) for tree in genome.trees)
        raw = np.broadcast_to(raw, (len(TIMES), len(self.points), 3))
        clamped = np.ascontiguousarray(np.clip(raw, -self.max_displacement, self.max_displacement))
        return Seen(clamped, np.clip(raw, -UNCLAMPED_CAP, UNCLAMPED_CAP).astype(np.float64), finite)

    # --- distances -------------------------------------------------------------------

    def rms(self, field: np.ndarray, times=None) -> float:
        """Area-weighted root mean square length of displacement vectors (times, points, 3)."""
        part = field if times is None else field[list(times)]
        squares = np.einsum("tpc,tpc->p", part, part) / len(part)
        return float(np.sqrt(max(float(squares @ self.weights), 0.0)))

    def share_apart(self, a: np.ndarray, b: np.ndarray, step: float, times=None) -> np.ndarray:
        """At each time, the share of the surface where a and b differ by more than
        ``step`` (largest component)."""
        difference = np.abs(a - b) if times is None else np.abs(a[list(times)] - b[list(times)])
        # Three comparisons, not a reduction over an axis of three (numpy's is slow there).
        apart = (difference[..., 0] > step) | (difference[..., 1] > step) | (difference[..., 2] > step)
        return apart.astype(np.float32) @ self.weights.astype(np.float32)

    def yardstick(self, cell: Seen, target: Seen) -> float:
        """The benchmark's one measure (whatever the person): clamped RMS
        difference over the whole loop / the target's own RMS."""
        return self.rms(cell.clamped - target.clamped) / max(self.rms(target.clamped), 1e-9)

    def perceived(self, person: Person, cell: Seen, target: Seen) -> float:
        """The distance ``person`` perceives from ``cell`` to ``target``, 1.0 for the rest shape."""
        if person.distance == "share":
            rest = np.zeros_like(target.clamped[:1])
            mine = self.share_apart(cell.clamped, target.clamped, PERCEIVED, person.times).mean()
            base = self.share_apart(np.broadcast_to(rest, target.clamped.shape), target.clamped, PERCEIVED,
                                    person.times).mean()  # fmt: skip
            # Ties at 0 (the target too faint to notice) broken by the clamped RMS.
            tie = 1e-3 * self.rms(cell.clamped - target.clamped, person.times)
            return float(mine / max(base, 1e-3)) + tie
        field, goal = (cell.raw, target.raw) if person.distance == "unclamped" else (cell.clamped, target.clamped)
        return self.rms(field - goal, person.times) / max(self.rms(goal, person.times), 1e-9)

    # --- the rules for a cell ------------------------------------------------

    def dead(self, cell: Seen) -> bool:
        """Not finite somewhere, or no shape change: at every time, less than
        SURFACE_SHARE of the surface strays by more than VISIBLE from that time's
        weighted mean displacement (a rigid translation of the whole model, static
        or moving)."""
        if cell.is_dead is None:
            field = cell.clamped
            mean = np.einsum("tpc,p->tc", field, self.weights.astype(np.float32))[:, None, :]
            cell.is_dead = not cell.finite or bool((self.share_apart(field, mean, VISIBLE) < SURFACE_SHARE).all())
        return cell.is_dead

    def duplicate(self, a: Seen, b: Seen) -> bool:
        """Less than SURFACE_SHARE of the surface apart by more than VISIBLE, at every time."""
        return bool((self.share_apart(a.clamped, b.clamped, VISIBLE) < SURFACE_SHARE).all())
