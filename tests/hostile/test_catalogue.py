"""A catalogue of bad requests across every endpoint, on SQLite and PostgreSQL.

Each case gets a 4xx application/problem+json whose detail names the problem; the
database is the same afterwards (row counts, ids, and every evolution's version and
generation, compared before and after); and the next good request to the same
endpoint succeeds.  One app and database per kind of database serve the whole table.
"""

from __future__ import annotations

import base64
import gzip
import io
import json
import os
import re
from dataclasses import dataclass, field
from typing import Any, Callable

import pytest
from sqlalchemy import create_engine, func, select, text

from shapebreeder.api import create_app
from shapebreeder.storage.db import normalise_url
from shapebreeder.storage.tables import Evolution, Generation, Model, Perturbation

POSTGRES_URL = os.environ.get("SHAPEBREEDER_TEST_POSTGRES_URL", "")
IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")

GENOME = {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]}
TETRA = {
    "metadata": {"version": 4.6, "type": "BufferGeometry"},
    "type": "BufferGeometry",
    "data": {
        "attributes": {"position": {"itemSize": 3, "type": "Float32Array", "array": [0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1]}},
        "index": {"type": "Uint16Array", "array": [0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3]},
    },
}
HUNDRED_MB = 100 * 1024 * 1024


# --- payload builders ---------------------------------------------------------------


def deep_tree_text(depth: int) -> str:
    """A tree nested ``depth`` deep, as JSON text (json.dumps would recurse)."""
    return '["sin",' * depth + '"x"' + "]" * depth


def balanced_tree_text(depth: int) -> str:
    """A balanced tree of add, 2**(depth+1) - 1 nodes."""
    node = '"x"'
    for _ in range(depth):
        node = f'["add",{node},{node}]'
    return node


def million_node_tree_text() -> str:
    """2**20 - 1 nodes (about 10 MB of JSON); that many cannot fit in depth 17."""
    return balanced_tree_text(19)


def body_text(template: dict, **raw: str) -> str:
    """JSON text of ``template`` with some values replaced by raw JSON text (NaN, bombs)."""
    text_ = json.dumps(template)
    for key, value in raw.items():
        text_ = text_.replace(json.dumps(f"@{key}"), value)
    return text_


def model_with(**changes) -> dict:
    model = json.loads(json.dumps(TETRA))
    attributes = model["data"]["attributes"]
    for key, value in changes.items():
        if key == "position":
            attributes["position"]["array"] = value
        elif key == "index":
            model["data"]["index"]["array"] = value
        else:
            attributes["position"][key] = value
    return model


def tiny_png_data_url(size: int = 0) -> str:
    png = b"\x89PNG\r\n\x1a\n" + b"\x00" * size
    return "data:image/png;base64," + base64.b64encode(png).decode()


class CountingStream(io.RawIOBase):
    """``size`` bytes of filler, made as they are read (never held); counts what was read."""

    def __init__(self, size: int):
        self.size, self.position, self.read_bytes = size, 0, 0

    def readable(self):
        return True

    def seekable(self):  # the test client measures the stream by seeking to its end
        return True

    def seek(self, offset, whence=0):
        self.position = {0: offset, 1: self.position + offset, 2: self.size + offset}[whence]
        return self.position

    def tell(self):
        return self.position

    def readinto(self, buffer):
        n = max(0, min(len(buffer), self.size - self.position))
        buffer[:n] = b" " * n
        self.position += n
        self.read_bytes += n
        return n


# --- the catalogue --------------------------------------------------------------------


@dataclass
class Case:
    name: str
    method: str
    path: str  # {evolution}, {perturbation}, {model}, {shown0} are filled in at run time
    status: int
    says: str  # lower-case text the problem's title or detail must contain
    json: Any = None
    data: str | bytes | Callable[[], str] | None = None
    content_type: str = "application/json"
    headers: dict = field(default_factory=dict)
    stream: int = 0  # bytes of a streamed body (not held in memory)

    def __str__(self):
        return self.name


E = "/api/evolutions/{evolution}"
P = "/api/perturbations"
M = "/api/models"
PARSE = "/api/expressions/parse"


