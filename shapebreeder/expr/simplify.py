"""Exact simplification: shorter trees that do the same thing.

``simplify_genome(genome)`` (and ``simplify(tree)``) rewrite a tree bottom-up
with a small rule set of our own (a measured choice: docs/design-notes.md):

- constants folded in float32, as the shader computes them, and written with the
  fewest digits that give the same float32 (``0.96``, never ``0.9599999785``);
- sums and products flattened, like terms collected (``a g + b g -> (a + b) g``,
  ``x + x -> 2 x``) and common factors pulled out (``P + c P g -> P (1 + c g)``);
- signs normalised, through products too (``x - -c -> x + c``, ``-(-u) -> u``, ``cos(-u) -> cos(u)``,
  ``sin(-u) -> -sin(u)``, ``floor(-u) -> -ceil(u)``, ``sqrt(-u) -> sqrt(u)``);
- ``ceil``/``floor`` of an integer-valued expression dropped (``ceil(ceil(u))``).

Protected semantics (primitives.py) decide what is exact: ``x / x -> 1`` is
(a small x gives 1 as well), ``-a / b -> -(a / b)`` is not (a small b gives 1,
not -1), and nothing moves a sign through a quotient.  Reassociation and
factoring are exact only up to float32 rounding, so under ``floor`` and
``ceil`` (where a rounding difference is a jump of 1) only bit-exact rules run.

Every rewrite is checked numerically (``Checker``): the new subtree against
the one it replaces on the given sample points (the model's vertices over the
time loop in the engine) and on special values (0, ±tiny, the protection
threshold, ±large); bit for bit under floor/ceil, within float32 noise
elsewhere.  A rewrite that disagrees is rejected and logged, and the whole tree
is checked once more at the end.
"""

from __future__ import annotations

import functools
import logging
import math
import struct
from typing import Mapping

import numpy as np

from . import numeric
from .primitives import PRIMITIVES, PROTECTION_EPSILON, VARIABLES
from .tree import MAX_CONSTANT, Genome, Tree

log = logging.getLogger(__name__)
# The evaluator's functions: the table's, or faster ones that numeric checked give the same values.
FUNCTIONS = getattr(numeric, "FUNCTIONS", None) or getattr(numeric, "_FUNCTIONS")

CONSTANT = "#"  # the key of a constant node: (CONSTANT, value); the engine's Forest uses the same
# Pointwise tolerance of a rewrite outside floor/ceil: RELATIVE x (|old| + |new|)
# plus RELATIVE x the largest |old| over the model's points (cancellation in a
# reassociated sum is relative to its terms, not its result), plus ABSOLUTE.
RELATIVE = 2e-5
ABSOLUTE = 1e-6
# Special values each variable takes on the special points: 0, tiny, around the
# protection threshold, and large (100x the model's extent: far beyond it, well
# inside where products saturate, where reassociation stops being exact).
SPECIAL_VALUES = (0.0, 1e-7, -1e-7, PROTECTION_EPSILON, -PROTECTION_EPSILON, 1.01e-6, -0.99e-6, 1.0, -1.0,
                  1e3, -1e3)  # fmt: skip
SPECIAL_POINTS = 96
# Points where the model lives when no model is given: its box (largest extent
# 10, centred) over the front end's time loop.
DEFAULT_POINTS = 256
DEFAULT_BOX = 5.0
DEFAULT_LOOP = 10.0


@functools.lru_cache(maxsize=65536)
def shortest(value: float) -> float:
    """``value`` as float32 (what the shader and the engine compute with), written
    with the fewest digits that read back as that float32."""
    (single,) = struct.unpack("f", struct.pack("f", value)) if abs(value) < 3.4e38 else (value,)
    for digits in range(1, 10):
        text = float(f"{single:.{digits}g}")
        if struct.unpack("f", struct.pack("f", text))[0] == single:
            return text + 0.0
    return single + 0.0


