"""Public models: list (keyset pages), get, add, delete."""

from __future__ import annotations

from sqlalchemy import func, select

from .db import Database
from .errors import Conflict, NotFound
from .pages import BadCursor, decode_cursor, encode_cursor
from .tables import Evolution, Model, Perturbation
from .tokens import hash_token, new_id, new_token, token_matches


# Everything but the geometry (megabytes for a sample): a list shows summaries.
_SUMMARY = [c for c in Model.__table__.columns if c.name not in ("geometry", "owner_token_hash")]


def list_page(database: Database, limit: int, cursor: str | None) -> tuple[list, int, str | None]:
    """Samples first, then uploads newest first; ``next`` is an opaque cursor."""
    offset = decode_cursor(cursor)
    if not isinstance(offset, int) or isinstance(offset, bool) or not 0 <= offset <= 10**7:
        raise BadCursor("cursor is not one this server gave out")
    with database.session() as session:
        total = session.scalar(select(func.count()).select_from(Model)) or 0
        query = select(*_SUMMARY).order_by(Model.sample.desc(), Model.created_at.desc(), Model.id.desc())
        rows = list(session.execute(query.offset(offset).limit(limit + 1)))
        next_cursor = encode_cursor(offset + limit) if len(rows) > limit else None
        return rows[:limit], total, next_cursor


def get(database: Database, model_id: str) -> Model:
    with database.session() as session:
        row = session.get(Model, model_id)
        if row is None:
            raise NotFound("model", model_id)
        session.expunge(row)
        return row


def hold(session, model_id: str) -> None:
    """Within a write that puts ``model_id`` to use: NotFound if it is gone, and its
    row held (PostgreSQL: FOR SHARE) so that a delete waits for the write and then
    sees the new user (SQLite's writers take turns anyway).  Found from outside: a
    model deleted while an evolution on it was being created left the evolution
    without its model."""
    found = session.scalar(select(Model.id).where(Model.id == model_id).with_for_update(read=True))
    if found is None:
        raise NotFound("model", model_id)


def add(database: Database, name: str, geometry_text: str, vertex_count: int) -> tuple[Model, str]:
    token = new_token()
    row = Model(id="m" + new_id(12), name=name, geometry=geometry_text, vertex_count=vertex_count,
                sample=False, owner_token_hash=hash_token(token))
    with database.session(write=True) as session:
        session.add(row)
    return row, token


def exists(database: Database, model_id: str) -> bool:
    with database.session() as session:
        return session.scalar(select(Model.id).where(Model.id == model_id)) is not None


def delete(database: Database, model_id: str, token: str | None) -> bool:
    """Delete if ``token`` owns it; False when it does not (samples have no owner).

    A model that an evolution or a gallery entry is on is not deleted (Conflict):
    others' runs and saved shapes would lose the model they deform."""
    with database.session(write=True) as session:
        # Locked first, so that a write putting the model to use (hold) either
        # finishes before the count below or finds the model gone.
        row = session.get(Model, model_id, with_for_update=True)
        if row is None:
            raise NotFound("model", model_id)
        if not token_matches(token, row.owner_token_hash):
            return False
        evolutions = session.scalar(select(func.count()).select_from(Evolution).where(Evolution.model_id == model_id))
        saved = session.scalar(select(func.count()).select_from(Perturbation).where(Perturbation.model_id == model_id))
        if evolutions or saved:
            raise Conflict(f"model {model_id!r} is in use by {evolutions} evolution(s) and {saved} gallery "
                           "entr(y/ies); it stays so that they keep their shape")
        session.delete(row)
        return True
