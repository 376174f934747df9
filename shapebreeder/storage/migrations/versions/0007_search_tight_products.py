"""Gallery search text with products and quotients printed tight.

Equations now print `0.3*sin(x) + 1`, not `0.3 * sin(x) + 1` (expr/tree.py). The
search compares a form of the text without spaces around `*` and `/`, for the stored
text and the query alike (storage/perturbations.search_form), so either spelling finds
either; this rewrites the rows stored before, in batches (on SQLite the update trigger
keeps the trigram index). The rule is written out here, not imported: a migration
must do tomorrow what it does today.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-22
"""

import re

import sqlalchemy as sa
from alembic import op

revision = "0007"
down_revision = "0006"
branch_labels = None
depends_on = None

BATCH = 1000
_AROUND_PRODUCTS = re.compile(r"[ \t]*([*/])[ \t]*")  # not across the fields' newlines
_ROWS = sa.table("perturbations", sa.column("id", sa.Integer), sa.column("name", sa.Text),
                 sa.column("note", sa.Text), sa.column("text", sa.Text), sa.column("search_text", sa.Text))


def _rewrite(form) -> None:
    bind = op.get_bind()
    last = -1
    while True:
        rows = bind.execute(sa.select(_ROWS).where(_ROWS.c.id > last).order_by(_ROWS.c.id).limit(BATCH)).all()
        if not rows:
            break
        for row in rows:
            searched = form(f"{row.name}\n{row.note}\n{row.text}".casefold())
            if searched != row.search_text:
                bind.execute(_ROWS.update().where(_ROWS.c.id == row.id).values(search_text=searched))
        last = rows[-1].id


def upgrade() -> None:
    _rewrite(lambda folded: _AROUND_PRODUCTS.sub(r"\1", folded))


def downgrade() -> None:
    # 0004's form. Rows saved since hold the tight text itself, which the old code's
    # spaced queries then miss.
    _rewrite(lambda folded: folded)