class Dag:
    """A hash-consed node table with the engine Forest's conventions: a node's
    key is ``(name, child id, ...)``, ``(variable,)`` or ``(CONSTANT, value)``,
    children have smaller ids than their parents."""

    def __init__(self) -> None:
        self.nodes: list[tuple] = []
        self.sizes: list[int] = []
        self.heights: list[int] = []
        self._index: dict[tuple, int] = {}

    def node(self, key: tuple) -> int:
        ident = self._index.get(key)
        if ident is None:
            ident = self._index[key] = len(self.nodes)
            self.nodes.append(key)
            leaf = len(key) == 1 or key[0] == CONSTANT
            self.sizes.append(1 if leaf else 1 + sum(self.sizes[c] for c in key[1:]))
            self.heights.append(0 if leaf else 1 + max(self.heights[c] for c in key[1:]))
        return ident

    def add(self, tree: Tree) -> int:
        if isinstance(tree, list):
            return self.node((tree[0], *(self.add(child) for child in tree[1:])))
        if isinstance(tree, str):
            return self.node((tree,))
        # + 0.0: -0.0 is 0.0 (the table would take them for one key anyway, and
        # no primitive tells them apart: |u| < epsilon divides to 1 either way).
        return self.node((CONSTANT, float(tree) + 0.0))

    def tree(self, ident: int) -> Tree:
        key = self.nodes[ident]
        if key[0] == CONSTANT:
            return key[1]
        if len(key) == 1:
            return key[0]
        return [key[0], *(self.tree(child) for child in key[1:])]


def default_points(count: int = DEFAULT_POINTS, seed: int = 13) -> dict[str, np.ndarray]:
    """Points in the normalised model's box over the time loop (no model at hand)."""
    rng = np.random.default_rng(seed)
    points = {name: rng.uniform(-DEFAULT_BOX, DEFAULT_BOX, count) for name in VARIABLES[:3]}
    points["t"] = rng.uniform(-DEFAULT_LOOP, DEFAULT_LOOP, count)
    return points


def _check_variables(points: Mapping[str, np.ndarray]) -> tuple[dict[str, np.ndarray], int]:
    """(x, y, z, t on ``points`` and then on the special points, float32; how many
    of them are ``points``)."""
    model = {name: np.asarray(points[name], dtype=np.float32).reshape(-1) for name in VARIABLES}
    rng = np.random.default_rng(7)
    special = {name: rng.choice(np.array(SPECIAL_VALUES, dtype=np.float32), SPECIAL_POINTS) for name in VARIABLES}
    for k, value in enumerate(SPECIAL_VALUES):  # and every variable at each value at once
        for name in VARIABLES:
            special[name][k] = value
    return {name: np.concatenate([model[name], special[name]]) for name in VARIABLES}, len(model["x"])


@functools.lru_cache(maxsize=1)
def _default_variables() -> tuple[dict[str, np.ndarray], int]:
    """_check_variables of default_points(), made once (a third of a millisecond, and
    the API simplifies each of the nine it shows with them); read-only, as shared."""
    variables, count = _check_variables(default_points())
    for value in variables.values():
        value.flags.writeable = False
    return variables, count


