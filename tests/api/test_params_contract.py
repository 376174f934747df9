"""The API's EvolutionParamsIn and the engine's Params accept and refuse the same things.

The API model exists so the OpenAPI document states the real ranges; the engine
stays the source of truth.  If either drifts, these tests fail.
"""

from __future__ import annotations

import dataclasses

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from shapebreeder.api.schemas import EvolutionParamsIn
from shapebreeder.evolution import InvalidParams, Params


def test_same_fields_and_defaults():
    engine_fields = {f.name for f in dataclasses.fields(Params)}
    assert set(EvolutionParamsIn.model_fields) == engine_fields, \
        "evolution/params.py changed: mirror its fields in api/schemas.py EvolutionParamsIn"
    defaults = Params()
    for name, field in EvolutionParamsIn.model_fields.items():
        if name in ("seed", "model_id"):  # drawn at random / the API's own default
            continue
        assert field.default == getattr(defaults, name), name


def _engine_accepts(raw: dict) -> bool:
    try:
        Params.from_json(raw)
    except InvalidParams:
        return False
    return True


def _api_accepts(raw: dict) -> bool:
    try:
        EvolutionParamsIn.model_validate(raw)
    except ValidationError:
        return False
    return True


# Values around every range's edges, of every JSON type.
_EDGES = st.one_of(
    st.integers(-3, 12), st.sampled_from([0, 1, 8, 9, 17, 18, 99, 100, 101, 9_999, 10_000, 10_001, 2**63, -(2**63)]),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, 0.05, 0.1, 0.5, 1.0, 1.0001, 50.0, 100.0, 100.5]),
    st.booleans(), st.none(), st.text(max_size=6), st.sampled_from(["uniform", "axes", "normal", "paper", "model", "tree"]),
    st.lists(st.integers(-1, 9), max_size=3),
)
_FIELDS = [f.name for f in dataclasses.fields(Params) if f.name != "model_id"]


@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(st.dictionaries(st.sampled_from(_FIELDS), _EDGES, max_size=5))
def test_accept_and_refuse_the_same(raw):
    assert _api_accepts(raw) == _engine_accepts(raw), raw


@pytest.mark.parametrize("raw", [
    {"population": 50.0}, {"init_depth": [2, 2], "height_limit": 2}, {"shown": 100, "population": 100},
    {"tournament": 9, "population": 9}, {"seed": 0}, {"seed": 2**63 - 1}, {"seed": None}, {"crossover": 1},
])
def test_edge_values_accepted_by_both(raw):
    assert _api_accepts(raw) and _engine_accepts(raw)


def test_what_the_api_passes_on_is_what_was_given():
    given_params = EvolutionParamsIn.model_validate({"population": 50.0, "mode": "axes"})
    assert given_params.engine_json() == {"population": 50, "mode": "axes"}
    assert Params.from_json(given_params.engine_json()).population == 50