def save(**fields) -> dict:
    return {"name": "n", "genome": GENOME, **fields}


CASES = [
    # expressions
    Case("parse: unknown function", "POST", PARSE, 422, "unknown", json={"text": "foo(x)"}),
    Case("parse: wrong arity", "POST", PARSE, 422, "argument", json={"text": "sin(x, y)"}),
    Case("parse: number for text", "POST", PARSE, 422, "text", json={"text": 5}),
    Case("parse: text too long", "POST", PARSE, 422, "text", json={"text": "x+" * 5001}),
    Case("parse: control character", "POST", PARSE, 422, "character", json={"text": "sin(x)\x00"}),
    Case("parse: parentheses bomb", "POST", PARSE, 422, "parenthes", json={"text": "(" * 200 + "x" + ")" * 200}),
    Case("parse: nested too deep", "POST", PARSE, 422, "deeper", json={"text": "sin(" * 40 + "x" + ")" * 40}),
    Case("parse: axes with two", "POST", PARSE, 422, "3 expressions", json={"text": "x; y", "mode": "axes"}),
    Case("parse: unknown mode", "POST", PARSE, 422, "mode", json={"text": "x", "mode": "radial"}),
    Case("parse: unknown field", "POST", PARSE, 422, "colour", json={"text": "x", "colour": 1}),
    Case("parse: not JSON", "POST", PARSE, 400, "not valid json", data="{text: x}"),
    Case("parse: empty body", "POST", PARSE, 400, "not valid json", data=""),
    Case("parse: JSON nested 10,000 deep", "POST", PARSE, 400, "nested", data="[" * 10_000 + "]" * 10_000),
    Case("parse: a list for a body", "POST", PARSE, 422, "json object", json=[]),
    Case("parse: form body", "POST", PARSE, 415, "application/json", data="text=x",
         content_type="application/x-www-form-urlencoded"),
    Case("parse: text/plain", "POST", PARSE, 415, "application/json", data='{"text": "x"}', content_type="text/plain"),
    # starting an evolution
    Case("start: population 0", "POST", "/api/evolutions", 422, "population", json={"params": {"population": 0}}),
    Case("start: population -1", "POST", "/api/evolutions", 422, "population", json={"params": {"population": -1}}),
    Case("start: population 10^9", "POST", "/api/evolutions", 422, "population", json={"params": {"population": 10**9}}),
    Case("start: population as a string", "POST", "/api/evolutions", 422, "population",
         json={"params": {"population": "100"}}),
    Case("start: population true", "POST", "/api/evolutions", 422, "population", json={"params": {"population": True}}),
    Case("start: mutation NaN", "POST", "/api/evolutions", 422, "mutation",
         data=body_text({"params": {"mutation": "@v"}}, v="NaN")),
    Case("start: crossover Infinity", "POST", "/api/evolutions", 422, "crossover",
         data=body_text({"params": {"crossover": "@v"}}, v="Infinity")),
    Case("start: unknown mode", "POST", "/api/evolutions", 422, "mode", json={"params": {"mode": "sideways"}}),
    Case("start: unknown parameter", "POST", "/api/evolutions", 422, "colour", json={"params": {"colour": "red"}}),
    Case("start: params a list", "POST", "/api/evolutions", 422, "params", json={"params": [1, 2]}),
    Case("start: tournament over population", "POST", "/api/evolutions", 422, "tournament",
         json={"params": {"population": 10, "tournament": 11}}),
    Case("start: init_depth backwards", "POST", "/api/evolutions", 422, "init_depth", json={"params": {"init_depth": [5, 2]}}),
    Case("start: seed 2^64", "POST", "/api/evolutions", 422, "seed", json={"params": {"seed": 2**64}}),
    Case("start: unknown model", "POST", "/api/evolutions", 404, "no model", json={"params": {"model_id": "nope"}}),
    Case("start: model id with unicode", "POST", "/api/evolutions", 422, "model_id",
         json={"params": {"model_id": "hüman\u202e"}}),
    Case("start: unknown seed perturbation", "POST", "/api/evolutions", 404, "no perturbation",
         json={"seed_perturbation_id": 999_999}),
    Case("start: seed perturbation id 10^30", "POST", "/api/evolutions", 422, "seed_perturbation_id",
         json={"seed_perturbation_id": 10**30}),
    Case("start: seed perturbation id true", "POST", "/api/evolutions", 422, "seed_perturbation_id",
         json={"seed_perturbation_id": True}),
    Case("save: parent id true", "POST", P, 422, "parent_id", json=save(parent_id=True)),
    Case("start: seed genome unknown name", "POST", "/api/evolutions", 422, "unknown function",
         json={"seed_genome": {"mode": "uniform", "trees": [["tan", "x"]]}}),
    # stepping
    Case("step: pick not in the nine", "POST", E + "/steps", 422, "pick", json={"picks": ["not-one-of-the-nine"]}),
    # Not the client's mistake: the nine changed since it read them (a step elsewhere, a seed).
    Case("step: a pick from an earlier generation", "POST", E + "/steps", 409, "no longer on show",
         json={"picks": ["{stale}"]}),
    Case("step: no picks", "POST", E + "/steps", 422, "picks", json={"picks": []}),
    Case("step: ten picks", "POST", E + "/steps", 422, "picks", json={"picks": ["{shown0}"] * 10}),
    Case("step: a pick 100 kB long", "POST", E + "/steps", 422, "picks", json={"picks": ["p" * 100_000]}),
    Case("step: picks a string", "POST", E + "/steps", 422, "picks", json={"picks": "{shown0}"}),
    Case("step: generations 10^6", "POST", E + "/steps", 422, "generations",
         json={"picks": ["{shown0}"], "generations": 10**6}),
    Case("step: generations 0", "POST", E + "/steps", 422, "generations", json={"picks": ["{shown0}"], "generations": 0}),
    Case("step: generations 1.5", "POST", E + "/steps", 422, "generations", json={"picks": ["{shown0}"], "generations": 1.5}),
    Case("step: generations a string", "POST", E + "/steps", 422, "generations",
         json={"picks": ["{shown0}"], "generations": "5"}),
    Case("step: too much work", "POST", E + "/steps", 422, "at most 133 generations per step",
         json={"picks": ["{shown0}"], "generations": 1000}),
    Case("step: stale version", "POST", E + "/steps", 409, "version", json={"picks": ["{shown0}"], "expected_version": 1}),
    Case("step: a gzip body", "POST", E + "/steps", 415, "content-encoding",
         data=gzip.compress(b'{"picks": ["0"]}'), headers={"Content-Encoding": "gzip"}),
    Case("start: two seeds at once", "POST", "/api/evolutions", 422, "at most one",
         json={"seed_perturbation_id": 1, "seed_genome": GENOME}),
    Case("generation: a full-width digit", "GET", E + "/generations/\uff11", 404, "not found"),
    Case("health: a doubled slash", "GET", "/api//health", 404, "not found"),
    Case("step: unknown evolution", "POST", "/api/evolutions/" + "A" * 32 + "/steps", 404, "no evolution",
         json={"picks": ["x"]}),
    Case("step: id with a dot-dot", "POST", "/api/evolutions/..%2F..%2Fetc/steps", 404, "not found", json={"picks": ["x"]}),
    Case("step: null body", "POST", E + "/steps", 422, "json object", data="null"),
    Case("step: wrong content type", "POST", E + "/steps", 415, "application/json", data="picks=a", content_type="text/plain"),
    # seeding
    Case("seed: neither", "POST", E + "/seeds", 422, "exactly one", json={}),
    Case("seed: both", "POST", E + "/seeds", 422, "exactly one", json={"perturbation_id": 1, "genome": GENOME}),
    Case("seed: wrong arity", "POST", E + "/seeds", 422, "argument", json={"genome": {"mode": "uniform", "trees": [["add", "x"]]}}),
    Case("seed: another mode", "POST", E + "/seeds", 422, "cannot join",
         json={"genome": {"mode": "axes", "trees": ["x", "y", "z"]}}),
    Case("seed: unknown perturbation", "POST", E + "/seeds", 404, "no perturbation", json={"perturbation_id": 999_999}),
    # Past the 2 MiB a body other than a model's may be: refused before it is parsed.
    Case("seed: a million nodes", "POST", E + "/seeds", 413, "at most 2 mib",
         data=lambda: '{"genome": {"mode": "uniform", "trees": [' + million_node_tree_text() + "]}}"),
    Case("seed: depth 10,000", "POST", E + "/seeds", 400, "nested",
         data=lambda: '{"genome": {"mode": "uniform", "trees": [' + deep_tree_text(10_000) + "]}}"),
    # history and branches
    Case("generation: not there", "GET", E + "/generations/999", 404, "no generation"),
    Case("generation: negative", "GET", E + "/generations/-1", 404, "not found"),
    Case("generation: 10^14", "GET", E + "/generations/99999999999999", 404, "not found"),
    Case("generation: not a number", "GET", E + "/generations/abc", 404, "not found"),
    Case("read: unknown evolution", "GET", "/api/evolutions/" + "B" * 32, 404, "no evolution"),
    Case("generation numbers: unknown evolution", "GET", "/api/evolutions/" + "C" * 32 + "/generations", 404, "no evolution"),
    Case("branch: generation not there", "POST", E + "/branches", 404, "no generation", json={"generation": 999}),
    Case("branch: generation -1", "POST", E + "/branches", 422, "generation", json={"generation": -1}),
    Case("branch: generation as a string", "POST", E + "/branches", 422, "generation", json={"generation": "0"}),
    # saving to the gallery
    Case("save: empty name", "POST", P, 422, "name", json=save(name="")),
    Case("save: blank name", "POST", P, 422, "blank", json=save(name="   ")),
    Case("save: name 101 characters", "POST", P, 422, "name", json=save(name="x" * 101)),
    Case("save: name with a bell", "POST", P, 422, "control", json=save(name="bell\x07")),
    Case("save: name with a right-to-left override", "POST", P, 422, "control", json=save(name="abc\u202egnp.exe")),
    Case("save: name with a lone surrogate", "POST", P, 422, "unicode", data='{"name": "a\\ud800", "genome": {"mode": "uniform", "trees": ["x"]}}'),
    Case("save: name that NFC makes 200 long", "POST", P, 422, "at most 100", json=save(name="\u0958" * 100)),
    Case("save: note 1001 characters", "POST", P, 422, "note", json=save(note="n" * 1001)),
    Case("save: unknown function", "POST", P, 422, "unknown function", json=save(genome={"mode": "uniform", "trees": [["nope", "x"]]})),
    Case("save: unknown variable", "POST", P, 422, "unknown variable", json=save(genome={"mode": "uniform", "trees": [["sin", "w"]]})),
    Case("save: wrong arity", "POST", P, 422, "argument", json=save(genome={"mode": "uniform", "trees": [["sin", "x", "y"]]})),
    Case("save: NaN constant", "POST", P, 422, "not finite",
         data=body_text(save(genome={"mode": "uniform", "trees": [["add", "x", "@c"]]}), c="NaN")),
    Case("save: huge constant", "POST", P, 422, "outside", json=save(genome={"mode": "uniform", "trees": [["add", "x", 1e308]]})),
    Case("save: constant as a string", "POST", P, 422, "constant is a json number",
         json=save(genome={"mode": "uniform", "trees": [["add", "x", "1.5"]]})),
    Case("save: axes with one tree", "POST", P, 422, "takes 3", json=save(genome={"mode": "axes", "trees": ["x"]})),
    Case("save: tree too deep", "POST", P, 422, "deeper", data=lambda: json.dumps(save()).replace(
        '[["sin", ["mul", "y", "t"]]]', "[" + deep_tree_text(18) + "]")),
    Case("save: a million nodes", "POST", P, 413, "at most 2 mib", data=lambda: json.dumps(save()).replace(
        '[["sin", ["mul", "y", "t"]]]', "[" + million_node_tree_text() + "]")),
    Case("save: 262,143 nodes within the depth limit", "POST", P, 422, "more than 500 nodes",
         data=lambda: json.dumps(save()).replace('[["sin", ["mul", "y", "t"]]]', "[" + balanced_tree_text(17) + "]")),
    Case("save: thumbnail not PNG", "POST", P, 422, "png", json=save(thumbnail="data:image/gif;base64,R0lGOD")),
    Case("save: thumbnail not base64", "POST", P, 422, "base64", json=save(thumbnail="not base64 !!")),
    Case("save: thumbnail too large", "POST", P, 413, "thumbnail", json=save(thumbnail=tiny_png_data_url(520 * 1024))),
    Case("save: unknown model", "POST", P, 404, "no model", json=save(model_id="no-such-model")),
    Case("save: unknown parent", "POST", P, 404, "no perturbation", json=save(parent_id=999_999)),
    Case("save: parent id 2^40", "POST", P, 422, "parent_id", json=save(parent_id=2**40)),
    Case("save: unknown field", "POST", P, 422, "owner_token", json=save(owner_token="mine")),
    Case("save: 100 MB body", "POST", P, 413, "too large", stream=HUNDRED_MB),
    # the gallery
    Case("list: limit 0", "GET", P + "?limit=0", 422, "limit"),
    Case("list: limit 10^9", "GET", P + "?limit=1000000000", 422, "limit"),
    Case("list: limit not a number", "GET", P + "?limit=ten", 422, "limit"),
    Case("list: unknown sort", "GET", P + "?sort=sideways", 422, "sort"),
    Case("list: garbage cursor", "GET", P + "?cursor=garbage!!", 400, "cursor"),
    Case("list: forged cursor", "GET", P + "?cursor=" + base64.urlsafe_b64encode(b'["2020-01-01T00:00:00", 1e30]').decode(),
         400, "cursor"),
    Case("list: NUL in the search", "GET", P + "?q=a%00b", 422, "control"),
    Case("list: search 101 characters", "GET", P + "?q=" + "q" * 101, 422, "q"),
    Case("list: unknown parameter", "GET", P + "?colour=red", 422, "colour"),
    Case("read: unknown perturbation", "GET", P + "/999999", 404, "no perturbation"),
    Case("read: perturbation id not a number", "GET", P + "/abc", 404, "not found"),
    Case("read: perturbation id 10^20", "GET", P + "/100000000000000000000", 404, "not found"),
    Case("delete: perturbation id 10^12", "DELETE", P + "/1000000000000", 404, "out of range"),
    Case("delete: perturbation id of 5,000 digits", "DELETE", P + "/" + "9" * 5000, 404, "not found"),
    Case("generation: 5,000 digits", "GET", E + "/generations/" + "9" * 5000, 404, "not found"),
    Case("delete: no token", "DELETE", P + "/{perturbation}", 403, "owner token"),
    Case("delete: wrong token", "DELETE", P + "/{perturbation}", 403, "owner token", headers={"Authorization": "Bearer nope"}),
    Case("delete: unknown perturbation", "DELETE", P + "/999999", 404, "no perturbation", headers={"Authorization": "Bearer x"}),
    Case("thumbnail: none saved", "GET", P + "/{perturbation}/thumbnail.png", 404, "no thumbnail"),
    Case("shader: unknown target", "GET", P + "/{perturbation}/shader?target=hlsl", 422, "target"),
    Case("bake: unknown format", "GET", P + "/{perturbation}/bake?format=fbx", 422, "format"),
    Case("bake: t NaN", "GET", P + "/{perturbation}/bake?t=nan", 422, "t"),
    Case("bake: t 1e308", "GET", P + "/{perturbation}/bake?t=1e308", 422, "t"),
    Case("bake: amplitude inf", "GET", P + "/{perturbation}/bake?amplitude=inf", 422, "amplitude"),
    Case("bake: unknown model", "GET", P + "/{perturbation}/bake?model=nope", 404, "no model"),
    Case("bake: 3mf of size 0 mm", "GET", P + "/{perturbation}/bake?format=3mf&size_mm=0", 422, "size_mm"),
    Case("animation: 10^6 frames", "GET", P + "/{perturbation}/animation?frames=1000000", 422, "frames"),
    Case("animation: one frame", "GET", P + "/{perturbation}/animation?frames=1", 422, "frames"),
    Case("animation: amplitude NaN", "GET", P + "/{perturbation}/animation?amplitude=nan", 422, "amplitude"),
    Case("animation: unknown model", "GET", P + "/{perturbation}/animation?model=nope", 404, "no model"),
    Case("shaders: unknown function", "POST", "/api/shaders", 422, "unknown",
         json={"genome": {"mode": "uniform", "trees": [["system", "x"]]}}),
    Case("shaders: user text as a tree", "POST", "/api/shaders", 422, "variable",
         json={"genome": {"mode": "uniform", "trees": ["x); discard; //"]}}),
    Case("bakes: no genome", "POST", "/api/bakes", 422, "genome", json={"format": "stl"}),
    Case("bakes: unknown format", "POST", "/api/bakes", 422, "format",
         json={"genome": {"mode": "uniform", "trees": ["x"]}, "format": "fbx"}),
    Case("bakes: frames 10^9", "POST", "/api/bakes", 422, "frames",
         json={"genome": {"mode": "uniform", "trees": ["x"]}, "format": "glb-animation", "frames": 10**9}),
    Case("bakes: t infinite", "POST", "/api/bakes", 422, "t",
         data='{"genome": {"mode": "uniform", "trees": ["x"]}, "t": Infinity}'),
    # models
    Case("upload: not JSON", "POST", M, 400, "not valid json", data="solid cube\nfacet normal 0 0 1\n"),
    Case("upload: truncated", "POST", M, 400, "not valid json", data=json.dumps({"name": "t", "model": TETRA})[:-40]),
    Case("upload: 100 MB body", "POST", M, 413, "too large", stream=HUNDRED_MB),
    Case("upload: claims 10^9 vertices", "POST", M, 422, "count", json={"name": "m", "model": model_with(count=10**9)}),
    Case("upload: more than 500,000 vertices", "POST", M, 413, "500,000",
         data=lambda: json.dumps({"name": "m", "model": model_with(position=[0.5] * 1_500_003)})),
    Case("upload: NaN position", "POST", M, 422, "finite",
         data=body_text({"name": "m", "model": model_with(position=["@n", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1])}, n="NaN")),
    Case("upload: Infinity position", "POST", M, 422, "finite",
         data=body_text({"name": "m", "model": model_with(position=["@n", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1])}, n="-Infinity")),
    Case("upload: NaN elsewhere", "POST", M, 422, "nan",
         data=body_text({"name": "m", "model": {**TETRA, "metadata": {"version": "@n"}}}, n="NaN")),
    Case("upload: index out of range", "POST", M, 422, "out of range", json={"name": "m", "model": model_with(index=[0, 1, 9])}),
    Case("upload: negative index", "POST", M, 422, "out of range", json={"name": "m", "model": model_with(index=[0, 1, -1])}),
    Case("upload: fractional index", "POST", M, 422, "whole", json={"name": "m", "model": model_with(index=[0, 1, 1.5])}),
    Case("upload: strings for numbers", "POST", M, 422, "numbers",
         json={"name": "m", "model": model_with(position=["0", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1])}),
    Case("upload: booleans for numbers", "POST", M, 422, "numbers",
         json={"name": "m", "model": model_with(position=[True, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1])}),
    Case("upload: nested arrays", "POST", M, 422, "flat", json={"name": "m", "model": model_with(position=[[0, 0, 0]] * 4)}),
    Case("upload: itemSize 2", "POST", M, 422, "itemsize", json={"name": "m", "model": model_with(itemSize=2)}),
    Case("upload: not three.js", "POST", M, 422, "three.js", json={"name": "m", "model": {"nothing": True}}),
    Case("upload: geometries not a list", "POST", M, 422, "geometries", json={"name": "m", "model": {"geometries": {}}}),
    Case("upload: 65 geometries", "POST", M, 413, "geometries", json={"name": "m", "model": {"geometries": [TETRA] * 65}}),
    Case("upload: model a list", "POST", M, 422, "model", json={"name": "m", "model": [TETRA]}),
    Case("upload: no model", "POST", M, 422, "model", json={"name": "m"}),
    Case("upload: empty name", "POST", M, 422, "name", json={"name": "", "model": TETRA}),
    Case("upload: name with escape codes", "POST", M, 422, "control", json={"name": "\x1b[31mred", "model": TETRA}),
    Case("models: limit 0", "GET", M + "?limit=0", 422, "limit"),
    Case("models: garbage cursor", "GET", M + "?cursor=%%%", 400, "cursor"),
    Case("models: unknown model", "GET", M + "/nope", 404, "no model"),
    Case("models: id with a slash", "GET", M + "/a%2Fb", 404, "not found"),
    Case("models: delete a sample", "DELETE", M + "/human", 403, "owner token", headers={"Authorization": "Bearer x"}),
    Case("models: delete with a wrong token", "DELETE", M + "/{model}", 403, "owner token",
         headers={"Authorization": "Bearer wrong"}),
    Case("models: delete unknown", "DELETE", M + "/nope", 404, "no model", headers={"Authorization": "Bearer x"}),
    # anywhere
    Case("unknown endpoint", "GET", "/api/nope", 404, "no such api endpoint"),
    Case("health: method not allowed", "PATCH", "/api/health", 405, "method"),
    Case("primitives: method not allowed", "DELETE", "/api/primitives", 405, "method"),
    Case("list evolutions: there is no such list", "GET", "/api/evolutions", 405, "method"),
]


