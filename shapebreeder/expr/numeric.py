"""Tree -> vectorised numpy evaluation.

Each distinct subtree is evaluated once over all points (hash-consing: a subtree is
keyed by its name and its children's keys, so a population that shares subtrees
shares work), and the variables may be given as arrays along separate broadcast axes
(the paper's sample grid: x, y, z, t each along its own axis, see ``grid_variables``),
so a node that depends only on ``x`` costs ten values, not ten thousand.

For a whole population, ``Evaluator.squared_distances`` gives every tree's
least-squares distance to reference displacements without materialising one
full array per tree, and ``Evaluator.evaluate_many`` stacks the values of a batch.
"""

from __future__ import annotations

import math
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from .primitives import PRIMITIVES, PROTECTION_EPSILON, SATURATION, VARIABLES
from .tree import Genome, Tree

DEFAULT_MAX_DISPLACEMENT = 5.0  # half the normalised model's extent
DEFAULT_MAX_CACHED_BYTES = 256 * 2**20


def grid_variables(n: int = 10, low: float = -10.0, high: float = 10.0, dtype=np.float64) -> dict[str, np.ndarray]:
    """The sample grid: ``n`` evenly spaced values of x, y, z, t over [low, high].

    Each variable lies along its own axis (x has shape (n, 1, 1, 1), t (1, 1, 1, n)),
    so together they broadcast to the n**4 points in C order of (x, y, z, t).
    """
    axis = np.linspace(low, high, n, dtype=dtype)
    return {name: axis.reshape([n if i == k else 1 for k in range(len(VARIABLES))]) for i, name in enumerate(VARIABLES)}


# Faster equivalents of the table's functions, for the evaluator's inner loop.
# The same results (see _agrees_with_table), fewer numpy calls: they run inside
# the evaluator's errstate and set none of their own; they pay for np.where only
# when some element is actually small, which on the sample grid is rare; and a
# scalar (a constant subtree) takes a plain comparison.  A result may have a
# smaller shape than its arguments' broadcast (1.0 for a small constant divisor):
# values only need to broadcast to the points.


def _clip_by_min_max(value, low, high, out=None):
    if out is None:
        return np.minimum(np.maximum(value, low), high)
    return np.minimum(np.maximum(value, low, out=out), high, out=out)


def _clip_agrees(clip) -> bool:
    """Whether ``clip`` gives minimum(maximum(...))'s values, signs, dtypes and types."""
    special = (math.nan, math.inf, -math.inf, 0.0, -0.0, 1e-45, 4.9999995, 5.0, 5.0000005, -5.0000005,
               1e20, 1.0000001e20, -1.1e20, 3e38, -3e38)  # fmt: skip
    for dtype in (np.float32, np.float64):
        column = np.array(special, dtype=dtype)
        for value in (column, column.reshape(-1, 1), np.asarray(column[2]), column[3], column[6]):
            for low, high in ((-5.0, 5.0), (-SATURATION, SATURATION)):
                with np.errstate(all="ignore"):
                    want, got = _clip_by_min_max(value, low, high), clip(value, low, high)
                if type(want) is not type(got) or np.asarray(want).dtype != np.asarray(got).dtype:
                    return False
                if not (np.array_equal(want, got, equal_nan=True) and np.array_equal(np.signbit(want), np.signbit(got))):
                    return False
    return True


def _clip_ufunc():
    try:  # numpy's clip ufunc itself: np.clip's Python wrapper costs more than the work on small arrays
        from numpy._core.umath import clip
    except ImportError:
        return None
    return clip if _clip_agrees(clip) else None


# clip(value, low, high[, out]): minimum(maximum(value, low), high) bit for bit, in
# one pass.  numpy's float32 maximum is slow here (1.2 ms for 800,000 values against
# 0.13 ms for the clip ufunc), and clamping is on every hot path.
clip = _clip_ufunc() or _clip_by_min_max


def _saturate(value):
    return clip(value, -SATURATION, SATURATION)


def _multiply(a, b):
    return _saturate(np.multiply(a, b))


