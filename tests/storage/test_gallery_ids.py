"""A gallery id is never given twice, not even after the newest entry is deleted
(SQLite gave it again: links, seeds, exports and the immutable thumbnail then named
someone else's entry; found from outside).  On SQLite and on PostgreSQL."""

from __future__ import annotations

from sqlalchemy import delete

from shapebreeder.storage import perturbations
from shapebreeder.storage.tables import Perturbation

GENOME = {"mode": "uniform", "trees": ["x"]}


def _add(database, name: str):
    row, token = perturbations.add(database, name, "", GENOME, "x", None, None, b"\x89PNG-" + name.encode())
    return row.id, token


def test_the_newest_entry_deleted_leaves_its_id_unused(database):
    first, _ = _add(database, "first")
    newest, token = _add(database, "newest")
    assert perturbations.delete(database, newest, token)
    again, _ = _add(database, "again")
    assert again > newest > first
    assert perturbations.thumbnail(database, again) == b"\x89PNG-again"


def test_rows_deleted_in_sql_leave_their_ids_unused_too(database):
    ids = [_add(database, f"n{k}")[0] for k in range(3)]
    with database.session(write=True) as session:  # an operator's clean-up, not the API
        session.execute(delete(Perturbation).where(Perturbation.id.in_(ids[1:])))
    assert _add(database, "after")[0] > ids[-1]
