import json
import random
from types import SimpleNamespace

import numpy as np
import pytest

from shapebreeder.evolution import InvalidModel, InvalidParams, InvalidPick, State, start, step
from shapebreeder.evolution.showcase import DEAD_REACH, SAME_BEHAVIOUR
from shapebreeder.expr.numeric import displacement
from shapebreeder.expr.tree import depth

from .conftest import small_params

GRID = np.linspace(-10, 10, 10, dtype=np.float32)


def grid_displacement(genome) -> np.ndarray:
    """The genome's clamped displacement on the paper grid, computed by expr alone."""
    x, y, z, t = np.meshgrid(GRID, GRID, GRID, GRID, indexing="ij")
    points = np.stack([x, y, z], axis=-1)
    return displacement(genome, points, t, dtype=np.float32).reshape(-1, 3)


def assert_distinct_and_live(individuals, skip: int = 0):
    values = [grid_displacement(i.genome) for i in individuals]
    for k, value in enumerate(values):
        if k >= skip:
            assert np.abs(value).max() >= DEAD_REACH, individuals[k].genome
        for other in values[:k]:
            if k >= skip:
                assert np.abs(value - other).max() >= SAME_BEHAVIOUR


def test_start_shows_nine_distinct_live_individuals(state):
    assert state.generation == 0
    assert len(state.ids) == 40 and len(set(state.ids)) == 40
    assert len(state.shown) == 9
    assert_distinct_and_live(state.shown)


def test_step_keeps_picks_first_and_unchanged(state):
    picks = [state.shown_ids[4], state.shown_ids[2]]
    before = {i: state.individual(i).genome for i in picks}
    after = step(state, picks)
    assert after.generation == 1
    assert after.shown_ids[:2] == picks
    assert {i: after.individual(i).genome for i in picks} == before
    assert len(after.ids) == 40 and len(set(after.ids)) == 40
    assert_distinct_and_live(after.shown, skip=2)


def test_many_generations_against_the_same_picks(state):
    after = step(state, [state.shown_ids[0]], generations=5)
    assert after.generation == 5
    assert after.shown_ids[0] == state.shown_ids[0]
    assert after.history == [{"generation": 0, "picks": [state.shown_ids[0]], "generations": 5}]


def test_same_seed_and_picks_give_identical_states():
    def run():
        state = start(small_params(seed=99))
        for k in range(4):
            state = step(state, state.shown_ids[k % 3 : k % 3 + 2])
        return json.dumps(state.to_json())

    assert run() == run()


def test_different_seeds_differ():
    assert start(small_params(seed=1)).to_json() != start(small_params(seed=2)).to_json()


def test_two_interleaved_runs_do_not_interfere():
    def alone(seed):
        state = start(small_params(seed=seed))
        for _ in range(3):
            state = step(state, [state.shown_ids[1]])
        return state.to_json()

    a, b = start(small_params(seed=5)), start(small_params(seed=6))
    for _ in range(3):
        a = step(a, [a.shown_ids[1]])
        b = step(b, [b.shown_ids[1]])
    assert a.to_json() == alone(5) and b.to_json() == alone(6)


def test_the_global_random_module_is_neither_used_nor_touched():
    before = random.getstate()
    first = start(small_params(seed=3))
    stepped = step(first, [first.shown_ids[0]])
    assert random.getstate() == before
    random.seed(12345)  # another global state changes nothing
    again = start(small_params(seed=3))
    assert step(again, [again.shown_ids[0]]).to_json() == stepped.to_json()


def test_steps_do_not_modify_their_input(state):
    frozen = json.dumps(state.to_json())
    step(state, [state.shown_ids[0]], generations=2)
    assert json.dumps(state.to_json()) == frozen


def test_height_limit_is_respected():
    params = small_params(height_limit=5, init_depth=[2, 4], mutation=0.9, crossover=1.0)
    state = start(params)
    for _ in range(8):
        state = step(state, [state.shown_ids[0]], generations=3)
    heights = [depth(tree) for individual in state.population for tree in individual.genome.trees]
    assert max(heights) <= 5
    assert max(heights) >= 4  # the limit was reached, not just never approached


@pytest.mark.parametrize("picks", [[], ["nobody"], [7], "0", None])
def test_bad_picks(state, picks):
    with pytest.raises(InvalidPick):
        step(state, picks)


def test_a_pick_must_be_on_show(state):
    hidden = next(i for i in state.ids if i not in state.shown_ids)
    with pytest.raises(InvalidPick):
        step(state, [hidden])


@pytest.mark.parametrize("generations", [0, 1001, 2.0, True])
def test_bad_generations(state, generations):
    with pytest.raises(InvalidParams):
        step(state, [state.shown_ids[0]], generations=generations)


def test_duplicate_picks_count_once(state):
    after = step(state, [state.shown_ids[3], state.shown_ids[3]])
    assert after.shown_ids[0] == state.shown_ids[3] and after.shown_ids.count(state.shown_ids[3]) == 1


@pytest.mark.parametrize("mode", ["axes", "normal"])
def test_other_modes(mode, model):
    state = start(small_params(mode=mode), model=model)
    assert all(len(i.genome.trees) == (3 if mode == "axes" else 1) for i in state.shown)
    after = step(state, [state.shown_ids[0]], model=model)
    assert after.shown[0].genome == state.shown[0].genome
    assert State.from_json(json.loads(json.dumps(after.to_json()))).to_json() == after.to_json()


def test_population_that_cannot_fill_nine_gets_fresh_individuals():
    # Every individual a copy of x: the picks' offspring are copies of x too.
    state = start(small_params(population=20, mutation=0.0, crossover=0.0))
    raw = state.to_json()
    raw["nodes"] = ["x"]
    raw["population"]["roots"] = [[0]] * 20
    raw.pop("unsimplified_from", None)  # of the node table replaced
    raw["shown"] = raw["population"]["ids"][:9]
    copies = State.from_json(raw)
    after = step(copies, [copies.shown_ids[0]])
    assert len(after.shown) == 9
    assert_distinct_and_live(after.shown)
    assert len(after.ids) == 20 and len(set(after.ids)) == 20


@pytest.mark.parametrize(
    "model",
    [
        SimpleNamespace(vertices=[[0, 0]]),
        SimpleNamespace(vertices=[[0, 0, float("nan")]]),
        SimpleNamespace(vertices=np.zeros((4, 3)), normals=np.zeros((3, 3))),
        SimpleNamespace(),
    ],
)
def test_bad_models(model):
    with pytest.raises(InvalidModel):
        start(small_params(fitness="model"), model=model)
