"""The database schema as SQLAlchemy 2 ORM classes.  Knows nothing of HTTP or DEAP."""

from __future__ import annotations

from datetime import datetime, timezone

from sqlalchemy import (
    JSON,
    Boolean,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column


def utcnow() -> datetime:
    return datetime.now(timezone.utc)


class Base(DeclarativeBase):
    pass


class Evolution(Base):
    """One person's run.  ``version`` guards concurrent steps (optimistic locking)."""

    __tablename__ = "evolutions"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    version: Mapped[int] = mapped_column(Integer, nullable=False, default=1)
    generation: Mapped[int] = mapped_column(Integer, nullable=False, default=0)
    params: Mapped[dict] = mapped_column(JSON, nullable=False)
    model_id: Mapped[str | None] = mapped_column(String(64), nullable=True)
    branched_from: Mapped[str | None] = mapped_column(String(64), nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow, nullable=False)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow, nullable=False)


class Generation(Base):
    """Every generation the person saw: its nine, and the engine state to go on from it."""

    __tablename__ = "generations"

    evolution_id: Mapped[str] = mapped_column(
        String(64), ForeignKey("evolutions.id", ondelete="CASCADE"), primary_key=True
    )
    number: Mapped[int] = mapped_column(Integer, primary_key=True)
    shown: Mapped[list] = mapped_column(JSON, nullable=False)
    picks: Mapped[list] = mapped_column(JSON, nullable=False, default=list)
    # zlib-compressed JSON when state_base is NULL; else a delta from generation
    # state_base's state (storage/history.py).  ``shown`` then holds only the ids.
    state: Mapped[bytes] = mapped_column(LargeBinary, nullable=False)
    state_base: Mapped[int | None] = mapped_column(Integer, nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow, nullable=False)


class Model(Base):
    """A public 3D model, stored as three.js JSON."""

    __tablename__ = "models"

    id: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(100), nullable=False)
    geometry: Mapped[str] = mapped_column(Text, nullable=False)  # three.js JSON text
    vertex_count: Mapped[int] = mapped_column(Integer, nullable=False)
    sample: Mapped[bool] = mapped_column(Boolean, nullable=False, default=False)
    owner_token_hash: Mapped[str | None] = mapped_column(String(64), nullable=True)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow, nullable=False)

    # The list's order (samples first, then newest), so a page is an index walk.
    __table_args__ = (Index("ix_models_listing", "sample", "created_at", "id"),)


class Perturbation(Base):
    """A saved deformation in the public gallery.

    Search is a substring match on ``search_text``, served by an index of its trigrams:
    pg_trgm's GIN index on PostgreSQL, and on SQLite the FTS5 table perturbation_search
    (tokenize=trigram), kept in step by triggers.  Both are made in migration 0002 and
    are not ORM objects (see SEARCH_INDEX_OBJECTS).  A migration that recreates this
    table on SQLite (batch mode) must make the triggers again, and migration 0006's
    perturbation_id_floor (the ids never given twice) too.
    """

    __tablename__ = "perturbations"

    id: Mapped[int] = mapped_column(Integer, primary_key=True, autoincrement=True)
    name: Mapped[str] = mapped_column(String(100), nullable=False)
    note: Mapped[str] = mapped_column(String(1000), nullable=False, default="")
    genome: Mapped[dict] = mapped_column(JSON, nullable=False)
    text: Mapped[str] = mapped_column(Text, nullable=False)
    search_text: Mapped[str] = mapped_column(Text, nullable=False)  # case-folded name + note + text
    model_id: Mapped[str | None] = mapped_column(String(64), nullable=True)
    parent_id: Mapped[int | None] = mapped_column(
        Integer, ForeignKey("perturbations.id", ondelete="SET NULL"), nullable=True
    )
    has_thumbnail: Mapped[bool] = mapped_column(Boolean, nullable=False, default=False)
    owner_token_hash: Mapped[str] = mapped_column(String(64), nullable=False)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow, nullable=False)

    __table_args__ = (Index("ix_perturbations_created", "created_at", "id"),)


class Thumbnail(Base):
    """A perturbation's PNG, in a table of its own so that gallery rows stay small
    (on SQLite a blob in the row pushes the columns after it onto overflow pages)."""

    __tablename__ = "perturbation_thumbnails"

    perturbation_id: Mapped[int] = mapped_column(
        Integer, ForeignKey("perturbations.id", ondelete="CASCADE"), primary_key=True
    )
    png: Mapped[bytes] = mapped_column(LargeBinary, nullable=False)


class RateLimitCount(Base):
    """One client's count of writes in the current window of one limit
    (storage/rate_limits.py): in the database, so every worker and host counts alike."""

    __tablename__ = "rate_limit_counts"

    key: Mapped[str] = mapped_column(String(255), primary_key=True)
    hits: Mapped[int] = mapped_column(Integer, nullable=False)
    expires_at: Mapped[float] = mapped_column(Float, nullable=False)  # seconds since the epoch

    __table_args__ = (Index("ix_rate_limit_counts_expiry", "expires_at"),)


class IdFloor(Base):
    """The largest id a table has ever given, where the database itself may give one
    again (SQLite, after the newest row is deleted; migration 0006 keeps it by a trigger)."""

    __tablename__ = "id_floors"

    name: Mapped[str] = mapped_column(String(64), primary_key=True)
    last: Mapped[int] = mapped_column(Integer, nullable=False)


# Database objects of the search index that the ORM does not describe (migration 0002).
SEARCH_INDEX_OBJECTS = frozenset({
    "ix_perturbations_search_trgm",  # PostgreSQL
    "ix_perturbations_search_scan", "perturbation_search", "perturbation_search_data", "perturbation_search_idx",  # SQLite FTS5
    "perturbation_search_content", "perturbation_search_docsize", "perturbation_search_config",
})
