"""Nobody where they don't belong: headers on every route, CORS closed unless configured,
rate limits on writes, owner tokens, unguessable ids, no debugger."""

from __future__ import annotations

import io
import json
import re

import pytest
from sqlalchemy import func, select

from shapebreeder.api import create_app
from shapebreeder.api.security import CSP, HEADERS
from shapebreeder.storage.tables import Model, Perturbation

GENOME = {"mode": "uniform", "trees": [["sin", "x"]]}
TETRA = {
    "type": "BufferGeometry",
    "data": {"attributes": {"position": {"itemSize": 3, "type": "Float32Array", "array": [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]}},
             "index": {"type": "Uint16Array", "array": [0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3]}},
}


def _assert_strict_headers(response, where):
    for name, value in HEADERS.items():
        assert response.headers.get(name) == value, (where, name)
    assert response.headers.get("Content-Security-Policy") == CSP, where
    assert response.headers.get("Cross-Origin-Resource-Policy") == "same-origin", where
    assert "Access-Control-Allow-Origin" not in response.headers, where


def _sample_url(rule) -> str:
    values = {"token": "abcdef", "id": "1", "path": "index.css", "default": "x"}
    return re.sub(r"<(?:(\w+)(?:\([^)]*\))?:)?(\w+)>", lambda m: values.get(m.group(1) or "default", "x"), rule.rule)


def test_security_headers_on_every_route_and_method(client, app):
    seen = 0
    for rule in app.url_map.iter_rules():
        url = _sample_url(rule)
        for method in sorted((rule.methods or set()) | {"OPTIONS"}):
            kwargs = {"json": {}} if method in ("POST", "PUT", "PATCH") else {}
            response = client.open(url, method=method, headers={"Origin": "https://evil.example"}, **kwargs)
            assert response.status_code < 500, (method, url, response.get_data()[:200])
            _assert_strict_headers(response, f"{method} {url} -> {response.status_code}")
            seen += 1
    assert seen > 30


@pytest.mark.parametrize("method, url, kwargs", [
    ("GET", "/api/nothing", {}),                                        # 404 from the catch-all
    ("GET", "/no-such-page", {}),                                       # 404 outside the API
    ("PUT", "/api/health", {}),                                         # 405
    ("POST", "/api/expressions/parse", {"data": "x", "content_type": "text/plain"}),  # 415
    ("POST", "/api/expressions/parse", {"data": "{", "content_type": "application/json"}),  # 400
    ("POST", "/api/expressions/parse", {"json": {"text": "sin("}}),     # 422
    ("GET", "/api/docs/static/swagger-ui.css", {}),                     # a static file
    ("GET", "/api/docs/static/../../secret", {}),                       # traversal: 404
    ("GET", "/assets/../../pyproject.toml", {}),
])
def test_security_headers_on_errors_and_static_files(client, method, url, kwargs):
    response = client.open(url, method=method, **kwargs)
    _assert_strict_headers(response, url)
    if response.status_code >= 400:
        assert response.mimetype == "application/problem+json", url
    assert b"[project]" not in response.data


def test_413_has_the_headers_too(app):
    app.config["MAX_CONTENT_LENGTH"] = 1000
    response = app.test_client().post("/api/models", data=b"{" + b" " * 5000 + b"}", content_type="application/json")
    assert response.status_code == 413 and response.mimetype == "application/problem+json"
    _assert_strict_headers(response, "413")


def test_cors_is_closed_by_default(client):
    preflight = client.options("/api/perturbations", headers={
        "Origin": "https://other.example", "Access-Control-Request-Method": "POST",
        "Access-Control-Request-Headers": "content-type"})
    assert "Access-Control-Allow-Origin" not in preflight.headers
    assert "Access-Control-Allow-Methods" not in preflight.headers
    response = client.get("/api/perturbations", headers={"Origin": "https://other.example"})
    assert "Access-Control-Allow-Origin" not in response.headers


