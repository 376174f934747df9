"""Declaring endpoints once: body/query parsing with pydantic, and the OpenAPI document.

``@endpoint(...)`` parses and validates the JSON body (415 for another content type,
400 for text that is not JSON, 422 naming the field) and the query string, calls the
view with them, and shapes its return value with the response model.  The same
declarations generate /api/openapi.json, so the document cannot drift from the code.
"""

from __future__ import annotations

import functools
import json
import re
from dataclasses import dataclass
from typing import Any, Callable

from flask import Blueprint, Response, current_app, request
from pydantic import BaseModel
from werkzeug.routing import BaseConverter, IntegerConverter

from .problems import Problem
from .schemas import MAX_DB_ID, TOKEN_PATTERN, TREE_MARKER, TREE_REF, TREE_SCHEMA

JSON_TYPE = "application/json"
PROBLEM_TYPE = "application/problem+json"


class IdConverter(IntegerConverter):
    """``<id:name>``: a database integer, 0..2**31-1 (larger ones are 404 in ``endpoint``).

    Not IntegerConverter(max=...): a value it refuses makes Werkzeug answer DELETE with
    405 (the GET rule on the same path still counts as a match).  So the regex refuses
    what int() could not read (Python reads at most 4300 digits) and the rest is 404.
    """

    regex = r"[0-9]{1,18}"  # not \d: that matches any script's digits ("１"), and int() reads them


class TokenConverter(BaseConverter):
    """``<token:name>``: an evolution or model id, URL-safe characters only."""

    regex = TOKEN_PATTERN.strip("^$")


CONVERTERS = {"id": IdConverter, "token": TokenConverter}
_PATH_SCHEMAS = {
    "id": {"type": "integer", "minimum": 0, "maximum": MAX_DB_ID},
    "token": {"type": "string", "pattern": TOKEN_PATTERN},
}


@dataclass
class EndpointSpec:
    method: str
    rule: str
    summary: str
    body: type[BaseModel] | None
    query: type[BaseModel] | None
    response: type[BaseModel] | None
    status: int
    errors: tuple[int, ...]
    content_type: str | tuple[str, ...] = JSON_TYPE
    operation_id: str = ""
    # OpenAPI links from the success response: name -> (operationId, parameters, requestBody)
    links: dict[str, tuple[str, dict, Any]] | None = None
    owner_token: bool = False  # takes Authorization: Bearer <owner token>


REGISTRY: list[EndpointSpec] = []


# A body other than a model needs far less than the server's limit (a genome's
# largest tree is a few kB, a thumbnail at most 800 kB): read past this, a request of
# a million unknown keys cost seconds and a gigabyte to refuse (found from outside).
SMALL_BODY_BYTES = 2 * 1024 * 1024


def read_json_body(limit: int | None = None) -> Any:
    """The request's JSON body, or a Problem (415 wrong type, 400 not JSON, 413
    larger than ``limit`` bytes, by default the server's MAX_CONTENT_LENGTH)."""
    if request.mimetype != JSON_TYPE:
        raise Problem(415, "Unsupported Media Type", f"send the body as {JSON_TYPE}")
    encoding = request.headers.get("Content-Encoding", "identity").strip().lower()
    if encoding not in ("", "identity"):
        # Read as it came, a gzip body would be a confusing "not valid JSON".
        raise Problem(415, "Unsupported Media Type", f"send the body without Content-Encoding ({encoding[:40]!r})")
    server_limit = current_app.config.get("MAX_CONTENT_LENGTH")
    limit = min(limit, server_limit) if limit and server_limit else (limit or server_limit)
    if request.content_length is not None and limit and request.content_length > limit:
        raise _too_large(limit)
    if request.content_length is None and limit:
        # Chunked: Werkzeug stops reading at the limit and hands over the cut body.
        raw = request.input_stream.read(limit + 1)
        if len(raw) > limit:
            raise _too_large(limit)
    else:
        raw = request.get_data(cache=False)
    try:
        return json.loads(raw)
    except RecursionError:
        raise Problem(400, "Bad Request", "JSON is nested too deeply") from None
    except (ValueError, UnicodeDecodeError) as error:
        raise Problem(400, "Bad Request", f"body is not valid JSON: {str(error)[:120]}") from None


def _too_large(limit: int) -> Problem:
    return Problem(413, "Request Entity Too Large",
                   f"the request body is too large: this endpoint takes at most {limit / 2**20:.0f} MiB")