def _divide(a, b):
    if b.ndim == 0:
        return b.dtype.type(1.0) if abs(b) < PROTECTION_EPSILON else _saturate(a / b)
    quotient = _saturate(np.divide(a, b))
    small = np.less(np.abs(b), PROTECTION_EPSILON)
    if np.count_nonzero(small):
        quotient = np.where(small, np.ones((), quotient.dtype), quotient)
    return quotient


def _log(a):
    magnitude = np.abs(a)
    if magnitude.ndim == 0:
        return magnitude.dtype.type(0.0) if magnitude < PROTECTION_EPSILON else np.log(magnitude)
    value = np.log(magnitude)
    small = np.less(magnitude, PROTECTION_EPSILON)
    if np.count_nonzero(small):
        value = np.where(small, np.zeros((), value.dtype), value)
    return value


def _sqrt(a):
    return np.sqrt(np.abs(a))


_EDGE_VALUES = (0.0, -0.0, 1e-7, -9.9e-7, 1e-6, -1e-6, 0.5, -2.0, 7.0, 1e19, -1e21, 1e30, math.inf, -math.inf, math.nan)


def _agrees_with_table(name: str, fast: Callable[..., np.ndarray]) -> bool:
    """Whether ``fast`` gives the table's values and dtype on edge cases, as arrays and scalars."""
    reference = PRIMITIVES[name].numpy
    arity = PRIMITIVES[name].arity
    for dtype in (np.float32, np.float64):
        column = np.array(_EDGE_VALUES, dtype=dtype)
        scalars = [dtype(v) for v in _EDGE_VALUES]
        if arity == 1:
            cases = [(column,), *((v,) for v in scalars)]
        else:
            cases = [(column[:, None], column[None, :]), *((column, v) for v in scalars)]
            cases += [(u, v) for u in scalars[6:] for v in scalars]  # constant subtrees: scalar by scalar
        for args in cases:
            with np.errstate(all="ignore"):
                expected = np.asarray(reference(*args))
                got = np.asarray(fast(*args))
            if got.dtype != expected.dtype or not np.array_equal(
                np.broadcast_to(got, expected.shape), expected, equal_nan=True
            ):
                return False
    return True


# A fast function is used only where it agrees with the table: if the table
# changes, the evaluator falls back to the table's own function, slower but
# never different (tests/expr/test_numeric_speed_shapes.py says which).
_FAST: dict[str, Callable[..., np.ndarray]] = {"mul": _multiply, "div": _divide, "log": _log, "sqrt": _sqrt}
_FUNCTIONS: dict[str, Callable[..., np.ndarray]] = {name: primitive.numpy for name, primitive in PRIMITIVES.items()}
_FUNCTIONS.update({name: fast for name, fast in _FAST.items() if name in PRIMITIVES and _agrees_with_table(name, fast)})


# --- Saturation that cannot bite, skipped -----------------------------------------
#
# A product's saturation (two more passes over its values: on float32 most of the
# cost of a product, 11 us against 1.5 us for 4,000 values) changes nothing when
# |a| |b| stays far below SATURATION.  An upper bound of |value| per node, carried
# from its children, says so at the cost of a few float operations: a node whose
# bound is within SAFE_BOUND skips it and gives the same values, bit for bit.
# Every bound has a relative margin (float32 rounds each operation by 6e-8), and
# a primitive without a rule here has no bound (inf): it is always saturated.
SAFE_BOUND = SATURATION / 2
_GROWTH = 1.0 + 1e-5
_LOG_SMALL = -math.log(PROTECTION_EPSILON)  # the largest |log| of an argument not protected


def _divide_unsaturated(a, b):
    """``_divide`` where no quotient of an unprotected divisor can reach SATURATION."""
    if b.ndim == 0:
        return b.dtype.type(1.0) if abs(b) < PROTECTION_EPSILON else a / b
    quotient = np.divide(a, b)
    small = np.less(np.abs(b), PROTECTION_EPSILON)
    if np.count_nonzero(small):
        quotient = np.where(small, np.ones((), quotient.dtype), quotient)
    return quotient


