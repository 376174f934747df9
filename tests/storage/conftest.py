"""A migrated database of each kind, for the storage tests that take `database`."""

from __future__ import annotations

import pytest

from shapebreeder.storage.db import Database
from shapebreeder.storage.migrate import upgrade


@pytest.fixture
def database(database_url):
    database = Database(database_url)
    upgrade(database)
    yield database
    database.dispose()
