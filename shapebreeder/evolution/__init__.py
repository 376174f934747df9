"""The interactive GA: DEAP lives here and nowhere else.  See engine.py."""

from .engine import seed, start, step
from .errors import (EvolutionError, InvalidModel, InvalidParams, InvalidPick, InvalidSeed, InvalidState, StalePick,
                     TooMuchWork)
from .params import Params
from .state import Individual, State

__all__ = [
    "EvolutionError",
    "Individual",
    "InvalidModel",
    "InvalidParams",
    "InvalidPick",
    "InvalidSeed",
    "InvalidState",
    "Params",
    "StalePick",
    "State",
    "TooMuchWork",
    "seed",
    "start",
    "step",
]