def test_cors_opens_only_to_configured_origins(database_url):
    app = create_app({"DATABASE_URL": database_url, "RATE_LIMIT": "off",
                      "CORS_ORIGINS": "https://friend.example, https://two.example/"})
    client = app.test_client()
    ok = client.get("/api/health", headers={"Origin": "https://friend.example"})
    assert ok.headers["Access-Control-Allow-Origin"] == "https://friend.example"
    assert "Origin" in ok.headers["Vary"]
    assert client.get("/api/health", headers={"Origin": "https://two.example"}).headers[
        "Access-Control-Allow-Origin"] == "https://two.example"
    preflight = client.options("/api/perturbations", headers={
        "Origin": "https://friend.example", "Access-Control-Request-Method": "POST"})
    assert "POST" in preflight.headers["Access-Control-Allow-Methods"]
    assert "Authorization" in preflight.headers["Access-Control-Allow-Headers"]
    for stranger in ("https://evil.example", "https://friend.example.evil.example", "null", "http://friend.example"):
        response = client.get("/api/health", headers={"Origin": stranger})
        assert "Access-Control-Allow-Origin" not in response.headers, stranger
    # A download's own headers (its file name, its checks) stay exposed beside the
    # common ones (found from outside: CORS replaced them).
    saved = client.post("/api/perturbations", json={"name": "n", "genome": GENOME}).get_json()
    bake = client.get(f"/api/perturbations/{saved['id']}/bake?format=stl", headers={"Origin": "https://friend.example"})
    assert bake.status_code == 200
    exposed = {h.strip() for h in bake.headers["Access-Control-Expose-Headers"].split(",")}
    assert {"Content-Disposition", "Retry-After", "X-RateLimit-Remaining"} <= exposed
    assert any(h.startswith("X-Shapebreeder-") for h in exposed), exposed
    app.extensions["shapebreeder.database"].dispose()


def test_writes_are_rate_limited_and_reads_are_not(database_url):
    app = create_app({"DATABASE_URL": database_url, "RATE_LIMIT": "3/minute"})
    client = app.test_client()
    for _ in range(3):
        assert client.post("/api/perturbations", json={"name": "n", "genome": GENOME}).status_code == 201
    limited = client.post("/api/perturbations", json={"name": "n", "genome": GENOME})
    assert limited.status_code == 429 and limited.mimetype == "application/problem+json"
    problem = limited.get_json()
    assert problem["status"] == 429 and "3 per 1 minute" in problem["detail"]
    # Said so that a person behind a shared address knows why and what to do (found from outside).
    assert "from this address" in problem["detail"] and "try again" in problem["detail"]
    assert int(limited.headers["Retry-After"]) > 0
    _assert_strict_headers(limited, "429")
    # one budget for all writes, deletes included; reads are free
    assert client.delete("/api/perturbations/1", headers={"Authorization": "Bearer x"}).status_code == 429
    assert client.post("/api/expressions/parse", json={"text": "x"}).status_code == 429
    for _ in range(10):
        assert client.get("/api/perturbations").status_code == 200
    # another client address has its own budget
    other = client.post("/api/perturbations", json={"name": "n", "genome": GENOME},
                        environ_base={"REMOTE_ADDR": "127.0.0.2"})
    assert other.status_code == 201
    with app.extensions["shapebreeder.database"].session() as session:
        assert session.scalar(select(func.count()).select_from(Perturbation)) == 4
    app.extensions["shapebreeder.database"].dispose()


def test_rate_limit_counts_the_forwarded_client_behind_a_proxy(database_url):
    app = create_app({"DATABASE_URL": database_url, "RATE_LIMIT": "1/minute", "PROXY_HOPS": 1})
    client = app.test_client()
    body = {"text": "x"}
    assert client.post("/api/expressions/parse", json=body, headers={"X-Forwarded-For": "203.0.113.1"}).status_code == 200
    assert client.post("/api/expressions/parse", json=body, headers={"X-Forwarded-For": "203.0.113.1"}).status_code == 429
    assert client.post("/api/expressions/parse", json=body, headers={"X-Forwarded-For": "203.0.113.2"}).status_code == 200
    app.extensions["shapebreeder.database"].dispose()


def test_a_broken_rate_limit_store_does_not_break_writes(database_url):
    app = create_app({"DATABASE_URL": database_url, "RATE_LIMIT": "5/minute",
                      "RATE_LIMIT_STORAGE": "redis://127.0.0.1:1/0"})
    assert app.test_client().post("/api/expressions/parse", json={"text": "x"}).status_code in (200,)
    app.extensions["shapebreeder.database"].dispose()


