"""The guided strategy: diverse showcase, step size, the target estimate, state."""

import json

import numpy as np
import pytest

from shapebreeder.evolution import InvalidPick, InvalidState, Params, State, start, step
from shapebreeder.evolution.behaviour import Behaviours
from shapebreeder.evolution.forest import CONSTANT, Forest
from shapebreeder.evolution.guidance import Posterior
from shapebreeder.evolution.samples import LOOP_SAMPLES, LOOP_TIMES, VIEW_SAMPLES, VIEW_TIMES, model_samples
from shapebreeder.evolution.showcase import DEAD_REACH, SAME_BEHAVIOUR, choose_diverse, choose_nine
from shapebreeder.evolution.state import Round
from shapebreeder.evolution.strategies import GUIDED, STRATEGIES, Strategy, strategy_for
from shapebreeder.expr.parse import parse

from .conftest import small_params, sphere_model


def guided_params(**overrides) -> Params:
    return small_params(fitness="guided", **overrides)


def model_behaviours(mode="uniform"):
    forest = Forest()
    return forest, Behaviours(forest, model_samples(sphere_model(300)), mode, 5.0)


def add(forest, *texts):
    return [(forest.add(parse(text)),) for text in texts]


def assert_live_and_distinct(behaviours, members):
    rows, finite = behaviours.batch(members)
    assert finite.all()
    assert (np.abs(rows).max(axis=1) >= DEAD_REACH).all()
    for k in range(len(rows)):
        for j in range(k):
            assert np.abs(rows[k] - rows[j]).max() >= SAME_BEHAVIOUR


def test_every_fitness_name_is_a_strategy():
    assert set(STRATEGIES) == {"guided", "paper", "model", "tree"}
    assert strategy_for("paper") == Strategy()  # the paper's way: every ingredient off
    assert strategy_for("guided") is GUIDED


def test_diverse_showcase_keeps_the_picks_and_shows_distinct_live_ones():
    forest, behaviours = model_behaviours()
    texts = ["0.5 * sin(x)", "0.51 * sin(x)", "0.52 * sin(x)", "0.001 * y", "x * 0.0"]
    texts += [f"{0.1 * k:.1f} * sin(x) + {0.05 * k:.2f} * cos(y)" for k in range(1, 12)]
    texts += ["cos(z)", "0.5 * t", "y * 0.3", "sin(x * y)", "ceil(z)", "0.4 * floor(x)"]
    members = add(forest, *texts)
    picks = [0, 17]
    ranked = [k for k in range(len(members)) if k not in picks]
    chosen = choose_diverse(behaviours, members, picks, ranked, None, 9).chosen
    assert chosen[:2] == picks and len(chosen) == 9 and len(set(chosen)) == 9
    assert 1 not in chosen and 2 not in chosen  # look like the pick 0.5 sin(x)
    assert 3 not in chosen and 4 not in chosen  # dead
    assert_live_and_distinct(behaviours, [members[k] for k in chosen[2:]] + [members[0]])