# --- the world the cases run in -----------------------------------------------------------


@pytest.fixture(scope="module", params=["sqlite", "postgres"])
def world(request, tmp_path_factory):
    if request.param == "sqlite":
        url = f"sqlite:///{tmp_path_factory.mktemp('hostile') / 'hostile.sqlite3'}"
    else:
        if not POSTGRES_URL:
            if IN_CI:
                pytest.fail("SHAPEBREEDER_TEST_POSTGRES_URL is not set in CI: PostgreSQL is missing")
            pytest.skip("PostgreSQL not available (set SHAPEBREEDER_TEST_POSTGRES_URL)")
        engine = create_engine(normalise_url(POSTGRES_URL), isolation_level="AUTOCOMMIT")
        with engine.connect() as connection:
            connection.execute(text("DROP SCHEMA IF EXISTS public CASCADE"))
            connection.execute(text("CREATE SCHEMA public"))
        engine.dispose()
        url = POSTGRES_URL
    app = create_app({"DATABASE_URL": url, "TESTING": True, "RATE_LIMIT": "off"})
    client = app.test_client()
    evolution = client.post("/api/evolutions", json={"params": {"population": 300, "seed": 1}}).get_json()
    client.post(f"/api/evolutions/{evolution['id']}/steps", json={"picks": [evolution["shown"][0]["id"]]})
    perturbation = client.post(P, json=save(name="kept")).get_json()
    model = client.post(M, json={"name": "tetra", "model": TETRA}).get_json()
    yield {"app": app, "client": client, "evolution": evolution["id"], "perturbation": perturbation["id"],
           "model": model["id"]}
    app.extensions["shapebreeder.database"].dispose()


