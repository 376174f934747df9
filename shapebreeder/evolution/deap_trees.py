"""DEAP's side of the expression language: the primitive set, creator classes,
and direct conversion between DEAP's PrimitiveTree and our forest of nodes.

The primitive set is derived from ``expr.primitives``, so the GA breeds exactly
the language that numpy measures and GLSL draws.  Nothing here goes through text:
``PrimitiveTree.from_string`` and ``gp.compile`` call ``eval`` and are never used.
Constants are plain ``gp.Terminal`` objects made by our own generator (see
operators.py), not DEAP ephemerals, whose generator function is process-global.

``creator`` makes process-global classes, so they are made here, once, at import.
"""

from __future__ import annotations

from deap import creator, gp

from ..expr.primitives import PRIMITIVES, VARIABLES
from .forest import CONSTANT, Forest

PSET = gp.PrimitiveSet("shapebreeder", 0)
for _primitive in PRIMITIVES.values():
    # The function is never called (trees are evaluated by fitness.py over the
    # forest), but DEAP wants one; the table's numpy function is the honest one.
    PSET.addPrimitive(_primitive.numpy, _primitive.arity, name=_primitive.name)
for _variable in VARIABLES:
    PSET.addTerminal(_variable, name=_variable)

PRIMITIVE_NODES: tuple[gp.Primitive, ...] = tuple(PSET.primitives[PSET.ret])
VARIABLE_NODES: dict[str, gp.Terminal] = {t.value: t for t in PSET.terminals[PSET.ret]}
PRIMITIVE_BY_NAME: dict[str, gp.Primitive] = {p.name: p for p in PRIMITIVE_NODES}

if not hasattr(creator, "ShapebreederGenome"):
    # One genome under variation: a list of PrimitiveTrees (one, or three for
    # axes).  No DEAP Fitness on it: selection reads a plain list of distances
    # (10,000 Fitness objects per generation cost more than the rest of a step).
    creator.create("ShapebreederGenome", list)

GenomeTrees = creator.ShapebreederGenome


def constant(value: float) -> gp.Terminal:
    """A constant leaf (not symbolic: its value is the number)."""
    return gp.Terminal(float(value), False, object)


class TreeConverter:
    """Converts between forest ids and PrimitiveTrees for one forest.

    Prefix lists of subtrees are memoised, so a subtree shared by many trees of a
    population is converted once.
    """

    def __init__(self, forest: Forest):
        self.forest = forest
        self._prefix: dict[int, list] = {}

    def primitive_tree(self, root: int) -> gp.PrimitiveTree:
        return gp.PrimitiveTree(self._prefix_of(root))

    def _prefix_of(self, root: int) -> list:
        memo = self._prefix
        found = memo.get(root)
        if found is not None:
            return found
        nodes = self.forest.nodes
        # Missing nodes of the closure, children first (ids ascend from leaves).
        missing = []
        stack = [root]
        while stack:
            ident = stack.pop()
            if ident in memo:
                continue
            missing.append(ident)
            key = nodes[ident]
            if len(key) > 1 and key[0] != CONSTANT:
                stack.extend(key[1:])
        for ident in sorted(set(missing)):
            key = nodes[ident]
            if key[0] == CONSTANT:
                memo[ident] = [constant(key[1])]
            elif len(key) == 1:
                memo[ident] = [VARIABLE_NODES[key[0]]]
            else:
                prefix = [PRIMITIVE_BY_NAME[key[0]]]
                for child in key[1:]:
                    prefix += memo[child]
                memo[ident] = prefix
        return memo[root]

    def root(self, tree: gp.PrimitiveTree) -> int:
        """Forest id of a PrimitiveTree (one pass from the last node to the first)."""
        node_id = self.forest.node
        ids: list[int] = []
        primitive = gp.Primitive
        for item in reversed(tree):
            if isinstance(item, primitive):
                arity = item.arity
                if arity == 1:
                    ids.append(node_id((item.name, ids.pop())))
                else:
                    # Prefix order reversed: the first child is on top of the stack.
                    ids.append(node_id((item.name, *[ids.pop() for _ in range(arity)])))
            elif isinstance(item.value, str):
                ids.append(node_id((item.value,)))
            else:
                ids.append(node_id((CONSTANT, float(item.value))))
        return ids[0]