def _bound_rules() -> dict[str, Callable[..., float]]:
    rules: dict[str, Callable[..., float]] = {
        "add": lambda a, b: (a + b) * _GROWTH,
        "sub": lambda a, b: (a + b) * _GROWTH,
        "neg": lambda a: a,
        "floor": lambda a: a + 1.0,
        "ceil": lambda a: a + 1.0,
        "sqrt": lambda a: math.sqrt(a) * _GROWTH + 1e-30,
        "log": lambda a: max(_LOG_SMALL, math.log(max(a, 1.0))) * _GROWTH,
        "sin": lambda a: _GROWTH,
        "cos": lambda a: _GROWTH,
        "mul": lambda a, b: min(a * b * _GROWTH, SATURATION * _GROWTH),
        # A protected quotient is 1, or |a| / |b| with |b| at least the protection.
        "div": lambda a, b: max(1.0, min(a / PROTECTION_EPSILON * _GROWTH, SATURATION * _GROWTH)),
    }
    # Only rules for functions that are what the rules assume: numpy's own (add,
    # sub, ...) or the fast equivalents checked against the table above.
    expected = {"add": np.add, "sub": np.subtract, "neg": np.negative, "floor": np.floor, "ceil": np.ceil,
                "sin": np.sin, "cos": np.cos, "sqrt": _sqrt, "log": _log, "mul": _multiply, "div": _divide}
    return {name: rule for name, rule in rules.items() if name in _FUNCTIONS and _FUNCTIONS[name] is expected[name]}


BOUND_RULES = _bound_rules()
# Where a node's bound is within SAFE_BOUND its saturation may go: name -> the function
# without it (the same values on children so bounded).
UNSATURATED: dict[str, Callable[..., np.ndarray]] = {
    name: fast for name, fast in (("mul", np.multiply), ("div", _divide_unsaturated)) if name in BOUND_RULES
}


def value_bound(values: np.ndarray) -> float:
    """An upper bound of |value| over ``values`` (a variable's samples), to start
    ``bound`` from: inf if any is not finite."""
    with np.errstate(all="ignore"):
        return float(np.abs(values).max(initial=0.0)) if np.isfinite(values).all() else math.inf


def bound(name: str, children: Sequence[float]) -> float:
    """An upper bound of |value| of primitive ``name`` on children bounded by
    ``children`` (inf if none is known)."""
    rule = BOUND_RULES.get(name)
    # Bounds are never negative or NaN, so their sum is finite only if each is.
    if rule is None or not sum(children) < math.inf:
        return math.inf
    return rule(*children)


