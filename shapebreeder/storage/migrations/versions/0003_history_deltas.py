"""Generations stored as differences: generations.state_base.

A generation's ``state`` is the whole compressed engine state when ``state_base``
is NULL (every row before this migration, and each evolution's current
generation), or a delta from generation ``state_base``'s state (storage/history.py).
Rows written before stay as they are and read as before.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-17
"""

import sqlalchemy as sa
from alembic import op

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("generations") as batch:
        batch.add_column(sa.Column("state_base", sa.Integer, nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("generations") as batch:
        batch.drop_column("state_base")
