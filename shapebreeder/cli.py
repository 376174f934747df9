"""Command line: `shapebreeder serve`, `init-db`, `bake`, `shader`."""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path


def _database_url(args) -> str:
    from .storage.db import default_url

    return args.database or default_url()


def gunicorn_settings(args) -> dict:
    """What `serve` hands gunicorn: the address it was told (127.0.0.1 by default)."""
    return {
        "bind": f"{args.host}:{args.port}",
        "workers": args.workers,
        "worker_class": "gthread",
        "threads": args.threads,
        "timeout": 180,
        "graceful_timeout": 30,
        "accesslog": "-" if args.access_log else None,
        # Request line and headers stay at gunicorn's limits; the body limit is Flask's
        # MAX_CONTENT_LENGTH, checked before the body is read.
        "limit_request_line": 8190,
    }


def app_settings(url: str) -> dict:
    # DEBUG is never on when serving: Werkzeug's debugger runs code typed into a page.
    return {"DATABASE_URL": url, "MIGRATE": False, "DEBUG": False}


def serve(args) -> int:
    from .api import create_app
    from .storage.db import Database
    from .storage.migrate import upgrade

    url = _database_url(args)
    # Migrate once here, before any worker starts, so workers never race on it.
    upgrade(Database(url))
    print(f"shapebreeder: serving on http://{args.host}:{args.port}/  (database: {_redacted(url)})", flush=True)
    if args.dev:
        app = create_app(app_settings(url))
        app.run(host=args.host, port=args.port, debug=False, threaded=True, use_reloader=False)
        return 0
    from gunicorn.app.base import BaseApplication

    class _Server(BaseApplication):
        def load_config(self):
            for name, value in gunicorn_settings(args).items():
                self.cfg.set(name, value)

        def load(self):
            return create_app(app_settings(url))

    _Server().run()
    return 0


def _redacted(url: str) -> str:
    """The URL without its password, for logs."""
    from sqlalchemy.engine import make_url

    try:
        return make_url(url).render_as_string(hide_password=True)
    except Exception:  # noqa: BLE001 - a log line must not fail the start
        return "(database URL)"


def init_db(args) -> int:
    from .storage.db import Database
    from .storage.migrate import upgrade

    url = _database_url(args)
    upgrade(Database(url))
    print(f"database ready: {_redacted(url)}")
    return 0


# What the API takes in one body: a file past it is not a model or a genome (found
# from outside: --model /dev/zero read until the machine ran out of memory).
MAX_INPUT_BYTES = 50 * 1024 * 1024


def _read_json(path: Path, option: str):
    """A JSON file's content, or SystemExit saying what is wrong with the file."""
    if not path.is_file():
        raise SystemExit(f"{option}: {str(path)!r} is not a file")
    if path.stat().st_size > MAX_INPUT_BYTES:
        raise SystemExit(f"{option}: {str(path)!r} is larger than {MAX_INPUT_BYTES // 2**20} MiB")
    with path.open("rb") as handle:
        data = handle.read(MAX_INPUT_BYTES + 1)
    if len(data) > MAX_INPUT_BYTES:
        raise SystemExit(f"{option}: {str(path)!r} is larger than {MAX_INPUT_BYTES // 2**20} MiB")
    try:
        return json.loads(data.decode("utf-8"))
    except UnicodeDecodeError:
        raise SystemExit(f"{option}: {str(path)!r} is not UTF-8 text") from None
    except RecursionError:
        raise SystemExit(f"{option}: {str(path)!r} is JSON nested too deeply") from None
    except ValueError as error:
        raise SystemExit(f"{option}: {str(path)!r} is not JSON ({str(error)[:120]})") from None


def _load_model(spec: str):
    """A three.js JSON model file, refused as the API refuses an upload (meshes.py)."""
    from .meshes import parse_model, require_surface

    mesh = parse_model(_read_json(Path(spec), "--model"))
    require_surface(mesh)
    return mesh


