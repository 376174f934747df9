import json

from shapebreeder.expr import glsl


def test_health_and_security_headers(client):
    response = client.get("/api/health")
    assert response.status_code == 200
    assert response.get_json() == {"status": "ok"}
    csp = response.headers["Content-Security-Policy"]
    assert "script-src 'self' 'wasm-unsafe-eval';" in csp and "frame-ancestors 'none'" in csp
    assert "unsafe-inline" not in csp and "'unsafe-eval'" not in csp
    assert response.headers["X-Content-Type-Options"] == "nosniff"
    assert response.headers["Referrer-Policy"] == "no-referrer"


def test_primitives_lists_the_table(client):
    body = client.get("/api/primitives").get_json()
    names = {p["name"] for p in body["primitives"]}
    assert names == {"add", "sub", "mul", "div", "neg", "ceil", "floor", "sqrt", "log", "sin", "cos"}
    assert body["variables"] == ["x", "y", "z", "t"]
    assert body["max_depth"] == 17 and body["max_nodes"] == 500
    # Found from outside: constant_range alone read as the trees' limit.
    assert body["constant_range"] == [-1.0, 1.0] and body["max_constant"] == 1e6


def test_parse_gives_genome_text_and_glsl(client):
    response = client.post("/api/expressions/parse", json={"text": "sin(y * time)"})
    assert response.status_code == 200
    body = response.get_json()
    assert body["genome"] == {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]}
    assert body["text"] == "sin(y*t)"
    assert "sin(" in body["glsl"] and "sb_displacement" in body["glsl"]


def test_parse_axes_needs_three_expressions(client):
    ok = client.post("/api/expressions/parse", json={"text": "x; sin(y); 0.5", "mode": "axes"})
    assert ok.status_code == 200 and len(ok.get_json()["genome"]["trees"]) == 3
    bad = client.post("/api/expressions/parse", json={"text": "x; y", "mode": "axes"})
    assert bad.status_code == 422 and bad.mimetype == "application/problem+json"


def test_parse_errors_are_problems(client):
    response = client.post("/api/expressions/parse", json={"text": "sin(x"})
    assert response.status_code == 422
    problem = response.get_json()
    assert problem["status"] == 422 and "expected ')'" in problem["detail"]


def test_wrong_content_type_is_415(client):
    response = client.post("/api/expressions/parse", data="text=x", content_type="application/x-www-form-urlencoded")
    assert response.status_code == 415 and response.mimetype == "application/problem+json"


def test_invalid_json_is_400(client):
    response = client.post("/api/expressions/parse", data="{not json", content_type="application/json")
    assert response.status_code == 400


def test_json_nesting_bomb_is_400(client):
    response = client.post("/api/expressions/parse", data="[" * 100_000 + "]" * 100_000, content_type="application/json")
    assert response.status_code == 400 and "nested" in response.get_json()["detail"]


def test_unknown_field_names_the_field(client):
    response = client.post("/api/expressions/parse", json={"text": "x", "colour": 1})
    assert response.status_code == 422
    assert any(e["field"] == "colour" for e in response.get_json()["errors"])


def test_unknown_api_path_is_problem_404(client):
    response = client.get("/api/nothing-here")
    assert response.status_code == 404 and response.mimetype == "application/problem+json"


def test_openapi_document_covers_every_endpoint(client):
    document = client.get("/api/openapi.json").get_json()
    assert document["openapi"].startswith("3.")
    paths = document["paths"]
    for path, method in [
        ("/api/evolutions", "post"), ("/api/evolutions/{evolution_id}/steps", "post"),
        ("/api/perturbations", "get"), ("/api/perturbations", "post"), ("/api/models", "post"),
        ("/api/perturbations/{perturbation_id}/bake", "get"), ("/api/expressions/parse", "post"),
    ]:
        assert method in paths[path], (path, method)
    # every $ref resolves
    text = json.dumps(document)
    for name in document["components"]["schemas"]:
        assert name
    import re

    for ref in re.findall(r'"#/components/schemas/([^"]+)"', text):
        assert ref in document["components"]["schemas"], ref


def test_front_end_splices_the_servers_injection_line():
    from pathlib import Path

    source = (Path(__file__).resolve().parents[2] / "web" / "src" / "rendering" / "shaders.ts").read_text()
    assert glsl.THREE_INJECTION in source


def test_a_database_that_is_gone_is_a_503_not_a_bug():
    # Found from outside: with PostgreSQL stopped, writes were "500 ... this is a bug"
    # and /api/health said "ok" throughout. Nothing listens on port 9 here.
    from shapebreeder.api import create_app

    app = create_app({"DATABASE_URL": "postgresql://nobody:x@127.0.0.1:9/gone", "MIGRATE": False,
                      "RATE_LIMIT": "off", "TESTING": True})
    client = app.test_client()
    for response in (client.get("/api/health"), client.post("/api/evolutions", json={"params": {"population": 9}})):
        assert response.status_code == 503 and response.mimetype == "application/problem+json"
        assert "not answering" in response.get_json()["detail"] and response.headers["Retry-After"] == "5"
    app.extensions["shapebreeder.database"].dispose()
