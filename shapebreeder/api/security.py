"""Who may do what from where: security headers on every response, CORS (closed unless
configured), and a rate limit on writes.

Settings (app config, defaulting to environment variables):
- CORS_ORIGINS (SHAPEBREEDER_CORS_ORIGINS): comma-separated origins allowed to call the
  API from another site, e.g. ``https://a.example,https://b.example``; default none.
- RATE_LIMIT (SHAPEBREEDER_RATE_LIMIT): writes (POST, DELETE) per client address, over
  a sliding window, in flask-limiter's notation (``60/minute``, ``1000/hour;60/minute``); ``off`` disables it.
  A bake or a loop (GET or POST) counts as EXPORT_COST writes.
- RATE_LIMIT_STORAGE (SHAPEBREEDER_RATE_LIMIT_STORAGE): where the counts live; the default
  ``database://`` is the app's own database (storage/rate_limits.py), which every worker
  and host shares; ``redis://host:6379/0`` keeps them in redis instead; ``memory://`` is
  per process (each worker counts alone).
- PROXY_HOPS (SHAPEBREEDER_PROXY_HOPS): how many trusted proxies set X-Forwarded-For in
  front of the server (0: none; behind one load balancer, 1).  The client address that
  the rate limit counts comes from there.
"""

from __future__ import annotations

import logging
import os
import sys

from flask import Flask, request
from flask_limiter import Limiter
from flask_limiter.util import get_remote_address
from werkzeug.middleware.proxy_fix import ProxyFix

from ..storage import rate_limits  # noqa: F401  (registers the database:// store with limits)
from .problems import first_line

# Per client address, so everyone behind one (a school's, an office's NAT) shares it:
# 600 a minute lets about 40 people there press Next every 5 s (120 had let 10 through
# of a class of 30, found from outside), and one address at the limit takes about one
# core (a Next is ~100 ms of CPU, docs/deploy.md).
DEFAULT_RATE_LIMIT = "600/minute"
WRITE_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
# Bakes and loops are counted whatever their method, as EXPORT_COST writes: a loop of
# 241 frames on the human is ~0.75 s of CPU, seven Nexts, and as a GET it had been
# counted not at all.
EXPORT_ENDPOINTS = frozenset({"perturbations.bake", "perturbations.animation", "exports.bake"})
EXPORT_COST = 10

# No inline script or style, no remote origins; blob: for models the user loads.
# 'wasm-unsafe-eval' lets the Draco decoder compile its WebAssembly; it permits no
# evaluation of JavaScript text, which would need 'unsafe-eval'.
CSP = (
    "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; style-src 'self'; img-src 'self' data: blob:; "
    "connect-src 'self' blob: data:; worker-src 'self' blob:; object-src 'none'; base-uri 'none'; "
    "form-action 'self'; frame-ancestors 'none'"
)
HEADERS = {
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "X-Frame-Options": "DENY",
    "Cross-Origin-Opener-Policy": "same-origin",
    # Browsers heed it only over HTTPS, where a deployment terminates TLS (docs/deploy.md).
    "Strict-Transport-Security": "max-age=63072000; includeSubDomains",
    "Permissions-Policy": "camera=(), microphone=(), geolocation=(), payment=(), usb=()",
}
CORS_METHODS = "GET, POST, DELETE"
CORS_HEADERS = "Content-Type, Authorization"
EXPOSED_HEADERS = ["Retry-After", "Location", "X-RateLimit-Limit", "X-RateLimit-Remaining", "X-RateLimit-Reset"]


def settings_from_environment() -> dict:
    return {
        "CORS_ORIGINS": os.environ.get("SHAPEBREEDER_CORS_ORIGINS", ""),
        "RATE_LIMIT": os.environ.get("SHAPEBREEDER_RATE_LIMIT", DEFAULT_RATE_LIMIT),
        "RATE_LIMIT_STORAGE": os.environ.get("SHAPEBREEDER_RATE_LIMIT_STORAGE", "database://"),
        "PROXY_HOPS": int(os.environ.get("SHAPEBREEDER_PROXY_HOPS", "0") or 0),
    }


