"""Evolutions and their generations: read and write engine state, never lose a step.

The engine state travels as JSON, compressed.  The current generation is stored
whole; when a step moves on, the generation before becomes a delta from the new
one (history.py), and its ``shown`` only the ids (the genomes are in its state),
except every FULL_EVERY generations, so that reading an old generation decodes
a bounded chain.  A step reads the evolution at some
version, computes outside any lock, and writes back only if the version is still the
same (optimistic locking): of two concurrent steps one succeeds and one gets
Conflict, and no generation is lost or duplicated.
"""

from __future__ import annotations

import json
import zlib
from dataclasses import dataclass, replace
from datetime import datetime

from sqlalchemy import and_, bindparam, insert, select, update
from sqlalchemy.exc import IntegrityError

from . import history, models
from .db import Database
from .errors import Conflict, NotFound
from .tables import Evolution, Generation, utcnow

# Generations that stay whole: the last before each multiple of FULL_EVERY.  Reading
# a generation decodes at most FULL_EVERY - 1 deltas (about 8 ms of CPU each at
# population 300); a whole one costs about 5 deltas' bytes.
FULL_EVERY = 16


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
    """``shown`` holds the nine as stored: whole individuals, or (for a generation
    stored as a delta) only their ids, whose genomes are in ``state``."""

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
        if model_id is not None:
            models.hold(session, model_id)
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


_EVOLUTIONS = Evolution.__table__
_GENERATIONS = Generation.__table__
_LOAD = (
    select(_EVOLUTIONS, _GENERATIONS.c.shown, _GENERATIONS.c.state)
    .join(_GENERATIONS, and_(_GENERATIONS.c.evolution_id == _EVOLUTIONS.c.id,
                             _GENERATIONS.c.number == _EVOLUTIONS.c.generation))
    .where(_EVOLUTIONS.c.id == bindparam("e"))
)


def load(database: Database, evolution_id: str) -> EvolutionRecord:
    """The evolution at its current generation, with the engine state (one query)."""
    with database.session() as session:
        row = session.connection().execute(_LOAD, {"e": evolution_id}).first()
        if row is None:
            raise NotFound("evolution", evolution_id)
        return EvolutionRecord(
            row.id, row.version, row.generation, row.params, row.model_id, row.branched_from,
            row.created_at, row.updated_at, row.shown, unpack(row.state),
        )


_CHAIN = (
    select(_GENERATIONS.c.number, _GENERATIONS.c.state, _GENERATIONS.c.state_base)
    .where(_GENERATIONS.c.evolution_id == bindparam("e"), _GENERATIONS.c.number > bindparam("n"))
    .order_by(_GENERATIONS.c.number)
    .limit(bindparam("limit"))
)


def load_generation(database: Database, evolution_id: str, number: int) -> GenerationRecord:
    with database.session() as session:
        if session.get(Evolution, evolution_id) is None:
            raise NotFound("evolution", evolution_id)
        row = session.get(Generation, (evolution_id, number))
        if row is None:
            raise NotFound("generation", number)
        state = _state_of(session.connection(), evolution_id, number, row.state, row.state_base)
        return GenerationRecord(evolution_id, number, row.shown, row.picks, row.created_at, state)


def _state_of(connection, evolution_id: str, number: int, blob: bytes, base: int | None) -> dict:
    """A generation's whole state: its own, or its delta applied down the chain of
    later generations to the first stored whole."""
    deltas = [blob]
    rows: dict[int, tuple[bytes, int | None]] = {}
    after = number
    while base is not None:
        if base not in rows:
            found = connection.execute(_CHAIN, {"e": evolution_id, "n": after, "limit": FULL_EVERY + 1}).all()
            if not found:
                raise NotFound("generation", base)
            rows.update((r.number, (r.state, r.state_base)) for r in found)
            after = found[-1].number
            continue
        blob, base = rows.pop(base)
        deltas.append(blob)
    state = unpack(deltas.pop())
    while deltas:
        state = history.decode(deltas.pop(), state)
    return state


def generation_numbers(database: Database, evolution_id: str) -> list[int]:
    """The numbers of the generations an evolution holds, oldest first (a step of many
    generations keeps only its last; a branch holds its history from the fork on)."""
    with database.session() as session:
        if session.get(Evolution, evolution_id) is None:
            raise NotFound("evolution", evolution_id)
        rows = session.connection().execute(
            select(_GENERATIONS.c.number).where(_GENERATIONS.c.evolution_id == evolution_id).order_by(_GENERATIONS.c.number))
        return [row.number for row in rows]


