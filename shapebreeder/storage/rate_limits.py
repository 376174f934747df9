"""The rate limit's counts in the app's own database (flask-limiter's sliding window
counter; its fixed window too).

Kept in each process's memory (``memory://``), the counts made two workers each let
a client through up to the limit, and which one answered decided (found from
outside); the server is to keep no state in memory between requests.  The database
is what every worker and host already shares, so it is the default store
(``database://``); ``redis://`` stays for a deployment that would rather not write
a row per counted request (docs/deploy.md).

A hit of the sliding window counter is one transaction: an upsert of the current
window's count (which holds its row until the transaction ends, so two workers
counting at once take turns) and a read of the previous window's; when the weighted
sum is past the limit it is rolled back.  A fixed window's hit is the upsert alone,
which starts a new window when the old one has expired.
"""

from __future__ import annotations

import hashlib
import random
import time
from contextlib import contextmanager

from limits.storage import SlidingWindowCounterSupport, Storage
from limits.storage.base import TimestampedSlidingWindow
from sqlalchemy import delete, func, select, text
from sqlalchemy.exc import SQLAlchemyError

from .db import SQLITE_BUSY_TIMEOUT_MS, Database
from .tables import RateLimitCount

_HIT = text(
    "INSERT INTO rate_limit_counts (key, hits, expires_at) VALUES (:key, :amount, :expires) "
    "ON CONFLICT (key) DO UPDATE SET "
    "hits = CASE WHEN rate_limit_counts.expires_at <= :now THEN :amount ELSE rate_limit_counts.hits + :amount END, "
    "expires_at = CASE WHEN rate_limit_counts.expires_at <= :now THEN :expires ELSE rate_limit_counts.expires_at END "
    "RETURNING hits"
)
_GET = text("SELECT hits FROM rate_limit_counts WHERE key = :key AND expires_at > :now")
_EXPIRY = text("SELECT expires_at FROM rate_limit_counts WHERE key = :key")
SWEEP_SHARE = 0.01  # of hits that then delete the expired windows of every client
SWEEP_BATCH = 1000
# A store that cannot answer soon fails open (flask-limiter's swallow_errors): waiting
# out SQLite's 15 s busy timeout, or a PostgreSQL lock without end, held every write
# and then every thread (found from outside).
TIMEOUT_MS = 1000
MAX_KEY = 200  # longer keys (a forged X-Forwarded-For) are hashed to fit the column


class _Refused(Exception):
    """Rolls a sliding window's hit back: it would pass the limit."""