def endpoint(
    blueprint: Blueprint,
    method: str,
    rule: str,
    summary: str,
    body: type[BaseModel] | None = None,
    query: type[BaseModel] | None = None,
    response: type[BaseModel] | None = None,
    status: int = 200,
    errors: tuple[int, ...] = (),
    content_type: str | tuple[str, ...] = JSON_TYPE,
    links: dict[str, tuple[str, dict, Any]] | None = None,
    owner_token: bool = False,
    location: str | None = None,
    max_body: int | None = SMALL_BODY_BYTES,
) -> Callable:
    """``location``: for a 201, where the resource made is read, e.g.
    ``/api/evolutions/{id}`` (filled from the response's fields), sent as Location.
    ``max_body``: the largest JSON body it reads (None: the server's MAX_CONTENT_LENGTH,
    which caps it anyway)."""
    spec = EndpointSpec(method, rule, summary, body, query, response, status, errors, content_type,
                        links=links, owner_token=owner_token)
    REGISTRY.append(spec)

    def decorate(view: Callable) -> Callable:
        spec.operation_id = f"{blueprint.name}_{view.__name__}"
        @functools.wraps(view)
        def wrapper(**path):
            for name, value in path.items():
                if isinstance(value, int) and value > MAX_DB_ID:
                    raise Problem(404, "Not Found", f"{name} {value} is out of range, so nothing has it")
            kwargs: dict[str, Any] = dict(path)
            if body is not None:
                kwargs["body"] = body.model_validate(read_json_body(max_body))
            if query is not None:
                kwargs["query"] = query.model_validate(request.args.to_dict())
            result = view(**kwargs)
            if isinstance(result, Response):
                return result
            if isinstance(result, BaseModel):
                payload = result.model_dump(mode="json")
                response = Response(json.dumps(payload, separators=(",", ":")), status=status, mimetype=JSON_TYPE)
                if location is not None:
                    response.headers["Location"] = location.format(**payload)
                return response
            return result

        blueprint.add_url_rule(rule, view_func=wrapper, methods=[method])
        return wrapper

    return decorate


_PATH_PARAM = re.compile(r"<(?:(\w+):)?(\w+)>")
_ERROR_TITLES = {
    400: "Bad request",
    403: "Forbidden",
    404: "Not found",
    409: "Conflict",
    413: "Too large",
    415: "Wrong content type",
    422: "Invalid input",
    429: "Too many requests (rate limit on writes)",
    503: "The database is not answering",
}


def openapi_document(prefix: str = "") -> dict:
    """OpenAPI 3.1 from the registered endpoints and their pydantic models."""
    schemas: dict[str, Any] = {
        "Problem": {
            "type": "object",
            "required": ["type", "title", "status", "detail"],
            "properties": {
                "type": {"type": "string"},
                "title": {"type": "string"},
                "status": {"type": "integer"},
                "detail": {"type": "string"},
            },
        },
        "Tree": TREE_SCHEMA,
    }

    def ref(model: type[BaseModel], mode: str) -> dict:
        schema = model.model_json_schema(ref_template="#/components/schemas/{model}", mode=mode)
        schemas.update(schema.pop("$defs", {}))
        schemas[model.__name__] = schema
        return {"$ref": f"#/components/schemas/{model.__name__}"}

    paths: dict[str, dict] = {}
    problem = {PROBLEM_TYPE: {"schema": {"$ref": "#/components/schemas/Problem"}}}
    for spec in REGISTRY:
        path = prefix + _PATH_PARAM.sub(lambda m: "{" + m.group(2) + "}", spec.rule)
        operation: dict[str, Any] = {"operationId": spec.operation_id, "summary": spec.summary, "responses": {}}
        parameters = [
            {"name": m.group(2), "in": "path", "required": True, "schema": _PATH_SCHEMAS.get(m.group(1), {"type": "string"})}
            for m in _PATH_PARAM.finditer(spec.rule)
        ]
        errors = set(spec.errors)
        if parameters:
            errors.add(404)
        if spec.query is not None:
            errors.add(422)
            query_schema = spec.query.model_json_schema()
            for name, prop in query_schema.get("properties", {}).items():
                parameters.append(
                    {"name": name, "in": "query", "required": name in query_schema.get("required", []), "schema": prop}
                )
        if spec.owner_token:
            parameters.append({"name": "Authorization", "in": "header", "required": False,
                               "description": "Bearer <owner_token>, as given when it was created",
                               "schema": {"type": "string"}})
        if parameters:
            operation["parameters"] = parameters
        if spec.body is not None:
            errors |= {400, 413, 415, 422}
            operation["requestBody"] = {"required": True, "content": {JSON_TYPE: {"schema": ref(spec.body, "validation")}}}
        if spec.method in ("POST", "DELETE"):
            errors.add(429)
        types = (spec.content_type,) if isinstance(spec.content_type, str) else spec.content_type
        schema = ref(spec.response, "serialization") if spec.response is not None else {}
        ok: dict[str, Any] = {"description": "OK"}
        if spec.status != 204:
            ok["content"] = {t: {"schema": schema} for t in types}
        if spec.links:
            ok["links"] = {
                name: {"operationId": target, "parameters": params, **({"requestBody": body} if body is not None else {})}
                for name, (target, params, body) in spec.links.items()
            }
        operation["responses"][str(spec.status)] = ok
        for code in sorted(errors):
            operation["responses"][str(code)] = {"description": _ERROR_TITLES.get(code, "Error"), "content": problem}
        paths.setdefault(path, {})[spec.method.lower()] = operation
    return _with_tree_refs({
        "openapi": "3.1.0",
        "info": {"title": "shapebreeder", "version": "1"},
        "paths": paths,
        "components": {"schemas": schemas},
    })


def _with_tree_refs(node: Any) -> Any:
    if node == TREE_MARKER:
        return dict(TREE_REF)
    if isinstance(node, dict):
        return {key: _with_tree_refs(value) for key, value in node.items()}
    if isinstance(node, list):
        return [_with_tree_refs(value) for value in node]
    return node
