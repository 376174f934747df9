"""The one place that shapes every error response: application/problem+json."""

from __future__ import annotations

from flask import Flask, Response, json, request
from pydantic import ValidationError
from sqlalchemy.exc import InterfaceError
from sqlalchemy.exc import OperationalError as DBAPIOperationalError
from werkzeug.exceptions import HTTPException

from ..evolution import EvolutionError, InvalidParams, InvalidPick, StalePick, TooMuchWork
from ..export import InvalidExport
from ..expr import ExprError
from ..meshes import InvalidModel
from ..storage.errors import Conflict, NotFound
from ..storage.pages import BadCursor

PROBLEM_TYPE = "application/problem+json"


class Problem(Exception):
    """An HTTP error raised by a view: status, short title, human-readable detail."""

    def __init__(self, status: int, title: str, detail: str, **extra):
        super().__init__(detail)
        self.status = status
        self.title = title
        self.detail = detail
        self.extra = extra


def problem_response(status: int, title: str, detail: str, **extra) -> Response:
    body = {"type": "about:blank", "title": title, "status": status, "detail": detail, **extra}
    return Response(json.dumps(body), status=status, mimetype=PROBLEM_TYPE)


# pydantic's wording for these names our classes; say it as JSON.
_PLAIN_MESSAGES = {"model_type": "must be a JSON object", "dict_type": "must be a JSON object",
                   "model_attributes_type": "must be a JSON object"}


# The errors listed in a 422: every one of a million unknown keys made a 67 MB answer
# to a 14 MB request (found from outside); `error_count` says how many there were.
MAX_LISTED_ERRORS = 20


def _field_errors(error: ValidationError) -> list[dict]:
    return [
        {"field": ".".join(str(part) for part in item["loc"]) or "(body)",
         "message": _PLAIN_MESSAGES.get(item["type"], item["msg"])}
        for item in error.errors(include_url=False, include_input=False)[:MAX_LISTED_ERRORS]
    ]


def first_line(error: BaseException, limit: int = 200) -> str:
    """An error's message for one log or terminal line: SQLAlchemy's goes on with the
    SQL and a link on lines of their own."""
    return (str(error).splitlines() or [type(error).__name__])[0][:limit]


def register_error_handlers(app: Flask) -> None:
    @app.errorhandler(Problem)
    def _problem(error: Problem):
        return problem_response(error.status, error.title, error.detail, **error.extra)

    @app.errorhandler(ValidationError)
    def _validation(error: ValidationError):
        errors = _field_errors(error)
        count = error.error_count()
        detail = "; ".join(f"{e['field']}: {e['message']}" for e in errors[:5])
        if count > 5:
            detail += f" (and {count - 5} more)"
        return problem_response(422, "Invalid request body", detail, errors=errors, error_count=count)

    @app.errorhandler(ExprError)
    def _expr(error: ExprError):
        return problem_response(422, "Invalid expression", str(error))

    @app.errorhandler(InvalidModel)
    def _model(error: InvalidModel):
        status = 413 if "more than" in str(error) else 422
        return problem_response(status, "Invalid model", str(error))

    @app.errorhandler(InvalidExport)
    def _export(error: InvalidExport):
        return problem_response(422, "Invalid export settings", str(error))

    @app.errorhandler(InvalidParams)
    def _params(error: InvalidParams):
        return problem_response(422, "Invalid evolution parameters", str(error))

    @app.errorhandler(InvalidPick)
    def _pick(error: InvalidPick):
        return problem_response(422, "Invalid pick", str(error))

    @app.errorhandler(StalePick)
    def _stale_pick(error: StalePick):
        # Not the client's mistake: what it read has changed; reading again mends it.
        return problem_response(409, "Conflict", str(error))

    @app.errorhandler(TooMuchWork)
    def _work(error: TooMuchWork):
        return problem_response(422, "Too much work for one request",
                                f"{error}; nothing was changed. Ask for fewer generations at a time, or start an "
                                "evolution with a smaller population or shallower trees")

    @app.errorhandler(EvolutionError)
    def _evolution(error: EvolutionError):
        return problem_response(422, "Evolution error", str(error))

    @app.errorhandler(NotFound)
    def _not_found(error: NotFound):
        return problem_response(404, "Not Found", str(error))

    @app.errorhandler(Conflict)
    def _conflict(error: Conflict):
        return problem_response(409, "Conflict", str(error))

    @app.errorhandler(BadCursor)
    def _cursor(error: BadCursor):
        return problem_response(400, "Bad Request", str(error))

    @app.errorhandler(HTTPException)
    def _http(error: HTTPException):
        detail = error.description or error.name
        if error.code == 404 and request.path.startswith("/api/"):
            detail = "no such API endpoint"
        limit = app.config.get("MAX_CONTENT_LENGTH")
        if error.code == 413 and limit:  # Werkzeug's own text does not say the limit
            detail = f"the request body is too large: this server takes at most {limit / 2**20:.0f} MiB"
        if error.code == 429:  # Flask-Limiter's own text is the bare limit ("6 per 1 minute")
            from .security import EXPORT_COST  # security imports this module
            detail = (f"too many writes from this address (at most {detail}, a bake or a loop counting as "
                      f"{EXPORT_COST}; everyone behind one address, a school's or an office's, shares it); "
                      f"wait a little and try again")
        response = problem_response(error.code or 500, error.name, detail)
        for name, value in error.get_headers():  # Allow on a 405, Retry-After on a 429
            if name.lower() not in ("content-type", "content-length"):
                response.headers[name] = value
        return response

    @app.errorhandler(DBAPIOperationalError)
    @app.errorhandler(InterfaceError)
    def _database_away(error: Exception):
        # Not a bug: the database is down, unreachable or held past its lock timeout.
        app.logger.warning("database unavailable: %s", first_line(error))
        response = problem_response(503, "Service Unavailable", "the database is not answering; try again shortly")
        response.headers["Retry-After"] = "5"
        return response

    @app.errorhandler(Exception)
    def _unexpected(error: Exception):
        app.logger.exception("unhandled error")
        return problem_response(500, "Internal Server Error", "The server failed; this is a bug.")