class DatabaseStorage(Storage, SlidingWindowCounterSupport, TimestampedSlidingWindow):
    """limits' Storage on a shapebreeder Database (``storage_options={"database": ...}``)."""

    STORAGE_SCHEME = ["database"]

    def __init__(self, uri: str | None = None, wrap_exceptions: bool = False, database: Database | None = None,
                 **options):
        if database is None:
            raise ValueError("database:// needs the app's Database as storage option 'database'")
        self.database = database
        super().__init__(uri, wrap_exceptions=wrap_exceptions, **options)

    @property
    def base_exceptions(self) -> type[Exception]:
        return SQLAlchemyError

    def incr(self, key: str, expiry: float, amount: int = 1) -> int:
        now = time.time()
        # A connection, not an ORM session (a third of the cost).
        with self._bounded(write=True) as connection:
            hits = connection.execute(_HIT, {"key": _fit(key), "amount": amount, "expires": now + expiry,
                                             "now": now}).scalar_one()
        self._maybe_sweep(now)
        return int(hits)

    # --- the sliding window counter (limits' SlidingWindowCounterSupport) ----------

    def acquire_sliding_window_entry(self, key: str, limit: int, expiry: int, amount: int = 1) -> bool:
        if amount > limit:
            return False
        now = time.time()
        previous_key, current_key = self.sliding_window_keys(key, expiry, now)
        try:
            with self._bounded(write=True) as connection:
                # Each window's key lives two windows: its own, then as the previous one.
                current = connection.execute(_HIT, {"key": _fit(current_key), "amount": amount,
                                                    "expires": now + 2 * expiry, "now": now}).scalar_one()
                previous = connection.scalar(_GET, {"key": _fit(previous_key), "now": now}) or 0
                if int(previous * _previous_share(now, expiry) + current) > limit:
                    raise _Refused
        except _Refused:
            return False
        self._maybe_sweep(now)
        return True

    def get_sliding_window(self, key: str, expiry: int) -> tuple[int, float, int, float]:
        now = time.time()
        previous_key, current_key = self.sliding_window_keys(key, expiry, now)
        with self._bounded(write=False) as connection:
            previous = int(connection.scalar(_GET, {"key": _fit(previous_key), "now": now}) or 0)
            current = int(connection.scalar(_GET, {"key": _fit(current_key), "now": now}) or 0)
        previous_ttl = _previous_share(now, expiry) * expiry if previous else 0.0
        return previous, previous_ttl, current, (1 - (now / expiry) % 1) * expiry + expiry

    def clear_sliding_window(self, key: str, expiry: int) -> None:
        for window in self.sliding_window_keys(key, expiry, time.time()):
            self.clear(window)

    def _maybe_sweep(self, now: float) -> None:
        if random.random() < SWEEP_SHARE:
            self._sweep(now)

    def _sweep(self, now: float) -> None:
        """Expired windows deleted in a transaction of their own, rows another sweep
        holds skipped (two sweeps beside their upserts had deadlocked on PostgreSQL)."""
        try:
            with self._bounded(write=True) as connection:
                expired = select(RateLimitCount.key).where(RateLimitCount.expires_at <= now).limit(SWEEP_BATCH)
                if not self.database.is_sqlite:  # SQLite's writers take turns anyway
                    expired = expired.with_for_update(skip_locked=True)
                connection.execute(delete(RateLimitCount).where(RateLimitCount.key.in_(expired.scalar_subquery())))
        except SQLAlchemyError:
            pass  # the next sweep will do

    @contextmanager
    def _bounded(self, write: bool):
        """A connection in a transaction that waits at most TIMEOUT_MS for a lock, for
        this use only: SQLite's busy timeout belongs to the pooled connection (set on
        the driver's connection before BEGIN, where a writer waits, and set back),
        PostgreSQL's timeouts to the transaction."""
        with self.database.engine.connect() as connection:
            if self.database.is_sqlite:
                raw = connection.connection.driver_connection
                raw.execute(f"PRAGMA busy_timeout = {TIMEOUT_MS}")
                try:
                    with connection.execution_options(sqlite_immediate=write).begin():
                        yield connection
                finally:
                    raw.execute(f"PRAGMA busy_timeout = {SQLITE_BUSY_TIMEOUT_MS}")
            else:
                with connection.begin():
                    connection.exec_driver_sql(f"SET LOCAL lock_timeout = {TIMEOUT_MS}")
                    connection.exec_driver_sql(f"SET LOCAL statement_timeout = {2 * TIMEOUT_MS}")
                    yield connection

    # Reads through a connection too: the response's X-RateLimit headers ask for both
    # after every counted write, and ORM sessions made them most of the store's cost.
    def get(self, key: str) -> int:
        with self._bounded(write=False) as connection:
            hits = connection.scalar(_GET, {"key": _fit(key), "now": time.time()})
        return int(hits or 0)

    def get_expiry(self, key: str) -> float:
        with self._bounded(write=False) as connection:
            expires = connection.scalar(_EXPIRY, {"key": _fit(key)})
        return float(expires) if expires is not None else time.time()

    def check(self) -> bool:
        try:
            self.database.ping()
            return True
        except SQLAlchemyError:
            return False

    def reset(self) -> int | None:
        with self.database.session(write=True) as session:
            count = session.scalar(select(func.count()).select_from(RateLimitCount)) or 0
            session.execute(delete(RateLimitCount))
        return int(count)

    def clear(self, key: str) -> None:
        with self.database.session(write=True) as session:
            session.execute(delete(RateLimitCount).where(RateLimitCount.key == _fit(key)))


def _previous_share(now: float, expiry: int) -> float:
    """How much of the previous window still counts: what is left of the current one
    (limits' own weighting, as its memory and redis stores do)."""
    return 1 - ((now - expiry) / expiry) % 1


def _fit(key: str) -> str:
    if len(key) <= MAX_KEY:
        return key
    return key[:64] + "#sha256:" + hashlib.sha256(key.encode("utf-8", "surrogatepass")).hexdigest()