def test_diverse_showcase_spreads_over_clusters():
    forest, behaviours = model_behaviours()
    # Three families, the best-ranked all from the first: best-of would show only it.
    family = [f"{0.3 + 0.02 * k:.2f} * sin(x)" for k in range(12)]
    family += [f"{0.3 + 0.02 * k:.2f} * cos(y)" for k in range(6)]
    family += [f"{0.3 + 0.02 * k:.2f} * z" for k in range(6)]
    members = add(forest, *family)
    chosen = choose_diverse(behaviours, members, [], range(len(members)), None, 3, pool=len(members)).chosen
    families = {k // 12 if k < 12 else 1 + (k - 12) // 6 for k in chosen}
    assert families == {0, 1, 2}


# 1 within a quarter of a time unit of t = 2.5 (mod 5), else 0: LOOP_TIMES all
# hit it, the view's sixteen times never do.
BLINK = "floor(cos(1.256637 * (t - 2.5)) * 0.5 + 0.525)"


def loop_and_view(mode="uniform"):
    forest = Forest()
    sphere = sphere_model(300)
    loop = Behaviours(forest, model_samples(sphere, LOOP_TIMES, LOOP_SAMPLES), mode, 5.0)
    return forest, loop, Behaviours(forest, model_samples(sphere, VIEW_TIMES, VIEW_SAMPLES), mode, 5.0)


@pytest.mark.parametrize("choose", [choose_diverse, choose_nine])
def test_the_showcase_checks_its_cells_over_the_whole_loop(choose):
    forest, loop, view = loop_and_view()
    texts = [f"0.8 * sin(x) * {BLINK}", "0.5 * sin(x)", f"0.5 * sin(x) + 0.6 * cos(y) * {BLINK}", "0.4 * cos(z)"]
    members = add(forest, *texts)
    # On the four fitness times all four are live and distinct...
    assert set(choose(loop, members, [], range(4), None, 4).chosen) == {0, 1, 2, 3}
    # ...but the first only blinks, and the third looks like the second most of the loop.
    chosen = choose(loop, members, [], range(4), None, 4, view).chosen
    assert 0 not in chosen and 1 in chosen and 3 in chosen and not {1, 2} <= set(chosen)


def test_a_forced_cell_is_shown_even_when_it_only_blinks():
    forest, loop, view = loop_and_view()
    members = add(forest, f"0.8 * sin(x) * {BLINK}", "0.5 * cos(y)")
    assert choose_diverse(loop, members, [0], [1], None, 2, view).chosen == [0, 1]


def test_motion_by_time_sees_each_moment():
    forest, loop, view = loop_and_view("axes")
    (member,) = [(forest.add(parse("sin(x)")), forest.add(parse(BLINK)), forest.add(parse("0.0")))]
    rows = loop.batch([member])[0]
    # x moves everywhere at every time; the blink shifts y rigidly at every fitness time
    moving = loop.motion_by_time(rows)[0]
    assert moving.shape == (4,) and (moving > 0.5).all()
    (still,) = [(forest.add(parse("0.3")), forest.add(parse(BLINK)), forest.add(parse("0.0")))]
    # a rigid shift, the same at every time: no motion at all
    assert loop.motion_by_time(loop.batch([still])[0])[0].max() < 1e-6
    assert view.motion_by_time(view.batch([still])[0])[0].max() < 1e-6


def test_guided_run_shows_nine_distinct_live_individuals_with_the_pick(model):
    # Checked on every vertex at times other than the engine's (between its view's).
    times = tuple(-10.0 + 20.0 * (k + 0.3) / 23 for k in range(23))

    def check(state):
        behaviours = Behaviours(state.forest, model_samples(model, times, 10**6), "uniform", 5.0)
        shown = [state.members[state.ids.index(i)] for i in state.shown_ids]
        assert_live_and_distinct(behaviours, shown)
        assert (behaviours.motion(behaviours.batch(shown)[0]) >= DEAD_REACH).all()

    state = start(guided_params(), model=model)
    check(state)
    for k in range(5):
        pick = state.shown_ids[(k * 4) % 9]
        state = step(state, [pick], model=model)
        assert state.shown_ids[0] == pick and len(state.shown_ids) == 9
        check(state)


def test_guided_runs_are_reproducible_from_the_seed(model):
    def run():
        state = start(guided_params(seed=5), model=model)
        for k in range(4):
            state = step(State.from_json(json.loads(json.dumps(state.to_json()))), [state.shown_ids[k % 3]], model=model)
        return json.dumps(state.to_json())

    assert run() == run()


def test_guided_state_remembers_rounds_and_step_size(model):
    state = start(guided_params(), model=model)
    first = step(state, [state.shown_ids[2]], model=model)
    assert first.step_size is not None and len(first.rounds) == 1
    (picked,) = first.rounds[0].picks
    assert first.forest.tree(picked[0]) == state.individual(state.shown_ids[2]).genome.trees[0]
    assert len(first.rounds[0].others) == 8
    again = step(first, [first.shown_ids[0]], model=model)  # the same pick: nothing better was shown
    moved = step(first, [first.shown_ids[5]], model=model)  # something new: the steps work
    assert again.step_size < first.step_size < moved.step_size
    raw = json.loads(json.dumps(again.to_json()))
    back = State.from_json(raw)
    assert back.to_json() == again.to_json() and back.rounds == again.rounds
    # States written before the guidance existed read back with none.
    del raw["guidance"]
    assert State.from_json(raw).rounds == [] and State.from_json(raw).step_size is None


@pytest.mark.parametrize("mode", ["axes", "normal"])
def test_guided_other_modes(mode, model):
    state = start(guided_params(mode=mode), model=model)
    for k in range(3):
        state = step(state, [state.shown_ids[k]], model=model)
    assert len(state.shown) == 9
    assert State.from_json(json.loads(json.dumps(state.to_json()))).to_json() == state.to_json()


def test_a_guided_start_in_mode_axes_moves_one_axis_in_some_cells(model):
    state = start(guided_params(mode="axes", population=60), model=model)
    still = [sum(state.forest.nodes[root] == (CONSTANT, 0.0) for root in member) for member in state.members]
    # About half the first population moves along one axis only (the pick then says which).
    assert 0.25 * len(still) <= sum(s == 2 for s in still) <= 0.75 * len(still)


def test_guided_without_a_model_uses_the_grid():
    state = start(guided_params())
    after = step(state, [state.shown_ids[3]])
    assert after.shown_ids[0] == state.shown_ids[3] and len(after.shown) == 9


def test_posterior_prefers_displacements_consistent_with_the_picks():
    forest, behaviours = model_behaviours()
    a, b, c, d = add(forest, "0.5 * sin(x)", "cos(y)", "0.4 * sin(x)", "0.9 * cos(y)")
    rounds = [Round((a,), (b,)), Round((c,), (d,))]  # twice a sine over a cosine
    posterior = Posterior(behaviours, rounds, 0.5)
    near_sine, near_cosine = add(forest, "0.45 * sin(x)", "0.95 * cos(y)")
    scores = posterior.scores(behaviours.batch([near_sine, near_cosine])[0])
    assert scores[0] < scores[1]


def test_posterior_scores_choices_of_one_size_together_bit_for_bit():
    # Posterior.scores groups rounds by their number of cells (issue 12); the
    # scores must be what scoring round after round gives, bit for bit.
    from shapebreeder.evolution.guidance import SLIP

    forest, behaviours = model_behaviours()
    cells = add(forest, *(f"{0.1 * k} * sin(x + {k})" for k in range(1, 12)), "cos(y)", "0.5 * z * t")
    rounds = [Round((cells[0],), tuple(cells[1:9]), (cells[5],)), Round((cells[3], cells[9]), tuple(cells[4:8])),
              Round((cells[10],), tuple(cells[1:3])), Round((cells[11],), tuple(cells[2:10]), (cells[2], cells[7]))]
    posterior = Posterior(behaviours, rounds, 0.5)
    assert len(posterior._groups) >= 3  # rounds of several sizes, picks and marks
    features = behaviours.batch(add(forest, *(f"{0.05 * k} * cos(x * y + {k})" for k in range(40))))[0]
    gaps = posterior._distances(features)
    want = gaps[:, posterior.recent].min(axis=1) / posterior.width
    for weight, shown, sign in posterior.choices:
        u = -sign * gaps[:, shown] / posterior.tau
        top = u.max(axis=1, keepdims=True)
        log_choice = u[:, 0] - (top[:, 0] + np.log(np.exp(u - top).sum(axis=1)))
        want -= weight * np.log((1 - SLIP) * np.exp(log_choice) + SLIP / len(shown))
    assert np.array_equal(posterior.scores(features), want)


def test_a_slip_of_the_hand_is_one_click_from_undone(model):
    state = start(guided_params(), model=model)
    good = state.shown_ids[1]
    state = step(state, [good], model=model)
    state = step(state, [good], model=model)
    slip = state.shown_ids[6]
    after = step(state, [slip], model=model)
    assert after.shown_ids[0] == slip and good in after.shown_ids


@pytest.mark.parametrize("chooser", ["nine", "diverse"])
def test_a_rigid_translation_is_dead_static_or_moving_but_an_inflation_is_not(chooser):
    from shapebreeder.evolution.showcase import choose_nine

    choose = choose_nine if chooser == "nine" else choose_diverse
    forest, behaviours = model_behaviours()
    members = add(forest, "0.8", "-1.5", "sin(t) * x", "0.5 * sin(x)", "sin(t)", "sin(floor(sin(t)))")
    chosen = choose(behaviours, members, [], range(len(members)), None, 9).chosen
    assert sorted(chosen) == [2, 3]  # the rest move the whole model and nothing of its shape
    forest, axes = model_behaviours("axes")
    members = [tuple(forest.add(parse(t)) for t in trees) for trees in (["0.5", "-0.3", "1.2"], ["0.5", "y", "1.2"])]
    assert choose(axes, members, [], range(2), None, 9).chosen == [1]
    forest, normal = model_behaviours("normal")
    members = add(forest, "0.8")  # along the normals a constant inflates the model
    assert choose(normal, members, [], range(1), None, 9).chosen == [0]


def test_additive_steps_add_a_term_to_the_pick(model):
    import re

    from shapebreeder.expr.tree import to_text

    def extended_after(strategy):
        state = start(guided_params(), model=model, strategy=strategy)
        for k in (1, 4):
            state = step(state, [state.shown_ids[k]], model=model, strategy=strategy)
        pick = state.shown_ids[2]
        pick_text = to_text(state.forest.tree(state.members[state.ids.index(pick)][0]))
        after = step(state, [pick], model=model, strategy=strategy)
        # pick + c * g, simplified: the pick's terms (its constant joins the new
        # constant at the end), then more; or pick * (c * g + 1).
        terms = re.sub(r" [-+] [0-9.e-]+$", "", pick_text)
        texts = [to_text(after.forest.tree(r)) for (r,) in after.members]
        return [t for t in texts if len(t) > len(pick_text) and (t.startswith(terms + " ") or
                t.startswith(f"({pick_text})*(") or t.startswith(f"{pick_text}*("))]  # fmt: skip

    assert len(extended_after(GUIDED)) >= 8
    assert len(extended_after(GUIDED.with_(additive=False))) <= 2


def test_fitting_drops_a_term_too_small_to_see():
    from shapebreeder.evolution.tuning import fitted_member

    forest, behaviours = model_behaviours()
    (member,) = add(forest, "sin(x)")
    (fitted,) = [fitted_member(behaviours, member, [(1e-17, 0.75)], 3)]
    assert forest.tree(fitted[0]) == 0.75
    (kept,) = [fitted_member(behaviours, member, [(0.01, 0.75)], 3)]
    assert forest.tree(kept[0]) == ["add", ["mul", 0.01, ["sin", "x"]], 0.75]


def test_the_defaults_are_the_guided_strategy_at_population_300():
    params = Params.from_json({})
    assert params.fitness == "guided" and params.population == 300
    paper = Params.from_json({"fitness": "paper", "population": 100})
    assert (paper.tournament, paper.crossover, paper.mutation, paper.init_depth) == (3, 0.5, 0.1, (1, 4))


def test_every_member_of_a_long_guided_run_is_a_valid_genome(model):
    from shapebreeder.expr.tree import MAX_NODES, validate_genome

    state = start(guided_params(seed=2), model=model)
    for k in range(25):
        state = step(state, [state.shown_ids[k % 2]], model=model)  # two alternating picks: additive steps pile up
        for ident in state.ids:
            genome = state.individual(ident).genome
            validate_genome(genome.to_json())  # raises past 500 nodes or depth 17
    assert max(state.forest.sizes[r] for m in state.members for r in m) <= MAX_NODES


def test_the_node_limit_counts_as_the_height_limit_in_variation():
    from shapebreeder.evolution.engine import _Run

    params = guided_params()
    run = _Run(params, Forest(), None, None, STRATEGIES["paper"])
    big = ["add", "x", "y"]
    for _ in range(9):
        big = ["add", big, big]  # 2**11 - 1 nodes, height 10: under the height limit, over the node limit
    member = (run.forest.add(big),)
    assert run.forest.sizes[member[0]] > 500 and not run.fits(member)
    small = (run.forest.add(["sin", "x"]),)
    assert run.fits(small)


@pytest.mark.parametrize("mode", ["uniform", "axes", "normal"])
def test_cells_apart_for_a_moment_of_the_loop_only_look_alike(mode):
    from shapebreeder.evolution.showcase import APART, _alike_any

    forest, behaviours = model_behaviours(mode)
    assert behaviours.times == 3
    shown = np.zeros((1, behaviours.size), dtype=np.float32)
    at_times = behaviours.by_time(np.arange(behaviours.size, dtype=np.float32))[0]  # each sample's flat index
    band = len(at_times) // 10  # a tenth of the values: more than a sliver of the surface
    once = np.zeros(behaviours.size, dtype=np.float32)
    once[at_times[:band, 0].astype(int)] = 2 * APART  # at the first time only
    twice = once.copy()
    twice[at_times[:band, 2].astype(int)] = 2 * APART  # and at the last
    sliver = np.zeros(behaviours.size, dtype=np.float32)
    sliver[at_times[5, :].astype(int)] = 2 * APART  # at every time, on one value only
    assert _alike_any(shown, sliver, behaviours)
    assert _alike_any(shown, once, behaviours)
    assert not _alike_any(shown, twice, behaviours)


@pytest.mark.parametrize("mode", ["uniform", "axes", "normal"])
def test_by_time_puts_the_samples_times_last(mode):
    forest, behaviours = model_behaviours(mode)
    member = tuple(forest.add("t") for _ in range(3 if mode == "axes" else 1))
    values = behaviours.by_time(behaviours.features(member))[0]  # (values at one time, times)
    if mode == "normal":  # t along unit normals: the size of each vector over three values
        lengths = np.sqrt((values.reshape(-1, 3, 3) ** 2).sum(axis=1))
        assert np.allclose(lengths, [0.0, 1.5, 3.0], atol=1e-5)
    else:
        assert np.allclose(values, [0.0, 1.5, 3.0])


def test_the_first_generation_is_tidy_already(model):
    state = start(guided_params(population=200, seed=4), model=model)
    for member in state.members:
        for root in member:
            stack = [root]
            while stack:
                key = state.forest.nodes[stack.pop()]
                if len(key) > 1 and key[0] != "#":
                    children = [state.forest.nodes[c] for c in key[1:]]
                    assert not all(c[0] == "#" for c in children), state.forest.tree(root)  # folded
                    stack.extend(key[1:])


def test_dropping_a_term_offers_the_pick_without_each_of_its_terms():
    from shapebreeder.evolution.forest import Forest
    from shapebreeder.evolution.proposals import dropped_terms
    from shapebreeder.expr.tree import to_text

    forest = Forest()
    pick = (forest.add(parse("sin(x) + 0.3 * y - z")), forest.add(parse("cos(t)")))
    texts = [tuple(to_text(forest.tree(r)) for r in member) for member in dropped_terms(forest, pick)]
    assert texts == [("0.3*y - z", "cos(t)"), ("sin(x) - z", "cos(t)"), ("sin(x) + 0.3*y", "cos(t)")]


def test_parsimony_keeps_bred_members_within_the_budget(model):
    strategy = GUIDED.with_(parsimony=20)
    state = start(guided_params(seed=3), model=model, strategy=strategy)
    for k in range(6):
        state = step(state, [state.shown_ids[k % 3]], model=model, strategy=strategy)
    sizes = [sum(state.forest.sizes[r] for r in member) for member in state.members]
    # Bred offspring keep within it; only what came in over it (fresh, and copies of such) may not.
    assert sorted(sizes)[len(sizes) // 2] <= 20 and state.generation == 6


@pytest.mark.parametrize("simplify, text", [(True, "2*x"), (False, "x + x")])
def test_the_engine_simplifies_new_members_unless_told_not_to(model, simplify, text):
    # Off only for the stepping-stone ablation (bench/simulated_user.py, 'guided unsimplified').
    from shapebreeder.evolution.engine import _Run
    from shapebreeder.expr.tree import to_text

    run = _Run(guided_params(seed=3), Forest(), None, model, GUIDED.with_(simplify=simplify))
    member = (run.forest.add(parse("x + x")),)
    (out,) = run.simplify([member])
    assert to_text(run.forest.tree(out[0])) == text


def test_members_are_simplified_when_first_bred_from_or_shown(model):
    # A population of x + x + k, none of it simplified yet (State.unsimplified_from 0).
    from shapebreeder.expr.tree import to_text

    state = start(guided_params(seed=3, population=20), model=model)
    raw = state.to_json()
    raw["nodes"] = ["x", ["add", 0, 0]]
    for k in range(20):
        raw["nodes"] += [0.1 * (k + 1), ["add", 1, len(raw["nodes"])]]
    raw["population"]["roots"] = [[3 + 2 * k] for k in range(20)]
    raw["guidance"] = {"step_size": None, "rounds": []}
    raw["unsimplified_from"] = 0
    unused = State.from_json(raw)
    pick = unused.shown_ids[0]
    after = step(unused, [pick], model=model)
    texts = [to_text(i.genome.trees[0]) for i in after.shown]
    assert texts[0] == f"2*x + {to_text(unused.individual(pick).genome.trees[0]).split(' + ')[-1]}"
    assert not any("x + x" in text for text in texts)
    # Shown ones are listed first in the node table; the unused ones are as they were.
    boundary = after.unsimplified_from
    shown = {after.members[after.ids.index(i)] for i in after.shown_ids}
    assert all(node < boundary for member in shown for node in after.forest.closure(member))
    unchanged = [m for m in after.members if to_text(after.forest.tree(m[0])).startswith("x + x + ")]
    assert unchanged and all(m[0] >= boundary for m in unchanged)


def test_what_a_guided_run_shows_and_remembers_is_simplified_already(model):
    from shapebreeder.evolution.engine import _Run

    state = start(guided_params(seed=5, population=60), model=model)
    for k in range(5):
        state = step(state, [state.shown_ids[k % 4]], model=model)
    boundary = state.unsimplified_from
    shown = [state.members[state.ids.index(i)] for i in state.shown_ids]
    remembered = [m for r in state.rounds for m in r.members()]
    assert all(node < boundary for member in shown + remembered for node in state.forest.closure(member))
    assert any(root >= boundary for member in state.members for root in member)  # and some not yet used
    # Simplifying again (every node looked at) changes nothing.
    run = _Run(state.params, state.forest.copy(), None, model, GUIDED, unsimplified_from=0)
    assert run.simplify(shown) == shown


def test_a_blend_of_a_step_is_half_the_step_and_lies_between(model):
    # Strategy.blend: (1 - r) A + r B, simplified; after an additive step it is that step, shorter.
    from shapebreeder.evolution.engine import _Run
    from shapebreeder.evolution.proposals import blend
    from shapebreeder.expr.tree import to_text

    run = _Run(guided_params(seed=3), Forest(), None, model, GUIDED.with_(blend=0.5))
    before = (run.forest.add(parse("sin(x) + 0.3 * y")),)
    after = (run.forest.add(parse("sin(x) + 0.3 * y + 0.8 * z")),)
    middle = blend(run, before, after, 0.5)
    assert to_text(run.forest.tree(middle[0])) == "sin(x) + 0.3*y + 0.4*z"
    rows = run.behaviours.batch([before, middle, after])[0].astype(np.float64)
    inside = (np.abs(rows) < run.params.max_displacement).all(axis=0)  # where nothing is clamped
    assert inside.mean() > 0.5
    assert np.allclose(rows[1][inside], (rows[0][inside] + rows[2][inside]) / 2, atol=1e-4)
    assert blend(run, before, before, 0.5) is None


def test_the_blend_cell_is_shown_and_picking_it_shrinks_the_step(model):
    strategy = GUIDED.with_(blend=0.5)
    state = start(guided_params(seed=5), model=model, strategy=strategy)
    for k in (1, 4):
        state = step(state, [state.shown_ids[k]], model=model, strategy=strategy)
    previous, pick = (state.rounds[-2].picks[0], state.rounds[-1].picks[0])
    members = {state.ids[k]: m for k, m in enumerate(state.members)}
    shown = [members[i] for i in state.shown_ids]
    from shapebreeder.evolution.engine import _Run, _blend_cell

    run = _Run(state.params, state.forest.copy(), state.random_state, model, strategy)
    cell = _blend_cell(run, state.rounds, 0.5)
    assert cell is not None and cell not in (previous, pick)
    assert cell in shown  # the same forest ids: the state's forest holds it
    taken_back = step(state, [state.shown_ids[shown.index(cell)]], model=model, strategy=strategy)
    other = next(i for i, m in zip(state.shown_ids, shown) if m not in (cell, pick, previous))
    moved_on = step(state, [other], model=model, strategy=strategy)
    assert taken_back.step_size < state.step_size < moved_on.step_size
    assert GUIDED.blend == 0.0  # an option, off by default


def test_a_cell_marked_not_like_this_makes_its_likes_less_probable():
    forest, behaviours = model_behaviours()
    cells = add(forest, "0.5 * sin(x)", "0.5 * cos(y)", "0.4 * z", "0.3 * sin(z + t)", "0.6 * cos(x * y)")
    plain = Posterior(behaviours, [Round((cells[0],), tuple(cells[1:]))], 0.5)
    marked = Posterior(behaviours, [Round((cells[0],), tuple(cells[1:]), (cells[4],))], 0.5)
    like_marked, like_other = add(forest, "0.6 * cos(x * y) + 0.05 * x", "0.4 * z + 0.05 * x")
    features = behaviours.batch([like_marked, like_other])[0]
    before, after = plain.scores(features), marked.scores(features)
    assert after[0] - before[0] > after[1] - before[1] + 1.0  # the mark costs its look-alike most


def test_marks_are_checked_and_remembered(model):
    state = start(guided_params(), model=model)
    pick, *rest = state.shown_ids
    for bad in (["nope"], [pick], "x", [3]):
        with pytest.raises(InvalidPick):
            step(state, [pick], model=model, rejects=bad)
    after = step(state, [pick], model=model, rejects=[rest[0], rest[0], rest[3]])
    (last,) = after.rounds[-1:]
    assert len(last.rejected) == 2 and set(last.rejected) <= set(last.others)
    again = State.from_json(json.loads(json.dumps(after.to_json())))
    assert again.rounds[-1].rejected == last.rejected
    assert "rejected" not in step(state, [pick], model=model).to_json()["guidance"]["rounds"][-1]
    broken = after.to_json()
    broken["guidance"]["rounds"][-1]["rejected"] = broken["guidance"]["rounds"][-1]["picks"]
    with pytest.raises(InvalidState):
        State.from_json(broken)
