"""What an individual does: its clamped displacement over the sample points.

``Behaviours`` evaluates a forest's nodes with the primitive table's numpy
functions (the same table the shader is built from), each distinct subtree once
per request, children before parents.  Node values keep the broadcast shape of the
variables they depend on; only whole individuals are spread to every point, a
batch at a time, so a population of 10,000 never needs 10,000 full arrays at once.
Nothing outlives the request: the server keeps no state between requests.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..expr.numeric import clamp_displacement
from ..expr.primitives import PRIMITIVES
from .forest import CONSTANT, Forest
from .samples import DTYPE, Samples

Member = tuple[int, ...]  # the forest ids of one individual's trees
BATCH = 256
MAX_CACHED_BYTES = 256 * 2**20
_FUNCTIONS = {name: primitive.numpy for name, primitive in PRIMITIVES.items()}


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
        self._bytes = 0
        self._references: np.ndarray | None = None
        self._scanned: dict[Member, tuple[float, float]] = {}

    # --- node values ----------------------------------------------------------

    def _ensure(self, roots: Sequence[int]) -> None:
        values = self._values
        nodes = self.forest.nodes
        missing: set[int] = set()
        stack = [r for r in roots if r not in values]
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
        added = 0
        with np.errstate(all="ignore"):
            for ident in sorted(missing):
                key = nodes[ident]
                if key[0] == CONSTANT:
                    value = np.asarray(key[1], dtype=DTYPE)
                elif len(key) == 1:
                    value = variables[key[0]]
                elif len(key) == 2:
                    value = functions[key[0]](values[key[1]])
                else:
                    value = functions[key[0]](*(values[c] for c in key[1:]))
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

    def raw_batch(self, members: Sequence[Member]) -> np.ndarray:
        """Unclamped displacements, shape (len(members), self.size), float32."""
        self._ensure([root for member in members for root in member])
        shape = self.samples.shape
        values = self._values
        count = len(members)
        if self.mode == "axes":
            out = np.empty((count, 3, *shape), dtype=DTYPE)
            for row, member in zip(out, members):
                for component, root in zip(row, member):
                    component[...] = values[root]
        elif self._with_normals:
            out = np.empty((count, *shape, 3), dtype=DTYPE)
            normals = self.samples.normals
            with np.errstate(all="ignore"):
                for row, member in zip(out, members):
                    np.multiply(values[member[0]][..., None], normals, out=row)
        else:
            out = np.empty((count, *shape), dtype=DTYPE)
            for row, member in zip(out, members):
                row[...] = values[member[0]]
        self._trim()
        return out.reshape(count, -1)

    def batch(self, members: Sequence[Member]) -> tuple[np.ndarray, np.ndarray]:
        """(clamped displacements, whether each was finite at every sample)."""
        raw = self.raw_batch(members)
        finite = np.isfinite(raw).all(axis=1)
        return clamp_displacement(raw, 1.0, self.max_displacement), finite

    def features(self, member: Member) -> np.ndarray:
        return self.batch([member])[0][0]

    def scan(self, members: Sequence[Member], references: np.ndarray | None):
        """For each member: (squared distance to the nearest reference row, or
        inf without references; largest |displacement|, or -1 if not finite)."""
        if references is not self._references:
            # Results hold for one set of references: within a request, every
            # generation is scored against the same picks.
            self._references = references
            self._scanned = {}
        scanned = self._scanned
        todo = list(dict.fromkeys(m for m in members if m not in scanned))
        for start in range(0, len(todo), BATCH):
            chunk = todo[start : start + BATCH]
            clamped, finite = self.batch(chunk)
            reach = np.where(finite, np.abs(clamped).max(axis=1, initial=0.0), -1.0)
            nearest = np.full(len(chunk), np.inf)
            if references is not None:
                for reference in references:
                    difference = clamped - reference
                    distance = np.einsum("ij,ij->i", difference, difference, dtype=np.float64)
                    np.minimum(nearest, distance * self.weight, out=nearest)
            scanned.update(zip(chunk, zip(nearest.tolist(), reach.tolist())))
        pairs = [scanned[m] for m in members]
        return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
