"""Parameters of one run of the interactive GA, validated.

The defaults are the paper's (tournament 3, crossover 0.5, mutation 0.1, initial
depth 1-4, height limit 17) but for two, chosen by measuring with a simulated
person (bench/simulated_user.py, docs/evolution.md): ``fitness`` is ``guided``
and ``population`` 300.  The paper's configuration is
``{"fitness": "paper", "population": 100}``.
"""

from __future__ import annotations

import math
import secrets
from dataclasses import asdict, dataclass, fields
from typing import Any

from ..expr.tree import MAX_DEPTH, MODES
from .errors import InvalidParams
from .strategies import STRATEGIES

FITNESS_METHODS = tuple(STRATEGIES)  # "guided", "paper", "model", "tree": strategies.py
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class Params:
    """One run's settings.  Build with ``Params.from_json``, which validates.

    ``seed`` is always set: when the caller gives none, ``from_json`` draws one, so
    the stored parameters alone reproduce the run.  ``model_id`` is the caller's
    (the evolution never reads it; it travels with the parameters).
    """

    population: int = 300
    shown: int = 9
    mode: str = "uniform"
    crossover: float = 0.5
    mutation: float = 0.1
    init_depth: tuple[int, int] = (1, 4)
    height_limit: int = MAX_DEPTH
    tournament: int = 3
    fitness: str = "guided"
    seed: int = 0
    max_displacement: float = 5.0
    model_id: str | int | None = None

    @classmethod
    def from_json(cls, raw: Any) -> "Params":
        """Validate a JSON object; every field is optional.  Raise InvalidParams."""
        if raw is None:
            raw = {}
        if not isinstance(raw, dict):
            raise InvalidParams("", "params must be an object")
        known = {f.name for f in fields(cls)}
        unknown = sorted(str(name) for name in raw if name not in known)
        if unknown:
            raise InvalidParams(unknown[0][:40], f"unknown field; expected one of {', '.join(sorted(known))}")
        defaults = cls()
        get = lambda name: raw.get(name, getattr(defaults, name))  # noqa: E731
        population = _integer(get("population"), "population", 9, 10_000)
        shown = _integer(get("shown"), "shown", 1, min(population, 100))
        mode = _choice(get("mode"), "mode", tuple(MODES))
        crossover = _number(get("crossover"), "crossover", 0.0, 1.0)
        mutation = _number(get("mutation"), "mutation", 0.0, 1.0)
        init_depth = _depth_range(get("init_depth"))
        height_limit = _integer(get("height_limit"), "height_limit", 1, MAX_DEPTH)
        if height_limit < init_depth[1]:
            raise InvalidParams("height_limit", f"must be at least init_depth's maximum ({init_depth[1]})")
        tournament = _integer(get("tournament"), "tournament", 1, population)
        fitness = _choice(get("fitness"), "fitness", FITNESS_METHODS)
        seed = raw.get("seed")
        seed = secrets.randbelow(MAX_SEED + 1) if seed is None else _integer(seed, "seed", 0, MAX_SEED)
        max_displacement = _number(get("max_displacement"), "max_displacement", 0.1, 100.0)
        model_id = raw.get("model_id")
        if model_id is not None and (isinstance(model_id, bool) or not isinstance(model_id, (str, int))):
            raise InvalidParams("model_id", "must be a string, an integer or null")
        return cls(
            population, shown, mode, crossover, mutation, init_depth, height_limit,
            tournament, fitness, seed, max_displacement, model_id,
        )  # fmt: skip

    def to_json(self) -> dict:
        """Every field, defaults filled; ``from_json(p.to_json()) == p``."""
        out = asdict(self)
        out["init_depth"] = list(self.init_depth)
        return out


def _integer(value: Any, name: str, low: int, high: int) -> int:
    # bool is an int in Python; a JSON true is not a population size.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidParams(name, f"must be an integer, got {type(value).__name__}")
    if isinstance(value, float):
        if not value.is_integer():
            raise InvalidParams(name, f"must be an integer, got {value!r}")
        value = int(value)
    if not low <= value <= high:
        raise InvalidParams(name, f"must be in {low}..{high}, got {value}")
    return value


def _number(value: Any, name: str, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidParams(name, f"must be a number, got {type(value).__name__}")
    value = float(value)
    if not math.isfinite(value) or not low <= value <= high:
        raise InvalidParams(name, f"must be in [{low:g}, {high:g}], got {value!r}")
    return value


def _choice(value: Any, name: str, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        shown = repr(value[:40]) if isinstance(value, str) else type(value).__name__
        raise InvalidParams(name, f"must be one of {', '.join(choices)}, got {shown}")
    return value


def _depth_range(value: Any) -> tuple[int, int]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise InvalidParams("init_depth", "must be a pair [min, max]")
    low = _integer(value[0], "init_depth", 0, 8)
    high = _integer(value[1], "init_depth", 0, 8)
    if low > high:
        raise InvalidParams("init_depth", f"min {low} is greater than max {high}")
    return low, high
