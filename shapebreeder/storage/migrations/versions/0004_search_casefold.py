"""Gallery search text case-folded, not lower-cased.

``str.lower`` leaves "ß" and a final "ς" as they are, so a search for "strasse" did not
find "Straße", nor "σασ" find "ΣΑΣ" (found from outside).  Both the stored search text
and the query are now ``casefold``-ed (storage/perturbations.py); this rewrites the
rows stored before, in batches (on SQLite the update trigger keeps the trigram index).

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-22
"""

import sqlalchemy as sa
from alembic import op

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None

BATCH = 1000
_ROWS = sa.table("perturbations", sa.column("id", sa.Integer), sa.column("name", sa.Text),
                 sa.column("note", sa.Text), sa.column("text", sa.Text), sa.column("search_text", sa.Text))


def upgrade() -> None:
    bind = op.get_bind()
    last = -1
    while True:
        rows = bind.execute(sa.select(_ROWS).where(_ROWS.c.id > last).order_by(_ROWS.c.id).limit(BATCH)).all()
        if not rows:
            break
        for row in rows:
            folded = f"{row.name}\n{row.note}\n{row.text}".casefold()
            if folded != row.search_text:
                bind.execute(_ROWS.update().where(_ROWS.c.id == row.id).values(search_text=folded))
        last = rows[-1].id


def downgrade() -> None:
    pass  # case-folded text still finds what lower-cased text found, except ß and ς
