"""Gallery search through the trigram index gives what a plain LIKE scan gives, on both
paths (rare terms sorted directly, common ones walked in order), with a capped total;
migration 0002 carries old thumbnails and rows over."""

from __future__ import annotations

from alembic import command
from sqlalchemy import select, text

from shapebreeder.storage import perturbations as store
from shapebreeder.storage.db import Database
from shapebreeder.storage.migrate import alembic_config, upgrade
from shapebreeder.storage.tables import Perturbation

GENOME = {"mode": "uniform", "trees": ["x"]}
NAMES = ["sine wave", "Sinister knot", "cosine bloom", "wave_2", "100% wave", "back\\slash", "crème brûlée",
         "ΣΙΝ", "spiral", "spiral arm", "tiny", "ab", "x"]
QUERIES = ["sin", "SIN", "wave", "e_2", "_", "%", "100%", "\\", "brûl", "σιν", "spiral", "ral a", "zzz", "a", "ab",
           "x", "in", "e b", "wave\n"]


def test_either_spacing_of_a_product_finds_either_and_rows_stored_spaced_are_rewritten(database_url):
    # Equations print `0.3*sin(x)` since 0007; entries saved before read `0.3 * sin(x)`.
    database = _upgraded_from(database_url, "0006", "old", "0.3 * sin(x) / y", "old\n\n0.3 * sin(x) / y")
    new, _ = store.add(database, "new", "", GENOME, "0.3*sin(x)/z", None, None, None)
    for q in ("0.3 * sin(x)", "0.3*sin(x)", "0.3 *sin(X)", "sin(x) /"):
        assert sorted(r.name for r in store.list_page(database, q, True, 10, None).rows) == ["new", "old"], q
    assert [r.name for r in store.list_page(database, "sin(x) / y", True, 10, None).rows] == ["old"]
    assert [r.id for r in store.list_page(database, "x)/z", True, 10, None).rows] == [new.id]
    database.dispose()


def _fill(database: Database) -> None:
    for i, name in enumerate(NAMES * 3):
        store.add(database, f"{name} {i}", "" if i % 2 else "a note", GENOME, "x", None, None, b"\x89PNG" if i % 4 == 0 else None)


def _plain_like(database: Database, q: str) -> list[int]:
    needle = store.search_form(q.strip())
    with database.session() as session:
        rows = session.scalars(select(Perturbation.id).where(
            Perturbation.search_text.like(f"%{store._escape_like(needle)}%", escape="\\"))
            .order_by(Perturbation.created_at.desc(), Perturbation.id.desc()))
        return list(rows)


def _all_pages(database: Database, q: str, limit: int = 4) -> list[int]:
    seen, cursor = [], None
    while True:
        page = store.list_page(database, q, True, limit, cursor)
        seen += [row.id for row in page.rows]
        if page.next is None:
            return seen
        cursor = page.next


def test_search_index_exists(database_url):
    database = Database(database_url)
    upgrade(database)
    with database.engine.connect() as connection:
        if database.is_sqlite:
            found = connection.execute(text("SELECT name FROM sqlite_master WHERE name = 'perturbation_search'")).first()
        else:
            found = connection.execute(text("SELECT indexname FROM pg_indexes WHERE indexname = 'ix_perturbations_search_trgm'")).first()
    assert found is not None
    database.dispose()


def test_search_matches_a_plain_scan_on_both_paths(database_url, monkeypatch):
    database = Database(database_url)
    upgrade(database)
    _fill(database)
    for cap in (1000, 2):  # 2: most terms take the "common" path
        monkeypatch.setattr(store, "TOTAL_CAP", cap)
        for q in QUERIES:
            expected = _plain_like(database, q)
            assert _all_pages(database, q) == expected, (cap, q)
            page = store.list_page(database, q, True, 24, None)
            assert page.total == min(len(expected), cap) and page.total_is_exact == (len(expected) <= cap), (cap, q)
    database.dispose()


def test_deleted_and_unlisted_rows_leave_the_index(database_url):
    database = Database(database_url)
    upgrade(database)
    row, token = store.add(database, "ephemeral quokka", "", GENOME, "x", None, None, b"\x89PNG")
    assert [r.id for r in store.list_page(database, "quokka", True, 10, None).rows] == [row.id]
    assert store.delete(database, row.id, token)
    assert store.list_page(database, "quokka", True, 10, None).rows == []
    with database.engine.connect() as connection:
        assert connection.execute(text("SELECT count(*) FROM perturbation_thumbnails")).scalar() == 0
    database.dispose()


