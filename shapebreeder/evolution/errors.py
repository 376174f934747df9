"""Typed errors of the interactive GA; the API maps them to 4xx responses."""


class EvolutionError(ValueError):
    """Base of every error the evolution package raises on bad input."""


class InvalidParams(EvolutionError):
    """Parameters of a run that are unknown, of the wrong type or out of range."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


class InvalidPick(EvolutionError):
    """A pick that names no individual on show, or an empty list of picks."""


class StalePick(InvalidPick):
    """A pick (or mark) of an individual this evolution made that is no longer on show:
    the nine changed since the picker saw them (a seed, or a step from elsewhere)."""


class InvalidSeed(EvolutionError):
    """A genome that cannot join this evolution (for instance, of another mode)."""


class InvalidState(EvolutionError):
    """A stored state that does not read back (corrupt or from another version)."""


class InvalidModel(EvolutionError):
    """A model whose vertices or normals are not (N, 3) arrays of finite numbers."""


class TooMuchWork(EvolutionError):
    """Breeding that ran past the CPU or wall time one request may take (work.py)."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        super().__init__(f"breeding took more than {seconds:g} s and was stopped")