def snapshot(app) -> dict:
    """Everything a bad request must leave alone."""
    with app.extensions["shapebreeder.database"].session() as session:
        return {
            "counts": [session.scalar(select(func.count()).select_from(t)) for t in (Evolution, Generation, Model, Perturbation)],
            "evolutions": sorted(session.execute(select(Evolution.id, Evolution.version, Evolution.generation)).all()),
            "generations": session.execute(select(func.max(Generation.number), func.count(Generation.picks))).one(),
            "perturbations": sorted(session.scalars(select(Perturbation.id))),
            "models": sorted(session.scalars(select(Model.id))),
        }


def fill(template: str, values: dict) -> str:
    for key, value in values.items():
        template = template.replace("{" + key + "}", str(value))
    return template


def fill_json(node, values: dict):
    if isinstance(node, str):
        return fill(node, values)
    if isinstance(node, list):
        return [fill_json(v, values) for v in node]
    if isinstance(node, dict):
        return {k: fill_json(v, values) for k, v in node.items()}
    return node


def good_request(client, case: Case, values: dict):
    """A valid request to the endpoint the case attacked (the server still works)."""
    path = case.path.split("?")[0]
    evolution = f"/api/evolutions/{values['evolution']}"
    if path == PARSE:
        return client.post(PARSE, json={"text": "sin(x * t)"})
    if path == "/api/evolutions":
        return client.post("/api/evolutions", json={"params": {"population": 9, "seed": 2}})
    if path.endswith("/steps"):
        return client.post(evolution + "/steps", json={"picks": [values["shown0"]]})
    if path.endswith("/seeds"):
        return client.post(evolution + "/seeds", json={"genome": {"mode": "uniform", "trees": [["cos", "y"]]}})
    if path.endswith("/branches"):
        return client.post(evolution + "/branches", json={"generation": 0})
    if "/generations/" in path or path.startswith("/api/evolutions/"):
        return client.get(evolution + "/generations/0")
    if path == P and case.method == "POST":
        return client.post(P, json=save(name="good"))
    if path.startswith(P):
        return client.get(f"{P}/{values['perturbation']}/shader?target=glsl" if "{perturbation}" in case.path else P)
    if path.startswith(M) and case.method in ("POST", "DELETE"):
        created = client.post(M, json={"name": "good", "model": TETRA}).get_json()
        return client.delete(f"{M}/{created['id']}", headers={"Authorization": f"Bearer {created['owner_token']}"})
    if path.startswith(M):
        return client.get(M)
    return client.get("/api/health")


