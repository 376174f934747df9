"""Tree -> vectorised numpy evaluation.

Each distinct subtree is evaluated once over all points (hash-consing: a subtree is
keyed by its name and its children's keys, so a population that shares subtrees
shares work), and the variables may be given as arrays along separate broadcast axes
(the paper's sample grid: x, y, z, t each along its own axis), so a node that
depends only on ``x`` costs ten values, not ten thousand.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .primitives import PRIMITIVES, VARIABLES
from .tree import Genome, Tree

DEFAULT_MAX_DISPLACEMENT = 5.0  # half the normalised model's extent


class Evaluator:
    """Evaluates trees over fixed variable arrays, caching shared subtrees.

    ``variables`` maps x, y, z, t to arrays that broadcast together.  The cache is
    bounded by ``max_cached`` arrays; past that it is cleared (trees of one
    population share most of their subtrees early, so a simple reset is enough).
    """

    def __init__(self, variables: Mapping[str, np.ndarray], dtype=np.float64, max_cached: int = 20_000):
        self.dtype = np.dtype(dtype)
        self.variables = {name: np.asarray(variables[name], dtype=self.dtype) for name in VARIABLES}
        self.shape = np.broadcast_shapes(*(v.shape for v in self.variables.values()))
        self.max_cached = max_cached
        self._keys: dict[tuple, int] = {}
        self._values: dict[int, np.ndarray] = {}

    def evaluate(self, tree: Tree) -> np.ndarray:
        """Value of ``tree`` broadcast to the full shape of the variables."""
        return np.broadcast_to(self._evaluate(tree)[1], self.shape)

    def _evaluate(self, root: Tree) -> tuple[int, np.ndarray]:
        if len(self._values) > self.max_cached:
            self._keys.clear()
            self._values.clear()
        # Post-order walk with an explicit stack: (node, visited?).
        results: list[tuple[int, np.ndarray]] = []
        stack: list[tuple[Tree, bool]] = [(root, False)]
        while stack:
            node, visited = stack.pop()
            if isinstance(node, list) and not visited:
                stack.append((node, True))
                stack.extend((child, False) for child in reversed(node[1:]))
                continue
            if isinstance(node, list):
                arity = len(node) - 1
                children = results[-arity:]
                del results[-arity:]
                key: tuple = (node[0], *(k for k, _ in children))
            elif isinstance(node, str):
                key = ("var", node)
            else:
                key = ("const", float(node))
            ident = self._keys.get(key)
            if ident is None:
                value = self._compute(node, key, children if isinstance(node, list) else ())
                ident = len(self._keys)
                self._keys[key] = ident
                self._values[ident] = value
            results.append((ident, self._values[ident]))
        return results[0]

    def _compute(self, node: Tree, key: tuple, children) -> np.ndarray:
        if isinstance(node, str):
            return self.variables[node]
        if not isinstance(node, list):
            return np.asarray(key[1], dtype=self.dtype)
        with np.errstate(all="ignore"):
            value = PRIMITIVES[node[0]].numpy(*(v for _, v in children))
        return np.asarray(value, dtype=self.dtype)


def evaluate(tree: Tree, variables: Mapping[str, np.ndarray], dtype=np.float64) -> np.ndarray:
    """Evaluate one tree over ``variables`` (x, y, z, t arrays that broadcast together)."""
    return Evaluator(variables, dtype).evaluate(tree)


def clamp_displacement(raw: np.ndarray, amplitude: float, max_displacement: float) -> np.ndarray:
    """amplitude * raw, clamped per component to ±max_displacement; non-finite -> 0.

    The shader applies the same rule, so an exploding individual stays on screen and
    two of them never compare as inf - inf.
    """
    with np.errstate(all="ignore"):
        scaled = raw * np.asarray(amplitude, dtype=raw.dtype)
    scaled = np.where(np.isfinite(scaled), scaled, np.zeros((), dtype=raw.dtype))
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
        evaluator = Evaluator(
            {"x": points[..., 0], "y": points[..., 1], "z": points[..., 2], "t": np.asarray(t, dtype=dtype)},
            dtype,
        )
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
