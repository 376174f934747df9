"""The Flask application factory: one blueprint per resource, errors as problem+json."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from flask import Flask, send_from_directory

from ..storage.db import Database, default_url
from ..storage.migrate import upgrade
from . import docs, evolutions, exports, meta, models, perturbations
from .endpoints import CONVERTERS
from .problems import Problem, register_error_handlers
from .security import register_security, settings_from_environment

STATIC_DIR = Path(__file__).resolve().parent.parent / "static"
MAX_BODY_BYTES = 50 * 1024 * 1024 + 64 * 1024  # a 50 MB model plus its envelope


def work_seconds() -> float:
    """SHAPEBREEDER_WORK_SECONDS: the CPU time, and the wall time, one request's breeding
    may take (default 10)."""
    raw = os.environ.get("SHAPEBREEDER_WORK_SECONDS", "10")
    try:
        seconds = float(raw)
    except ValueError:
        seconds = float("nan")
    if not 0 < seconds < 3600:
        raise ValueError(f"SHAPEBREEDER_WORK_SECONDS must be a number of seconds in (0, 3600), not {raw!r}")
    return seconds


def create_app(test_config: dict[str, Any] | None = None) -> Flask:
    """Make the app; ``test_config`` lays settings over the defaults.

    Settings: DATABASE_URL (default SHAPEBREEDER_DATABASE_URL or a SQLite file under
    ./instance), MIGRATE (run Alembic upgrades at start, default True), and those of
    security.py (CORS_ORIGINS, RATE_LIMIT, RATE_LIMIT_STORAGE, PROXY_HOPS), and
    WORK_SECONDS (work_seconds).  DEBUG is off whatever FLASK_DEBUG says: the
    debugger runs code typed into a page.
    """
    app = Flask(__name__, static_folder=None)
    app.config.update(DATABASE_URL=default_url(), MIGRATE=True, WORK_SECONDS=work_seconds(),
                      MAX_CONTENT_LENGTH=MAX_BODY_BYTES, JSON_SORT_KEYS=False, DEBUG=False,
                      **settings_from_environment())
    if test_config:
        app.config.update(test_config)
    database = Database(app.config["DATABASE_URL"])
    if app.config["MIGRATE"]:
        upgrade(database)
    app.extensions["shapebreeder.database"] = database
    app.url_map.converters.update(CONVERTERS)
    # "/api//health" is a 404 in problem+json, not Werkzeug's HTML redirect.
    app.url_map.merge_slashes = False

    for blueprint in (meta.bp, docs.bp, evolutions.bp, perturbations.bp, models.bp, exports.bp):
        app.register_blueprint(blueprint, url_prefix="/api")
    register_error_handlers(app)
    register_security(app)

    @app.get("/")
    def index():
        if not (STATIC_DIR / "index.html").is_file():
            raise Problem(404, "Not Found", "the front end is not built: run `make build`")
        response = send_from_directory(STATIC_DIR, "index.html")
        response.headers["Cache-Control"] = "no-cache"
        return response

    @app.get("/bench.html")
    def bench_page():
        # The plain three.js page bench/render.py compares the grid with.
        if not (STATIC_DIR / "bench.html").is_file():
            raise Problem(404, "Not Found", "the front end is not built: run `make build`")
        response = send_from_directory(STATIC_DIR, "bench.html")
        response.headers["Cache-Control"] = "no-cache"
        return response

    @app.get("/assets/<path:name>")
    def assets(name: str):
        response = send_from_directory(STATIC_DIR / "assets", name)
        response.headers["Cache-Control"] = "public, max-age=31536000, immutable"
        return response

    return app