def _origins(setting) -> frozenset[str]:
    items = setting.split(",") if isinstance(setting, str) else list(setting or ())
    return frozenset(item.strip().rstrip("/") for item in items if item.strip())


def register_security(app: Flask) -> None:
    """Headers, CORS, rate limit and proxy handling, from the app's config."""
    hops = int(app.config["PROXY_HOPS"])
    if hops > 0:
        app.wsgi_app = ProxyFix(app.wsgi_app, x_for=hops, x_proto=hops, x_host=hops)  # type: ignore[method-assign]
    _register_rate_limit(app)
    allowed = _origins(app.config["CORS_ORIGINS"])
    resource_policy = "cross-origin" if allowed else "same-origin"

    @app.after_request
    def _headers(response):
        response.headers.setdefault("Content-Security-Policy", CSP)
        for name, value in HEADERS.items():
            response.headers[name] = value
        response.headers["Cross-Origin-Resource-Policy"] = resource_policy
        if allowed:
            response.vary.add("Origin")
            origin = request.headers.get("Origin", "")
            if origin in allowed:
                response.headers["Access-Control-Allow-Origin"] = origin
                # Added to what a view exposes (a download's file name and checks), not in its place.
                exposed = [h.strip() for h in response.headers.get("Access-Control-Expose-Headers", "").split(",")]
                exposed += EXPOSED_HEADERS
                response.headers["Access-Control-Expose-Headers"] = ", ".join(dict.fromkeys(h for h in exposed if h))
                if request.method == "OPTIONS":
                    response.headers["Access-Control-Allow-Methods"] = CORS_METHODS
                    response.headers["Access-Control-Allow-Headers"] = CORS_HEADERS
                    response.headers["Access-Control-Max-Age"] = "600"
        return response


class _StoreDown(logging.Filter):
    """flask-limiter logs a swallowed store error as an error with its traceback,
    on every write while the store is down: say it in one line, as a warning."""

    def filter(self, record: logging.LogRecord) -> bool:
        if record.exc_info and record.exc_info[1] is not None:
            error = record.exc_info[1]
            record.msg = "rate limit store unreachable, request let through uncounted: %s: %s"
            record.args = (type(error).__name__, first_line(error))
            record.exc_info, record.exc_text = None, None
            record.levelno, record.levelname = logging.WARNING, "WARNING"
        return True


def _log_limiter_to_stderr() -> None:
    # flask-limiter's logger has only a NullHandler: without this a store going
    # away would fail open silently.  stderr is the server's log under gunicorn.
    logger = logging.getLogger("flask-limiter")
    if not any(getattr(h, "_shapebreeder", False) for h in logger.handlers):
        handler = logging.StreamHandler(sys.stderr)
        handler._shapebreeder = True  # type: ignore[attr-defined]
        handler.setFormatter(logging.Formatter("[%(asctime)s] [%(process)d] [%(levelname)s] %(name)s: %(message)s"))
        handler.addFilter(_StoreDown())
        logger.addHandler(handler)


def _register_rate_limit(app: Flask) -> None:
    rate = str(app.config["RATE_LIMIT"] or "off").strip()
    enabled = rate.lower() not in ("off", "none", "0", "")
    storage = str(app.config["RATE_LIMIT_STORAGE"])
    options = {"database": app.extensions["shapebreeder.database"]} if storage.startswith("database:") else {}
    limiter = Limiter(
        get_remote_address,
        app=app,
        application_limits=[rate] if enabled else [],
        application_limits_exempt_when=lambda: request.method not in WRITE_METHODS
        and request.endpoint not in EXPORT_ENDPOINTS,
        application_limits_cost=lambda: EXPORT_COST if request.endpoint in EXPORT_ENDPOINTS else 1,
        storage_uri=storage,
        storage_options=options,
        # Weighs the last window in: a fixed window let a class use up a minute's
        # writes in 20 s and then refused everyone for 40 (found from outside), and
        # let twice the limit through across a window's edge.
        strategy="sliding-window-counter",
        headers_enabled=True,
        # A store that is down must not take the writes down with it: count nothing, log.
        swallow_errors=True,
        enabled=enabled,
    )
    _log_limiter_to_stderr()
    app.extensions["shapebreeder.limiter"] = limiter
