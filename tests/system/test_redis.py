"""The rate limit across hosts: two `shapebreeder serve` on one PostgreSQL and one
redis share one client's count; redis going away fails open, with a logged warning;
without redis, the database is the shared store (the default).

Fail open (docs/deploy.md): a rate-limit store that is down must not take the
writes down; the limit is a guard against floods, not part of what a write means.
"""

from __future__ import annotations

import json
import os
import shutil
import urllib.error
import urllib.request

import pytest

from servers import RedisServer, Server

IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
REDIS_URL = os.environ.get("SHAPEBREEDER_TEST_REDIS_URL", "")
LIMIT = 4
START = {"params": {"population": 9, "fitness": "paper", "seed": 1}}  # a cheap write


def _need(found: bool, what: str) -> None:
    if not found:
        if IN_CI:
            pytest.fail(f"{what} is missing in CI")
        pytest.skip(f"{what} not available")


def _post(url: str, body: dict) -> tuple[int, dict, dict]:
    req = urllib.request.Request(url + "/api/evolutions", data=json.dumps(body).encode(), method="POST",
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=60) as response:
            return response.status, dict(response.headers), json.loads(response.read())
    except urllib.error.HTTPError as error:
        return error.code, dict(error.headers), json.loads(error.read() or b"null")


def _limited(redis_url: str) -> dict[str, str]:
    return {"SHAPEBREEDER_RATE_LIMIT": f"{LIMIT}/hour", "SHAPEBREEDER_RATE_LIMIT_STORAGE": redis_url}


def _flush(redis_url: str) -> None:
    import redis

    redis.Redis.from_url(redis_url).flushdb()


def test_two_servers_share_one_clients_limit(tmp_path, request_postgres_url):
    _need(bool(REDIS_URL), "redis (SHAPEBREEDER_TEST_REDIS_URL, scripts/redis-for-tests)")
    _flush(REDIS_URL)
    servers = [Server(request_postgres_url, tmp_path / f"server-{k}.log", workers=1, env=_limited(REDIS_URL))
               for k in range(2)]
    try:
        statuses = [_post(servers[k % 2].url, START)[0] for k in range(LIMIT)]
        assert statuses == [201] * LIMIT  # half on each server: each alone would allow LIMIT
        for server in servers:  # refused at the limit whichever server it reaches
            status, headers, body = _post(server.url, START)
            assert status == 429, body
            assert headers["Content-Type"].startswith("application/problem+json") and body["status"] == 429
            assert int(headers["Retry-After"]) > 0
    finally:
        for server in servers:
            server.stop()
        _flush(REDIS_URL)


def test_redis_going_away_fails_open_with_a_logged_warning(tmp_path, sqlite_url):
    _need(shutil.which("redis-server") is not None, "redis-server (Debian's redis-server)")
    redis_server = RedisServer(tmp_path)
    server = Server(sqlite_url, tmp_path / "server.log", workers=1, env=_limited(redis_server.url))
    try:
        assert [_post(server.url, START)[0] for _ in range(LIMIT)] == [201] * LIMIT
        assert _post(server.url, START)[0] == 429
        redis_server.stop()
        # Writes go through, uncounted, and the server says why in its log.
        assert [_post(server.url, START)[0] for _ in range(LIMIT + 2)] == [201] * (LIMIT + 2)
        log = (tmp_path / "server.log").read_text(errors="replace")
        assert "[WARNING] flask-limiter: rate limit store unreachable, request let through uncounted" in log
        assert "Traceback" not in log
        # Back again: counting starts over (the counts lived in redis, without persistence).
        redis_server.start()
        assert [_post(server.url, START)[0] for _ in range(LIMIT)] == [201] * LIMIT
        assert _post(server.url, START)[0] == 429
    finally:
        server.stop()
        redis_server.stop()


@pytest.mark.parametrize("kind", ["sqlite", "postgres"])
def test_the_default_store_is_the_database_so_workers_and_servers_count_alike(tmp_path, kind, request):
    # Found from outside: counted in each worker's memory, 20/minute let 40 through
    # on two workers, which one answered deciding.  Now the database counts (no redis).
    url = f"sqlite:///{tmp_path / 'limit.sqlite3'}" if kind == "sqlite" else request.getfixturevalue("request_postgres_url")
    env = {"SHAPEBREEDER_RATE_LIMIT": f"{LIMIT}/hour"}  # no storage named: the default
    servers = [Server(url, tmp_path / f"server-{k}.log", workers=2, env=env) for k in range(2 if kind == "postgres" else 1)]
    try:
        # A fresh connection each time (urllib): gunicorn hands each to either worker.
        statuses = [_post(servers[k % len(servers)].url, START)[0] for k in range(3 * LIMIT)]
        assert statuses == [201] * LIMIT + [429] * (2 * LIMIT), statuses
    finally:
        for server in servers:
            server.stop()
