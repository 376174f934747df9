"""Interactive API docs at /api/docs: Swagger UI from local files (the flask-swagger-ui
package ships its dist), with our own page and init script so the CSP needs no inline
script and no remote origin."""

from __future__ import annotations

from pathlib import Path

import flask_swagger_ui
from flask import Blueprint, Response, send_from_directory

bp = Blueprint("docs", __name__)

SWAGGER_DIST = Path(flask_swagger_ui.__file__).resolve().parent / "dist"

PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>shapebreeder API</title>
<link rel="stylesheet" href="/api/docs/static/swagger-ui.css">
<link rel="icon" href="/api/docs/static/favicon-32x32.png">
</head>
<body>
<div id="swagger-ui"></div>
<script src="/api/docs/static/swagger-ui-bundle.js"></script>
<script src="/api/docs/init.js"></script>
</body>
</html>
"""

INIT = """window.ui = SwaggerUIBundle({ url: "/api/openapi.json", dom_id: "#swagger-ui", deepLinking: true });
"""


@bp.get("/docs")
def page():
    return Response(PAGE, mimetype="text/html")


@bp.get("/docs/init.js")
def init():
    return Response(INIT, mimetype="text/javascript")


@bp.get("/docs/static/<path:name>")
def static(name: str):
    response = send_from_directory(SWAGGER_DIST, name)
    response.headers["Cache-Control"] = "public, max-age=86400"
    return response