def _counts(app):
    with app.extensions["shapebreeder.database"].session() as session:
        return (session.scalar(select(func.count()).select_from(Perturbation)),
                session.scalar(select(func.count()).select_from(Model)))


def _bad_authorizations(token: str, other_token: str) -> list[dict]:
    return [
        {}, {"Authorization": ""}, {"Authorization": "Bearer"}, {"Authorization": "Bearer "},
        {"Authorization": "Bearer wrong"}, {"Authorization": "Bearer " + "A" * len(token)},
        {"Authorization": "Bearer " + token[:-1]}, {"Authorization": "Bearer " + token + "x"},
        {"Authorization": "Bearer " + token.swapcase()}, {"Authorization": "Basic " + token},
        {"Authorization": token}, {"Authorization": "Bearer " + other_token},
        {"Authorization": "Bearer \u00e9" + token[1:]}, {"X-Owner-Token": token},
    ]


def test_wrong_or_missing_token_deletes_nothing(client, app):
    first = client.post("/api/perturbations", json={"name": "a", "genome": GENOME}).get_json()
    second = client.post("/api/perturbations", json={"name": "b", "genome": GENOME}).get_json()
    model = client.post("/api/models", json={"name": "m", "model": TETRA}).get_json()
    before = _counts(app)
    for headers in _bad_authorizations(first["owner_token"], second["owner_token"]):
        response = client.delete(f"/api/perturbations/{first['id']}", headers=headers)
        assert response.status_code == 403 and response.mimetype == "application/problem+json", headers
        response = client.delete(f"/api/models/{model['id']}", headers=headers)
        assert response.status_code == 403, headers
    # the stored hash is not a token either
    from shapebreeder.storage.tokens import hash_token

    assert client.delete(f"/api/perturbations/{first['id']}",
                         headers={"Authorization": "Bearer " + hash_token(first["owner_token"])}).status_code == 403
    assert _counts(app) == before
    assert client.delete(f"/api/perturbations/{first['id']}",
                         headers={"Authorization": "Bearer " + first["owner_token"]}).status_code == 204
    assert client.delete(f"/api/models/{model['id']}",
                         headers={"Authorization": "bearer  " + model["owner_token"]}).status_code == 204
    assert _counts(app) == (before[0] - 1, before[1] - 1)


def test_tokens_are_never_shown_again(client):
    created = client.post("/api/perturbations", json={"name": "a", "genome": GENOME}).get_json()
    for url in (f"/api/perturbations/{created['id']}", "/api/perturbations"):
        assert created["owner_token"] not in client.get(url).get_data(as_text=True)


def test_ids_and_tokens_are_unguessable(client):
    ids = {client.post("/api/evolutions", json={"params": {"population": 9, "seed": 1}}).get_json()["id"] for _ in range(5)}
    assert len(ids) == 5 and all(len(i) >= 32 and re.fullmatch(r"[A-Za-z0-9_-]+", i) for i in ids)
    tokens = {client.post("/api/perturbations", json={"name": "a", "genome": GENOME}).get_json()["owner_token"]
              for _ in range(5)}
    assert len(tokens) == 5 and all(len(t) >= 43 for t in tokens)  # 256 bits


def test_debug_is_off_whatever_flask_debug_says(monkeypatch, sqlite_url):
    monkeypatch.setenv("FLASK_DEBUG", "1")
    app = create_app({"DATABASE_URL": sqlite_url})
    assert app.debug is False
    app.extensions["shapebreeder.database"].dispose()


def test_serve_binds_loopback_and_never_debugs(monkeypatch, sqlite_url):
    from shapebreeder import cli

    monkeypatch.delenv("SHAPEBREEDER_HOST", raising=False)
    monkeypatch.setenv("FLASK_DEBUG", "1")
    args = cli.build_parser().parse_args(["serve", "--database", sqlite_url])
    assert args.host == "127.0.0.1"
    assert cli.gunicorn_settings(args)["bind"] == f"127.0.0.1:{args.port}"
    assert cli.app_settings(sqlite_url)["DEBUG"] is False
    ran = {}
    monkeypatch.setattr("flask.Flask.run", lambda self, **kwargs: ran.update(kwargs, app_debug=self.debug))
    args.dev = True
    assert cli.serve(args) == 0
    assert ran["host"] == "127.0.0.1" and ran["debug"] is False and ran["app_debug"] is False


