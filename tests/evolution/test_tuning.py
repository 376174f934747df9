"""Constant fitting (scale and offset, Gauss-Newton), component assembly, tidying."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shapebreeder.evolution.behaviour import Behaviours
from shapebreeder.evolution.forest import Forest
from shapebreeder.evolution.samples import model_samples, paper_grid
from shapebreeder.evolution.tidy import Tidy
from shapebreeder.evolution.tuning import affine_fits, assemble, fit_constants, fitted_member, unwrap
from shapebreeder.expr.parse import parse
from shapebreeder.expr.tree import to_text

from .conftest import sphere_model


def behaviours_for(mode: str, on_model: bool = True):
    forest = Forest()
    samples = model_samples(sphere_model(400)) if on_model else paper_grid()
    return forest, Behaviours(forest, samples, mode, 5.0)


def member(forest, *texts):
    return tuple(forest.add(parse(text)) for text in texts)


def fit_affine(behaviours, m, reference, digits):
    """The engine's path (proposals.fit): each tree's a g + b, then the member."""
    scales = []
    for component, root in enumerate(m):
        a, b, _, _ = affine_fits(behaviours, [unwrap(behaviours.forest, root)], reference, component, len(m))
        scales.append((a[0], b[0]))
    return fitted_member(behaviours, m, scales, digits)


def distance(behaviours, m, reference) -> float:
    return float(((behaviours.features(m).astype(np.float64) - reference) ** 2).sum())


@pytest.mark.parametrize("mode", ["uniform", "normal"])
def test_affine_fit_reduces_the_distance_to_the_pick(mode):
    forest, behaviours = behaviours_for(mode)
    pick = member(forest, "0.8 * sin(0.3 * x) + 0.2")
    candidate = member(forest, "sin(0.3 * x) + cos(y)")
    reference = behaviours.features(pick).astype(np.float64)
    fitted = fit_affine(behaviours, candidate, reference, digits=3)
    assert distance(behaviours, fitted, reference) < 0.5 * distance(behaviours, candidate, reference)
    # The same shape, a scale and an offset around it.
    assert "sin(0.3*x) + cos(y)" in to_text(forest.tree(fitted[0]))


def test_affine_fit_recovers_scale_and_offset_exactly():
    forest, behaviours = behaviours_for("uniform")
    pick = member(forest, "0.37 * cos(x * y) + 0.12")
    reference = behaviours.features(pick).astype(np.float64)
    fitted = fit_affine(behaviours, member(forest, "cos(x * y)"), reference, digits=3)
    assert fitted == pick  # rounded to 3 digits, the very same tree
    # Fitting again replaces the scale and offset instead of wrapping them.
    assert fit_affine(behaviours, fitted, reference, digits=3) == pick


def test_axes_fits_each_tree_to_its_own_component():
    forest, behaviours = behaviours_for("axes")
    pick = member(forest, "0.5 * x", "-0.25 * y + 1.0", "0.8 * z")  # nothing clamps
    reference = behaviours.features(pick).astype(np.float64)
    fitted = fit_affine(behaviours, member(forest, "x", "y", "z"), reference, digits=3)
    assert fitted == pick


def test_vectorised_fits_agree_with_least_squares():
    forest, behaviours = behaviours_for("uniform")
    reference = behaviours.features(member(forest, "sin(x) * 0.6 - 0.1")).astype(np.float64)
    roots = [forest.add(parse(text)) for text in ("sin(x)", "x", "cos(z) * y", "t")]
    a, b, gain, explained = affine_fits(behaviours, roots, reference)
    for k, root in enumerate(roots):
        # uniform: the features repeat g on x, y and z; numpy's lstsq on (g, 1) columns
        g = behaviours.features((root,)).astype(np.float64)
        (a_k, b_k), *_ = np.linalg.lstsq(np.stack([g, np.ones_like(g)], axis=1), reference, rcond=None)
        assert (a[k], b[k]) == pytest.approx((a_k, b_k), rel=1e-4, abs=1e-6)
        after = reference - (a_k * g + b_k)
        before = reference - g
        assert gain[k] == pytest.approx(before @ before - after @ after, rel=1e-4, abs=1e-3)
        assert explained[k] == pytest.approx(reference @ reference - after @ after, rel=1e-4, abs=1e-3)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.2, 0.9), st.floats(-0.5, 0.5))
def test_gauss_newton_fits_a_tree_s_own_constants(frequency, offset):
    forest, behaviours = behaviours_for("uniform")
    pick = member(forest, f"sin({frequency} * x) + {offset}")
    reference = behaviours.features(pick).astype(np.float64)
    start = member(forest, "sin(0.5 * x) + 0.1")
    tuned = fit_constants(behaviours, start, reference, digits=3, steps=4)
    assert distance(behaviours, tuned, reference) <= distance(behaviours, start, reference)
    if abs(frequency - 0.5) > 0.05 or abs(offset - 0.1) > 0.05:
        assert distance(behaviours, tuned, reference) < 0.5 * distance(behaviours, start, reference)


def test_gauss_newton_leaves_trees_without_constants_alone():
    forest, behaviours = behaviours_for("uniform")
    reference = behaviours.features(member(forest, "x")).astype(np.float64)
    start = member(forest, "sin(y)")
    assert fit_constants(behaviours, start, reference, digits=3) == start


def test_assembly_takes_the_best_tree_for_each_component():
    forest, behaviours = behaviours_for("axes")
    pick = member(forest, "sin(y)", "0.5 * x", "cos(z)")
    reference = behaviours.features(pick).astype(np.float64)
    # Each right tree sits in another member, in another position.
    population = [member(forest, "x", "cos(z)", "t"), member(forest, "sin(y)", "z", "y")]
    assembled = assemble(behaviours, population, reference, digits=3)
    assert distance(behaviours, assembled, reference) < 1e-6 * (1 + float(reference @ reference))
    assert assemble(behaviours_for("uniform")[1], population, reference, 3) is None


@pytest.mark.parametrize(
    "text, tidied",
    [
        ("0.5 * (0.2 * (cos(x) * y))", "0.1*(cos(x)*y)"),
        ("5.0 * (0.2 * log(y) + 0.3) + 1.0", "log(y) + 2.5"),
        ("2.0 * -(x + 0.5)", "-2*x + -1"),
        ("sin(ceil(0.63)) + x * 1.0", "x + 0.841"),
        ("(x + 0.5) + 0.25", "x + 0.75"),
        ("-(-sin(t))", "sin(t)"),
        ("x / (y - y)", "x/(y - y)"),  # nothing constant to fold: left alone
    ],
)
def test_tidy_folds_and_merges_constants(text, tidied):
    forest = Forest()
    assert to_text(forest.tree(Tidy(forest, 3).root(forest.add(parse(text))))) == tidied


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**9))
def test_tidy_keeps_the_displacement(seed):
    import random

    from deap import gp

    from shapebreeder.evolution.deap_trees import TreeConverter
    from shapebreeder.evolution.operators import gen_half_and_half

    forest, behaviours = behaviours_for("uniform", on_model=False)
    root = TreeConverter(forest).root(gp.PrimitiveTree(gen_half_and_half(1, 5, random.Random(seed), digits=2)))
    tidied = Tidy(forest, None).root(root)  # no rounding: only the folding and merging
    before, after = behaviours.features((root,)), behaviours.features((tidied,))
    assert np.allclose(before, after, rtol=1e-4, atol=1e-4)