class Checker:
    """Values of a node table's nodes on check points, and whether two nodes agree."""

    def __init__(self, store, points: Mapping[str, np.ndarray] | None = None):
        self.variables, self.model_count = _default_variables() if points is None else _check_variables(points)
        self.store = store
        self._values: dict[int, np.ndarray] = {}
        self._bounds: dict[int, float] = {}  # an upper bound of |value| per node (numeric.bound)
        self._variable_bounds = {name: numeric.value_bound(value) for name, value in self.variables.items()}
        self.rejected: list[tuple[str, str, str]] = []  # (rule, old text, new text)

    def values(self, ident: int) -> np.ndarray:
        """The node's float32 values on the check points (call inside np.errstate)."""
        found = self._values.get(ident)
        if found is not None:
            return found
        key = self.store.nodes[ident]
        if key[0] == CONSTANT:
            value = np.full(len(self.variables["x"]), key[1], dtype=np.float32)
            bound = abs(float(value[0]))
        elif len(key) == 1:
            value = self.variables[key[0]]
            bound = self._variable_bounds[key[0]]
        else:
            name = key[0]
            arguments = [self.values(child) for child in key[1:]]
            bound = numeric.bound(name, [self._bounds[child] for child in key[1:]])
            # A product (quotient) far within saturation skips it: the same values (numeric.SAFE_BOUND).
            unsaturated = numeric.UNSATURATED.get(name) if bound <= numeric.SAFE_BOUND else None
            function = unsaturated or FUNCTIONS[name]
            value = np.asarray(function(*arguments), dtype=np.float32)
        self._values[ident] = value
        self._bounds[ident] = bound
        return value

    def agrees(self, old: int, new: int, exact: bool) -> bool:
        with np.errstate(all="ignore"):
            a, b = self.values(old), self.values(new)
            if exact:
                return bool(np.array_equal(a, b, equal_nan=True))
            magnitude = np.abs(a)
            scale = float(magnitude[: self.model_count].max(initial=0.0))
            tolerance = RELATIVE * (magnitude + np.abs(b) + scale) + ABSOLUTE
            close = np.abs(a - b) <= tolerance
            if close.all():
                return True
            # What is left must be the same inf or both nan (a nan scale rejects, as it should).
            rest = ~close
            return bool(np.array_equal(a[rest], b[rest], equal_nan=True))


class _OutOfRange(Exception):
    """A rewrite would need a constant beyond the language's range: not taken."""


