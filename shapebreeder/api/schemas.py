"""Request and response bodies (pydantic v2); the OpenAPI document is made from them."""

from __future__ import annotations

import unicodedata
from datetime import datetime
from typing import Annotated, Any, Literal

from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    WithJsonSchema,
    model_validator,
)

from ..evolution.params import FITNESS_METHODS, MAX_SEED, Params
from ..export.glb_animation import MAX_FRAMES, MIN_FRAMES
from ..export.print3d import DEFAULT_SIZE_MM
from ..expr.primitives import PRIMITIVES, VARIABLES
from ..expr.tree import MAX_CONSTANT, MAX_DEPTH, MAX_NODES, MODES

# Every integer id in the database is a 32-bit column on PostgreSQL; larger numbers
# are refused here rather than overflowing in the driver.
MAX_DB_ID = 2**31 - 1
# Evolution ids, owner tokens and model ids are URL-safe tokens (secrets.token_urlsafe).
TOKEN_PATTERN = r"^[A-Za-z0-9_-]{1,64}$"


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


# Format characters that writing needs: the zero-width non-joiner and joiner (Persian,
# Indic scripts, emoji sequences such as a family), and the left-to-right, right-to-left
# and Arabic letter marks (Hebrew and Arabic mixed with Latin or digits; they turn no run
# of text around, found from outside). Bidi overrides, embeddings and isolates stay refused.
JOINERS = "\u200c\u200d\u200e\u200f\u061c"


# Letters that draw nothing (Hangul fillers, the braille blank): a name of only these,
# and spaces, is blank (found from outside: U+2800 and U+3164 made names that look empty).
BLANK_LOOKING = frozenset("\u115f\u1160\u3164\uffa0\u2800")


def _refused(c: str) -> bool:
    """Control, format (but JOINERS), private-use, surrogate, line and paragraph
    separators (U+2028, U+2029: they break a line where a name has none), and
    noncharacters (U+FDD0-FDEF and the last two of each plane)."""
    if c in "\n\t" or c in JOINERS:
        return False
    code = ord(c)
    return (unicodedata.category(c) in ("Cc", "Cf", "Cs", "Co", "Zl", "Zp")
            or 0xFDD0 <= code <= 0xFDEF or code & 0xFFFE == 0xFFFE)


def clean_label(value: str, field: str) -> str:
    """Trim a name or note; refuse control characters (they hide text in a gallery);
    one of only blank-looking letters is blank."""
    value = unicodedata.normalize("NFC", value).strip()
    if any(_refused(c) for c in value):
        raise ValueError(f"{field} must not contain control characters")
    if all(c.isspace() or c in BLANK_LOOKING for c in value):
        return ""
    return value


def _label(field: str, max_length: int, blank_ok: bool = False):
    def check(value: str) -> str:
        value = clean_label(value, field)
        if not value and not blank_ok:
            raise ValueError(f"{field} must not be blank")
        # NFC can lengthen a string (U+0958 becomes two code points): check again.
        if len(value) > max_length:
            raise ValueError(f"{field} must be at most {max_length} characters "
                             f"(it is {len(value)} in Unicode's composed form, NFC)")
        return value

    return AfterValidator(check)


def _printable(value: str) -> str:
    """Query text: no control characters or lone surrogates (no database stores them),
    in the composed form (NFC) names and notes are stored in, so "e" + U+0301 finds "é"."""
    if any(unicodedata.category(c) in ("Cc", "Cs") for c in value):
        raise ValueError("must not contain control characters")
    return unicodedata.normalize("NFC", value)


def _whole(value: Any) -> Any:
    # As the engine reads integers: a JSON true or "100" is not a number; 50.0 is 50.
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError("must be an integer")
    if isinstance(value, float):
        if not value.is_integer():
            raise ValueError("must be a whole number")
        return int(value)
    return value


Whole = Annotated[int, BeforeValidator(_whole)]
Number = Annotated[float, Field(strict=True, allow_inf_nan=False)]
DbId = Annotated[Whole, Field(ge=1, le=MAX_DB_ID)]  # a JSON true is not perturbation 1
Token = Annotated[str, Field(pattern=TOKEN_PATTERN)]
QueryText = Annotated[str, AfterValidator(_printable)]

# --- expressions ------------------------------------------------------------------

