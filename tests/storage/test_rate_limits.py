"""The rate limit's database store under what a shared database does to it.

Found from outside: a store locked by another writer held every write for SQLite's
15 s busy timeout (PostgreSQL: without end) and then every thread; a 300-character
forged client address overflowed the key column on PostgreSQL and was never counted;
two sweeps of expired windows deadlocked beside their upserts.
"""

from __future__ import annotations

import sqlite3
import threading
import time

from sqlalchemy import func, select

from shapebreeder.api import create_app
from shapebreeder.storage import rate_limits
from shapebreeder.storage.db import Database
from shapebreeder.storage.tables import RateLimitCount


def _counted(database: Database) -> int:
    with database.session() as session:
        return int(session.scalar(select(func.coalesce(func.sum(RateLimitCount.hits), 0))))


def test_a_locked_store_lets_a_write_through_uncounted_while_the_lock_is_still_held(database, database_url):
    app = create_app({"DATABASE_URL": database_url, "RATE_LIMIT": "100/minute", "TESTING": True})
    client = app.test_client()
    assert client.post("/api/expressions/parse", json={"text": "x"}).status_code == 200
    assert _counted(database) == 1
    held, released = threading.Event(), threading.Event()

    def hold():
        if database.is_sqlite:  # another process's writer, as sqlite3 would hold it
            other = sqlite3.connect(database_url.removeprefix("sqlite:///"), isolation_level=None)
            other.execute("BEGIN IMMEDIATE")
            held.set()
            time.sleep(8)
            released.set()
            other.execute("ROLLBACK")
            other.close()
            return
        other = Database(database_url)
        with other.engine.connect() as connection, connection.begin():
            connection.exec_driver_sql("LOCK TABLE rate_limit_counts IN ACCESS EXCLUSIVE MODE")
            held.set()
            time.sleep(8)
            released.set()
        other.dispose()

    holder = threading.Thread(target=hold)
    holder.start()
    assert held.wait(10)
    response = client.post("/api/expressions/parse", json={"text": "x"})
    # Answered (fail open) before the lock went away, not after waiting it out.
    assert response.status_code == 200 and not released.is_set()
    holder.join()
    assert _counted(database) == 1, "let through uncounted"
    assert client.post("/api/expressions/parse", json={"text": "x"}).status_code == 200
    assert _counted(database) == 2, "counting resumes"
    app.extensions["shapebreeder.database"].dispose()


def test_a_long_client_address_is_counted_like_any_other(database, database_url):
    app = create_app({"DATABASE_URL": database_url, "RATE_LIMIT": "3/minute", "PROXY_HOPS": 1, "TESTING": True})
    client = app.test_client()
    forged = {"X-Forwarded-For": "1" * 300}
    statuses = [client.post("/api/expressions/parse", json={"text": "x"}, headers=forged).status_code for _ in range(4)]
    assert statuses == [200, 200, 200, 429]
    other = client.post("/api/expressions/parse", json={"text": "x"}, headers={"X-Forwarded-For": "1" * 299 + "2"})
    assert other.status_code == 200, "a different long address is another client"
    app.extensions["shapebreeder.database"].dispose()


def test_expired_windows_are_swept_in_a_transaction_of_their_own(database, monkeypatch):
    store = rate_limits.DatabaseStorage("database://", database=database)
    for k in range(20):
        store.incr(f"client-{k}", expiry=0.01)
    time.sleep(0.05)
    monkeypatch.setattr(rate_limits, "SWEEP_SHARE", 1.0)
    assert store.incr("fresh", expiry=60) == 1
    with database.session() as session:
        assert session.scalars(select(RateLimitCount.key)).all() == ["fresh"]
    assert store.get("fresh") == 1 and store.get("client-3") == 0


class _Clock:
    def __init__(self, now: float):
        self.now = now

    def time(self) -> float:
        return self.now


def test_the_sliding_window_weighs_the_last_window_in(database, monkeypatch):
    # Found from outside: with a fixed window a class used a minute's writes up in 20 s,
    # was refused for 40, and twice the limit could pass across a window's edge.
    clock = _Clock(1_000_000 * 60 + 59.5)  # half a second before a minute's edge
    monkeypatch.setattr(rate_limits, "time", clock)
    store = rate_limits.DatabaseStorage("database://", database=database)
    assert [store.acquire_sliding_window_entry("c", 10, 60) for _ in range(10)] == [True] * 10
    assert not store.acquire_sliding_window_entry("c", 10, 60)
    clock.now += 1.0  # just past the edge: the last window still counts almost whole (9.92)
    assert [store.acquire_sliding_window_entry("c", 10, 60) for _ in range(3)] == [True, False, False]
    clock.now += 29.5  # half way: half of it counts, so 5 in this window in all
    assert [store.acquire_sliding_window_entry("c", 10, 60) for _ in range(6)] == [True] * 4 + [False] * 2
    previous, previous_ttl, current, current_ttl = store.get_sliding_window("c", 60)
    assert (previous, current) == (10, 5) and abs(previous_ttl - 30) < 1e-6 and abs(current_ttl - 90) < 1e-6
    assert _counted(database) == 15, "refused hits are rolled back, not counted"
    assert store.acquire_sliding_window_entry("other", 10, 60), "each client has its own windows"
    store.clear_sliding_window("c", 60)
    assert store.get_sliding_window("c", 60)[::2] == (0, 0)


def test_the_sliding_window_admits_exactly_the_limit_under_concurrent_hits(database):
    store = rate_limits.DatabaseStorage("database://", database=database)
    admitted: list[bool] = []
    lock = threading.Lock()

    def hit():
        for _ in range(8):
            ok = store.acquire_sliding_window_entry("busy", 10, 86_400)
            with lock:
                admitted.append(ok)

    threads = [threading.Thread(target=hit) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert admitted.count(True) == 10 and len(admitted) == 32