def test_serve_host_is_only_what_it_is_told(monkeypatch):
    from shapebreeder import cli

    assert cli.build_parser().parse_args(["serve", "--host", "::1"]).host == "::1"
    monkeypatch.setenv("SHAPEBREEDER_HOST", "0.0.0.0")
    assert cli.build_parser().parse_args(["serve"]).host == "0.0.0.0"


def test_a_chunked_body_past_the_limit_is_413_not_a_cut_json_error(client, app):
    # Found from outside: Werkzeug hands a chunked body over cut at the limit, and
    # the cut JSON was answered "not valid JSON".
    limit = app.config["MAX_CONTENT_LENGTH"]
    body = b'{"name": "big", "model": "' + b"x" * limit + b'"}'
    response = client.post("/api/models", input_stream=io.BytesIO(body), content_type="application/json",
                           headers={"Transfer-Encoding": "chunked"}, environ_overrides={"wsgi.input_terminated": True})
    assert response.status_code == 413 and "at most 50 MiB" in response.get_json()["detail"]
    small = json.dumps({"name": "tetra", "model": {"type": "nothing"}}).encode()
    response = client.post("/api/models", input_stream=io.BytesIO(small), content_type="application/json",
                           headers={"Transfer-Encoding": "chunked"}, environ_overrides={"wsgi.input_terminated": True})
    assert response.status_code == 422, response.get_json()  # read whole, then judged as a model


def test_a_body_other_than_a_model_is_capped_well_below_the_models_limit(client):
    # Found from outside: a 14 MB body of unknown keys to /expressions/parse took 9 s
    # and a gigabyte to refuse. Bodies other than a model's stop at 2 MiB, before parsing.
    big = json.dumps({"text": "x", "pad": "y" * (3 * 2**20)})
    response = client.post("/api/expressions/parse", data=big, content_type="application/json")
    assert response.status_code == 413 and "at most 2 MiB" in response.get_json()["detail"]
    chunked = client.post("/api/expressions/parse", input_stream=io.BytesIO(big.encode()),
                          content_type="application/json", headers={"Transfer-Encoding": "chunked"},
                          environ_overrides={"wsgi.input_terminated": True})
    assert chunked.status_code == 413
    # A model of the same size is read whole and judged as a model.
    model = json.dumps({"name": "padded", "model": {"type": "nothing", "pad": "y" * (3 * 2**20)}})
    assert client.post("/api/models", data=model, content_type="application/json").status_code == 422


def test_a_422_lists_a_bounded_number_of_field_errors_and_counts_them_all(client):
    body = {"text": "x", **{f"k{i}": 0 for i in range(5000)}}
    response = client.post("/api/expressions/parse", json=body)
    problem = response.get_json()
    assert response.status_code == 422 and problem["error_count"] == 5000
    assert len(problem["errors"]) == 20 and "(and 4995 more)" in problem["detail"]
    assert len(response.data) < 5000


def test_bakes_and_loops_count_as_ten_writes_whatever_their_method(database_url):
    # Found from outside: a loop of 241 frames is seven Nexts of CPU, and as a GET it
    # was not counted at all.
    app = create_app({"DATABASE_URL": database_url, "RATE_LIMIT": "25/minute"})
    client = app.test_client()
    genome = {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]}
    saved = client.post("/api/perturbations", json={"name": "w", "genome": genome})
    assert saved.status_code == 201 and saved.headers["X-RateLimit-Remaining"] == "24"
    entry = f"/api/perturbations/{saved.get_json()['id']}"
    for _ in range(3):  # reads and shaders are free
        assert client.get(entry).status_code == 200 and client.get(entry + "/shader").status_code == 200
    loop = client.get(entry + "/animation?frames=5")
    assert loop.status_code == 200 and loop.headers["X-RateLimit-Remaining"] == "14"
    assert client.post("/api/bakes", json={"genome": genome, "format": "obj"}).headers["X-RateLimit-Remaining"] == "4"
    refused = client.get(entry + "/bake?format=obj")
    assert refused.status_code == 429 and "counting as 10" in refused.get_json()["detail"]
    assert client.post("/api/expressions/parse", json={"text": "x"}).status_code == 200, "one write still fits"
    app.extensions["shapebreeder.database"].dispose()
