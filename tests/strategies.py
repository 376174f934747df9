"""Random trees and genomes for tests: hypothesis strategies and a seeded generator.

Everything is built from the primitive table, so a new primitive is covered
without touching this file.  Constants come from the GA's range [-1, 1) and from
numbers a person types (3.0, -1e-3, 2.5e2, 0.0).
"""

from __future__ import annotations

import functools
import random

from hypothesis import strategies as st

from shapebreeder.expr.primitives import CONSTANT_RANGE, PRIMITIVES, VARIABLES
from shapebreeder.expr.tree import MAX_CONSTANT, MODES, Genome, Tree

# Numbers people type, including the edges of what validation accepts.
TYPED_CONSTANTS: tuple[float, ...] = (
    3.0, -1e-3, 0.5, 10.0, 2.0, -2.5, 0.1, 1e-5, 1e-7, 100.0, 0.0, -0.0, 1.0, -1.0, 123.456,
    MAX_CONSTANT, -MAX_CONSTANT,
)  # fmt: skip

NAMES: tuple[str, ...] = tuple(PRIMITIVES)


def constants() -> st.SearchStrategy[float]:
    """Constants as the GA draws them and as people type them."""
    low, high = CONSTANT_RANGE
    drawn = st.floats(low, high, exclude_max=True)
    typed = st.sampled_from(TYPED_CONSTANTS)
    # A few significant digits and an exponent: 3.0, -0.001, 2.5e2, 7e-8.
    written = st.builds(lambda mantissa, exponent: float(f"{mantissa}e{exponent}"),
                        st.integers(-9999, 9999), st.integers(-8, 2))  # fmt: skip
    return st.one_of(drawn, typed, written)


def leaves() -> st.SearchStrategy[Tree]:
    return st.one_of(st.sampled_from(VARIABLES), constants())


@functools.lru_cache(maxsize=None)
def trees(max_depth: int = 6) -> st.SearchStrategy[Tree]:
    """Valid trees of height at most ``max_depth`` (a leaf has height 0).

    Half the draws at each level are leaves, so most trees are small and some
    reach the full height; at height 6 a tree has at most 127 nodes (< 500).
    """
    if max_depth == 0:
        return leaves()
    child = trees(max_depth - 1)

    def node(name: str) -> st.SearchStrategy[Tree]:
        arity = PRIMITIVES[name].arity
        return st.tuples(*[child] * arity).map(lambda args: [name, *args])

    return st.one_of(leaves(), st.one_of([node(name) for name in NAMES]))


def genomes(max_depth: int = 5) -> st.SearchStrategy[Genome]:
    """Valid genomes of every mode."""
    return st.sampled_from(sorted(MODES)).flatmap(
        lambda mode: st.lists(trees(max_depth), min_size=MODES[mode], max_size=MODES[mode]).map(
            lambda chosen: Genome(mode, tuple(chosen))
        )
    )


@st.composite
def typed_texts(draw, max_depth: int = 4) -> tuple[Tree, str]:
    """(tree, text): the tree typed as a person might type it — spacing, redundant
    parentheses, ``time`` for ``t``, function-call spelling of operators, ``.5``."""
    tree = draw(trees(max_depth))
    return tree, _typed(draw, tree)


def _typed(draw, node: Tree) -> str:
    space = lambda: draw(st.sampled_from(["", " ", "  ", "\t", "\n"]))  # noqa: E731
    if isinstance(node, str):
        text = "time" if node == "t" and draw(st.booleans()) else node
    elif isinstance(node, float):
        text = draw(st.sampled_from([repr(node), _plain_number(node)]))
        if text.startswith("-"):
            # A negative literal after an operator is fine, but keep it unambiguous.
            text = f"({text})"
    else:
        name, *args = node
        primitive = PRIMITIVES[name]
        inner = [_typed(draw, arg) for arg in args]
        if primitive.infix and draw(st.booleans()):
            text = f"({inner[0]}{space()}{primitive.infix}{space()}{inner[1]})"
        elif name == "neg" and draw(st.booleans()):
            text = f"(-{space()}({inner[0]}))"
        else:
            text = f"{name}({space()}{(',' + space()).join(inner)}{space()})"
    if draw(st.integers(0, 5)) == 0:
        text = f"({space()}{text}{space()})"
    return text


def _plain_number(value: float) -> str:
    """``value`` spelt without Python's repr habits: ``.5``, ``3.``, ``1E-3``."""
    text = repr(value)
    if text.startswith("0."):
        return text[1:]
    if text.startswith("-0.") and text != "-0.0":
        return "-" + text[2:]
    if text.endswith(".0"):
        return text[:-1]
    return text.replace("e", "E")


# --- a plain seeded generator, for batches too big for hypothesis' pace -------


def random_constant(rng: random.Random) -> float:
    if rng.random() < 0.7:
        low, high = CONSTANT_RANGE
        return rng.uniform(low, high) if rng.random() < 0.99 else low
    return rng.choice(TYPED_CONSTANTS)


def random_tree(rng: random.Random, max_depth: int = 6, leaf_probability: float = 0.3) -> Tree:
    """A random valid tree: "grow" initialisation over the whole primitive table."""
    if max_depth == 0 or rng.random() < leaf_probability:
        return rng.choice(VARIABLES) if rng.random() < 0.6 else random_constant(rng)
    name = rng.choice(NAMES)
    return [name, *(random_tree(rng, max_depth - 1, leaf_probability) for _ in range(PRIMITIVES[name].arity))]


def random_genome(rng: random.Random, mode: str | None = None, max_depth: int = 6) -> Genome:
    mode = mode or rng.choice(sorted(MODES))
    # The root is never a bare leaf: those are covered by fixed cases.
    chosen = []
    while len(chosen) < MODES[mode]:
        tree = random_tree(rng, max_depth)
        if isinstance(tree, list):
            chosen.append(tree)
    return Genome(mode, tuple(chosen))
