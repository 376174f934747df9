"""Shared fixtures: a fresh database per test, on SQLite and (when available) PostgreSQL.

PostgreSQL runs when SHAPEBREEDER_TEST_POSTGRES_URL is set (`make test` sets it from
scripts/postgres-for-tests).  In CI (CI=true) a missing PostgreSQL is a failure,
never a skip.
"""

from __future__ import annotations

import os

import pytest

from shapebreeder.api import create_app
from system.servers import reset_postgres

POSTGRES_URL = os.environ.get("SHAPEBREEDER_TEST_POSTGRES_URL", "")
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


@pytest.fixture(params=["sqlite", "postgres"])
def database_url(request, tmp_path) -> str:
    """A URL to an empty database of each kind."""
    if request.param == "sqlite":
        return f"sqlite:///{tmp_path / 'test.sqlite3'}"
    if not POSTGRES_URL:
        if IN_CI:
            pytest.fail("SHAPEBREEDER_TEST_POSTGRES_URL is not set in CI: PostgreSQL is missing")
        pytest.skip("PostgreSQL not available (set SHAPEBREEDER_TEST_POSTGRES_URL)")
    reset_postgres(POSTGRES_URL)
    return POSTGRES_URL


@pytest.fixture
def sqlite_url(tmp_path) -> str:
    return f"sqlite:///{tmp_path / 'test.sqlite3'}"


@pytest.fixture
def app(database_url):
    # The rate limit is off here; tests/api/test_security.py turns it on where it is the subject.
    app = create_app({"DATABASE_URL": database_url, "TESTING": True, "RATE_LIMIT": "off"})
    yield app
    app.extensions["shapebreeder.database"].dispose()


@pytest.fixture
def client(app):
    return app.test_client()


@pytest.fixture
def request_postgres_url() -> str:
    """An empty PostgreSQL database (for tests that need PostgreSQL itself)."""
    if not POSTGRES_URL:
        if IN_CI:
            pytest.fail("SHAPEBREEDER_TEST_POSTGRES_URL is not set in CI: PostgreSQL is missing")
        pytest.skip("PostgreSQL not available (set SHAPEBREEDER_TEST_POSTGRES_URL)")
    reset_postgres(POSTGRES_URL)
    return POSTGRES_URL