class Evaluator:
    """Evaluates trees over fixed variable arrays, caching shared subtrees.

    ``variables`` maps x, y, z, t to arrays that broadcast together.  The cache
    lives as long as the evaluator, so every tree of a population (and of the next
    generation, which shares most of its subtrees) reuses it.  It is bounded by
    ``max_cached`` arrays and ``max_cached_bytes``; past either it is cleared
    between two trees (a simple reset: most sharing is within one population).
    """

    def __init__(
        self,
        variables: Mapping[str, np.ndarray],
        dtype=np.float64,
        max_cached: int = 100_000,
        max_cached_bytes: int = DEFAULT_MAX_CACHED_BYTES,
    ):
        self.dtype = np.dtype(dtype)
        self.variables = {name: np.asarray(variables[name], dtype=self.dtype) for name in VARIABLES}
        self.shape = np.broadcast_shapes(*(v.shape for v in self.variables.values()))
        self.max_cached = max_cached
        self.max_cached_bytes = max_cached_bytes
        # key -> (ident, value).  A key is a variable's name, a constant's float,
        # or (primitive name, child idents...); idents only grow, so they stay
        # unique across a reset.
        self._cache: dict = {}
        self._cached_bytes = 0
        self._next_ident = 0
        self._walk = self._make_walk()

    # --- public -------------------------------------------------------------

    def evaluate(self, tree: Tree) -> np.ndarray:
        """Value of ``tree`` broadcast to the full shape of the variables (read-only)."""
        return np.broadcast_to(self._entries([tree])[0][1], self.shape)

    def evaluate_many(self, trees: Iterable[Tree]) -> np.ndarray:
        """Values of all ``trees``, stacked: shape (len(trees), *self.shape)."""
        entries = self._entries(trees)
        out = np.empty((len(entries), *self.shape), dtype=self.dtype)
        for row, (_, value) in zip(out, entries):
            row[...] = value
        return out

    def clamped(
        self, tree: Tree, amplitude: float = 1.0, max_displacement: float = DEFAULT_MAX_DISPLACEMENT
    ) -> np.ndarray:
        """``clamp_displacement`` of one tree's value, broadcast to the full shape (read-only)."""
        value = self._entries([tree])[0][1]
        return np.broadcast_to(clamp_displacement(value, amplitude, max_displacement), self.shape)

    def squared_distances(
        self,
        trees: Iterable[Tree],
        references: Sequence[Tree | np.ndarray],
        amplitude: float = 1.0,
        max_displacement: float = DEFAULT_MAX_DISPLACEMENT,
    ) -> np.ndarray:
        """Sum over the points of (clamped tree value - reference)**2, per tree and reference.

        Returns float64 of shape (len(trees), len(references)).  A reference is a
        tree (its clamped value is used) or an array broadcasting to ``self.shape``.
        This is one component of a displacement: the ``uniform`` mode repeats it on
        three axes (three times the distance), ``axes`` sums three of them.

        Trees with the same key share one computation.  A tree whose value depends
        on only some axes of the points is compared through the references' sums
        over the other axes (sum c**2 + sum r**2 - 2 sum c*r), so it costs the size
        of its value, not of the grid; a distance that comes out small against
        those sums is recomputed point by point, so near-duplicates (and exact
        ones, which give 0.0) are as exact as a direct sum.
        """
        return _Distances(self, references, amplitude, max_displacement).of(trees)

    # --- the walk -------------------------------------------------------------

    def _entries(self, trees: Iterable[Tree]) -> list[tuple[int, np.ndarray]]:
        """(ident, value) of each tree, through the cache."""
        walk = self._walk
        entries = []
        with np.errstate(all="ignore"):
            for tree in trees:
                if len(self._cache) > self.max_cached or self._cached_bytes > self.max_cached_bytes:
                    self._cache.clear()
                    self._cached_bytes = 0
                try:
                    entries.append(walk(tree))
                except RecursionError:
                    # Deeper than Python's stack allows (validated trees never are):
                    # the cache holds only finished nodes, so carry on iteratively.
                    entries.append(self._walk_iteratively(tree))
        return entries

    def _make_walk(self) -> Callable[[Tree], tuple[int, np.ndarray]]:
        # A recursive closure over locals: for trees of validated depth (<= 17)
        # this is the fastest walk in CPython, and the walk is most of the cost
        # of a large population (most nodes are cache hits).
        get = self._cache.get
        store = self._store
        functions = _FUNCTIONS
        variables = self.variables

        def walk(node):
            kind = type(node)
            if kind is list:
                if len(node) == 3:
                    left = walk(node[1])
                    right = walk(node[2])
                    key = (node[0], left[0], right[0])
                    entry = get(key)
                    if entry is None:
                        entry = store(key, functions[node[0]](left[1], right[1]))
                    return entry
                if len(node) == 2:
                    child = walk(node[1])
                    key = (node[0], child[0])
                    entry = get(key)
                    if entry is None:
                        entry = store(key, functions[node[0]](child[1]))
                    return entry
                children = [walk(child) for child in node[1:]]
                key = (node[0], *(ident for ident, _ in children))
                entry = get(key)
                if entry is None:
                    entry = store(key, functions[node[0]](*(value for _, value in children)))
                return entry
            if kind is str:
                entry = get(node)
                return store(node, variables[node]) if entry is None else entry
            if kind is float:
                entry = get(node)
                return store(node, self.dtype.type(node)) if entry is None else entry
            return walk(_plain(node))

        return walk

    def _walk_iteratively(self, root: Tree) -> tuple[int, np.ndarray]:
        results: list[tuple[int, np.ndarray]] = []
        stack: list[tuple[Tree, bool]] = [(_plain(root), False)]
        while stack:
            node, visited = stack.pop()
            if type(node) is list and not visited:
                stack.append((node, True))
                stack.extend((_plain(child), False) for child in reversed(node[1:]))
                continue
            if type(node) is list:
                arity = len(node) - 1
                children = results[len(results) - arity :]
                del results[len(results) - arity :]
                key: object = (node[0], *(ident for ident, _ in children))
                entry = self._cache.get(key)
                if entry is None:
                    entry = self._store(key, _FUNCTIONS[node[0]](*(value for _, value in children)))
            else:
                entry = self._cache.get(node)
                if entry is None:
                    value = self.variables[node] if type(node) is str else self.dtype.type(node)
                    entry = self._store(node, value)
            results.append(entry)
        return results[0]

    def release(self) -> None:
        """Drop the cache now.  The walk closes over the evaluator (a reference
        cycle), so without this a finished evaluator's arrays wait for the cyclic
        garbage collector: found from outside, an export over a large model held
        hundreds of megabytes past its end.  ``with Evaluator(...) as e:`` calls it."""
        self._cache.clear()
        self._cached_bytes = 0

    def __enter__(self) -> "Evaluator":
        return self

    def __exit__(self, *_exc) -> None:
        self.release()

    def _store(self, key, value) -> tuple[int, np.ndarray]:
        if value.dtype is not self.dtype:
            value = value.astype(self.dtype)
        entry = (self._next_ident, value)
        self._next_ident += 1
        self._cache[key] = entry
        self._cached_bytes += value.nbytes
        return entry