def _load_genome(spec: str, database_url: str):
    """A genome from a JSON file (a genome, or a saved perturbation) or a perturbation id."""
    from .expr.tree import validate_genome

    path = Path(spec)
    if path.exists() or not spec.isdigit():
        if not path.exists():
            raise SystemExit(f"--perturbation: {spec!r} is neither a file nor a perturbation id")
        raw = _read_json(path, "--perturbation")
        return validate_genome(raw.get("genome", raw) if isinstance(raw, dict) else raw)
    from .storage import perturbations
    from .storage.db import Database, normalise_url
    from .storage.errors import NotFound

    url = normalise_url(database_url)
    # A lookup must not create a database (an empty one, and its directory) on the way.
    if url.startswith("sqlite:///") and not Path(url.removeprefix("sqlite:///")).is_file():
        raise SystemExit(f"no database at {url.removeprefix('sqlite:///')!r}: give --database, or run "
                         "`shapebreeder init-db` there first")
    try:
        return validate_genome(perturbations.get(Database(url), int(spec)).genome)
    except NotFound as error:
        raise SystemExit(str(error)) from None


def _writable(output: str) -> None:
    """Refuse an output path before the work, not after it."""
    if output == "-":
        return
    path = Path(output)
    if path.is_dir():
        raise SystemExit(f"-o: {output!r} is a directory")
    if not path.parent.is_dir():
        raise SystemExit(f"-o: no directory {str(path.parent)!r}")


def _write(output: str, data: bytes) -> None:
    """Whole or not at all: written beside the destination, then renamed over it, so a
    failed write (a full disk, a file size limit) leaves no cut file behind."""
    if output == "-":
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    path = Path(output)
    if path.exists() and not path.is_file():  # /dev/null, a FIFO: write in place
        path.write_bytes(data)
        return
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def bake_command(args) -> int:
    from .export import FORMATS, InvalidExport
    from .export.files import export_file
    from .meshes import parse_model

    _writable(args.output)
    genome = _load_genome(args.perturbation, _database_url(args))
    suffix = "" if args.output == "-" else Path(args.output).suffix.lstrip(".").lower()
    fmt = "glb-animation" if args.animation else (args.format or suffix or "glb")
    if fmt not in FORMATS:
        raise SystemExit(f"unknown format {fmt!r}; use one of {', '.join(f for f in FORMATS if f != 'glb-animation')}"
                         " or --animation")
    mesh = _load_model(args.model)
    try:
        exported = export_file(genome, mesh, fmt, t=args.t, amplitude=args.amplitude, frames=args.frames,
                               size_mm=args.size_mm)
    except InvalidExport as error:
        raise SystemExit(str(error)) from None
    if suffix and suffix != exported.extension.lstrip(".") and not (fmt == "glb-animation" and suffix == "glb"):
        print(f"note: {args.output} holds {fmt}, not what its name says", file=sys.stderr)
    _write(args.output, exported.data)
    facts = "".join(f", {name.lower()} {value}" for name, value in exported.facts.items())
    when = "one loop, t -10..10" if fmt == "glb-animation" else f"t={args.t}"
    print(f"wrote {args.output} ({len(exported.data):,} bytes, {mesh.vertex_count} vertices, {when}{facts})",
          file=sys.stderr if args.output == "-" else sys.stdout)
    return 0


def shader_command(args) -> int:
    from .expr import glsl

    from .expr.simplify import simplify_genome

    genome = simplify_genome(_load_genome(args.perturbation, _database_url(args)))  # exactly the same shape, shorter
    if args.target in ("unity", "unreal"):
        from .expr import hlsl
        from .meshes import normalisation

        # The snippet carries the model's normalisation; without a model it assumes one
        # already in shapebreeder units (a GLB or OBJ baked by `shapebreeder bake`).
        norm = hlsl.Normalisation()
        if args.model:
            norm = hlsl.Normalisation(*normalisation(_load_model(args.model)))
        make = hlsl.unity_custom_function if args.target == "unity" else hlsl.unreal_custom_node
        code = make(genome, norm)
    else:
        code = glsl.TARGETS[args.target](genome)
        if args.model and args.target != "three":  # three's snippet works in shapebreeder units
            from .meshes import normalisation

            code = glsl.with_model_units(code, *normalisation(_load_model(args.model)))
    if args.output and args.output != "-":
        _writable(args.output)
        _write(args.output, code.encode())
    else:
        sys.stdout.write(code)
    return 0