_UNARY = sorted(name for name, p in PRIMITIVES.items() if p.arity == 1)
_BINARY = sorted(name for name, p in PRIMITIVES.items() if p.arity == 2)
TREE_REF = {"$ref": "#/components/schemas/Tree"}
# The tree grammar as JSON Schema, for the OpenAPI document.  Depth and size limits
# cannot be said in JSON Schema; the validator (expr.tree) enforces them.
TREE_SCHEMA = {
    "description": f"An expression tree: a constant, a variable, or [function, argument trees...]; "
                   f"at most {MAX_DEPTH} deep and {MAX_NODES} nodes",
    "anyOf": [
        {"type": "number", "minimum": -MAX_CONSTANT, "maximum": MAX_CONSTANT},
        {"type": "string", "enum": list(VARIABLES)},
        {"type": "array", "minItems": 2, "maxItems": 2, "prefixItems": [{"enum": _UNARY}, TREE_REF]},
        {"type": "array", "minItems": 3, "maxItems": 3, "prefixItems": [{"enum": _BINARY}, TREE_REF, TREE_REF]},
    ],
}
# pydantic resolves a "$ref" it is handed; this marker becomes TREE_REF in the document.
TREE_MARKER = {"x-shapebreeder-tree": True}
TreeJson = Annotated[Any, WithJsonSchema(TREE_MARKER)]
Mode = Literal["uniform", "axes", "normal"]


class GenomeIn(Strict):
    mode: Mode = "uniform"
    trees: list[TreeJson] = Field(min_length=1, max_length=3,
                                  description="one tree, or three for mode axes (x, y, z)")

    @model_validator(mode="after")
    def _count(self):
        if len(self.trees) != MODES[self.mode]:
            raise ValueError(f"mode {self.mode} takes {MODES[self.mode]} tree(s), got {len(self.trees)}")
        return self

    def as_json(self) -> dict:
        """For validate_genome, without model_dump's deep copy (a hostile tree is huge)."""
        return {"mode": self.mode, "trees": list(self.trees)}


class GenomeOut(BaseModel):
    mode: Mode
    trees: list[TreeJson]


class ParseIn(Strict):
    text: str = Field(max_length=10_000, description="infix text, e.g. sin(y * t); for axes three separated by ';'")
    mode: Mode = "uniform"


class ExpressionOut(BaseModel):
    genome: GenomeOut
    text: str
    glsl: str


class PrimitiveOut(BaseModel):
    name: str
    arity: int
    infix: str | None


class PrimitivesOut(BaseModel):
    primitives: list[PrimitiveOut]
    variables: list[str]
    constant_range: tuple[float, float] = Field(
        description="where the engine draws new random constants; a tree may hold any within ±max_constant")
    max_constant: float = Field(description="the largest |constant| a tree may hold")
    max_depth: int
    max_nodes: int
    modes: dict[str, int]


# --- evolutions -------------------------------------------------------------------


class ExtentOut(BaseModel):
    """Where a shown individual reaches (evolution/extents.py), for framing the view."""

    low: tuple[float, float, float]
    high: tuple[float, float, float]


class SplitOut(BaseModel):
    """The grid's form of ``glsl`` split at time (expr/glsl.split)."""

    prepass: str = Field(description=(
        "a GLSL ES 3.00 vertex shader that computes the displacement's time-free parts "
        "once per vertex from `in vec3 position` into `out vec4 sbStatic` (transform feedback)"))
    glsl: str = Field(description="the declarations of `glsl`, reading those parts from `in vec4 sbStatic`")
    values: int = Field(ge=1, le=4, description="how many components of sbStatic are used (x, then y, z, w)")


class IndividualOut(BaseModel):
    id: str
    genome: GenomeOut
    text: str
    glsl: str
    split: SplitOut | None = Field(None, description=(
        "the same displacement with what does not change with time computed once per vertex; "
        "null when every operation depends on time"))
    extent: ExtentOut | None = Field(None, description=(
        "a box holding the displaced model over the whole loop (t in [-10, 10], amplitude 1): "
        "per time the 1st to 99th percentile of 500 of its vertices on each axis, joined over "
        "8 times; null when the model has no vertices"))


_DEFAULTS = Params()


