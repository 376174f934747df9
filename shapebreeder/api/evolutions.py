"""Evolutions: start, read, step, seed, history, branch."""

from __future__ import annotations

from datetime import timezone

from flask import Blueprint

from .. import evolution as engine
from ..evolution.extents import displaced_boxes
from ..evolution.strategies import RELATIVE_COST
from ..expr import glsl
from ..expr.simplify import simplify_genome
from ..expr.tree import MODES, Genome, genome_text, validate_genome
from ..meshes import NORMALISED_EXTENT
from ..storage import evolutions as store
from ..storage import perturbations as gallery
from ..storage.samples import DEFAULT_MODEL_ID
from ..storage.tokens import new_id
from .context import database, limited_work, model_mesh
from .endpoints import endpoint
from .problems import Problem
from .schemas import (
    BranchIn,
    CreateEvolutionIn,
    EvolutionOut,
    ExtentOut,
    GenerationNumbersOut,
    GenerationOut,
    IndividualOut,
    SeedIn,
    SplitOut,
    StepIn,
)

bp = Blueprint("evolutions", __name__)

_ID = "$response.body#/id"
# What a client does next with an evolution it holds (OpenAPI links; schemathesis follows them).
GOING_ON = {
    "read": ("evolutions_read", {"evolution_id": _ID}, None),
    "step": ("evolutions_step", {"evolution_id": _ID}, {"picks": ["$response.body#/shown/0/id"]}),
    "seed": ("evolutions_add_seed", {"evolution_id": _ID}, None),
    "history": ("evolutions_generation", {"evolution_id": _ID, "number": "$response.body#/generation"}, None),
    "branch": ("evolutions_branch", {"evolution_id": _ID}, {"generation": "$response.body#/generation"}),
}

# A step costs about population x generations individual evaluations (times the
# strategy's relative cost, strategies.RELATIVE_COST); past this a request would
# hold a worker for minutes, so it is refused with a clear message.
MAX_WORK_PER_REQUEST = 200_000


def individual_json(ind) -> dict:
    return {"id": ind.id, "genome": ind.genome.to_json()}


# Where the grid's shaders run: the front end normalises every model to a largest
# extent of 10, centred (|x|, |y|, |z| <= 5; web/src/rendering/models.ts), and plays t
# over [-10, 10] (clock.ts). Twice those bound them (glsl.shared_expression).
GRID_BOUNDS = {"x": NORMALISED_EXTENT, "y": NORMALISED_EXTENT, "z": NORMALISED_EXTENT, "t": 20.0}


def individuals_out(raws: list[dict], model_id: str | None, params: dict) -> list[IndividualOut]:
    # Simplified (exactly: the same shape), so a genome stored before the engine
    # simplified is shown short too.
    genomes = [simplify_genome(validate_genome(raw["genome"])) for raw in raws]
    boxes = displaced_boxes(genomes, _mesh_for(model_id), float(params.get("max_displacement", 5.0)))
    splits = [glsl.split(genome, GRID_BOUNDS) for genome in genomes]
    return [
        IndividualOut(id=raw["id"], genome=genome.to_json(), text=genome_text(genome),
                      glsl=glsl.three_snippet(genome, GRID_BOUNDS),
                      split=None if cut is None else SplitOut(prepass=cut.prepass, glsl=cut.snippet, values=len(cut.terms)),
                      extent=None if box is None else ExtentOut(low=tuple(box[0]), high=tuple(box[1])))
        for raw, genome, box, cut in zip(raws, genomes, boxes, splits)
    ]


def shown_of(row: store.GenerationRecord) -> list[dict]:
    """A stored generation's nine as individuals: stored whole, or (a generation
    kept as a delta, storage/evolutions.py) read from its state by id."""
    if all(isinstance(entry, dict) for entry in row.shown):
        return row.shown
    state = engine.State.from_json(row.state)
    return [individual_json(state.individual(ident)) for ident in row.shown]


def _utc(value):
    return value.replace(tzinfo=timezone.utc) if value.tzinfo is None else value


def work_per_individual(params: dict) -> float:
    """An individual's evaluation cost in paper individuals: the strategy's
    relative cost, times the trees each has (three in mode axes)."""
    cost = RELATIVE_COST.get(str(params.get("fitness", "paper")), 1.0)
    return cost * MODES.get(str(params.get("mode", "uniform")), 1)


