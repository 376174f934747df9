"""A gallery that grows: thumbnails in their own table, a trigram search index, and an
index in the models list's order.

- perturbations.thumbnail moves to perturbation_thumbnails (png), leaving a boolean
  has_thumbnail: gallery rows stay small, so listing and scanning stay fast.
- Search (substring of name, note and equation) gets a trigram index: pg_trgm's GIN
  index on PostgreSQL (skipped, with search still working by scanning, where the
  extension cannot be created); on SQLite an FTS5 table with the trigram tokenizer over
  perturbations.search_text (external content), kept in step by triggers, and a plain
  index on search_text that needles under 3 characters scan instead of the table.
- models: ix_models_listing (sample, created_at, id) replaces ix_models_created.

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13
"""

import logging

import sqlalchemy as sa
from alembic import op

revision = "0002"
down_revision = "0001"
branch_labels = None
depends_on = None

log = logging.getLogger("alembic.runtime.migration")

SQLITE_SEARCH = [
    "CREATE VIRTUAL TABLE perturbation_search USING fts5("
    "search_text, content='perturbations', content_rowid='id', tokenize='trigram')",
    "CREATE TRIGGER perturbation_search_insert AFTER INSERT ON perturbations BEGIN "
    "INSERT INTO perturbation_search(rowid, search_text) VALUES (new.id, new.search_text); END",
    "CREATE TRIGGER perturbation_search_delete AFTER DELETE ON perturbations BEGIN "
    "INSERT INTO perturbation_search(perturbation_search, rowid, search_text) VALUES ('delete', old.id, old.search_text); END",
    "CREATE TRIGGER perturbation_search_update AFTER UPDATE OF search_text ON perturbations BEGIN "
    "INSERT INTO perturbation_search(perturbation_search, rowid, search_text) VALUES ('delete', old.id, old.search_text); "
    "INSERT INTO perturbation_search(rowid, search_text) VALUES (new.id, new.search_text); END",
    "INSERT INTO perturbation_search(perturbation_search) VALUES ('rebuild')",
    # Needles under 3 characters cannot use trigrams and scan; scanning this index reads
    # half the bytes of the table.  (Not on PostgreSQL: a btree entry is limited to ~2.7 kB.)
    "CREATE INDEX ix_perturbations_search_scan ON perturbations (search_text)",
]


def upgrade() -> None:
    bind = op.get_bind()
    # Staged in a table without a foreign key: on SQLite, batch mode recreates
    # perturbations, and dropping the old one would cascade to a referencing table.
    op.create_table("thumbnails_moving", sa.Column("perturbation_id", sa.Integer, primary_key=True),
                    sa.Column("png", sa.LargeBinary, nullable=False))
    op.execute("INSERT INTO thumbnails_moving (perturbation_id, png) "
               "SELECT id, thumbnail FROM perturbations WHERE thumbnail IS NOT NULL")
    with op.batch_alter_table("perturbations") as batch:
        batch.add_column(sa.Column("has_thumbnail", sa.Boolean, nullable=False, server_default=sa.false()))
    op.execute("UPDATE perturbations SET has_thumbnail = (thumbnail IS NOT NULL)")
    with op.batch_alter_table("perturbations") as batch:
        batch.alter_column("has_thumbnail", server_default=None)
        batch.drop_column("thumbnail")
    op.create_table(
        "perturbation_thumbnails",
        sa.Column("perturbation_id", sa.Integer, sa.ForeignKey("perturbations.id", ondelete="CASCADE"),
                  primary_key=True),
        sa.Column("png", sa.LargeBinary, nullable=False),
    )
    op.execute("INSERT INTO perturbation_thumbnails (perturbation_id, png) SELECT perturbation_id, png FROM thumbnails_moving")
    op.drop_table("thumbnails_moving")
    op.drop_index("ix_models_created", "models")
    op.create_index("ix_models_listing", "models", ["sample", "created_at", "id"])

    if bind.dialect.name == "postgresql":
        # pg_trgm is a trusted extension (PostgreSQL 13+): a database owner may create it.
        savepoint = bind.begin_nested()
        try:
            bind.exec_driver_sql("CREATE EXTENSION IF NOT EXISTS pg_trgm")
            bind.exec_driver_sql("CREATE INDEX ix_perturbations_search_trgm ON perturbations "
                                 "USING gin (search_text gin_trgm_ops)")
            savepoint.commit()
        except sa.exc.DBAPIError as error:
            savepoint.rollback()
            log.warning("no trigram index (pg_trgm unavailable: %s); gallery search will scan", error.orig)
    elif bind.dialect.name == "sqlite":
        try:
            bind.exec_driver_sql(SQLITE_SEARCH[0])
        except sa.exc.OperationalError as error:  # built without FTS5, or older than 3.34
            log.warning("no trigram index (SQLite FTS5 trigram unavailable: %s); gallery search will scan", error.orig)
            return
        for statement in SQLITE_SEARCH[1:]:
            bind.exec_driver_sql(statement)


def downgrade() -> None:
    bind = op.get_bind()
    if bind.dialect.name == "postgresql":
        op.execute("DROP INDEX IF EXISTS ix_perturbations_search_trgm")
    elif bind.dialect.name == "sqlite":
        for trigger in ("insert", "delete", "update"):
            op.execute(f"DROP TRIGGER IF EXISTS perturbation_search_{trigger}")
        op.execute("DROP INDEX IF EXISTS ix_perturbations_search_scan")
        op.execute("DROP TABLE IF EXISTS perturbation_search")
    op.drop_index("ix_models_listing", "models")
    op.create_index("ix_models_created", "models", ["created_at", "id"])
    with op.batch_alter_table("perturbations") as batch:
        batch.add_column(sa.Column("thumbnail", sa.LargeBinary, nullable=True))
    op.execute("UPDATE perturbations SET thumbnail = (SELECT png FROM perturbation_thumbnails "
               "WHERE perturbation_thumbnails.perturbation_id = perturbations.id)")
    with op.batch_alter_table("perturbations") as batch:
        batch.drop_column("has_thumbnail")
    op.drop_table("perturbation_thumbnails")
