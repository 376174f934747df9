"""Tidying trees so their equations read well: ``0.37 * sin(x)``, not
``3.59 * (0.103 * sin(x))`` or ``sqrt(cos(floor(sin(-1.47)))) * x``.

``Tidy(forest, digits).root(ident)`` rewrites a tree bottom-up:

- a function of constants only becomes one constant (evaluated with the primitive
  table's own numpy function, in float32 as the shader would);
- nested scales and offsets merge: ``a * (b * g)`` is ``(a b) * g``,
  ``(g + a) + b`` is ``g + (a + b)``, ``a * (g + b)`` is ``a * g + a b``,
  ``a * -g`` is ``(-a) * g``, ``-(-g)`` is ``g``, ``1 * g`` and ``g + 0`` are ``g``;

and rounds every constant it makes to ``digits`` significant digits.  Then
``expr.simplify`` (like terms, factoring, signs, floor/ceil idempotence; each
rewrite checked on ``points``, the model's samples) and a last rounding of the
constants it made, so the engine breeds simplified trees and parents stay
simplified.  The displacement changes only by that rounding (and where a product
saturates), so the engine tidies offspring before measuring them.
"""

from __future__ import annotations

import numpy as np

from ..expr.primitives import PRIMITIVES
from ..expr.simplify import Checker, Simplifier
from .forest import CONSTANT, Forest
from .operators import round_constant
from .samples import Samples


# Sample points simplification is checked on (besides its special values): this
# many of the samples, spread evenly over them (vertices and times alike).
CHECK_POINTS = 256


def check_points(samples: Samples) -> dict[str, np.ndarray]:
    """CHECK_POINTS of ``samples`` as flat x, y, z, t arrays of one length."""
    full = {name: np.broadcast_to(value, samples.shape).reshape(-1) for name, value in samples.variables.items()}
    count = len(next(iter(full.values())))
    index = np.unique(np.linspace(0, count - 1, min(CHECK_POINTS, count)).astype(np.int64))
    return {name: value[index] for name, value in full.items()}