def test_unfiltered_total_is_capped(database_url, monkeypatch):
    database = Database(database_url)
    upgrade(database)
    _fill(database)
    monkeypatch.setattr(store, "TOTAL_CAP", 10)
    page = store.list_page(database, "", True, 5, None)
    assert (page.total, page.total_is_exact, len(page.rows)) == (10, False, 5)
    monkeypatch.setattr(store, "TOTAL_CAP", 1000)
    assert store.list_page(database, "", True, 5, None).total == 3 * len(NAMES)
    database.dispose()


def _at_revision(database_url: str, revision: str) -> Database:
    """A database migrated only as far as ``revision``, to store rows as its code did."""
    database = Database(database_url)
    config = alembic_config()
    with database.engine.begin() as connection:
        config.attributes["connection"] = connection
        command.upgrade(config, revision)
    return database


def _upgraded_from(database_url: str, revision: str, name: str, equation: str, searched: str) -> Database:
    """A database with one row stored as ``revision``'s code stored it, then upgraded."""
    database = _at_revision(database_url, revision)
    with database.engine.begin() as connection:
        connection.execute(text("INSERT INTO perturbations (name, note, genome, text, search_text, model_id, "
                                "has_thumbnail, owner_token_hash, created_at) VALUES (:name, '', '{}', :equation, "
                                ":searched, NULL, false, 'h', '2026-01-01')"),
                           {"name": name, "equation": equation, "searched": searched})
    upgrade(database)
    return database


def test_migration_0002_carries_thumbnails_and_search_over(database_url):
    database = _at_revision(database_url, "0001")
    with database.engine.begin() as connection:
        connection.execute(text(
            "INSERT INTO perturbations (name, note, genome, text, search_text, owner_token_hash, created_at, thumbnail) "
            "VALUES ('old wombat', '', '{\"mode\": \"uniform\", \"trees\": [\"x\"]}', 'x', 'old wombat\n\nx', 'h', "
            ":now, :png)"), {"now": "2026-01-01 00:00:00+00:00", "png": b"\x89PNG old"})
    upgrade(database)
    page = store.list_page(database, "wombat", True, 10, None)
    assert len(page.rows) == 1 and page.rows[0].has_thumbnail
    assert store.thumbnail(database, page.rows[0].id) == b"\x89PNG old"
    database.dispose()


def test_pages_cross_ties_in_created_at(database_url):
    from datetime import datetime, timezone

    from sqlalchemy import insert

    database = Database(database_url)
    upgrade(database)
    moments = [datetime(2026, 1, 1, tzinfo=timezone.utc), datetime(2026, 1, 2, tzinfo=timezone.utc)]
    with database.engine.begin() as connection:
        connection.execute(insert(Perturbation.__table__), [
            {"name": f"tie {i}", "note": "", "genome": GENOME, "text": "x", "search_text": f"tie {i}",
             "has_thumbnail": False, "owner_token_hash": "h", "created_at": moments[i % 2]} for i in range(9)])
    for newest_first in (True, False):
        with database.session() as session:
            order = (Perturbation.created_at.desc(), Perturbation.id.desc()) if newest_first else \
                (Perturbation.created_at, Perturbation.id)
            expected = list(session.scalars(select(Perturbation.id).order_by(*order)))
        for q in ("", "tie"):
            seen, cursor = [], None
            while True:
                page = store.list_page(database, q, newest_first, 2, cursor)
                seen += [row.id for row in page.rows]
                if page.next is None:
                    break
                cursor = page.next
            assert seen == expected, (newest_first, q)
    database.dispose()


def test_search_is_case_folded_and_rows_stored_lower_cased_are_folded_on_upgrade(database_url):
    # str.lower keeps "ß" and a final "ς": "strasse" did not find "Straße" (found from outside).
    database = _upgraded_from(database_url, "0003", "Große Straße", "x", "große straße\n\nx")
    new, _ = store.add(database, "ΣΑΣ", "", GENOME, "x", None, None, None)
    assert [r.name for r in store.list_page(database, "strasse", True, 10, None).rows] == ["Große Straße"]
    assert [r.name for r in store.list_page(database, "GROSSE", True, 10, None).rows] == ["Große Straße"]
    assert [r.id for r in store.list_page(database, "σασ", True, 10, None).rows] == [new.id]
    database.dispose()
