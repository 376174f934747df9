"""Typed errors of the expression language; the API maps them to 4xx responses."""


class ExprError(ValueError):
    """Base of every error the expression language raises on bad input."""


class InvalidTree(ExprError):
    """A tree or genome that breaks the contract; ``path`` locates the bad node."""

    def __init__(self, message: str, path: tuple[int, ...] = ()):
        self.path = path
        where = f" at node {'/'.join(map(str, path))}" if path else ""
        super().__init__(f"{message}{where}")
        self.message = message


class ParseError(ExprError):
    """Infix text that is not an expression; ``position`` is a 0-based offset."""

    def __init__(self, message: str, position: int):
        self.position = position
        super().__init__(f"{message} (at character {position + 1})")
        self.message = message
