"""Health, the primitive table, expression parsing, and the OpenAPI document."""

from __future__ import annotations

from flask import Blueprint, jsonify

from ..expr import glsl, parse
from ..expr.primitives import CONSTANT_RANGE, PRIMITIVES, VARIABLES
from ..expr.tree import MAX_CONSTANT, MAX_DEPTH, MAX_NODES, MODES, Genome, genome_text
from .context import database
from .endpoints import endpoint, openapi_document
from .problems import Problem
from .schemas import ExpressionOut, Health, ParseIn, PrimitiveOut, PrimitivesOut

bp = Blueprint("meta", __name__)


@endpoint(bp, "GET", "/health", "Liveness: the server answers and its database does (else 503)", response=Health,
          errors=(503,))
def health():
    # One trivial query: a load balancer should take a host whose database is gone
    # out of rotation (found from outside: "ok" throughout an outage).
    database().ping()
    return Health(status="ok")


@endpoint(bp, "GET", "/primitives", "The functions and variables of the expression language", response=PrimitivesOut)
def primitives():
    return PrimitivesOut(
        primitives=[PrimitiveOut(name=p.name, arity=p.arity, infix=p.infix) for p in PRIMITIVES.values()],
        variables=list(VARIABLES), constant_range=CONSTANT_RANGE, max_constant=MAX_CONSTANT, max_depth=MAX_DEPTH,
        max_nodes=MAX_NODES, modes=MODES,
    )


@endpoint(bp, "POST", "/expressions/parse", "Infix text to a genome, its canonical text and GLSL",
          body=ParseIn, response=ExpressionOut)
def parse_expression(body: ParseIn):
    parts = body.text.split(";") if body.mode == "axes" else [body.text]
    if len(parts) != MODES[body.mode]:
        raise Problem(422, "Invalid expression", f"mode {body.mode!r} needs {MODES[body.mode]} expressions separated by ';'")
    genome = Genome(body.mode, tuple(parse(part) for part in parts))
    return ExpressionOut(genome=genome.to_json(), text=genome_text(genome), glsl=glsl.three_snippet(genome))


@bp.get("/openapi.json")
def openapi():
    return jsonify(openapi_document(prefix="/api"))
