"""Create or upgrade the schema with Alembic, then add the sample models."""

from __future__ import annotations

from pathlib import Path

from alembic import command
from alembic.config import Config
from sqlalchemy import text

from .db import Database
from .samples import ensure_sample_models

ALEMBIC_INI = Path(__file__).with_name("alembic.ini")
# Any fixed 64-bit number: a PostgreSQL advisory lock so that servers starting
# together on one database run the migrations one at a time.
_MIGRATION_LOCK = 0x5AB7_B4EE_D000_0001 & 0x7FFF_FFFF_FFFF_FFFF


def alembic_config() -> Config:
    return Config(str(ALEMBIC_INI))


def upgrade(database: Database) -> None:
    """Bring the schema to the newest revision and make sure the samples exist."""
    config = alembic_config()
    # On SQLite the migration is one writer among those that may start at once:
    # BEGIN IMMEDIATE waits its turn (a deferred BEGIN failed at once with "database
    # is locked" when three servers started on a new file; found from outside).
    with database.engine.execution_options(sqlite_immediate=True).begin() as connection:
        if connection.dialect.name == "postgresql":
            connection.execute(text("SELECT pg_advisory_xact_lock(:key)"), {"key": _MIGRATION_LOCK})
        config.attributes["connection"] = connection
        command.upgrade(config, "head")
    ensure_sample_models(database)
