"""How a run breeds: the ingredients each ``fitness`` name stands for.

A run's ``Params.fitness`` names a ``Strategy``.  ``paper`` is the paper's GA as
published (grid fitness, subtree mutation, the best nine shown); ``model`` and
``tree`` change only what fitness measures; ``guided`` is the default, every
ingredient below, chosen by measuring with a simulated person
(bench/simulated_user.py, docs/evolution.md).  The engine also takes a Strategy
object directly, which is how the benchmark measures each ingredient alone.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from .errors import InvalidParams


@dataclass(frozen=True)
class Strategy:
    """One way to breed.  Every field defaults to the paper's way.

    - ``samples``: where behaviour is measured: ``grid`` (the paper's x, y, z, t
      grid over [-10, 10]), ``model`` (the model's vertices at t = 0, 1.5, 3) or
      ``loop`` (the model's vertices at times spread over the front end's time
      loop, [-10, 10]); without a model, always the grid;
    - ``distance``: ``behaviour`` (least squares over the samples) or ``tree``
      (tree edit distance);
    - ``showcase``: ``best`` (the best of the rest after the picks) or ``diverse``
      (one from each cluster of the best candidates' behaviours);
    - ``fine_mutation``: constant (Gaussian) and point mutation beside subtree
      mutation, their size from the step size;
    - ``adaptive_step``: the step size follows the picks (it shrinks as
      successive picks get closer to each other and when the person picks the
      same one again); without it, it stays at its initial value;
    - ``fit_constants``: offspring's constants fitted to the pick by least
      squares (a scale and an offset, then a few Gauss-Newton steps on the
      tree's own constants);
    - ``visible_start``: the first population drawn towards visible, well-scaled
      displacements;
    - ``history``: how many past rounds of picks (with the cells not picked)
      count in fitness; 0: the current picks only;
    - ``digits``: significant digits of new constants (None: as drawn), and
      constant subexpressions folded (tidy.py);
    - ``bred_share``: the share of the population bred each generation, the
      rest being the best of the last one, unchanged (1: generational, as the
      paper).
    - ``additive``: offspring that add a small term to the pick (engine.extend),
      its sign and size chosen by the remembered rounds.
    - ``parsimony``: the most nodes an individual's trees may have together
      (None: only the language's limit per tree); offspring over it keep their
      parent's place, additive steps over it are not offered, and additive
      steps also offer the pick with one of its terms dropped.
    - ``simplify``: with ``digits``, members are simplified exactly
      (expr/simplify.py) when first bred from or shown, so the short form is
      what is bred and stored for the nine; off only to measure what that costs
      the search (stepping stones; what is shown is simplified either way).
    - ``blend``: r > 0 puts in each nine (when it fits the budget and looks
      different) the cell ``(1 - r) * A + r * B`` between the pick B and the
      pick before it A (Moraglio's geometric semantic blend, simplified: after
      an additive step ``B = A + c g`` it is ``A + r c g``), a smaller version
      of the last step, so a person whose pick said little can take some of it
      back; picking that cell shrinks the step as picking the same again does.
      0 (the default): no such cell.  Measured on issue 11's benchmark: no help
      across its simulated people (docs/evolution.md, "What did not help").
    """

    samples: str = "grid"
    distance: str = "behaviour"
    showcase: str = "best"
    fine_mutation: bool = False
    adaptive_step: bool = False
    fit_constants: bool = False
    visible_start: bool = False
    history: int = 0
    digits: int | None = None
    bred_share: float = 1.0
    additive: bool = False
    parsimony: int | None = None
    simplify: bool = True
    blend: float = 0.0

    def with_(self, **changes) -> "Strategy":
        return replace(self, **changes)


# The guided strategy's node budget per individual (all trees together): a median
# of 93 characters of equation (at most 136) after 20 picks, with no loss in how
# close the simulated person gets (36 gave 112; bench/simulated_user.py,
# docs/evolution.md).
PARSIMONY = 32

PAPER = Strategy()
GUIDED = Strategy(
    samples="loop", showcase="diverse", fine_mutation=True, adaptive_step=True, fit_constants=True,
    visible_start=True, history=6, digits=3, bred_share=0.5, additive=True, parsimony=PARSIMONY,
)  # fmt: skip

STRATEGIES: dict[str, Strategy] = {
    "guided": GUIDED,
    "paper": PAPER,
    "model": PAPER.with_(samples="model"),
    "tree": PAPER.with_(samples="model", distance="tree"),
}


# What one individual of one generation costs, relative to the paper's GA
# (measured at population 100-1,000 in bench/simulated_user.py's runs: fitting,
# additive steps and the diverse showcase cost about four times its evaluation).
# The API's work limit per request counts population x generations x this.
# "tree": Zhang-Shasha in Python on trees near fitness.EDIT_DISTANCE_NODES costs
# up to ~200 paper individuals each (a generation of full depth-5 trees at
# population 100: 430 ms against the paper's 7 ms; near the cap, ~1.5 s).
RELATIVE_COST: dict[str, float] = {"guided": 5.0, "paper": 1.0, "model": 1.0, "tree": 200.0}


def strategy_for(fitness: str) -> Strategy:
    """The strategy a ``Params.fitness`` name stands for."""
    try:
        return STRATEGIES[fitness]
    except KeyError:
        raise InvalidParams("fitness", f"must be one of {', '.join(STRATEGIES)}, got {fitness[:40]!r}") from None
