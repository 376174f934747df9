"""Gallery ids are never given twice: id_floors, and on SQLite a trigger.

SQLite gives a new row the largest id plus one, so deleting the newest entry gave its
id to the next one saved: its links, the seeds and exports made from it, and its
thumbnail (served immutable) then named someone else's entry (found from outside).
PostgreSQL's sequence never goes back.  On SQLite the largest id ever deleted is
kept in id_floors (by a trigger, whoever deletes) and a new entry's id is chosen past
it (storage/perturbations.py).  AUTOINCREMENT would do the same, but adding it means
rebuilding the table, its search index and the rows that reference it.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-22
"""

import sqlalchemy as sa
from alembic import op

revision = "0006"
down_revision = "0005"
branch_labels = None
depends_on = None

SQLITE_TRIGGER = (
    "CREATE TRIGGER perturbation_id_floor AFTER DELETE ON perturbations BEGIN "
    "UPDATE id_floors SET last = max(last, old.id) WHERE name = 'perturbations'; END"
)


def upgrade() -> None:
    op.create_table(
        "id_floors",
        sa.Column("name", sa.String(64), primary_key=True),
        sa.Column("last", sa.Integer, nullable=False),
    )
    op.execute("INSERT INTO id_floors (name, last) SELECT 'perturbations', coalesce(max(id), 0) FROM perturbations")
    if op.get_bind().dialect.name == "sqlite":
        op.execute(SQLITE_TRIGGER)


def downgrade() -> None:
    if op.get_bind().dialect.name == "sqlite":
        op.execute("DROP TRIGGER IF EXISTS perturbation_id_floor")
    op.drop_table("id_floors")
