"""The public gallery of saved perturbations: search, keyset pages, thumbnails."""

from __future__ import annotations

from datetime import datetime

from sqlalchemy import and_, func, or_, select

from .db import Database
from .errors import NotFound
from .pages import BadCursor, decode_cursor, encode_cursor
from .tables import Perturbation, utcnow
from .tokens import hash_token, new_token, token_matches


def _escape_like(text: str) -> str:
    return text.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")


def add(
    database: Database,
    name: str,
    note: str,
    genome: dict,
    text: str,
    model_id: str | None,
    parent_id: int | None,
    thumbnail: bytes | None,
) -> tuple[Perturbation, str]:
    token = new_token()
    row = Perturbation(
        name=name, note=note, genome=genome, text=text, search_text=f"{name}\n{note}\n{text}".lower(),
        model_id=model_id, parent_id=parent_id, thumbnail=thumbnail, owner_token_hash=hash_token(token),
        created_at=utcnow(),
    )
    with database.session(write=True) as session:
        if parent_id is not None and session.get(Perturbation, parent_id) is None:
            raise NotFound("perturbation", parent_id)
        session.add(row)
        session.flush()
        session.expunge(row)
    return row, token


def get(database: Database, perturbation_id: int) -> Perturbation:
    with database.session() as session:
        row = session.get(Perturbation, perturbation_id)
        if row is None:
            raise NotFound("perturbation", perturbation_id)
        session.expunge(row)
        return row


def thumbnail(database: Database, perturbation_id: int) -> bytes | None:
    with database.session() as session:
        row = session.execute(
            select(Perturbation.thumbnail).where(Perturbation.id == perturbation_id)
        ).first()
        if row is None:
            raise NotFound("perturbation", perturbation_id)
        return row[0]


def list_page(
    database: Database, q: str, newest_first: bool, limit: int, cursor: str | None
) -> tuple[list[Perturbation], int, str | None]:
    """A page ordered by (created_at, id), resumed from an opaque keyset cursor."""
    columns = [c for c in Perturbation.__table__.columns if c.name not in ("thumbnail", "search_text", "owner_token_hash")]
    conditions = []
    if q.strip():
        conditions.append(Perturbation.search_text.like(f"%{_escape_like(q.strip().lower())}%", escape="\\"))
    count_query = select(func.count()).select_from(Perturbation).where(*conditions)
    key = decode_cursor(cursor, default=None)
    if key is not None:
        try:
            created, ident = datetime.fromisoformat(key[0]), key[1]
        except (TypeError, ValueError, IndexError, KeyError):
            raise BadCursor("cursor is not one this server gave out") from None
        if isinstance(ident, bool) or not isinstance(ident, int) or not 0 <= ident < 2**31:
            raise BadCursor("cursor is not one this server gave out")
        if newest_first:
            conditions.append(or_(Perturbation.created_at < created, and_(Perturbation.created_at == created, Perturbation.id < ident)))
        else:
            conditions.append(or_(Perturbation.created_at > created, and_(Perturbation.created_at == created, Perturbation.id > ident)))
    order = (Perturbation.created_at.desc(), Perturbation.id.desc()) if newest_first else (Perturbation.created_at, Perturbation.id)
    query = select(*columns, Perturbation.thumbnail.isnot(None).label("has_thumbnail")).where(*conditions).order_by(*order).limit(limit + 1)
    with database.session() as session:
        total = session.scalar(count_query) or 0
        rows = list(session.execute(query))
    page = rows[:limit]
    next_cursor = None
    if len(rows) > limit:
        last = page[-1]
        next_cursor = encode_cursor([last.created_at.isoformat(), last.id])
    return page, total, next_cursor


def delete(database: Database, perturbation_id: int, token: str | None) -> bool:
    with database.session(write=True) as session:
        row = session.get(Perturbation, perturbation_id)
        if row is None:
            raise NotFound("perturbation", perturbation_id)
        if not token_matches(token, row.owner_token_hash):
            return False
        session.delete(row)
        return True
