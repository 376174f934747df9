"""Typed errors of the exports; the API maps them to 422."""


class InvalidExport(ValueError):
    """An export asked for with settings it cannot have (the message says which)."""
