import pytest

from shapebreeder.evolution import InvalidParams, Params


def test_defaults_are_the_papers_but_fitness_and_population():
    # guided at 300: what the simulated person reached the target with soonest (docs/evolution.md).
    params = Params.from_json({"seed": 5}).to_json()
    assert params == {
        "population": 300, "shown": 9, "mode": "uniform", "crossover": 0.5, "mutation": 0.1,
        "init_depth": [1, 4], "height_limit": 17, "tournament": 3, "fitness": "guided", "seed": 5,
        "max_displacement": 5.0, "model_id": None,
    }  # fmt: skip


def test_round_trip_and_empty_body():
    params = Params.from_json({})
    assert Params.from_json(params.to_json()) == params


def test_missing_seed_is_drawn_and_stored():
    first, second = Params.from_json({}), Params.from_json({"seed": None})
    assert isinstance(first.seed, int) and first.seed != second.seed
    assert Params.from_json(first.to_json()).seed == first.seed


def test_integral_floats_are_integers():
    assert Params.from_json({"population": 50.0}).population == 50


@pytest.mark.parametrize(
    "raw, field",
    [
        ({"colour": 1}, "colour"),
        ({"population": 8}, "population"),
        ({"population": 10_001}, "population"),
        ({"population": True}, "population"),
        ({"population": "100"}, "population"),
        ({"population": 10.5}, "population"),
        ({"shown": 0}, "shown"),
        ({"shown": 20, "population": 10}, "shown"),
        ({"mode": "radial"}, "mode"),
        ({"mode": 1}, "mode"),
        ({"crossover": 1.5}, "crossover"),
        ({"mutation": -0.1}, "mutation"),
        ({"mutation": float("nan")}, "mutation"),
        ({"init_depth": [3, 2]}, "init_depth"),
        ({"init_depth": [-1, 2]}, "init_depth"),
        ({"init_depth": [1, 9]}, "init_depth"),
        ({"init_depth": 4}, "init_depth"),
        ({"height_limit": 18}, "height_limit"),
        ({"height_limit": 3}, "height_limit"),
        ({"tournament": 0}, "tournament"),
        ({"fitness": "beauty"}, "fitness"),
        ({"seed": -1}, "seed"),
        ({"seed": "abc"}, "seed"),
        ({"seed": 2**64}, "seed"),
        ({"max_displacement": 0}, "max_displacement"),
        ({"model_id": [1]}, "model_id"),
    ],
)
def test_bad_params_name_the_field(raw, field):
    with pytest.raises(InvalidParams) as caught:
        Params.from_json(raw)
    assert caught.value.field == field
    assert field in str(caught.value)


def test_not_an_object():
    with pytest.raises(InvalidParams):
        Params.from_json([1, 2])
