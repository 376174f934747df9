"""A hash-consed table of the subtrees of a whole population.

Every distinct subtree is one node with an integer id; a tree is the id of its
root.  Children always get smaller ids than their parents, so ascending id order
is an evaluation order.  Offspring share most subtrees with their parents, so a
population of 10,000 trees is a few tens of thousands of nodes, each evaluated
once per request and stored once in the state's JSON.

A node's key is its record: ``(name, child id, ...)`` for a primitive, ``(name,)``
for a variable, ``(CONSTANT, value)`` for a constant.
"""

from __future__ import annotations

from typing import Iterable

from ..expr.primitives import PRIMITIVES, VARIABLES
from ..expr.tree import Tree

CONSTANT = "#"


class Forest:
    """Nodes, their heights and sizes; add trees, read them back as nested arrays."""

    __slots__ = ("nodes", "heights", "sizes", "_index", "constant_counts")

    def __init__(self) -> None:
        self.nodes: list[tuple] = []
        self.heights: list[int] = []
        self.sizes: list[int] = []
        self._index: dict[tuple, int] = {}
        # Constant leaves under each node, filled as asked (operators.mut_constants):
        # a node never changes, so a count stays true for the forest's life.
        self.constant_counts: dict[int, int] = {}

    def __len__(self) -> int:
        return len(self.nodes)

    def copy(self) -> "Forest":
        """An independent forest with the same ids (the old one stays as it was)."""
        fresh = Forest()
        fresh.nodes = self.nodes.copy()
        fresh.heights = self.heights.copy()
        fresh.sizes = self.sizes.copy()
        fresh._index = self._index.copy()
        fresh.constant_counts = self.constant_counts.copy()
        return fresh

    def node(self, key: tuple) -> int:
        """Id of the node with record ``key`` (children already in the forest)."""
        ident = self._index.get(key)
        if ident is None:
            ident = self._append(key)
        return ident

    def _append(self, key: tuple) -> int:
        ident = len(self.nodes)
        self._index[key] = ident
        self.nodes.append(key)
        if len(key) == 1 or key[0] == CONSTANT:
            self.heights.append(0)
            self.sizes.append(1)
        elif len(key) == 2:
            self.heights.append(1 + self.heights[key[1]])
            self.sizes.append(1 + self.sizes[key[1]])
        elif len(key) == 3:  # binary, the most common: no generators (a few % of a step in all)
            heights, sizes = self.heights, self.sizes
            left, right = key[1], key[2]
            heights.append(1 + (heights[left] if heights[left] > heights[right] else heights[right]))
            sizes.append(1 + sizes[left] + sizes[right])
        else:
            self.heights.append(1 + max(self.heights[c] for c in key[1:]))
            self.sizes.append(1 + sum(self.sizes[c] for c in key[1:]))
        return ident

    def add(self, tree: Tree) -> int:
        """Id of a validated nested-array tree (iterative: deep trees cost no recursion)."""
        ids: list[int] = []
        stack: list[tuple[Tree, bool]] = [(tree, False)]
        while stack:
            item, visited = stack.pop()
            if isinstance(item, list):
                if not visited:
                    stack.append((item, True))
                    stack.extend((child, False) for child in reversed(item[1:]))
                    continue
                arity = len(item) - 1
                children = ids[-arity:]
                del ids[-arity:]
                ids.append(self.node((item[0], *children)))
            elif isinstance(item, str):
                ids.append(self.node((item,)))
            else:
                ids.append(self.node((CONSTANT, float(item))))
        return ids[0]

    def tree(self, root: int) -> Tree:
        """The nested-array tree of ``root`` (fresh lists the caller may keep)."""
        holder: list = []
        stack: list[tuple[int, list]] = [(root, holder)]
        nodes = self.nodes
        while stack:
            ident, target = stack.pop()
            key = nodes[ident]
            if key[0] == CONSTANT:
                target.append(key[1])
            elif len(key) == 1:
                target.append(key[0])
            else:
                item: list = [key[0]]
                target.append(item)
                # Children are appended in order: push them reversed.
                stack.extend((child, item) for child in reversed(key[1:]))
        return holder[0]

    def closure(self, roots: Iterable[int]) -> set[int]:
        """Every node reachable from ``roots``."""
        seen: set[int] = set()
        stack = list(roots)
        nodes = self.nodes
        while stack:
            ident = stack.pop()
            if ident in seen:
                continue
            seen.add(ident)
            key = nodes[ident]
            if len(key) > 1 and key[0] != CONSTANT:
                stack.extend(key[1:])
        return seen

    def compact(self, roots: Iterable[int], later: Iterable[int] = ()) -> tuple["Forest", dict[int, int]]:
        """A new forest holding only what ``roots`` (and ``later``) reach, and the
        old -> new id map (``compact_split``)."""
        fresh, mapping, _ = self.compact_split(roots, later)
        return fresh, mapping

    def compact_split(self, roots: Iterable[int], later: Iterable[int]) -> tuple["Forest", dict[int, int], int]:
        """``compact``, and the id from which on the nodes are those only ``later``
        reaches: they come after all the rest (children still before parents: what
        ``roots`` reach reaches nothing of it)."""
        fresh = Forest()
        mapping: dict[int, int] = {}
        nodes, heights, sizes = self.nodes, self.heights, self.sizes
        first = self.closure(roots)
        order = sorted(first) + sorted(self.closure(later) - first)
        fresh_nodes = fresh.nodes
        for new, ident in enumerate(order):
            key = nodes[ident]
            # Arity 2 and 1 spelt out (most nodes): a comprehension per node was
            # most of the loop's time.
            if len(key) == 3 and key[0] != CONSTANT:
                key = (key[0], mapping[key[1]], mapping[key[2]])
            elif len(key) == 2 and key[0] != CONSTANT:
                key = (key[0], mapping[key[1]])
            elif len(key) > 3:
                key = (key[0], *[mapping[c] for c in key[1:]])
            mapping[ident] = new
            fresh_nodes.append(key)
        fresh.heights = [heights[ident] for ident in order]
        fresh.sizes = [sizes[ident] for ident in order]
        # Keys are distinct already (they were in this forest): index them at once.
        fresh._index = dict(zip(fresh.nodes, range(len(fresh.nodes))))
        return fresh, mapping, len(first)

    # --- JSON: one entry per node; a number is a constant, a string a variable,
    # a list [name, child id, ...] a primitive (ids are indices into the list).

    def to_json(self) -> list:
        out: list = []
        for key in self.nodes:
            if key[0] == CONSTANT:
                out.append(key[1])
            elif len(key) == 1:
                out.append(key[0])
            else:
                out.append(list(key))
        return out

    @classmethod
    def from_json(cls, raw: list) -> "Forest":
        """Read ``to_json`` output back; raise ValueError on anything malformed."""
        if not isinstance(raw, list):
            raise ValueError("nodes must be a list")
        forest = cls()
        nodes, heights, sizes = forest.nodes, forest.heights, forest.sizes
        leaf = (CONSTANT,)
        for position, entry in enumerate(raw):
            kind = type(entry)
            if kind is list:
                name = entry[0] if entry else None
                primitive = PRIMITIVES.get(name) if type(name) is str else None
                children = entry[1:]
                if primitive is None or len(children) != primitive.arity:
                    raise ValueError(f"node {position}: not a node")
                for child in children:
                    if type(child) is not int or not 0 <= child < position:
                        raise ValueError(f"node {position}: bad children")
                nodes.append((name, *children))
                # Arity 1 and 2 spelt out: generators were half of reading a state.
                if len(children) == 2:
                    left, right = children
                    heights.append(1 + (heights[left] if heights[left] > heights[right] else heights[right]))
                    sizes.append(1 + sizes[left] + sizes[right])
                elif len(children) == 1:
                    heights.append(1 + heights[children[0]])
                    sizes.append(1 + sizes[children[0]])
                else:
                    heights.append(1 + max(heights[c] for c in children))
                    sizes.append(1 + sum(sizes[c] for c in children))
                continue
            if kind is str:
                if entry not in VARIABLES:
                    raise ValueError(f"node {position}: unknown variable")
                nodes.append((entry,))
            elif kind is float or kind is int:
                nodes.append(leaf + (float(entry),))
            else:
                raise ValueError(f"node {position}: not a node")
            heights.append(0)
            sizes.append(1)
        forest._index = dict(zip(nodes, range(len(nodes))))
        if len(forest._index) != len(nodes):
            raise ValueError("nodes: duplicates")
        return forest
