"""A model put to use and deleted at the same moment: one of the two wins whole.

Found from outside: a model deleted while an evolution on it was being created left
an evolution whose model was gone (every later request on it 404ed).  Both orders
are run on SQLite and PostgreSQL with two real connections.
"""

from __future__ import annotations

import threading
import time

import pytest

from shapebreeder.storage import evolutions as store
from shapebreeder.storage import models
from shapebreeder.storage.errors import Conflict, NotFound
from shapebreeder.storage.tables import Evolution, utcnow
from shapebreeder.storage.tokens import new_id

GEOMETRY = '{"type": "BufferGeometry"}'


def _evolution(model_id: str) -> Evolution:
    now = utcnow()
    return Evolution(id=new_id(), version=1, generation=0, params={}, model_id=model_id, branched_from=None,
                     created_at=now, updated_at=now)


def test_a_delete_waits_for_a_write_that_holds_the_model_then_refuses(database):
    model, token = models.add(database, "tetra", GEOMETRY, 4)
    held, outcome = threading.Event(), {}

    def use_it():
        with database.session(write=True) as session:
            models.hold(session, model.id)
            held.set()
            time.sleep(0.5)  # the delete below starts meanwhile and must wait
            session.add(_evolution(model.id))

    writer = threading.Thread(target=use_it)
    writer.start()
    assert held.wait(10)

    try:
        outcome["deleted"] = models.delete(database, model.id, token)
    except Conflict as error:
        outcome["refused"] = str(error)
    writer.join()
    assert "in use by 1 evolution" in outcome.get("refused", ""), outcome
    assert models.exists(database, model.id)


def test_a_write_after_the_delete_finds_the_model_gone_and_writes_nothing(database):
    model, token = models.add(database, "tetra", GEOMETRY, 4)
    assert models.delete(database, model.id, token)
    with pytest.raises(NotFound):
        store.create(database, new_id(), {}, model.id, 0, [], {})
    with database.session() as session:
        assert session.query(Evolution).filter(Evolution.model_id == model.id).count() == 0
