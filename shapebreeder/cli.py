"""Command line: `shapebreeder serve`, `init-db`, `bake`, `shader`."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path


def _database_url(args) -> str:
    from .storage.db import default_url

    return args.database or default_url()


def serve(args) -> int:
    from .api import create_app
    from .storage.db import Database
    from .storage.migrate import upgrade

    url = _database_url(args)
    # Migrate once here, before any worker starts, so workers never race on it.
    upgrade(Database(url))
    print(f"shapebreeder: serving on http://{args.host}:{args.port}/  (database: {url})", flush=True)
    if args.dev:
        app = create_app({"DATABASE_URL": url, "MIGRATE": False})
        app.run(host=args.host, port=args.port, debug=False, threaded=True, use_reloader=False)
        return 0
    from gunicorn.app.base import BaseApplication

    class _Server(BaseApplication):
        def load_config(self):
            self.cfg.set("bind", f"{args.host}:{args.port}")
            self.cfg.set("workers", args.workers)
            self.cfg.set("worker_class", "gthread")
            self.cfg.set("threads", args.threads)
            self.cfg.set("timeout", 180)
            self.cfg.set("accesslog", "-" if args.access_log else None)

        def load(self):
            return create_app({"DATABASE_URL": url, "MIGRATE": False})

    _Server().run()
    return 0


def init_db(args) -> int:
    from .storage.db import Database
    from .storage.migrate import upgrade

    url = _database_url(args)
    upgrade(Database(url))
    print(f"database ready: {url}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="shapebreeder", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    serve_parser = commands.add_parser("serve", help="run the web server")
    serve_parser.add_argument("--host", default=os.environ.get("SHAPEBREEDER_HOST", "127.0.0.1"),
                              help="address to bind (default 127.0.0.1; SHAPEBREEDER_HOST)")
    serve_parser.add_argument("--port", type=int, default=int(os.environ.get("SHAPEBREEDER_PORT", "8000")),
                              help="port (default 8000; SHAPEBREEDER_PORT)")
    serve_parser.add_argument("--database", help="database URL (default SHAPEBREEDER_DATABASE_URL or instance/shapebreeder.sqlite3)")
    serve_parser.add_argument("--workers", type=int, default=int(os.environ.get("SHAPEBREEDER_WORKERS", "2")))
    serve_parser.add_argument("--threads", type=int, default=int(os.environ.get("SHAPEBREEDER_THREADS", "4")))
    serve_parser.add_argument("--access-log", action="store_true")
    serve_parser.add_argument("--dev", action="store_true", help="Flask's development server (single process)")
    serve_parser.set_defaults(run=serve)

    init_parser = commands.add_parser("init-db", help="create or upgrade the database schema")
    init_parser.add_argument("--database")
    init_parser.set_defaults(run=init_db)

    args = parser.parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
