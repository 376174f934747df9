"""Evolutions and their generations: read and write engine state, never lose a step.

The engine state travels as JSON, compressed.  A step reads the evolution at some
version, computes outside any lock, and writes back only if the version is still the
same (optimistic locking): of two concurrent steps one succeeds and one gets
Conflict, and no generation is lost or duplicated.
"""

from __future__ import annotations

import json
import zlib
from dataclasses import dataclass
from datetime import datetime

from sqlalchemy import update
from sqlalchemy.exc import IntegrityError

from .db import Database
from .errors import Conflict, NotFound
from .tables import Evolution, Generation, utcnow


def pack(state: dict) -> bytes:
    return zlib.compress(json.dumps(state, separators=(",", ":")).encode(), 3)


def unpack(blob: bytes) -> dict:
    return json.loads(zlib.decompress(blob))


@dataclass(frozen=True)
class EvolutionRecord:
    id: str
    version: int
    generation: int
    params: dict
    model_id: str | None
    branched_from: str | None
    created_at: datetime
    updated_at: datetime
    shown: list
    state: dict


@dataclass(frozen=True)
class GenerationRecord:
    evolution_id: str
    number: int
    shown: list
    picks: list
    created_at: datetime
    state: dict


def create(
    database: Database,
    evolution_id: str,
    params: dict,
    model_id: str | None,
    generation: int,
    shown: list,
    state: dict,
    branched_from: str | None = None,
) -> EvolutionRecord:
    now = utcnow()
    with database.session(write=True) as session:
        session.add(
            Evolution(
                id=evolution_id,
                version=1,
                generation=generation,
                params=params,
                model_id=model_id,
                branched_from=branched_from,
                created_at=now,
                updated_at=now,
            )
        )
        session.flush()
        session.add(Generation(evolution_id=evolution_id, number=generation, shown=shown, picks=[], state=pack(state), created_at=now))
    return EvolutionRecord(evolution_id, 1, generation, params, model_id, branched_from, now, now, shown, state)


def load(database: Database, evolution_id: str) -> EvolutionRecord:
    """The evolution at its current generation, with the engine state."""
    with database.session() as session:
        row = session.get(Evolution, evolution_id)
        if row is None:
            raise NotFound("evolution", evolution_id)
        current = session.get(Generation, (evolution_id, row.generation))
        if current is None:  # cannot happen: written in the same transaction as the row
            raise NotFound("generation", row.generation)
        return EvolutionRecord(
            row.id, row.version, row.generation, row.params, row.model_id, row.branched_from,
            row.created_at, row.updated_at, current.shown, unpack(current.state),
        )


def load_generation(database: Database, evolution_id: str, number: int) -> GenerationRecord:
    with database.session() as session:
        if session.get(Evolution, evolution_id) is None:
            raise NotFound("evolution", evolution_id)
        row = session.get(Generation, (evolution_id, number))
        if row is None:
            raise NotFound("generation", number)
        return GenerationRecord(evolution_id, number, row.shown, row.picks, row.created_at, unpack(row.state))


def _bump(session, evolution_id: str, expected_version: int, generation: int) -> int:
    result = session.execute(
        update(Evolution)
        .where(Evolution.id == evolution_id, Evolution.version == expected_version)
        .values(version=expected_version + 1, generation=generation, updated_at=utcnow())
    )
    if result.rowcount != 1:
        raise Conflict("the evolution changed since it was read; reload and try again")
    return expected_version + 1


def advance(
    database: Database,
    evolution_id: str,
    expected_version: int,
    from_generation: int,
    generation: int,
    shown: list,
    picks: list,
    state: dict,
) -> int:
    """Record a new generation if nobody else moved the evolution; return the new version.

    History is append-only: going on from an earlier generation is a branch (a new
    evolution), so a generation once acknowledged never changes.
    """
    try:
        with database.session(write=True) as session:
            version = _bump(session, evolution_id, expected_version, generation)
            previous = session.get(Generation, (evolution_id, from_generation))
            if previous is not None:
                previous.picks = picks
            session.add(Generation(evolution_id=evolution_id, number=generation, shown=shown, picks=[], state=pack(state)))
        return version
    except IntegrityError:
        raise Conflict("the evolution changed since it was read; reload and try again") from None


def replace_current(
    database: Database, evolution_id: str, expected_version: int, generation: int, shown: list, state: dict
) -> int:
    """Replace the current generation's state (e.g. after seeding); return the new version."""
    with database.session(write=True) as session:
        version = _bump(session, evolution_id, expected_version, generation)
        row = session.get(Generation, (evolution_id, generation))
        if row is None:
            raise NotFound("generation", generation)
        row.shown = shown
        row.state = pack(state)
    return version