class Tidy:
    """Tidied ids of one forest's trees, memoised per node."""

    def __init__(
        self, forest: Forest, digits: int | None, tidy_below: int = 0, points=None, simplified_below: int | None = None
    ):  # fmt: skip
        """Nodes with ids below ``tidy_below`` are taken as tidy already (the
        engine passes the size of the forest it was handed: what an earlier step
        stored was tidied then), so only new nodes are looked at; below
        ``simplified_below`` (default ``tidy_below``), as simplified already.
        ``points`` (x, y, z, t arrays of one length) are where simplification is checked."""
        self.forest = forest
        self.digits = digits
        self.tidy_below = tidy_below
        self._done: dict[int, int] = {}
        self._rounded: dict[int, int] = {}
        below = tidy_below if simplified_below is None else simplified_below
        self.simplifier = Simplifier(forest, Checker(forest, points), fixed_below=below)

    def member(self, member: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(self.root(root) for root in member)

    def simplified(self, member: tuple[int, ...]) -> tuple[int, ...]:
        """``member`` tidied, simplified (checked), and the constants that made
        rounded to ``digits`` (not under floor or ceil: there a rounding is a jump)."""
        out = []
        for root in member:
            tidied = self.root(root)
            simplified = self.simplifier.root(tidied)
            # Tidy rounded what it made; only what simplification made is left to round.
            out.append(tidied if simplified == tidied else self._round(simplified, False))
        return tuple(out)

    def settle(self, member: tuple[int, ...]) -> None:
        """Take ``member``'s nodes as tidy from now on: a simplified member is bred
        from as it is (what simplification keeps, tidying would not undo)."""
        nodes, done, below = self.forest.nodes, self._done, self.tidy_below
        stack = [root for root in member if root >= below]
        while stack:
            node = stack.pop()
            if done.get(node) == node:
                continue  # and so is everything below it
            done[node] = node
            key = nodes[node]
            if len(key) > 1 and key[0] != CONSTANT:
                stack.extend(child for child in key[1:] if child >= below)

    def _round(self, ident: int, under: bool) -> int:
        done = self._rounded.get((ident, under))
        if done is not None:
            return done
        if ident < self.tidy_below:
            return ident
        key = self.forest.nodes[ident]
        if key[0] == CONSTANT:
            result = ident if under else self._make_constant(key[1])
        elif len(key) == 1:
            result = ident
        else:
            inner = under or key[0] in ("floor", "ceil")
            result = self.forest.node((key[0], *(self._round(c, inner) for c in key[1:])))
        self._rounded[(ident, under)] = result
        return result

    def root(self, ident: int) -> int:
        done = self._done
        if ident < self.tidy_below:
            return ident
        if ident in done:
            return done[ident]
        nodes = self.forest.nodes
        below = self.tidy_below
        # Children before parents: ids ascend from the leaves.
        order, stack, seen = [], [ident], set()
        while stack:
            node = stack.pop()
            if node < below:
                done[node] = node
                continue
            if node in seen or node in done:
                continue
            seen.add(node)
            order.append(node)
            key = nodes[node]
            if len(key) > 1 and key[0] != CONSTANT:
                stack.extend(key[1:])
        for node in sorted(order):
            key = nodes[node]
            if len(key) == 1 or key[0] == CONSTANT:
                done[node] = node
            else:
                done[node] = self._rewrite(key[0], [done[c] for c in key[1:]])
        return done[ident]

    # --- rules --------------------------------------------------------------------

    def _constant(self, ident: int) -> float | None:
        key = self.forest.nodes[ident]
        return key[1] if key[0] == CONSTANT else None

    def _make_constant(self, value: float) -> int:
        return self.forest.node((CONSTANT, round_constant(float(value), self.digits)))

    def _split(self, key: tuple, order: tuple[int, int]) -> tuple[float, int] | None:
        """(c, g) of a binary node ``key`` with a constant child c (the child at
        ``order[0]`` looked at first) and the other child g; None without one."""
        for k in order:
            value = self._constant(key[1 + k])
            if value is not None:
                return value, key[2 - k]
        return None

    def _rewrite(self, name: str, children: list[int]) -> int:
        forest = self.forest
        key = (name, *children)
        values = [self._constant(c) for c in children]
        if all(v is not None for v in values):
            with np.errstate(all="ignore"):
                folded = float(PRIMITIVES[name].numpy(*(np.float32(v) for v in values)))
            if np.isfinite(folded) and abs(folded) <= 1e6:
                return self._make_constant(folded)
        if name == "neg":
            inner = forest.nodes[children[0]]
            if inner[0] == "neg":
                return inner[1]
        if name == "mul" and (found := self._split(key, (0, 1))) is not None:
            scale, other = found
            if scale == 1.0:
                return other
            inner = forest.nodes[other]
            if inner[0] == "mul" and (nested := self._split(inner, (0, 1))) is not None:
                return self._rewrite("mul", [self._make_constant(scale * nested[0]), nested[1]])
            if inner[0] == "neg":
                return self._rewrite("mul", [self._make_constant(-scale), inner[1]])
            if inner[0] == "add" and (nested := self._split(inner, (1, 0))) is not None:
                # c (g + d) = c g + c d: scales and offsets stay outermost.
                scaled = self._rewrite("mul", [self._make_constant(scale), nested[1]])
                return self._rewrite("add", [scaled, self._make_constant(scale * nested[0])])
            return forest.node(("mul", self._make_constant(scale), other))
        if name == "add" and (found := self._split(key, (1, 0))) is not None:
            offset, other = found
            if offset == 0.0:
                return other
            inner = forest.nodes[other]
            if inner[0] == "add" and (nested := self._split(inner, (1, 0))) is not None:
                return self._rewrite("add", [nested[1], self._make_constant(offset + nested[0])])
            return forest.node(("add", other, self._make_constant(offset)))
        return forest.node(key)