# Statements with bound parameters, built once: values passed as parameters are not
# walked as SQL expressions (that walk cost more than the SQLite write itself).
_BUMP = (
    update(Evolution.__table__)
    .where(Evolution.id == bindparam("e"), Evolution.version == bindparam("expected"))
    .values(version=bindparam("version"), generation=bindparam("generation"), updated_at=bindparam("now"))
)
_SET_PICKS = (
    update(Generation.__table__)
    .where(Generation.evolution_id == bindparam("e"), Generation.number == bindparam("n"))
    .values(picks=bindparam("picks", type_=Generation.__table__.c.picks.type))
)
_AS_DELTA = (
    update(Generation.__table__)
    .where(Generation.evolution_id == bindparam("e"), Generation.number == bindparam("n"))
    .values(state=bindparam("state"), state_base=bindparam("base"),
            shown=bindparam("shown", type_=Generation.__table__.c.shown.type))
)
_ADD_GENERATION = insert(Generation.__table__)


def _ids(shown: list) -> list:
    return [entry["id"] if isinstance(entry, dict) else entry for entry in shown]


def _bump(session, evolution_id: str, expected_version: int, generation: int, now=None) -> int:
    result = session.connection().execute(
        _BUMP,
        {"e": evolution_id, "expected": expected_version, "version": expected_version + 1,
         "generation": generation, "now": now or utcnow()},
    )
    if result.rowcount != 1:
        raise Conflict("the evolution changed since it was read; reload and try again")
    return expected_version + 1


def advance(
    database: Database,
    record: EvolutionRecord,
    generation: int,
    shown: list,
    picks: list,
    state: dict,
) -> EvolutionRecord:
    """Record a new generation if nobody else moved the evolution since ``record`` was read.

    History is append-only: going on from an earlier generation is a branch (a new
    evolution), so a generation once acknowledged never changes.
    """
    now = utcnow()
    # Outside the transaction: the write lock is held for the writes only.
    delta = None
    if record.generation // FULL_EVERY == generation // FULL_EVERY:
        delta = history.encode(record.state, state)
    try:
        with database.session(write=True) as session:
            version = _bump(session, record.id, record.version, generation, now)
            connection = session.connection()
            connection.execute(_SET_PICKS, {"e": record.id, "n": record.generation, "picks": picks})
            if delta is not None:
                connection.execute(_AS_DELTA, {"e": record.id, "n": record.generation, "state": delta,
                                               "base": generation, "shown": _ids(record.shown)})
            connection.execute(
                _ADD_GENERATION,
                {"evolution_id": record.id, "number": generation, "shown": shown, "picks": [],
                 "state": pack(state), "created_at": now},
            )
    except IntegrityError:
        raise Conflict("the evolution changed since it was read; reload and try again") from None
    return replace(record, version=version, generation=generation, updated_at=now, shown=shown, state=state)


def replace_current(database: Database, record: EvolutionRecord, shown: list, state: dict) -> EvolutionRecord:
    """Replace the current generation's state (e.g. after seeding) if nobody moved the
    evolution since ``record`` was read; return the record as written (not read
    again: a write in between would be reported as this one's).

    The generation before, stored as a delta from the state replaced, becomes one
    from the new state."""
    evolution_id, generation, now = record.id, record.generation, utcnow()
    with database.session(write=True) as session:
        version = _bump(session, evolution_id, record.version, generation, now)
        row = session.get(Generation, (evolution_id, generation))
        if row is None:
            raise NotFound("generation", generation)
        child = session.execute(
            select(Generation).where(Generation.evolution_id == evolution_id, Generation.state_base == generation)
        ).scalars().first()
        if child is not None:
            earlier = history.decode(child.state, _state_of(session.connection(), evolution_id, generation,
                                                            row.state, row.state_base))
            delta = history.encode(earlier, state)
            if delta is None:
                child.state, child.state_base = pack(earlier), None
            else:
                child.state = delta
        row.shown = shown
        row.state = pack(state)
        row.state_base = None
    return replace(record, version=version, shown=shown, state=state, updated_at=now)
