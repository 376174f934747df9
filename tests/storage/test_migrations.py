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
        assert connection.execute(text("SELECT version_num FROM alembic_version")).scalar() == "0007"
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


def test_servers_starting_together_on_a_new_sqlite_file_all_upgrade_it(tmp_path):
    # Found from outside: a deferred BEGIN failed at once with "database is locked"
    # for 5 of 24 init-db runs started three at a time; now each waits its turn.
    import subprocess
    import sys

    for round_ in range(3):
        url = f"sqlite:///{tmp_path / f'race-{round_}.sqlite3'}"
        runs = [subprocess.Popen([sys.executable, "-m", "shapebreeder", "init-db", "--database", url],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(3)]
        for run in runs:
            out, err = run.communicate(timeout=120)
            assert run.returncode == 0, err[-2000:]
        database = Database(url)
        with database.engine.connect() as connection:
            assert connection.execute(text("SELECT version_num FROM alembic_version")).scalar() == "0007"
        database.dispose()
