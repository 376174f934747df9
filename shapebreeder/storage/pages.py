"""Opaque page cursors for list endpoints."""

from __future__ import annotations

import base64
import json

from .errors import StorageError


class BadCursor(StorageError):
    pass


def encode_cursor(value) -> str:
    return base64.urlsafe_b64encode(json.dumps(value, separators=(",", ":")).encode()).decode().rstrip("=")


def decode_cursor(cursor: str | None, default=0):
    if not cursor:
        return default
    try:
        padded = cursor + "=" * (-len(cursor) % 4)
        return json.loads(base64.urlsafe_b64decode(padded.encode()))
    except (ValueError, UnicodeDecodeError):
        raise BadCursor("cursor is not one this server gave out") from None
