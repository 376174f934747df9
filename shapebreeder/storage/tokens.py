"""Unguessable ids and owner tokens; tokens are stored only as hashes."""

from __future__ import annotations

import hashlib
import hmac
import secrets

from .errors import NotFound


def new_id(nbytes: int = 24) -> str:
    """A URL-safe random id (24 bytes = 192 bits)."""
    return secrets.token_urlsafe(nbytes)


def new_token() -> str:
    return secrets.token_urlsafe(32)


def hash_token(token: str) -> str:
    # Tokens are 256-bit random, so a plain SHA-256 is enough (no password stretching needed).
    return hashlib.sha256(token.encode("utf-8", "surrogatepass")).hexdigest()


def token_matches(token: str | None, stored_hash: str | None) -> bool:
    """Constant-time comparison of a presented token with a stored hash."""
    if not token or not stored_hash:
        return False
    return hmac.compare_digest(hash_token(token), stored_hash)


def delete_owned(database, row_class, kind: str, key, token: str | None) -> bool:
    """Delete the row if ``token`` owns it; False when it does not (NotFound when absent)."""
    with database.session(write=True) as session:
        row = session.get(row_class, key)
        if row is None:
            raise NotFound(kind, key)
        if not token_matches(token, row.owner_token_hash):
            return False
        session.delete(row)
        return True