def _plain(node: Tree) -> Tree:
    """A node as list, str or float exactly (subclasses and ints are converted)."""
    if isinstance(node, list):
        return list(node)
    if isinstance(node, str):
        return str(node)
    return float(node)


class _Distances:
    """Squared distances of clamped tree values to fixed references (see squared_distances)."""

    # Below this fraction of (sum c**2 + sum r**2) the expanded form may have lost
    # too many digits to cancellation; such distances are summed point by point.
    RECOMPUTE_BELOW = 1e-7
    CHUNK_ELEMENTS = 2**21  # values held at once: 16 MB of float64
    CHUNK_TREES = 1024

    def __init__(self, evaluator: Evaluator, references, amplitude: float, max_displacement: float):
        self.evaluator = evaluator
        self.amplitude = amplitude
        self.max_displacement = max_displacement
        self.shape = evaluator.shape
        fields = np.empty((len(references), *self.shape), dtype=np.float64)
        for row, reference in zip(fields, references):
            row[...] = reference if isinstance(reference, np.ndarray) else evaluator.clamped(
                reference, amplitude, max_displacement
            )
        self.fields = fields
        self.points = int(np.prod(self.shape, dtype=np.int64))
        flat = fields.reshape(len(fields), self.points)
        self.squares = np.einsum("ij,ij->i", flat, flat)
        self.marginals: dict[tuple[int, ...], np.ndarray] = {}

    def of(self, trees: Iterable[Tree]) -> np.ndarray:
        trees = list(trees)
        # Distinct values, grouped by shape (by the axes they depend on), with a
        # bounded number of values held at once.
        position: dict[int, int] = {}
        order = np.empty(len(trees), dtype=np.intp)
        found = np.empty((len(trees), len(self.fields)))
        groups: dict[tuple[int, ...], tuple[list[int], list[np.ndarray]]] = {}
        pending = 0
        for start in range(0, len(trees), self.CHUNK_TREES):
            entries = self.evaluator._entries(trees[start : start + self.CHUNK_TREES])
            for at, (ident, value) in enumerate(entries, start):
                index = position.get(ident)
                if index is None:
                    index = position[ident] = len(position)
                    group = groups.get(value.shape)
                    if group is None:
                        group = groups[value.shape] = ([], [])
                    group[0].append(index)
                    group[1].append(value)
                    pending += value.size
                    if pending > self.CHUNK_ELEMENTS:
                        self.flush(groups, found)
                        pending = 0
                order[at] = index
        self.flush(groups, found)
        return found[order]

    def flush(self, groups: dict, found: np.ndarray) -> None:
        ndim = len(self.shape)
        for shape, (indices, values) in groups.items():
            aligned = (1,) * (ndim - len(shape)) + shape
            found[indices] = self.rows(np.array(values).reshape(len(values), -1), aligned)
        groups.clear()

    def marginal(self, shape: tuple[int, ...]) -> np.ndarray:
        """The references summed over the axes where ``shape`` is 1, shape (k, *shape)."""
        summed = [axis for axis, (own, full) in enumerate(zip(shape, self.shape)) if own != full]
        if not summed:
            return self.fields
        found = self.marginals.get(shape)
        if found is None:
            # From the marginal with one axis more: one cheap sum over one axis.
            axis = summed[0]
            wider = shape[:axis] + (self.shape[axis],) + shape[axis + 1 :]
            found = self.marginals[shape] = self.marginal(wider).sum(axis=1 + axis, keepdims=True)
        return found

    def rows(self, stacked: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
        """Distances of values ``stacked`` (n, size), each of broadcast ``shape``."""
        with np.errstate(all="ignore"):
            clamped = clamp_displacement(stacked, self.amplitude, self.max_displacement).astype(np.float64, copy=False)
        size = clamped.shape[1]
        marginal = self.marginal(shape).reshape(len(self.fields), size)
        own = np.einsum("ij,ij->i", clamped, clamped) * (self.points // size)
        scale = own[:, None] + self.squares[None, :]
        # einsum, not @: numpy's own loop, where BLAS would spin up threads on a shared machine.
        rows = scale - 2.0 * np.einsum("ij,kj->ik", clamped, marginal)
        for index in np.flatnonzero((rows <= self.RECOMPUTE_BELOW * scale).any(axis=1)):
            difference = (clamped[index].reshape(shape) - self.fields).reshape(len(self.fields), -1)
            rows[index] = np.einsum("ij,ij->i", difference, difference)
        return rows


def evaluate(tree: Tree, variables: Mapping[str, np.ndarray], dtype=np.float64) -> np.ndarray:
    """Evaluate one tree over ``variables`` (x, y, z, t arrays that broadcast together)."""
    with Evaluator(variables, dtype) as evaluator:
        return evaluator.evaluate(tree)


def clamp_displacement(raw: np.ndarray, amplitude: float, max_displacement: float) -> np.ndarray:
    """amplitude * raw, clamped per component to ±max_displacement; non-finite -> 0.

    The shader applies the same rule, so an exploding individual stays on screen and
    two of them never compare as inf - inf.
    """
    raw = np.asarray(raw)
    scaled = raw
    if np.ndim(amplitude) or amplitude != 1.0:  # times 1 changes nothing, not even inf or nan
        with np.errstate(all="ignore"):
            scaled = raw * np.asarray(amplitude, dtype=raw.dtype)
    finite = np.isfinite(scaled)
    if np.count_nonzero(finite) != finite.size:
        scaled = np.where(finite, scaled, np.zeros((), dtype=raw.dtype))
    limit = np.asarray(max_displacement, dtype=raw.dtype)
    return np.clip(scaled, -limit, limit)


def displacement(
    genome: Genome,
    points: np.ndarray,
    t: float | np.ndarray = 0.0,
    normals: np.ndarray | None = None,
    amplitude: float = 1.0,
    max_displacement: float = DEFAULT_MAX_DISPLACEMENT,
    dtype=np.float64,
    evaluator: Evaluator | None = None,
) -> np.ndarray:
    """Displacement vectors, shape (..., 3), of ``genome`` at ``points`` (shape (..., 3)).

    ``t`` is a scalar or an array broadcasting against the points' leading shape.
    ``normals`` (same shape as ``points``) is required for mode ``normal``.
    """
    points = np.asarray(points, dtype=dtype)
    if evaluator is None:
        with Evaluator(
            {"x": points[..., 0], "y": points[..., 1], "z": points[..., 2], "t": np.asarray(t, dtype=dtype)},
            dtype,
        ) as own:
            return displacement(genome, points, t, normals, amplitude, max_displacement, dtype, own)
    values = [evaluator.evaluate(tree) for tree in genome.trees]
    if genome.mode == "axes":
        raw = np.stack(values, axis=-1)
    elif genome.mode == "normal":
        if normals is None:
            raise ValueError("mode 'normal' needs normals")
        raw = values[0][..., None] * np.asarray(normals, dtype=dtype)
    else:
        raw = np.repeat(values[0][..., None], 3, axis=-1)
    return clamp_displacement(raw, amplitude, max_displacement)