class EvolutionParamsIn(Strict):
    """The engine's Params (evolution/params.py), field for field, range for range.

    The engine validates again (it is the source of truth); tests/api check that the
    two accept and refuse the same parameters.
    """

    population: Whole = Field(_DEFAULTS.population, ge=9, le=10_000)
    shown: Whole = Field(_DEFAULTS.shown, ge=1, le=100, description="at most population")
    mode: Mode = _DEFAULTS.mode
    crossover: Number = Field(_DEFAULTS.crossover, ge=0.0, le=1.0)
    mutation: Number = Field(_DEFAULTS.mutation, ge=0.0, le=1.0)
    init_depth: tuple[Annotated[Whole, Field(ge=0, le=8)], Annotated[Whole, Field(ge=0, le=8)]] = Field(
        _DEFAULTS.init_depth, description="[min, max] depth of the first generation's trees")
    height_limit: Whole = Field(_DEFAULTS.height_limit, ge=1, le=MAX_DEPTH,
                                description="at least init_depth's max")
    tournament: Whole = Field(_DEFAULTS.tournament, ge=1, le=10_000, description="at most population")
    fitness: Literal[FITNESS_METHODS] = _DEFAULTS.fitness  # type: ignore[valid-type]
    seed: Whole | None = Field(None, ge=0, le=MAX_SEED, description="drawn at random when missing")
    max_displacement: Number = Field(_DEFAULTS.max_displacement, ge=0.1, le=100.0)
    model_id: Token | None = Field(None, description="the model it evolves on (default: human)")

    @model_validator(mode="after")
    def _together(self):
        # The engine's cross-field rules, in the engine's order.
        if self.shown > min(self.population, 100):
            raise ValueError(f"shown must be at most population ({self.population})")
        if self.init_depth[0] > self.init_depth[1]:
            raise ValueError("init_depth's min is greater than its max")
        if self.height_limit < self.init_depth[1]:
            raise ValueError(f"height_limit must be at least init_depth's maximum ({self.init_depth[1]})")
        if self.tournament > self.population:
            raise ValueError(f"tournament must be at most population ({self.population})")
        return self

    def engine_json(self) -> dict:
        """What the caller gave, for ``Params.from_json`` (which fills the defaults)."""
        return self.model_dump(exclude_unset=True, exclude={"model_id"})


class EvolutionParamsOut(BaseModel):
    population: int
    shown: int
    mode: Mode
    crossover: float
    mutation: float
    init_depth: tuple[int, int]
    height_limit: int
    tournament: int
    fitness: str
    seed: int
    max_displacement: float
    model_id: str | None


class EvolutionOut(BaseModel):
    id: str
    generation: int
    version: int
    params: EvolutionParamsOut
    model_id: str | None
    branched_from: str | None = None
    shown: list[IndividualOut]
    created_at: datetime
    updated_at: datetime
    max_generations_per_step: int = Field(description="the most generations one POST /steps may ask for")


class GenerationOut(BaseModel):
    evolution_id: str
    number: int
    shown: list[IndividualOut]
    picks: list[str]
    created_at: datetime


class GenerationNumbersOut(BaseModel):
    evolution_id: str
    numbers: list[int] = Field(description=(
        "the generations this evolution holds, oldest first: a step of many generations keeps "
        "only its last, and a branch holds its history from the generation it was made at"))


class CreateEvolutionIn(Strict):
    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [
        {}, {"params": {"population": 30, "seed": 1}},
        {"params": {"mode": "axes", "population": 20}, "seed_genome": {"mode": "axes", "trees": ["y", 0.5, ["sin", "x"]]}},
    ]})

    params: EvolutionParamsIn = Field(default_factory=EvolutionParamsIn, description="every field optional")
    seed_perturbation_id: DbId | None = Field(default=None, description="start seeded with this saved perturbation")
    seed_genome: GenomeIn | None = None

    @model_validator(mode="after")
    def _at_most_one_seed(self):
        if self.seed_perturbation_id is not None and self.seed_genome is not None:
            raise ValueError("give at most one of seed_perturbation_id or seed_genome")
        return self


class StepIn(Strict):
    picks: list[Annotated[str, Field(max_length=64)]] = Field(
        min_length=1, max_length=9, description="ids of the picked individuals (of the nine shown)")
    rejects: list[Annotated[str, Field(max_length=64)]] = Field(
        default_factory=list, max_length=8,
        description='ids of shown individuals marked "not like this" (not picked): fitness "guided" '
                    'steers away from them; the others ignore them')
    generations: Whole = Field(default=1, ge=1, le=1000, description="population × generations at most 200,000")
    expected_version: Whole | None = Field(default=None, ge=1, le=MAX_DB_ID,
                                           description="refuse with 409 unless the evolution is at this version")


class SeedIn(Strict):
    perturbation_id: DbId | None = None
    genome: GenomeIn | None = None
    expected_version: Whole | None = Field(default=None, ge=1, le=MAX_DB_ID,
                                           description="refuse with 409 unless the evolution is at this version")

    @model_validator(mode="after")
    def _one_of(self):
        if (self.perturbation_id is None) == (self.genome is None):
            raise ValueError("give exactly one of perturbation_id or genome")
        return self


class BranchIn(Strict):
    generation: Whole = Field(ge=0, le=MAX_DB_ID)


# --- gallery ----------------------------------------------------------------------