def max_generations(params: dict) -> int:
    """The most generations one step may ask for, for an evolution's stored params."""
    population = max(1, int(params.get("population", 100)))
    cost = work_per_individual(params)
    return max(1, min(1000, int(MAX_WORK_PER_REQUEST // (population * cost))))


def evolution_out(record: store.EvolutionRecord) -> EvolutionOut:
    return EvolutionOut(
        id=record.id, generation=record.generation, version=record.version, params=record.params,
        model_id=record.model_id, branched_from=record.branched_from,
        shown=individuals_out(record.shown, record.model_id, record.params),
        created_at=_utc(record.created_at), updated_at=_utc(record.updated_at),
        max_generations_per_step=max_generations(record.params),
    )


def _mesh_for(model_id: str | None):
    # Always handed over: fitness methods and mode "normal" may use the model's own
    # vertices; the parsed mesh is cached per process, so this costs nothing per step.
    return model_mesh(model_id or DEFAULT_MODEL_ID)


def _seed_genome(perturbation_id: int | None, genome_in) -> Genome | None:
    if perturbation_id is not None:
        return simplify_genome(validate_genome(gallery.get(database(), perturbation_id).genome))
    if genome_in is not None:
        return simplify_genome(validate_genome(genome_in.as_json()))
    return None


@endpoint(bp, "POST", "/evolutions", "Start an evolution (generation 0, nine shown)",
          body=CreateEvolutionIn, response=EvolutionOut, status=201, errors=(404,), links=GOING_ON,
          location="/api/evolutions/{id}")
def create(body: CreateEvolutionIn):
    model_id = body.params.model_id or DEFAULT_MODEL_ID
    params = engine.Params.from_json(body.params.engine_json())
    params_json = params.to_json()
    cost = work_per_individual(params_json)
    if params.population * cost > MAX_WORK_PER_REQUEST:
        # Even one generation would hold a worker for minutes.
        raise Problem(422, "Too much work for one request",
                      f"fitness {params.fitness} in mode {params.mode} takes a population of at most "
                      f"{int(MAX_WORK_PER_REQUEST // cost)}, not {params.population}")
    mesh = _mesh_for(model_id)  # 404 for an unknown model, before any work
    seed = _seed_genome(body.seed_perturbation_id, body.seed_genome)
    with limited_work():
        state = engine.start(params, model=mesh)
        if seed is not None:
            state = engine.seed(state, seed)
    stored_params = {**params_json, "model_id": model_id}
    record = store.create(database(), new_id(), stored_params, model_id, state.generation,
                          [individual_json(i) for i in state.shown], state.to_json())
    return evolution_out(record)


@endpoint(bp, "GET", "/evolutions/<token:evolution_id>", "The evolution at its current generation",
          response=EvolutionOut, errors=(404,))
def read(evolution_id: str):
    return evolution_out(store.load(database(), evolution_id))


def _expect(record, version: int | None) -> None:
    if version is not None and version != record.version:
        raise Problem(409, "Conflict", f"the evolution is at version {record.version}, not {version}")


@endpoint(bp, "POST", "/evolutions/<token:evolution_id>/steps", "Breed the next generation(s) from the picks",
          body=StepIn, response=EvolutionOut, errors=(404, 409), links=GOING_ON)
def step(evolution_id: str, body: StepIn):
    record = store.load(database(), evolution_id)
    _expect(record, body.expected_version)
    most = max_generations(record.params)
    if body.generations > most:
        raise Problem(422, "Too much work for one request",
                      f"this evolution takes at most {most} generations per step "
                      f"(population {record.params.get('population', 100)}, fitness "
                      f"{record.params.get('fitness', 'paper')}); ask for fewer")
    state = engine.State.from_json(record.state)
    mesh = _mesh_for(record.model_id)
    # Each once, as the engine counts them, and so stored.
    picks, rejects = list(dict.fromkeys(body.picks)), list(dict.fromkeys(body.rejects))
    with limited_work():
        new_state = engine.step(state, picks=picks, generations=body.generations, model=mesh, rejects=rejects)
    shown = [individual_json(i) for i in new_state.shown]
    record = store.advance(database(), record, new_state.generation, shown, picks, new_state.to_json())
    return evolution_out(record)


@endpoint(bp, "POST", "/evolutions/<token:evolution_id>/seeds", "Put a perturbation or genome into the population",
          body=SeedIn, response=EvolutionOut, status=201, errors=(404, 409), links=GOING_ON,
          location="/api/evolutions/{id}")
def add_seed(evolution_id: str, body: SeedIn):
    record = store.load(database(), evolution_id)
    _expect(record, body.expected_version)
    genome = _seed_genome(body.perturbation_id, body.genome)
    with limited_work():
        state = engine.seed(engine.State.from_json(record.state), genome)
    shown = [individual_json(i) for i in state.shown]
    return evolution_out(store.replace_current(database(), record, shown, state.to_json()))


@endpoint(bp, "GET", "/evolutions/<token:evolution_id>/generations", "Which generations the history holds",
          response=GenerationNumbersOut, errors=(404,))
def generation_numbers(evolution_id: str):
    return GenerationNumbersOut(evolution_id=evolution_id, numbers=store.generation_numbers(database(), evolution_id))


@endpoint(bp, "GET", "/evolutions/<token:evolution_id>/generations/<id:number>", "One generation of the history",
          response=GenerationOut, errors=(404,))
def generation(evolution_id: str, number: int):
    record = store.load(database(), evolution_id)
    row = store.load_generation(database(), evolution_id, number)
    shown = individuals_out(shown_of(row), record.model_id, record.params)
    return GenerationOut(evolution_id=evolution_id, number=number, shown=shown,
                         picks=row.picks, created_at=_utc(row.created_at))


@endpoint(bp, "POST", "/evolutions/<token:evolution_id>/branches", "A new evolution going on from an earlier generation",
          body=BranchIn, response=EvolutionOut, status=201, errors=(404,), links=GOING_ON,
          location="/api/evolutions/{id}")
def branch(evolution_id: str, body: BranchIn):
    source = store.load(database(), evolution_id)
    row = store.load_generation(database(), evolution_id, body.generation)
    record = store.create(database(), new_id(), source.params, source.model_id, row.number, shown_of(row), row.state,
                          branched_from=evolution_id)
    return evolution_out(record)
