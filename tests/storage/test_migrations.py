"""The Alembic migrations build exactly the schema the ORM describes, on each database."""

from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import inspect, text

from shapebreeder.storage.db import Database
from shapebreeder.storage.migrate import upgrade
from shapebreeder.storage.tables import SEARCH_INDEX_OBJECTS, Base, Model


def test_upgrade_matches_the_models_and_is_idempotent(database_url):
    database = Database(database_url)
    upgrade(database)
    upgrade(database)  # a second start changes nothing
    with database.engine.connect() as connection:
        # The trigram search index is not an ORM object (tables.SEARCH_INDEX_OBJECTS).
        context = MigrationContext.configure(connection, opts={
            "include_name": lambda name, kind, _parent: name not in SEARCH_INDEX_OBJECTS})
        diff = compare_metadata(context, Base.metadata)
        assert diff == [], diff
        assert connection.execute(text("SELECT version_num FROM alembic_version")).scalar() == "0005"
    with database.session() as session:
        assert session.query(Model).filter(Model.sample.is_(True)).count() == 3
    database.dispose()


def test_sqlite_runs_in_wal_mode(sqlite_url):
    database = Database(sqlite_url)
    upgrade(database)
    with database.engine.connect() as connection:
        assert connection.exec_driver_sql("PRAGMA journal_mode").scalar() == "wal"
        assert connection.exec_driver_sql("PRAGMA integrity_check").scalar() == "ok"
    assert "perturbations" in inspect(database.engine).get_table_names()
    database.dispose()