def send(client, case: Case, values: dict):
    kwargs: dict = {"headers": case.headers}
    url = fill(case.path, values)
    if case.stream:
        stream = CountingStream(case.stream)
        kwargs.update(input_stream=stream, content_length=case.stream, content_type=case.content_type)
        response = client.open(url, method=case.method, **kwargs)
        # refused from Content-Length alone, before the body is read
        assert stream.read_bytes < 1024 * 1024, stream.read_bytes
        return response
    if case.json is not None:
        kwargs.update(data=json.dumps(fill_json(case.json, values)), content_type=case.content_type)
    elif case.data is not None:
        data = case.data() if callable(case.data) else case.data
        kwargs.update(data=fill(data, values) if isinstance(data, str) and len(data) < 100_000 else data,
                      content_type=case.content_type)
    return client.open(url, method=case.method, **kwargs)


def test_the_catalogue_is_large_and_covers_every_endpoint(world):
    assert len(CASES) >= 60
    assert len({c.name for c in CASES}) == len(CASES)
    from shapebreeder.api.endpoints import REGISTRY

    attacked = {c.path.split("?")[0].removeprefix("/api") for c in CASES}
    for spec in REGISTRY:
        pattern = "^" + re.sub(r"<(?:\w+:)?(\w+)>", "[^/]+", spec.rule) + "$"
        assert any(re.match(pattern, path) for path in attacked), (spec.method, spec.rule)


@pytest.mark.parametrize("case", CASES, ids=str)
def test_bad_request_is_a_named_problem_and_changes_nothing(world, case):
    app, client = world["app"], world["client"]
    current = client.get(f"/api/evolutions/{world['evolution']}").get_json()
    shown_now = {i["id"] for i in current["shown"]}
    first = client.get(f"/api/evolutions/{world['evolution']}/generations/0").get_json()
    stale = next(i["id"] for i in first["shown"] if i["id"] not in shown_now)  # shown once, not now
    values = {**world, "shown0": current["shown"][0]["id"], "stale": stale}
    before = snapshot(app)
    response = send(client, case, values)
    assert response.status_code == case.status, (case.name, response.get_data(as_text=True)[:500])
    assert response.mimetype == "application/problem+json", case.name
    problem = response.get_json()
    assert set(problem) >= {"type", "title", "status", "detail"} and problem["status"] == case.status
    said = (problem["title"] + " " + problem["detail"]).lower()
    assert case.says in said, (case.name, problem)
    assert len(response.data) < 20_000, "a problem names the problem; it does not echo the input"
    assert snapshot(app) == before, case.name
    good = good_request(client, case, values)
    assert 200 <= good.status_code < 300, (case.name, good.get_data(as_text=True)[:300])
