"""Generations stored as deltas (storage/history.py): each reads back exactly, on
both databases, through the API; old whole rows keep working."""

from __future__ import annotations

import json
import random
import statistics

import pytest
from sqlalchemy import select

from shapebreeder import evolution
from shapebreeder.storage import evolutions as store
from shapebreeder.storage import history
from shapebreeder.storage.db import Database
from shapebreeder.storage.tables import Generation


def _states(steps: int, **params) -> list[dict]:
    rng = random.Random(5)
    state = evolution.start(evolution.Params.from_json({"population": 60, "seed": 9, **params}))
    out = [state.to_json()]
    for _ in range(steps):
        state = evolution.step(evolution.State.from_json(out[-1]), [rng.choice(state.shown_ids)])
        out.append(json.loads(json.dumps(state.to_json())))
    return out


@pytest.mark.parametrize("mode", ["uniform", "axes", "normal"])
def test_every_delta_gives_back_the_state_it_was_made_from(mode):
    states = _states(6, mode=mode)
    whole = [len(store.pack(s)) for s in states]
    for old, new, size in zip(states, states[1:], whole):
        blob = history.encode(old, new)
        assert blob is not None and history.decode(blob, new) == old
        assert len(blob) < size


def test_deltas_written_at_the_earlier_preset_still_read_back(monkeypatch):
    """Deltas stored before the encoder's preset changed (6, now 1) decode as they were."""
    states = _states(2)
    monkeypatch.setattr(history, "_ENCODE", [{**history._ENCODE[0], "preset": 6}])
    earlier = [history.encode(old, new) for old, new in zip(states, states[1:])]
    monkeypatch.undo()
    now = [history.encode(old, new) for old, new in zip(states, states[1:])]
    assert all(blob is not None for blob in earlier + now) and earlier != now
    for blob, old, new in zip(earlier, states, states[1:]):
        assert history.decode(blob, new) == old


def test_a_state_it_cannot_rebuild_is_left_whole():
    old, new = _states(1)
    assert history.encode({**old, "nodes": {"not": "a list"}}, new) is not None  # stored in the delta as it is
    assert history.encode({**old, "nodes": [["sin", "x"]]}, new) is None  # a child that is no index
    with pytest.raises(ValueError):
        history.decode(store.pack(old), new)


def _start(client, **params):
    response = client.post("/api/evolutions", json={"params": params})
    assert response.status_code == 201, response.get_json()
    return response.get_json()


def _rows(app, evolution_id):
    database: Database = app.extensions["shapebreeder.database"]
    with database.session() as session:
        return session.execute(
            select(Generation).where(Generation.evolution_id == evolution_id).order_by(Generation.number)
        ).scalars().all()


def test_every_generation_reads_back_and_branches_as_it_was_shown(app, client):
    body = _start(client, seed=4)  # the default: guided, population 300, the human
    seen = [body]
    rng = random.Random(2)
    for _ in range(8):
        picks = [rng.choice(seen[-1]["shown"])["id"]]
        response = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": picks})
        assert response.status_code == 200, response.get_json()
        seen.append(response.get_json())
    rows = _rows(app, body["id"])
    assert [r.state_base for r in rows] == [n + 1 for n in range(8)] + [None]
    whole = len(rows[-1].state)
    assert statistics.median(len(r.state) for r in rows[:-1]) < whole / 3
    for number, shown in enumerate(seen):
        read = client.get(f"/api/evolutions/{body['id']}/generations/{number}").get_json()
        assert read["shown"] == shown["shown"]
    # A branch from the middle goes on exactly as the original did.
    branch = client.post(f"/api/evolutions/{body['id']}/branches", json={"generation": 3}).get_json()
    assert branch["shown"] == seen[3]["shown"]
    picks = client.get(f"/api/evolutions/{body['id']}/generations/3").get_json()["picks"]
    stepped = client.post(f"/api/evolutions/{branch['id']}/steps", json={"picks": picks}).get_json()
    assert stepped["shown"] == seen[4]["shown"]


def test_seeding_the_current_generation_keeps_the_one_before_readable(app, client):
    body = _start(client, seed=6, population=40)
    stepped = client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": [body["shown"][2]["id"]]}).get_json()
    genome = {"mode": "uniform", "trees": [["sin", "y"]]}
    seeded = client.post(f"/api/evolutions/{body['id']}/seeds", json={"genome": genome})
    assert seeded.status_code == 201, seeded.get_json()
    assert seeded.get_json()["shown"] != stepped["shown"]
    assert client.get(f"/api/evolutions/{body['id']}/generations/0").get_json()["shown"] == body["shown"]
    assert _rows(app, body["id"])[0].state_base == 1


def test_an_evolution_stored_whole_before_deltas_still_steps_and_reads(app, client):
    # As stored before: the whole random.Random state, the nine in full, no state_base.
    state = evolution.start(evolution.Params.from_json({"population": 30, "seed": 1}))
    old = state.to_json()
    old["random"] = dict(zip(("version", "internal", "gauss"), random.Random(1).getstate()))
    old["random"]["internal"] = list(old["random"]["internal"])
    shown = [{"id": i.id, "genome": i.genome.to_json()} for i in state.shown]
    database: Database = app.extensions["shapebreeder.database"]
    params = {**state.params.to_json(), "model_id": "human"}
    record = store.create(database, "old-evolution-0000000001", params, "human", 0, shown, old)
    assert client.get(f"/api/evolutions/{record.id}").status_code == 200
    stepped = client.post(f"/api/evolutions/{record.id}/steps", json={"picks": [shown[0]["id"]]})
    assert stepped.status_code == 200, stepped.get_json()
    first = client.get(f"/api/evolutions/{record.id}/generations/0").get_json()
    assert [i["genome"] for i in first["shown"]] == [i["genome"] for i in shown]
    assert client.post(f"/api/evolutions/{record.id}/branches", json={"generation": 0}).status_code == 201


def test_a_long_history_keeps_a_whole_generation_every_full_every(app, client):
    body = _start(client, seed=8, population=20, fitness="paper")
    seen = [body]
    for k in range(store.FULL_EVERY + 2):
        picks = [seen[-1]["shown"][k % 3]["id"]]
        seen.append(client.post(f"/api/evolutions/{body['id']}/steps", json={"picks": picks}).get_json())
    bases = [r.state_base for r in _rows(app, body["id"])]
    whole = store.FULL_EVERY - 1  # the last before a multiple of FULL_EVERY
    assert bases[whole] is None and bases[-1] is None
    assert all(base == n + 1 for n, base in enumerate(bases[:-1]) if n != whole)
    for number in (0, whole - 1, whole, whole + 1, len(seen) - 1):
        read = client.get(f"/api/evolutions/{body['id']}/generations/{number}").get_json()
        assert read["shown"] == seen[number]["shown"], number
