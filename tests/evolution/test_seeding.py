import pytest

from shapebreeder.evolution import InvalidSeed, seed, start, step
from shapebreeder.expr import validate_genome

from .conftest import small_params

SINE = validate_genome({"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]})


def test_the_seed_is_shown_after_the_picks(state):
    seeded = seed(state, SINE)
    ident = seeded.pending_seeds[0]
    assert seeded.shown_ids == [ident] + state.shown_ids[:8]  # on show at once...
    assert seeded.individual(ident).genome == SINE
    after = step(seeded, [state.shown_ids[5]])  # ... and after the picks next time
    assert after.shown_ids[:2] == [state.shown_ids[5], ident]
    assert after.individual(ident).genome == SINE
    assert after.pending_seeds == []


def test_a_waiting_seed_can_be_picked(state):
    seeded = seed(state, SINE)
    after = step(seeded, [seeded.pending_seeds[0]])
    assert after.shown[0].genome == SINE


def test_seeds_beyond_the_nine_wait_for_the_next_step(state):
    seeded = state
    for k in range(12):
        seeded = seed(seeded, validate_genome({"mode": "uniform", "trees": [["mul", float(k + 1), "x"]]}))
    assert seeded.shown_ids == seeded.pending_seeds[:9]
    after = step(seeded, [seeded.pending_seeds[0]])
    assert after.shown_ids == seeded.pending_seeds[:9]
    assert after.pending_seeds == seeded.pending_seeds[9:]
    again = step(after, [after.shown_ids[0]])
    assert again.shown_ids[1:4] == seeded.pending_seeds[9:]


def test_a_uniform_seed_joins_an_axes_run_as_three_equal_trees():
    state = start(small_params(mode="axes"))
    seeded = seed(state, SINE)
    assert seeded.individual(seeded.pending_seeds[0]).genome.trees == SINE.trees * 3


def test_other_mode_mismatches_are_refused(state):
    with pytest.raises(InvalidSeed):
        seed(state, validate_genome({"mode": "axes", "trees": ["x", "y", "z"]}))
    with pytest.raises(InvalidSeed):
        seed(state, {"mode": "uniform", "trees": ["x"]})


def test_seeding_does_not_modify_its_input(state):
    before = state.to_json()
    seed(state, SINE)
    assert state.to_json() == before
