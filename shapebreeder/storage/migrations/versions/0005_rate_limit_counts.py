"""The rate limit's counts in the database: rate_limit_counts.

Counted in each process's memory, two workers each let a client through up to the
limit, and which answered depended on the connection (found from outside).  The
database is what every worker and host already shares (storage/rate_limits.py).

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-22
"""

import sqlalchemy as sa
from alembic import op

revision = "0005"
down_revision = "0004"
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table(
        "rate_limit_counts",
        sa.Column("key", sa.String(255), primary_key=True),
        sa.Column("hits", sa.Integer, nullable=False),
        sa.Column("expires_at", sa.Float, nullable=False),
    )
    op.create_index("ix_rate_limit_counts_expiry", "rate_limit_counts", ["expires_at"])


def downgrade() -> None:
    op.drop_index("ix_rate_limit_counts_expiry", "rate_limit_counts")
    op.drop_table("rate_limit_counts")