class PerturbationIn(Strict):
    name: Annotated[str, _label("name", 100)] = Field(min_length=1, max_length=100)
    note: Annotated[str, _label("note", 1000, blank_ok=True)] = Field(default="", max_length=1000)
    genome: GenomeIn
    model_id: Token | None = None
    parent_id: DbId | None = None
    # The decoded PNG's limit (512 KiB, 413) is the one that bites; this one bounds the work.
    thumbnail: str | None = Field(default=None, max_length=800_000, description="PNG (at most 512 KiB) as base64 or a data: URL")


class PerturbationOut(BaseModel):
    id: int
    name: str
    note: str
    genome: GenomeOut
    text: str
    model_id: str | None
    parent_id: int | None
    thumbnail_url: str | None
    created_at: datetime


class PerturbationCreated(PerturbationOut):
    owner_token: str


CURSOR = Field(default=None, max_length=200, description="`next` of the page before (400 for any other text)")


class PerturbationList(BaseModel):
    items: list[PerturbationOut]
    total: int = Field(description="matches, counted up to 1,000")
    total_is_exact: bool = Field(True, description="false when there are more than total (the count stopped at 1,000)")
    next: str | None


class PerturbationQuery(Strict):
    q: QueryText = Field(default="", max_length=100, description="words of the name, note or equation")
    sort: Literal["newest", "oldest"] = "newest"
    limit: int = Field(default=24, ge=1, le=100)
    cursor: QueryText | None = CURSOR


ShaderTarget = Literal["three", "glsl", "godot", "unity", "unreal"]
SHADER_MODEL_FIELD = Field(default=None, description="unity and unreal: the model whose normalisation the snippet "
                                                     "carries (default: the perturbation's, or human)")


class ShaderQuery(Strict):
    target: ShaderTarget = "three"
    model: Token | None = SHADER_MODEL_FIELD


class ShaderOut(BaseModel):
    target: str
    filename: str
    code: str


FrameFormat = Literal["glb", "obj", "json", "stl", "3mf"]
T_FIELD = Field(default=0.0, ge=-1e6, le=1e6, allow_inf_nan=False, description="time in seconds (the loop is -10..10)")
AMPLITUDE_FIELD = Field(default=1.0, ge=-100, le=100, allow_inf_nan=False)
SIZE_FIELD = Field(default=DEFAULT_SIZE_MM, ge=1, le=10_000, allow_inf_nan=False,
                   description="stl and 3mf: the rest pose's largest extent in millimetres")
FRAMES_FIELD = Field(default=None, ge=MIN_FRAMES, le=MAX_FRAMES,
                     description="frames of the loop baked (default: by the model's size, 61 for small models)")


class BakeQuery(Strict):
    model: Token | None = None
    t: float = T_FIELD
    amplitude: float = AMPLITUDE_FIELD
    format: FrameFormat = "glb"
    size_mm: float = SIZE_FIELD


class AnimationQuery(Strict):
    model: Token | None = None
    frames: int | None = FRAMES_FIELD
    amplitude: float = AMPLITUDE_FIELD


class BakeIn(Strict):
    """A bake of a genome that is not saved: the same settings as the GET endpoints."""

    model_config = ConfigDict(extra="forbid", json_schema_extra={"examples": [
        {"genome": {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]}, "format": "glb-animation"},
        {"genome": {"mode": "uniform", "trees": [["sin", "y"]]}, "model": "bunny", "format": "stl", "t": 2.5},
    ]})

    genome: GenomeIn
    model: Token | None = Field(default=None, description="a model id (default: human)")
    format: Literal["glb", "obj", "json", "stl", "3mf", "glb-animation"] = "glb"
    t: Number = T_FIELD
    amplitude: Number = AMPLITUDE_FIELD
    size_mm: Number = SIZE_FIELD
    frames: Whole | None = FRAMES_FIELD


class ShaderIn(Strict):
    genome: GenomeIn
    target: ShaderTarget = "three"
    model: Token | None = SHADER_MODEL_FIELD


# --- models -----------------------------------------------------------------------


class ModelIn(Strict):
    name: Annotated[str, _label("name", 100)] = Field(min_length=1, max_length=100)
    model: dict[str, Any] = Field(description="three.js JSON: Object format 4 (Mesh.toJSON()) or a BufferGeometry")


class ModelSummary(BaseModel):
    id: str
    name: str
    vertex_count: int
    sample: bool
    created_at: datetime


class ModelOut(ModelSummary):
    model: dict


class ModelCreated(ModelSummary):
    owner_token: str


class ModelList(BaseModel):
    items: list[ModelSummary]
    total: int
    next: str | None


class PageQuery(Strict):
    limit: int = Field(default=50, ge=1, le=200)
    cursor: QueryText | None = CURSOR


class Health(BaseModel):
    status: str
