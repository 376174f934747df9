"""Typed storage errors; the API maps them to 404 and 409."""


class StorageError(Exception):
    pass


class NotFound(StorageError):
    def __init__(self, kind: str, ident: object):
        super().__init__(f"no {kind} with id {str(ident)[:80]!r}")
        self.kind = kind


class Conflict(StorageError):
    """Someone else changed the row first (optimistic locking)."""
