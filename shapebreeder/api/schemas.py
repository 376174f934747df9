"""Request and response bodies (pydantic v2); the OpenAPI document is made from them."""

from __future__ import annotations

import unicodedata
from datetime import datetime
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


def clean_label(value: str, field: str) -> str:
    """Trim a name or note; refuse control characters (they hide text in a gallery)."""
    value = unicodedata.normalize("NFC", value).strip()
    if any(unicodedata.category(c) in ("Cc", "Cf", "Cs", "Co") and c not in "\n\t" for c in value):
        raise ValueError(f"{field} must not contain control characters")
    return value


# --- expressions ------------------------------------------------------------------


class GenomeIn(Strict):
    mode: Literal["uniform", "axes", "normal"] = "uniform"
    trees: list[Any] = Field(min_length=1, max_length=3, description="nested-array trees, e.g. [\"sin\", \"x\"]")


class ParseIn(Strict):
    text: str = Field(max_length=10_000, description="infix text, e.g. sin(y * t)")
    mode: Literal["uniform", "axes", "normal"] = "uniform"


class ExpressionOut(BaseModel):
    genome: dict
    text: str
    glsl: str


class PrimitiveOut(BaseModel):
    name: str
    arity: int
    infix: str | None


class PrimitivesOut(BaseModel):
    primitives: list[PrimitiveOut]
    variables: list[str]
    constant_range: tuple[float, float]
    max_depth: int
    max_nodes: int
    modes: dict[str, int]


# --- evolutions -------------------------------------------------------------------


class IndividualOut(BaseModel):
    id: str
    genome: dict
    text: str
    glsl: str


class EvolutionOut(BaseModel):
    id: str
    generation: int
    version: int
    params: dict
    model_id: str | None
    branched_from: str | None = None
    shown: list[IndividualOut]
    created_at: datetime
    updated_at: datetime


class GenerationOut(BaseModel):
    evolution_id: str
    number: int
    shown: list[IndividualOut]
    picks: list[str]
    created_at: datetime


class CreateEvolutionIn(Strict):
    params: dict[str, Any] = Field(default_factory=dict, description="population, mode, crossover, mutation, "
                                   "init_depth, height_limit, tournament, fitness, seed, model_id; all optional")
    seed_perturbation_id: int | None = Field(default=None, description="start seeded with this saved perturbation")
    seed_genome: GenomeIn | None = None


class StepIn(Strict):
    picks: list[str] = Field(min_length=1, max_length=9, description="ids of the picked individuals")
    generations: int = Field(default=1, ge=1, le=1000)
    expected_version: int | None = Field(default=None, description="refuse with 409 unless the evolution is at this version")


class SeedIn(Strict):
    perturbation_id: int | None = None
    genome: GenomeIn | None = None

    @model_validator(mode="after")
    def _one_of(self):
        if (self.perturbation_id is None) == (self.genome is None):
            raise ValueError("give exactly one of perturbation_id or genome")
        return self


class BranchIn(Strict):
    generation: int = Field(ge=0)


# --- gallery ----------------------------------------------------------------------


class PerturbationIn(Strict):
    name: str = Field(min_length=1, max_length=100)
    note: str = Field(default="", max_length=1000)
    genome: GenomeIn
    model_id: str | None = Field(default=None, max_length=64)
    parent_id: int | None = None
    thumbnail: str | None = Field(default=None, max_length=700_000, description="PNG as base64 or a data: URL")

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        value = clean_label(value, "name")
        if not value:
            raise ValueError("name must not be blank")
        return value

    @field_validator("note")
    @classmethod
    def _note(cls, value: str) -> str:
        return clean_label(value, "note")


class PerturbationOut(BaseModel):
    id: int
    name: str
    note: str
    genome: dict
    text: str
    model_id: str | None
    parent_id: int | None
    thumbnail_url: str | None
    created_at: datetime


class PerturbationCreated(PerturbationOut):
    owner_token: str


class PerturbationList(BaseModel):
    items: list[PerturbationOut]
    total: int
    next: str | None


class PerturbationQuery(Strict):
    q: str = Field(default="", max_length=100)
    sort: Literal["newest", "oldest"] = "newest"
    limit: int = Field(default=24, ge=1, le=100)
    cursor: str | None = Field(default=None, max_length=100)


class ShaderQuery(Strict):
    target: Literal["three", "glsl", "godot"] = "three"


class ShaderOut(BaseModel):
    target: str
    filename: str
    code: str


class BakeQuery(Strict):
    model: str | None = Field(default=None, max_length=64)
    t: float = Field(default=0.0, ge=-1e6, le=1e6, allow_inf_nan=False)
    amplitude: float = Field(default=1.0, ge=-100, le=100, allow_inf_nan=False)
    format: Literal["glb", "obj", "json"] = "glb"


# --- models -----------------------------------------------------------------------


class ModelIn(Strict):
    name: str = Field(min_length=1, max_length=100)
    model: dict[str, Any]

    @field_validator("name")
    @classmethod
    def _name(cls, value: str) -> str:
        value = clean_label(value, "name")
        if not value:
            raise ValueError("name must not be blank")
        return value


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
    cursor: str | None = Field(default=None, max_length=100)


class Health(BaseModel):
    status: str
