"""What an individual does: its clamped displacement over the sample points.

``Behaviours`` evaluates a forest's nodes with the primitive table's numpy
functions (the same table the shader is built from), each distinct subtree once
per request, children before parents.  Node values keep the broadcast shape of the
variables they depend on (a subtree of x alone is ten numbers on the paper grid),
and scoring works on those shapes too (see ``_scan_parts``): a population of
10,000 is scored without spreading its members over the 10,000 points.  Nothing
outlives the request: the server keeps no state between requests.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..expr import numeric
from ..expr.numeric import clamp_displacement
from ..expr.primitives import PRIMITIVES
from .forest import CONSTANT, Forest
from .samples import DTYPE, Samples
from .work import check as check_work

Member = tuple[int, ...]  # the forest ids of one individual's trees
BATCH = 64  # rows of 10,000 float32: a batch stays in cache
GROUP_ELEMENTS = 1 << 20  # values stacked at once when scoring parts of one shape
MAX_CACHED_BYTES = 256 * 2**20
MAX_CACHED_ROWS_BYTES = 64 * 2**20
# numeric may carry faster equivalents of the table's functions (checked against
# the table there, and again in our tests); the table itself otherwise.
_FUNCTIONS = dict(
    getattr(numeric, "FUNCTIONS", None)
    or getattr(numeric, "_FUNCTIONS", None)
    or {name: primitive.numpy for name, primitive in PRIMITIVES.items()}
)
# Products and quotients without their saturation where bounds show it cannot bite;
# only where the table's function is numeric's fast one (what the rule assumes).
_UNSATURATED = {name: f for name, f in numeric.UNSATURATED.items() if _FUNCTIONS.get(name) is numeric._FUNCTIONS[name]}


class Behaviours:
    """Clamped displacements of a forest's individuals over fixed samples.

    ``features(member)`` is one flat float32 vector per individual, so that the
    least-squares distance between two individuals is ``weight * sum((a - b)**2)``
    over the samples in 3D: mode uniform repeats one scalar on x, y and z
    (weight 3); axes has three components; normal is f along unit normals (the
    scalar f itself where the samples carry no normals, see samples.py).
    """

    def __init__(self, forest: Forest, samples: Samples, mode: str, max_displacement: float):
        self.forest = forest
        self.samples = samples
        self.mode = mode
        self.max_displacement = max_displacement
        self.weight = 3.0 if mode == "uniform" else 1.0
        self._with_normals = mode == "normal" and samples.normals is not None
        per_point = 3 if (mode == "axes" or self._with_normals) else 1
        self.size = samples.count * per_point
        self._values: dict[int, np.ndarray] = {}
        # An upper bound of |value| per node (numeric.bound), kept past _trim: a
        # node's values never change.
        self._bounds: dict[int, float] = {}
        self._variable_bounds = {name: numeric.value_bound(value) for name, value in samples.variables.items()}
        self._bytes = 0
        self._rows: dict[Member, tuple[np.ndarray, bool]] = {}
        self._rows_bytes = 0
        self._picks: tuple[Member, ...] | None = None
        self._references: np.ndarray | None = None
        self._scanned: dict[Member, tuple[float, float]] = {}
        self._marginals: dict[tuple, np.ndarray] = {}

    # --- node values ----------------------------------------------------------

    def _ensure(self, roots: Sequence[int]) -> None:
        values = self._values
        stack = [r for r in roots if r not in values]
        if not stack:
            return
        nodes = self.forest.nodes
        missing: set[int] = set()
        while stack:
            ident = stack.pop()
            if ident in missing or ident in values:
                continue
            missing.add(ident)
            key = nodes[ident]
            if len(key) > 1 and key[0] != CONSTANT:
                stack.extend(key[1:])
        variables = self.samples.variables
        functions = _FUNCTIONS
        bounds, bound, unsaturated, safe = self._bounds, numeric.bound, _UNSATURATED, numeric.SAFE_BOUND
        added = 0
        with np.errstate(all="ignore"):
            for ident in sorted(missing):
                check_work()
                key = nodes[ident]
                name = key[0]
                if name == CONSTANT:
                    value = np.asarray(key[1], dtype=DTYPE)
                    bounds[ident] = abs(float(value))
                elif len(key) == 1:
                    value = variables[name]
                    bounds[ident] = self._variable_bounds[name]
                else:
                    children = [bounds[c] for c in key[1:]]
                    bounds[ident] = bound(name, children)
                    # A product (quotient) far within SATURATION skips its saturation:
                    # the same values, a third of the work (numeric.SAFE_BOUND).
                    function = unsaturated[name] if name in unsaturated and bounds[ident] <= safe \
                        else functions[name]  # fmt: skip
                    if len(key) == 2:
                        value = function(values[key[1]])
                    elif len(key) == 3:
                        value = function(values[key[1]], values[key[2]])
                    else:
                        value = function(*(values[c] for c in key[1:]))
                values[ident] = value
                added += value.nbytes
        self._bytes += added

    def _trim(self) -> None:
        # A simple reset: values are shared within a generation and with its
        # offspring; past the budget, recomputing beats holding gigabytes.
        if self._bytes > MAX_CACHED_BYTES:
            self._values.clear()
            self._bytes = 0

    # --- individuals -------------------------------------------------------------

    def batch(self, members: Sequence[Member]) -> tuple[np.ndarray, np.ndarray]:
        """(clamped displacements, shape (len(members), self.size), float32;
        whether each was finite at every sample).  numeric.clamp_displacement's
        rule: non-finite -> 0, then clamp each component to ±max_displacement.

        Rows are kept for the request (up to MAX_CACHED_ROWS_BYTES): scoring,
        fitting and the showcase look at the same individuals."""
        rows = self._rows
        missing = [m for m in dict.fromkeys(members) if m not in rows]
        if missing:
            values, finite = self._compute(missing)
            if self._rows_bytes + values.nbytes > MAX_CACHED_ROWS_BYTES:
                rows.clear()
                self._rows_bytes = 0
            for member, value, ok in zip(missing, values, finite):
                rows[member] = (value, bool(ok))
            self._rows_bytes += values.nbytes
            if len(missing) == len(members):
                return values, finite
        found = [rows.get(m) for m in members]
        if any(f is None for f in found):  # cleared on the way: compute what is asked, as asked
            return self._compute(list(members))
        return np.stack([f[0] for f in found]), np.array([f[1] for f in found], dtype=bool)

    def _compute(self, members: Sequence[Member]) -> tuple[np.ndarray, np.ndarray]:
        shape = self.samples.shape
        count = len(members)
        finite = np.ones(count, dtype=bool)
        if self._with_normals:
            self._ensure([root for member in members for root in member])
            out = np.empty((count, *shape, 3), dtype=DTYPE)
            with np.errstate(all="ignore"):
                for row, member in zip(out, members):
                    np.multiply(self._values[member[0]][..., None], self.samples.normals, out=row)
            flat = out.reshape(count, -1)
            finite = np.isfinite(flat).all(axis=1)
            clamped = clamp_displacement(flat, 1.0, self.max_displacement)
            self._trim()
            return clamped, finite
        self._ensure([root for member in members for root in member])
        out = np.empty((count, len(members[0]) if count else 1, *shape), dtype=DTYPE)
        values = self._values
        # Members whose values have one shape are spread over the samples at once
        # (one fancy assignment per shape, not one numpy call per member).
        groups: dict[tuple, list[tuple[int, int]]] = {}
        for k, member in enumerate(members):
            for component, root in enumerate(member):
                groups.setdefault((component, values[root].shape), []).append((k, root))
        for (component, part_shape), entries in groups.items():
            where = np.fromiter((k for k, _ in entries), dtype=np.intp, count=len(entries))
            own = (1,) * (len(shape) - len(part_shape)) + tuple(part_shape)  # numpy's broadcasting
            out[where, component] = np.stack([values[root] for _, root in entries]).reshape(len(entries), *own)
        # The clamp is elementwise, so the whole block at once gives each row what
        # clamping each member's values would: three numpy calls, not a few per member.
        flat = out.reshape(count, -1)
        with np.errstate(invalid="ignore"):
            good = np.isfinite(flat)
            finite = good.all(axis=1)
            if not finite.all():
                flat[~good] = 0.0
            numeric.clip(flat, -self.max_displacement, self.max_displacement, out=flat)
        self._trim()
        return flat, finite

    def features(self, member: Member) -> np.ndarray:
        return self.batch([member])[0][0]

    def tree_values(self, root: int) -> np.ndarray:
        """One tree's values at every sample, flat float64, non-finite as 0 and
        clamped to ±max_displacement (what a component of its displacement can be)."""
        return self.tree_matrix([root])[0].astype(np.float64)

    @property
    def times(self) -> int | None:
        """How many times the samples hold (the model's vertices at a few times),
        or None when they have no time axis of their own (the paper's grid)."""
        return self.samples.shape[1] if len(self.samples.shape) == 2 else None

    def by_time(self, rows: np.ndarray) -> np.ndarray:
        """Rows of features as (rows, values at one time, times): time last.
        Only for samples with ``times``."""
        rows = np.atleast_2d(rows)
        times = self.times
        if self._with_normals:  # (vertices, times, 3) per row
            return rows.reshape(len(rows), -1, times, 3).transpose(0, 1, 3, 2).reshape(len(rows), -1, times)
        return rows.reshape(len(rows), -1, times)  # ([3,] vertices, times) per row

    def motion(self, rows: np.ndarray) -> np.ndarray:
        """For each row of features: how far the displacement strays from a
        static rigid shift (largest |component - its mean| over the samples).
        A constant displacement moves the whole model and changes nothing of its
        shape, so the showcase counts it as dead.  Along normals a constant
        inflates the model: there the largest |displacement| itself."""
        rows = np.atleast_2d(rows)
        if self._with_normals:
            return np.abs(rows).max(axis=1, initial=0.0)
        parts = rows.reshape(len(rows), 3 if self.mode == "axes" else 1, -1)
        return np.abs(parts - parts.mean(axis=2, keepdims=True)).max(axis=(1, 2), initial=0.0)

    def motion_by_time(self, rows: np.ndarray) -> np.ndarray:
        """``motion`` at each time of the samples: (rows, times), each the largest
        |component - its mean over every sample| at that time.  Only for samples
        with ``times``."""
        rows = np.atleast_2d(rows)
        times = self.times
        if self._with_normals:  # (vertices, times, 3) per row
            return np.abs(rows.reshape(len(rows), -1, times, 3)).max(axis=(1, 3), initial=0.0)
        parts = rows.reshape(len(rows), 3 if self.mode == "axes" else 1, -1, times)
        return np.abs(parts - parts.mean(axis=(2, 3), keepdims=True)).max(axis=(1, 2), initial=0.0)

    def tree_reach(self, root: int) -> float:
        """The largest finite |value| of one tree over the samples (0 if none)."""
        self._ensure([root])
        value = self._values[root]
        with np.errstate(all="ignore"):
            finite = np.abs(value[np.isfinite(value)])
        return float(finite.max()) if finite.size else 0.0

    def tree_matrix(self, roots: Sequence[int]) -> np.ndarray:
        """``tree_values`` of many trees, one row each, float32."""
        self._ensure(list(roots))
        limit = self.max_displacement
        out = np.empty((len(roots), *self.samples.shape), dtype=DTYPE)
        with np.errstate(all="ignore"):
            for row, root in zip(out, roots):
                value = self._values[root]
                if not np.isfinite(value).all():
                    value = np.where(np.isfinite(value), value, np.zeros((), DTYPE))
                numeric.clip(value, -limit, limit, out=row)
        self._trim()
        return out.reshape(len(roots), -1)

    def scan(self, members: Sequence[Member], picks: Sequence[Member] = ()):
        """For each member: (squared distance to the nearest of ``picks``, or inf
        without picks; largest |displacement| component, or -1 if not finite).
        Along a model's normals the second is an upper bound, exact only past the
        clamp (the showcase measures the few it shows exactly).

        Results are kept for the picks given: within a request every generation
        is scored against the same picks, and unchanged individuals are not
        measured again.
        """
        picks = tuple(picks)
        if picks != self._picks:
            self._picks = picks
            self._references = np.stack([self.features(p) for p in picks]) if picks else None
            self._scanned = {}
            self._marginals = {}
        return self._scan_cached(members)

    def _scan_cached(self, members: Sequence[Member]):
        scanned = self._scanned
        todo = list(dict.fromkeys(m for m in members if m not in scanned))
        self._scan_parts(todo, self._references)
        pairs = [scanned[m] for m in members]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])

    def _scan_parts(self, todo: list[Member], references: np.ndarray | None) -> None:
        # Without spreading a row per member over every point: a clamped part c
        # that depends on few variables is constant along the other axes, so
        #   sum over points (c - g)^2 = sum(c^2 * W) - 2 sum(c * G) + sum(g^2)
        # with G the reference g and W the weights (1, or |n|^2 along normals)
        # summed over those axes, once per shape.  Parts of one shape are stacked
        # and done together: a few numpy calls per group of members rather than
        # per member.  float64 sums: no cancellation trouble.
        #
        # Along normals, f n is clamped per component, which does not factor; but
        # where |f| max|n| stays within the limit there is nothing to clamp and
        #   sum |f n - g|^2 = sum(f^2 |n|^2) - 2 sum(f (n . g)) + sum(|g|^2).
        # Members over the limit are measured point by point (_scan_rows).
        if not todo:
            return
        shape, limit = self.samples.shape, self.max_displacement
        components = len(todo[0])
        normals = self.samples.normals if self._with_normals else None
        if references is None:
            refs: list[np.ndarray] = []
        elif normals is None:
            refs = [r.reshape(components, *shape).astype(np.float64) for r in references]
        else:
            wide_normals = np.broadcast_to(normals, (*shape, 3)).astype(np.float64)
            refs = [(wide_normals * r.reshape(*shape, 3)).sum(axis=-1)[None] for r in references]
        wide_refs = [] if references is None else [r.astype(np.float64) for r in references]
        totals = np.array([float(np.vdot(r, r)) for r in wide_refs])
        if normals is None:
            weights = None
            stretch = 1.0
        else:
            weights = np.broadcast_to((normals.astype(np.float64) ** 2).sum(axis=-1), shape)
            stretch = float(np.abs(normals).max(initial=0.0))
        self._ensure([root for member in todo for root in member])
        values = self._values
        groups: dict[tuple, list[tuple[int, int]]] = {}
        for index, member in enumerate(todo):
            for component, root in enumerate(member):
                groups.setdefault((values[root].shape, component), []).append((index, root))
        reach = np.zeros(len(todo))
        finite = np.ones(len(todo), dtype=bool)
        squares = np.zeros(len(todo))
        cross = np.zeros((len(todo), len(refs)))
        for (part_shape, component), entries in groups.items():
            size = int(np.prod(part_shape, dtype=np.int64))
            step = max(1, GROUP_ELEMENTS // max(1, size))
            marginals = [self._marginal(("ref", j, component), part_shape, g[component]) for j, g in enumerate(refs)]
            if weights is None:
                repeats = self.samples.count // size
            else:
                weight = self._marginal(("weight",), part_shape, weights)
            for begin in range(0, len(entries), step):
                chunk = entries[begin : begin + step]
                rows = np.stack([values[root] for _, root in chunk]).reshape(len(chunk), size)
                good = np.isfinite(rows).all(axis=1)
                if not good.all():
                    rows = np.where(np.isfinite(rows), rows, np.zeros((), DTYPE))
                if normals is None:
                    rows = numeric.clip(rows, -limit, limit)
                where = np.fromiter((index for index, _ in chunk), dtype=np.int64, count=len(chunk))
                reach[where] = np.maximum(reach[where], np.abs(rows).max(axis=1) * stretch)
                finite[where] &= good
                wide = rows.astype(np.float64)
                if weights is None:
                    squares[where] += np.einsum("ij,ij->i", wide, wide) * repeats
                else:
                    squares[where] += (wide * wide) @ weight
                for j, marginal in enumerate(marginals):
                    cross[where, j] += wide @ marginal
        if refs:
            nearest = np.maximum(squares[:, None] - 2.0 * cross + totals[None, :], 0.0).min(axis=1) * self.weight
        else:
            nearest = np.full(len(todo), np.inf)
        self._scanned.update(zip(todo, zip(nearest.tolist(), np.where(finite, reach, -1.0).tolist())))
        if normals is not None:
            # Reach along normals is an upper bound (|f| max|n|); those that may
            # be clamped, or are not finite, are measured exactly.
            exact = [member for member, r, ok in zip(todo, reach, finite) if r > limit or not ok]
            self._scan_rows(exact, references)
        self._trim()

    def _marginal(self, key: tuple, part_shape: tuple, full_array: np.ndarray) -> np.ndarray:
        """``full_array`` summed over the axes along which a part of ``part_shape``
        is constant, flattened like the part."""
        key = (key, part_shape)
        found = self._marginals.get(key)
        if found is None:
            full = self.samples.shape
            own = (1,) * (len(full) - len(part_shape)) + tuple(part_shape)  # numpy's broadcasting
            axes = tuple(a for a, n in enumerate(own) if n == 1 and full[a] != 1)
            found = self._marginals[key] = np.asarray(full_array).sum(axis=axes, keepdims=True).reshape(-1)
        return found

    def _scan_rows(self, todo: list[Member], references: np.ndarray | None) -> None:
        scanned = self._scanned
        buffer = np.empty((BATCH, self.size), dtype=DTYPE)
        for start in range(0, len(todo), BATCH):
            chunk = todo[start : start + BATCH]
            clamped, finite = self.batch(chunk)
            reach = np.where(finite, np.abs(clamped).max(axis=1, initial=0.0), -1.0)
            nearest = np.full(len(chunk), np.inf)
            if references is not None:
                difference = buffer[: len(chunk)]
                for reference in references:
                    np.subtract(clamped, reference, out=difference)
                    distance = np.einsum("ij,ij->i", difference, difference, dtype=np.float64)
                    np.minimum(nearest, distance * self.weight, out=nearest)
            scanned.update(zip(chunk, zip(nearest.tolist(), reach.tolist())))