def _at_least_one(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, not {value}")
    return value


def _port(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number") from None
    if not 1 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 1..65535, not {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="shapebreeder", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    serve_parser = commands.add_parser("serve", help="run the web server")
    serve_parser.add_argument("--host", default=os.environ.get("SHAPEBREEDER_HOST", "127.0.0.1"),
                              help="address to bind (default 127.0.0.1; SHAPEBREEDER_HOST)")
    serve_parser.add_argument("--port", type=_port, default=os.environ.get("SHAPEBREEDER_PORT", "8000"),
                              help="port (default 8000; SHAPEBREEDER_PORT)")
    serve_parser.add_argument("--database", help="database URL (default SHAPEBREEDER_DATABASE_URL or instance/shapebreeder.sqlite3)")
    serve_parser.add_argument("--workers", type=_at_least_one, default=os.environ.get("SHAPEBREEDER_WORKERS", "2"))
    serve_parser.add_argument("--threads", type=_at_least_one, default=os.environ.get("SHAPEBREEDER_THREADS", "4"))
    serve_parser.add_argument("--access-log", action="store_true")
    serve_parser.add_argument("--dev", action="store_true", help="Flask's development server (single process)")
    serve_parser.set_defaults(run=serve)

    init_parser = commands.add_parser("init-db", help="create or upgrade the database schema")
    init_parser.add_argument("--database")
    init_parser.set_defaults(run=init_db)

    bake_parser = commands.add_parser("bake", help="bake a perturbation onto a model (three.js JSON) at time t, "
                                                  "or one loop of it (--animation)")
    bake_parser.add_argument("--perturbation", required=True, help="a saved perturbation's id, or a .json file")
    bake_parser.add_argument("--model", required=True, help="a three.js JSON model file")
    bake_parser.add_argument("--t", type=float, default=0.0, help="time in seconds")
    bake_parser.add_argument("--amplitude", type=float, default=1.0)
    bake_parser.add_argument("--format", choices=["glb", "obj", "json", "stl", "3mf"],
                             help="default: from the output's extension")
    bake_parser.add_argument("--animation", action="store_true",
                             help="one loop (t over -10..10, 20 s) as a GLB with morph targets and a weights animation")
    bake_parser.add_argument("--frames", type=int, help="--animation: frames baked (default by the model's size)")
    bake_parser.add_argument("--size-mm", type=float, default=100.0,
                             help="stl and 3mf: the rest pose's largest extent in millimetres")
    bake_parser.add_argument("-o", "--output", required=True)
    bake_parser.add_argument("--database")
    bake_parser.set_defaults(run=bake_command)

    shader_parser = commands.add_parser("shader", help="print a perturbation's shader")
    shader_parser.add_argument("--perturbation", required=True, help="a saved perturbation's id, or a .json file")
    shader_parser.add_argument("--target", choices=["three", "glsl", "godot", "unity", "unreal"], default="glsl")
    shader_parser.add_argument("--model", help="the three.js JSON model whose normalisation to carry (unity, unreal; "
                               "glsl and godot say it in a comment)")
    shader_parser.add_argument("-o", "--output")
    shader_parser.add_argument("--database")
    shader_parser.set_defaults(run=shader_command)

    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from sqlalchemy.exc import SQLAlchemyError

    from .api.problems import first_line

    try:
        return args.run(args)
    except (ValueError, OSError, RecursionError, SQLAlchemyError) as error:
        # Bad input (a model, a genome, a value; InvalidModel and the expression and
        # export errors are ValueErrors), a file or a database that fails: one line,
        # not a traceback (found from outside).
        print(f"shapebreeder: error: {first_line(error, 300)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