class Simplifier:
    """Simplified ids of a node table's nodes (memoised per node, so a
    population that shares subtrees simplifies each once).

    ``store`` has ``nodes``, ``sizes``, ``heights`` and ``node(key)`` (Dag, or the engine's
    Forest); ``checker`` checks each rewrite on its points."""

    def __init__(self, store, checker: Checker | None = None, fixed_below: int = 0, careful: bool = False):
        """Nodes with ids below ``fixed_below`` are taken as simplified already.
        Checked: every tree as a whole, and the argument of every floor and ceil
        bit for bit; ``careful``, every single rewrite (``root`` turns careful
        for a tree whose whole disagrees)."""
        self.careful = careful
        self.store = store
        self.checker = checker if checker is not None else Checker(store)
        self.fixed_below = fixed_below
        self._done: dict[tuple[int, bool], int] = {}
        self._term_cache: dict[tuple[int, bool], tuple[tuple, float]] = {}
        self._scaled: dict[int, bool] = {}
        self._factor_cache: dict[int, tuple[float, tuple[int, ...]]] = {}

    # --- public -----------------------------------------------------------------

    def root(self, ident: int) -> int:
        """The simplified id of ``ident``, checked as a whole; the original if
        the whole disagrees (logged)."""
        new = self._simplify(ident, False)
        if new == ident or self.checker.agrees(ident, new, False):
            return new
        # Some rewrite disagrees: again, checking each one, rejecting (and
        # logging) those that disagree; the original if the whole still does.
        careful = Simplifier(self.store, self.checker, self.fixed_below, careful=True)
        new = careful._simplify(ident, False)
        if new != ident and not self.checker.agrees(ident, new, False):
            self._reject("whole tree", ident, new)
            return self._signs_only(ident)
        return new

    def _signs_only(self, ident: int) -> int:
        """``ident`` with only the bit-exact sign rule (``_signs``) applied throughout."""
        key = self.store.nodes[ident]
        if ident < self.fixed_below or len(key) == 1 or key[0] == CONSTANT:
            return ident
        return self._signs(self._node(key[0], *(self._signs_only(child) for child in key[1:])))

    # --- the walk -----------------------------------------------------------------

    def _simplify(self, ident: int, exact: bool) -> int:
        done = self._done.get((ident, exact))
        if done is not None:
            return done
        if ident < self.fixed_below:
            return ident
        key = self.store.nodes[ident]
        if len(key) == 1 or key[0] == CONSTANT:
            result = ident
        else:
            name = key[0]
            inner = exact or name in ("floor", "ceil")
            below = self.fixed_below
            children = [child if child < below else self._simplify(child, inner) for child in key[1:]]
            if inner and not exact:
                # The argument of floor or ceil: bit for bit, or left as it was.
                if children[0] != key[1] and not self.checker.agrees(key[1], children[0], True):
                    self._reject(name, key[1], children[0])
                    children[0] = key[1]
            rebuilt = self.store.node((name, *children))
            try:
                result = self._rewrite(name, children, exact)
            except _OutOfRange:
                result = rebuilt
            if result != rebuilt:
                # Never more nodes, never taller (so never past the depth limit).
                sizes, heights = self.store.sizes, self.store.heights
                if sizes[result] > sizes[rebuilt] or heights[result] > heights[rebuilt]:
                    result = rebuilt
                elif self.careful and not self.checker.agrees(rebuilt, result, exact):
                    self._reject(name, rebuilt, result)
                    result = rebuilt
            # Whatever the rules above did or were refused (a longer sum can be
            # taller): "a - 16.9 * g", never "a + -16.9 * g".
            result = self._signs(result)
        self._done[(ident, exact)] = result
        self._done[(result, exact)] = result  # a fixed point: never rewritten again
        return result

    def _reject(self, rule: str, old: int, new: int) -> None:
        from .tree import to_text

        texts = (to_text(self._tree(old)), to_text(self._tree(new)))
        self.checker.rejected.append((rule, *texts))
        log.info("simplification rejected (%s): %s -> %s disagree numerically", rule, *texts)

    def _tree(self, ident: int) -> Tree:
        key = self.store.nodes[ident]
        if key[0] == CONSTANT:
            return key[1]
        if len(key) == 1:
            return key[0]
        return [key[0], *(self._tree(child) for child in key[1:])]

    # --- helpers ------------------------------------------------------------------

    def _key(self, ident: int) -> tuple:
        return self.store.nodes[ident]

    def _value(self, ident: int) -> float | None:
        key = self.store.nodes[ident]
        return key[1] if key[0] == CONSTANT else None

    def _const(self, value: float) -> int:
        value = shortest(value)
        if not abs(value) <= MAX_CONSTANT:  # the language's constants (and not nan)
            raise _OutOfRange
        return self.store.node((CONSTANT, value))

    def _node(self, name: str, *children: int) -> int:
        return self.store.node((name, *children))

    def _negative(self, ident: int) -> int | None:
        """u if ``ident`` is -u, c < 0 (then |c|), (c < 0) * g (then |c| * g) or
        (-u) * g (then u * g; both also along a product chain), or p - q with p
        one of these (then |p| + q: -p - q = -(p + q) bit for bit)."""
        key = self._key(ident)
        if key[0] == "neg":
            return key[1]
        if key[0] == CONSTANT and key[1] < 0:
            return self._const(-key[1])
        if key[0] == "mul" and (c := self._value(key[1])) is not None and c < 0:
            return self._node("mul", self._const(-c), key[2]) if c != -1.0 else key[2]
        if key[0] == "mul" and self._key(key[1])[0] == "neg":
            return self._node("mul", self._key(key[1])[1], key[2])  # (-u) v = -(u v), as products of -1 are built
        if key[0] == "mul" and self._key(key[1])[0] == "mul" and (inner := self._negative(key[1])) is not None:
            return self._node("mul", inner, key[2])  # a product chain led by c < 0: "0.19 * t * z"
        if key[0] == "sub" and self._key(key[1])[0] != "sub" and (inner := self._negative(key[1])) is not None:
            # The constant last, as sums are written: "y + 0.786".
            return self._node("add", *((key[2], inner) if self._value(inner) is not None else (inner, key[2])))
        return None

    def _signs(self, ident: int) -> int:
        """``a + (-u) -> a - u`` and ``a - (-u) -> a + u`` (u a constant, a
        negation or a product led by a constant): bit for bit the same (negation
        is exact, and so is (-c) g = -(c g)), never more nodes, never taller.
        A negated quotient stays (``a + -0.8 / g``): with a small g it is 1."""
        key = self._key(ident)
        if key[0] not in ("add", "sub"):
            return ident
        inner = self._negative(key[2])
        if inner is None:
            return ident
        # Again, for u itself negative: "a + -(-0.001)" is "a + 0.001", not "a - -0.001".
        return self._signs(self._node("sub" if key[0] == "add" else "add", key[1], inner))

    def _integer_valued(self, ident: int) -> bool:
        key = self._key(ident)
        if key[0] == CONSTANT:
            return float(key[1]).is_integer()
        if key[0] in ("floor", "ceil"):
            return True
        # Sums, differences, products and negations of integers are integers in
        # float32 too (every float32 of magnitude 2**24 or more is one, and the
        # saturation bound 1e20 is).
        if key[0] in ("add", "sub", "mul", "neg"):
            return all(self._integer_valued(child) for child in key[1:])
        return False

    # --- rules --------------------------------------------------------------------

    def _rewrite(self, name: str, children: list[int], exact: bool) -> int:
        nodes = self.store.nodes
        if all(nodes[c][0] == CONSTANT for c in children):
            values = [nodes[c][1] for c in children]
            with np.errstate(all="ignore"):
                folded = float(PRIMITIVES[name].numpy(*(np.float32(v) for v in values)))
            if math.isfinite(folded) and abs(folded) <= MAX_CONSTANT:
                return self._const(folded)
            return self._node(name, *children)
        if name == "neg":
            return self._neg(children[0])
        if name in ("cos", "sqrt", "log"):
            # Even functions (sqrt and log of |u| in this language).
            inner = self._negative(children[0])
            return self._node(name, inner if inner is not None else children[0])
        if name == "sin":
            inner = self._negative(children[0])
            return self._neg(self._node("sin", inner)) if inner is not None else self._node("sin", children[0])
        if name in ("floor", "ceil"):
            if self._integer_valued(children[0]):
                return children[0]
            inner = self._negative(children[0])
            if inner is not None:  # floor(-u) = -ceil(u), bit for bit
                other = "ceil" if name == "floor" else "floor"
                return self._neg(self._simplify(self._node(other, inner), exact))
            return self._node(name, children[0])
        if name == "div":
            if children[0] == children[1]:
                return self._const(1.0)  # |u| < epsilon gives 1 too
            c = self._value(children[1])
            if c in (1.0, -1.0):  # u / 1 = u and u / -1 = -u, bit for bit where |u| <= 1e20
                return children[0] if c == 1.0 else self._neg(children[0])
            if not exact and (inverse := self._inverse(children[1], short=True)) is not None:
                return self._product([self._const(inverse), children[0]], exact)  # "2 * x", not "x / 0.5"
            return self._node("div", *children)
        if name == "mul":
            return self._product(children, exact)
        return self._sum(name, children, exact)

    def _neg(self, ident: int) -> int:
        key = self._key(ident)
        if key[0] == "neg":
            return key[1]
        if key[0] == CONSTANT:
            return self._const(-key[1])
        if key[0] == "sub":
            return self._node("sub", key[2], key[1])
        if key[0] == "mul" and (c := self._value(key[1])) is not None:
            return self._node("mul", self._const(-c), key[2]) if c != -1.0 else key[2]
        if key[0] == "mul" and self._key(key[1])[0] == "neg":
            return self._node("mul", self._key(key[1])[1], key[2])
        return self._node("neg", ident)

    def _inverse(self, ident: int, short: bool = False) -> float | None:
        """1 / c if ``ident`` is a constant c the protection leaves alone (|c| >=
        epsilon, so u / c is u times 1 / c up to float32 rounding); with
        ``short``, only an inverse of at most three significant digits between
        0.001 and 1000 (0.5, 1.25, 4: written no longer than the quotient)."""
        c = self._value(ident)
        # In float32, as the shader and the evaluator compare.
        if c is None or not np.float32(abs(c)) >= np.float32(PROTECTION_EPSILON):
            return None
        inverse = shortest(1.0 / c)
        if not abs(inverse) <= MAX_CONSTANT:
            return None
        if short and (float(f"{inverse:.3g}") != inverse or not 1e-3 <= abs(inverse) <= 1e3):
            return None  # "x / 1e-06", not "1000000 * x" (which no scale may join past the constants' range)
        return inverse

    # Products: coefficient times factors.

    def _factors(self, ident: int, out: list[int]) -> float:
        """Append the factors of ``ident`` (through products and negations) to
        ``out``; return the product of its constants."""
        coefficient, factors = self._factored(ident)
        out.extend(factors)
        return coefficient

    def _factored(self, ident: int) -> tuple[float, tuple[int, ...]]:
        found = self._factor_cache.get(ident)
        if found is None:
            key = self.store.nodes[ident]
            if key[0] == CONSTANT:
                found = (key[1], ())
            elif key[0] == "neg":
                coefficient, factors = self._factored(key[1])
                found = (-coefficient, factors)
            elif key[0] == "mul":
                (left, first), (right, second) = self._factored(key[1]), self._factored(key[2])
                found = (left * right, first + second)
            else:
                found = (1.0, (ident,))
            self._factor_cache[ident] = found
        return found

    def _build_product(self, coefficient: float, factors: list[int]) -> int:
        if coefficient == 0.0 or not factors:
            return self._const(coefficient)
        # Left to right, the coefficient first: "0.3 * sin(x) * y" needs no parentheses.
        if coefficient == 1.0:
            node = factors[0]
        elif coefficient == -1.0:
            node = self._node("neg", factors[0])
        else:
            node = self._node("mul", self._const(coefficient), factors[0])
        for factor in factors[1:]:
            node = self._node("mul", node, factor)
        return node

    def _product(self, children: list[int], exact: bool) -> int:
        a, b = children
        if exact:
            # Bit-exact only: 0 g = 0 (g is finite), 1 g = g, g c = c g, (-a) b = -(a b).
            if self._value(b) is not None:
                a, b = b, a
            c = self._value(a)
            if c == 0.0:
                return self._const(0.0)
            if c == 1.0:
                return b
            if c == -1.0:
                return self._neg(b)
            for x, y in ((a, b), (b, a)):
                if self._key(x)[0] == "neg":
                    return self._neg(self._product([self._key(x)[1], y], True))
            return self._node("mul", a, b)
        factors: list[int] = []
        coefficient = self._factors(a, factors) * self._factors(b, factors)
        if coefficient not in (1.0, -1.0):
            # A scale joins the divisor of a quotient by a constant: "2.06 * z",
            # not "2.03 * (z / 0.985)" (outside floor and ceil: one rounding more).
            for k, factor in enumerate(factors):
                key = self._key(factor)
                if key[0] == "div" and (inverse := self._inverse(key[2])) is not None:
                    inner: list[int] = []
                    coefficient *= inverse * self._factors(key[1], inner)
                    factors[k : k + 1] = inner
                    break
        if not math.isfinite(coefficient) or abs(coefficient) > MAX_CONSTANT:
            return self._node("mul", a, b)
        return self._build_product(shortest(coefficient), factors)

    # Sums: terms (coefficient, factors) and a constant.

    def _terms(self, ident: int, spread: bool) -> tuple[tuple, float]:
        """(the terms (coefficient, factors) of the sum ``ident``, through add,
        sub, neg and, with ``spread``, through scaled sums too; its constant),
        memoised: a pick's terms are read by each of its additive steps."""
        found = self._term_cache.get((ident, spread))
        if found is None:
            found = self._term_cache[(ident, spread)] = self._collect_terms(ident, spread)
        return found

    def _collect_terms(self, ident: int, spread: bool) -> tuple[tuple, float]:
        key = self._key(ident)
        if key[0] == CONSTANT:
            return (), key[1]
        if key[0] in ("add", "sub"):
            first, offset = self._terms(key[1], spread)
            second, other = self._terms(key[2], spread)
            if key[0] == "add":
                return first + second, offset + other
            return first + tuple((-c, f) for c, f in second), offset - other
        if key[0] == "neg":
            terms, offset = self._terms(key[1], spread)
            return tuple((-c, f) for c, f in terms), -offset
        factors: list[int] = []
        coefficient = self._factors(ident, factors)
        if len(factors) == 1 and self._key(factors[0])[0] in ("add", "sub") and (
                spread or self._offset(factors[0]) is not None):  # fmt: skip
            # c (g + d) = c g + c d: the offset joins the sum's constant.
            terms, offset = self._terms(factors[0], spread)
            return tuple((coefficient * c, f) for c, f in terms), coefficient * offset
        return ((coefficient, tuple(factors)),), 0.0

    def _offset(self, ident: int) -> float | None:
        """d if ``ident`` is g + d or g - d (d a constant, g not one)."""
        key = self._key(ident)
        if key[0] in ("add", "sub") and (d := self._value(key[2])) is not None and self._value(key[1]) is None:
            return d
        return None

    def _sum(self, name: str, children: list[int], exact: bool) -> int:
        a, b = children
        if exact:
            return self._exact_sum(name, a, b)
        # P + c P g = P (1 + c g): the pick inside its own additive step.
        for whole, part, sign in ((a, b, 1.0 if name == "add" else -1.0), (b, a, 1.0)):
            factors: list[int] = []
            coefficient = self._factors(part, factors)
            if whole in factors and not (name == "sub" and part is a):
                factors.remove(whole)
                rest = self._simplify(self._build_product(shortest(sign * coefficient), factors), False)
                inner = self._simplify(self._node("add", rest, self._const(1.0)), False)
                return self._product([whole, inner], False)
        # Two candidates, the smaller taken: scales kept on the sums they
        # multiply ("0.5 * (x + y)"), and distributed over them ("0.3 x + 0.6 y"
        # from "0.6 * (0.5 x + y)"), where like terms and constants may merge.
        kept = self._collected(name, a, b, False)
        if not any(self._scaled_sum(ident) for ident in (a, b)):
            return kept
        spread = self._collected(name, a, b, True)
        return spread if self.store.sizes[spread] <= self.store.sizes[kept] else kept

    def _scaled_sum(self, ident: int) -> bool:
        """Whether ``ident`` (through sums) has a term c * (a sum): something to spread."""
        found = self._scaled.get(ident)
        if found is None:
            key = self._key(ident)
            if key[0] in ("add", "sub"):
                found = self._scaled_sum(key[1]) or self._scaled_sum(key[2])
            elif key[0] == "neg":
                found = self._scaled_sum(key[1])
            else:
                found = key[0] == "mul" and any(self._key(c)[0] in ("add", "sub") for c in key[1:])
            self._scaled[ident] = found
        return found

    def _collected(self, name: str, a: int, b: int, spread: bool) -> int:
        first, offset = self._terms(a, spread)
        second, other = self._terms(b, spread)
        sign = 1.0 if name == "add" else -1.0
        merged: dict[tuple[int, ...], list] = {}
        for terms, scale in ((first, 1.0), (second, sign)):
            for coefficient, factors in terms:
                like = tuple(sorted(factors))
                if like in merged:
                    merged[like][0] += scale * coefficient
                else:
                    merged[like] = [scale * coefficient, factors]
        terms = [t for t in merged.values() if t[0] != 0.0]
        terms = self._factor_out(terms)
        return self._build_sum(terms, offset + sign * other)

    def _factor_out(self, terms: list) -> list:
        """Pull the common factor worth most nodes out of the terms that share it,
        ``a f g + b f h -> f (a g + b h)``, while some factor is shared."""
        while len(terms) > 1:
            count: dict[int, int] = {}
            for _, factors in terms:
                for factor in set(factors):
                    count[factor] = count.get(factor, 0) + 1
            shared = [f for f, n in count.items() if n > 1]
            if not shared:
                break
            best = max(shared, key=lambda f: ((count[f] - 1) * self.store.sizes[f], -f))
            inside, out, first = [], [], None
            for coefficient, factors in terms:
                if best in factors:
                    rest = list(factors)
                    rest.remove(best)
                    inside.append([coefficient, rest])
                    if first is None:
                        first = len(out)
                        out.append(None)
                else:
                    out.append([coefficient, factors])
            inner = self._simplify(self._build_sum(inside, 0.0), False)
            factors = []
            coefficient = self._factors(inner, factors)
            out[first] = [coefficient, [best, *factors]]
            terms = [t for t in out if t[0] != 0.0]
        return terms

    def _build_sum(self, terms: list, constant: float) -> int:
        constant = shortest(constant)
        if not terms:
            return self._const(constant)
        # Lead with a positive term: "y - 0.3 sin(x)", not "-0.3 sin(x) + y".
        lead = next((k for k, t in enumerate(terms) if t[0] > 0), 0)
        terms = [terms[lead]] + terms[:lead] + terms[lead + 1 :]
        node = self._build_product(shortest(terms[0][0]), terms[0][1])
        for coefficient, factors in terms[1:]:
            magnitude = self._build_product(shortest(abs(coefficient)), factors)
            node = self._node("add" if coefficient > 0 else "sub", node, magnitude)
        if constant > 0:
            node = self._node("add", node, self._const(constant))
        elif constant < 0:
            node = self._node("sub", node, self._const(-constant))
        return node

    def _exact_sum(self, name: str, a: int, b: int) -> int:
        """Bit-exact rules only (under floor and ceil)."""
        if name == "sub":
            if a == b:
                return self._const(0.0)
            if self._value(b) == 0.0:
                return a
            if self._value(a) == 0.0:
                return self._neg(b)
            key = self._key(b)
            if key[0] == "neg":
                return self._exact_sum("add", a, key[1])
            if key[0] == CONSTANT and key[1] < 0:
                return self._node("add", a, self._const(-key[1]))
            return self._node("sub", a, b)
        if self._value(a) is not None:
            a, b = b, a  # the constant last: "g + c"
        if a == b:
            return self._node("mul", self._const(2.0), a)
        if self._value(b) == 0.0:
            return a
        for x, y in ((b, a), (a, b)):
            key = self._key(x)
            if key[0] == "neg":
                return self._node("sub", y, key[1])
        key = self._key(b)
        if key[0] == CONSTANT and key[1] < 0:
            return self._node("sub", a, self._const(-key[1]))
        return self._node("add", a, b)


def simplify(tree: Tree, points: Mapping[str, np.ndarray] | None = None) -> Tree:
    """``tree`` simplified (see the module's docstring), checked on ``points``
    (x, y, z, t arrays of the same length; default: the model's box over the loop)."""
    dag = Dag()
    simplifier = Simplifier(dag, Checker(dag, points))
    return dag.tree(simplifier.root(dag.add(tree)))


def simplify_genome(genome: Genome, points: Mapping[str, np.ndarray] | None = None) -> Genome:
    """Every tree of ``genome`` simplified, sharing one node table and checker."""
    dag = Dag()
    simplifier = Simplifier(dag, Checker(dag, points))
    return Genome(genome.mode, tuple(dag.tree(simplifier.root(dag.add(tree))) for tree in genome.trees))
