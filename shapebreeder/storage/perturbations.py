"""The public gallery of saved perturbations: search, keyset pages, thumbnails.

Counting matches is capped: a list says how many up to TOTAL_CAP, and "more" past it,
so no request counts a hundred thousand rows.  A search first asks the trigram index
(see tables.Perturbation) for up to TOTAL_CAP + 1 matching ids.  That probe is the
capped count, and it picks the plan: a rare term's few ids are sorted directly; a
common term is found by walking the (created_at, id) index, where matches are dense.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from datetime import datetime, timedelta

from sqlalchemy import func, literal, select, text, tuple_

from . import models
from .db import Database
from .errors import NotFound
from .pages import BadCursor, decode_cursor, encode_cursor
from .tables import IdFloor, Perturbation, Thumbnail, utcnow
from .tokens import delete_owned, hash_token, new_token

TOTAL_CAP = 1000
MIN_INDEXED_LENGTH = 3  # a trigram index cannot answer shorter substrings


@dataclass(frozen=True)
class Page:
    rows: list
    total: int  # at most TOTAL_CAP
    total_is_exact: bool
    next: str | None


def _escape_like(text_: str) -> str:
    return text_.replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_")


_AROUND_PRODUCTS = re.compile(r"[ \t]*([*/])[ \t]*")  # not across the fields' newlines


def search_form(text: str) -> str:
    """What a search compares, for the stored text and the query alike: case-folded,
    products and quotients without spaces, so "sin(y * t)" finds "sin(y*t)" as the
    equations print now, and the other way round (migration 0007 rewrote the rows
    saved before)."""
    return _AROUND_PRODUCTS.sub(r"\1", text.casefold())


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
        name=name, note=note, genome=genome, text=text, search_text=search_form(f"{name}\n{note}\n{text}"),
        model_id=model_id, parent_id=parent_id, has_thumbnail=thumbnail is not None,
        owner_token_hash=hash_token(token), created_at=utcnow(),
    )
    with database.session(write=True) as session:
        if model_id is not None:
            models.hold(session, model_id)
        if parent_id is not None and session.get(Perturbation, parent_id) is None:
            raise NotFound("perturbation", parent_id)
        if database.is_sqlite:
            # Past every id given before, deleted ones too (migration 0006): SQLite alone
            # would give the newest deleted entry's id again.  Writers hold the lock here.
            floor = session.scalar(select(IdFloor.last).where(IdFloor.name == "perturbations")) or 0
            row.id = max(floor, session.scalar(select(func.max(Perturbation.id))) or 0) + 1
        session.add(row)
        session.flush()
        if thumbnail is not None:
            session.add(Thumbnail(perturbation_id=row.id, png=thumbnail))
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
            select(Perturbation.id, Thumbnail.png)
            .outerjoin(Thumbnail, Thumbnail.perturbation_id == Perturbation.id)
            .where(Perturbation.id == perturbation_id)
        ).first()
        if row is None:
            raise NotFound("perturbation", perturbation_id)
        return row.png


_LISTED = [c for c in Perturbation.__table__.columns if c.name not in ("search_text", "owner_token_hash")]


def _has_search_index(database: Database, session) -> bool:
    if not database.is_sqlite:
        return False  # PostgreSQL's planner picks the trigram index by itself
    cached = getattr(database, "_sqlite_search_index", None)
    if cached is None:
        cached = session.execute(
            text("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'perturbation_search'")
        ).first() is not None
        database._sqlite_search_index = cached  # type: ignore[attr-defined]
    return cached


def _contains(database: Database, needle: str):
    """search_text contains ``needle``, said so that the database can use its index."""
    if len(needle) >= MIN_INDEXED_LENGTH:
        return Perturbation.search_text.like(f"%{_escape_like(needle)}%", escape="\\")
    # Trigrams cannot answer a shorter needle, and PostgreSQL would still walk the
    # whole GIN index for a LIKE: strpos/instr, which no index serves, make it scan.
    position = func.instr if database.is_sqlite else func.strpos
    return position(Perturbation.search_text, needle) > 0


def _probe(database: Database, session, needle: str) -> list[int]:
    """Up to TOTAL_CAP + 1 ids whose search text contains ``needle``."""
    plain = len(needle) >= MIN_INDEXED_LENGTH and not any(c in needle for c in "%_\\")
    if plain and _has_search_index(database, session):
        statement = text("SELECT rowid FROM perturbation_search WHERE search_text LIKE :pattern LIMIT :n")
        return list(session.scalars(statement, {"pattern": f"%{needle}%", "n": TOTAL_CAP + 1}))
    query = select(Perturbation.id).where(_contains(database, needle)).limit(TOTAL_CAP + 1)
    return list(session.scalars(query))


def list_page(database: Database, q: str, newest_first: bool, limit: int, cursor: str | None) -> Page:
    """A page ordered by (created_at, id), resumed from an opaque keyset cursor."""
    conditions = []
    key = decode_cursor(cursor, default=None)
    if key is not None:
        try:
            created, ident = datetime.fromisoformat(key[0]), key[1]
        except (TypeError, ValueError, IndexError, KeyError):
            raise BadCursor("cursor is not one this server gave out") from None
        if isinstance(ident, bool) or not isinstance(ident, int) or not 0 <= ident < 2**31:
            raise BadCursor("cursor is not one this server gave out")
        # The server gives out UTC (naive from SQLite); another offset was read as UTC
        # by SQLite and converted by PostgreSQL, so the two paged it apart (found from outside).
        if created.utcoffset() not in (None, timedelta(0)) or len(key) != 2:
            raise BadCursor("cursor is not one this server gave out")
        # A row-value comparison, which both databases answer by seeking in the
        # (created_at, id) index; the spelled-out OR form is scanned from the start.
        position = tuple_(Perturbation.created_at, Perturbation.id)
        after = tuple_(literal(created, Perturbation.created_at.type), literal(ident))
        conditions.append(position < after if newest_first else position > after)
    order = ((Perturbation.created_at.desc(), Perturbation.id.desc()) if newest_first
             else (Perturbation.created_at, Perturbation.id))
    needle = search_form(q.strip())
    with database.session() as session:
        if needle:
            ids = _probe(database, session, needle)
            if not ids:
                return Page([], 0, True, None)
            if len(ids) <= TOTAL_CAP:  # rare: sort the few matches
                conditions.append(Perturbation.id.in_(ids))
            else:  # common: walk the created index, matches are dense
                conditions.append(_contains(database, needle))
            matches = len(ids)
        else:
            capped = select(Perturbation.id).limit(TOTAL_CAP + 1).subquery()
            matches = session.scalar(select(func.count()).select_from(capped)) or 0
        query = select(*_LISTED).where(*conditions).order_by(*order).limit(limit + 1)
        rows = list(session.execute(query))
    page = rows[:limit]
    next_cursor = None
    if len(rows) > limit:
        last = page[-1]
        next_cursor = encode_cursor([last.created_at.isoformat(), last.id])
    return Page(page, min(matches, TOTAL_CAP), matches <= TOTAL_CAP, next_cursor)


def delete(database: Database, perturbation_id: int, token: str | None) -> bool:
    return delete_owned(database, Perturbation, "perturbation", perturbation_id, token)
