"""Initial schema: evolutions, generations, models, perturbations.

Revision ID: 0001
Revises:
Create Date: 2026-12-13
"""

import sqlalchemy as sa
from alembic import op

revision = "0001"
down_revision = None
branch_labels = None
depends_on = None

TZ = sa.DateTime(timezone=True)


def upgrade() -> None:
    op.create_table(
        "evolutions",
        sa.Column("id", sa.String(64), primary_key=True),
        sa.Column("version", sa.Integer, nullable=False),
        sa.Column("generation", sa.Integer, nullable=False),
        sa.Column("params", sa.JSON, nullable=False),
        sa.Column("model_id", sa.String(64), nullable=True),
        sa.Column("branched_from", sa.String(64), nullable=True),
        sa.Column("created_at", TZ, nullable=False),
        sa.Column("updated_at", TZ, nullable=False),
    )
    op.create_table(
        "generations",
        sa.Column(
            "evolution_id", sa.String(64), sa.ForeignKey("evolutions.id", ondelete="CASCADE"), primary_key=True
        ),
        sa.Column("number", sa.Integer, primary_key=True),
        sa.Column("shown", sa.JSON, nullable=False),
        sa.Column("picks", sa.JSON, nullable=False),
        sa.Column("state", sa.LargeBinary, nullable=False),
        sa.Column("created_at", TZ, nullable=False),
    )
    op.create_table(
        "models",
        sa.Column("id", sa.String(64), primary_key=True),
        sa.Column("name", sa.String(100), nullable=False),
        sa.Column("geometry", sa.Text, nullable=False),
        sa.Column("vertex_count", sa.Integer, nullable=False),
        sa.Column("sample", sa.Boolean, nullable=False),
        sa.Column("owner_token_hash", sa.String(64), nullable=True),
        sa.Column("created_at", TZ, nullable=False),
    )
    op.create_index("ix_models_created", "models", ["created_at", "id"])
    op.create_table(
        "perturbations",
        sa.Column("id", sa.Integer, primary_key=True, autoincrement=True),
        sa.Column("name", sa.String(100), nullable=False),
        sa.Column("note", sa.String(1000), nullable=False),
        sa.Column("genome", sa.JSON, nullable=False),
        sa.Column("text", sa.Text, nullable=False),
        sa.Column("search_text", sa.Text, nullable=False),
        sa.Column("model_id", sa.String(64), nullable=True),
        sa.Column(
            "parent_id", sa.Integer, sa.ForeignKey("perturbations.id", ondelete="SET NULL"), nullable=True
        ),
        sa.Column("thumbnail", sa.LargeBinary, nullable=True),
        sa.Column("owner_token_hash", sa.String(64), nullable=False),
        sa.Column("created_at", TZ, nullable=False),
    )
    op.create_index("ix_perturbations_created", "perturbations", ["created_at", "id"])


def downgrade() -> None:
    op.drop_index("ix_perturbations_created", "perturbations")
    op.drop_table("perturbations")
    op.drop_index("ix_models_created", "models")
    op.drop_table("models")
    op.drop_table("generations")
    op.drop_table("evolutions")
