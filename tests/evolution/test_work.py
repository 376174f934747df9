"""The CPU-time bound on one call's breeding (evolution/work.py)."""

from __future__ import annotations

import time

import pytest

from shapebreeder.evolution import TooMuchWork, start, step, work

from .conftest import small_params


def test_breeding_past_the_limit_stops_and_leaves_the_state_as_it_was(state):
    before = state.to_json()
    with work.limit(0.0), pytest.raises(TooMuchWork, match="more than 0 s"):
        step(state, [state.shown_ids[0]], generations=5)
    assert state.to_json() == before
    # The limit is the block's only: the same step runs to the end outside it.
    assert step(state, [state.shown_ids[0]], generations=5).generation == 5


def test_the_limit_counts_the_wall_clock_too(state):
    # A request that waits for the other threads of a busy worker holds its own thread
    # all the while (found from outside: 80 s for 10 s of CPU, eight at once).
    with work.limit(0.3):
        work.check()  # well within it
        time.sleep(0.4)  # no CPU spent, but the time has passed
        with pytest.raises(TooMuchWork):
            step(state, [state.shown_ids[0]], generations=3)


def test_starting_a_large_population_is_bounded_too():
    # The whole start takes seconds of CPU: checked on the way, not only between generations.
    with work.limit(0.2), pytest.raises(TooMuchWork):
        start(small_params(population=10_000, init_depth=[6, 8]))
