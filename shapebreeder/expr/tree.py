"""Expression trees as nested JSON arrays: validation, limits, genomes, infix printing.

A tree is a JSON number (a constant), a variable name (``"x"``), or a list whose
first item is a primitive name and whose other items are its argument trees:
``["sin", ["mul", "y", "t"]]``.  Validation is iterative, so a nesting bomb costs
no recursion, and stops at the first node over a limit.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Union

from .errors import InvalidTree
from .primitives import PRIMITIVES, VARIABLES

Tree = Union[float, str, list]

MAX_DEPTH = 17  # DEAP's static height limit in the paper; a single leaf has depth 0
MAX_NODES = 500
# Constants stay well inside float32 so numpy and GLSL read the same literal.
MAX_CONSTANT = 1e6
MODES: dict[str, int] = {"uniform": 1, "axes": 3, "normal": 1}


def validate_tree(raw: Any, max_depth: int = MAX_DEPTH, max_nodes: int = MAX_NODES) -> Tree:
    """Return a clean copy of ``raw`` (constants as float) or raise InvalidTree."""
    nodes = 0
    # Build the copy with an explicit stack: (raw node, path, depth, parent list).
    root: list = []
    stack: list[tuple[Any, tuple[int, ...], int, list]] = [(raw, (), 0, root)]
    while stack:
        node, path, depth, out = stack.pop()
        nodes += 1
        if nodes > max_nodes:
            raise InvalidTree(f"tree has more than {max_nodes} nodes", path)
        if depth > max_depth:
            raise InvalidTree(f"tree is deeper than {max_depth}", path)
        if isinstance(node, numbers.Real) and not isinstance(node, bool):
            # Integers are range-checked exactly: float() of a 400-digit JSON integer overflows.
            if not isinstance(node, numbers.Integral) and not math.isfinite(node):
                raise InvalidTree(f"constant {node!r} is not finite", path)
            if not -MAX_CONSTANT <= node <= MAX_CONSTANT:
                raise InvalidTree(f"constant {_shorten(repr(node))} is outside ±{MAX_CONSTANT:g}", path)
            out.append(float(node))
        elif isinstance(node, str):
            if node not in VARIABLES:
                raise InvalidTree(
                    f"unknown variable {_shorten(node)!r}{_variable_hint(node)}; "
                    f"expected one of {', '.join(VARIABLES)}",
                    path,
                )
            out.append(node)
        elif isinstance(node, list):
            if not node:
                raise InvalidTree("empty list is not a tree", path)
            name = node[0]
            if not isinstance(name, str) or name not in PRIMITIVES:
                if isinstance(name, str):
                    raise InvalidTree(f"unknown function {_shorten(name)!r}", path)
                raise InvalidTree(f"a list must start with a function name, not {_json_type(name)}", path)
            arity = PRIMITIVES[name].arity
            if len(node) - 1 != arity:
                raise InvalidTree(f"{name} takes {arity} argument(s), got {len(node) - 1}", path)
            copy: list = [name]
            out.append(copy)
            # Push children reversed so they are appended in order.
            for index in range(len(node) - 1, 0, -1):
                stack.append((node[index], path + (index,), depth + 1, copy))
        else:
            raise InvalidTree(f"{_json_type(node)} is not a number, variable or list", path)
    return root[0]


def _shorten(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[:limit] + "…"


def _json_type(value: Any) -> str:
    """How a JSON user would name the type of ``value`` (for messages)."""
    if isinstance(value, bool):
        return str(value).lower()
    names = {type(None): "null", dict: "an object", list: "a list", str: "a string"}
    return names.get(type(value), "a number" if isinstance(value, numbers.Real) else type(value).__name__)


def _variable_hint(name: str) -> str:
    if name in PRIMITIVES:
        return " (a function goes first in a list)"
    try:
        float(name)
    except ValueError:
        return ""
    return " (a constant is a JSON number, not a string)"


def depth(tree: Tree) -> int:
    """Height of the tree: 0 for a leaf."""
    best = 0
    stack = [(tree, 0)]
    while stack:
        node, d = stack.pop()
        best = max(best, d)
        if isinstance(node, list):
            stack.extend((child, d + 1) for child in node[1:])
    return best


def size(tree: Tree) -> int:
    """Number of nodes."""
    count = 0
    stack = [tree]
    while stack:
        node = stack.pop()
        count += 1
        if isinstance(node, list):
            stack.extend(node[1:])
    return count


@dataclass(frozen=True)
class Genome:
    """A deformation: a mode and its trees (one, or three for ``axes``)."""

    mode: str
    trees: tuple[Tree, ...]

    def to_json(self) -> dict:
        return {"mode": self.mode, "trees": list(self.trees)}


def validate_genome(raw: Any) -> Genome:
    """Validate ``{"mode": M, "trees": [...]}``; raise InvalidTree naming the problem."""
    if not isinstance(raw, dict):
        raise InvalidTree("genome must be an object with 'mode' and 'trees'")
    unknown = set(raw) - {"mode", "trees"}
    if unknown:
        raise InvalidTree(f"unknown genome field(s): {', '.join(sorted(map(str, unknown)))[:80]}")
    mode = raw.get("mode", "uniform")
    if not isinstance(mode, str) or mode not in MODES:
        raise InvalidTree(f"unknown mode {str(mode)[:40]!r}; expected one of {', '.join(MODES)}")
    trees = raw.get("trees")
    if not isinstance(trees, list):
        raise InvalidTree("genome 'trees' must be a list of trees")
    if len(trees) != MODES[mode]:
        raise InvalidTree(f"mode {mode!r} needs {MODES[mode]} tree(s), got {len(trees)}")
    clean = []
    for index, tree in enumerate(trees):
        try:
            clean.append(validate_tree(tree))
        except InvalidTree as error:
            raise InvalidTree(f"tree {index}: {error.message}", error.path) from None
    return Genome(mode, tuple(clean))


# --- infix text ---------------------------------------------------------------

UNARY_PRECEDENCE = 3  # unary minus binds tighter than * and /, as in C
# Products and quotients are printed without spaces, sums with them (PEP 8's "space
# around the operators of lowest priority", and sympy's printing): the terms of a
# long sum stand apart, `0.36*sin(x) - 0.1*z*z + 0.7`. "x * -0.5" keeps its spaces.
TIGHT = frozenset({"*", "/"})
ATOM_PRECEDENCE = 4


def format_constant(value: float) -> str:
    """Shortest text that reads back as exactly ``value``: Python's repr, and a
    whole number without its ".0" (``2 * x``; -0.0 keeps its sign)."""
    value = float(value)
    negative_zero = value == 0.0 and math.copysign(1.0, value) < 0
    if value.is_integer() and abs(value) <= MAX_CONSTANT and not negative_zero:
        return str(int(value))
    return repr(value)


def to_text(tree: Tree) -> str:
    """Infix text with the fewest parentheses that parse back to the same tree."""
    return _text(tree)[0]


def _text(node: Tree) -> tuple[str, int]:
    # Returns (text, precedence of its outermost operator).
    if isinstance(node, str):
        return node, ATOM_PRECEDENCE
    if not isinstance(node, list):
        text = format_constant(node)
        # A negative constant reads as unary minus on a literal: same binding.
        return text, UNARY_PRECEDENCE if text.startswith("-") else ATOM_PRECEDENCE
    name, *args = node
    primitive = PRIMITIVES[name]
    if primitive.infix:
        left, left_prec = _text(args[0])
        right, right_prec = _text(args[1])
        if left_prec < primitive.precedence:
            left = f"({left})"
        # Operators are read left-associatively, so an equal-precedence right
        # operand needs parentheses to stay the same tree.
        if right_prec <= primitive.precedence:
            right = f"({right})"
        if primitive.infix in TIGHT and not right.startswith("-"):
            return f"{left}{primitive.infix}{right}", primitive.precedence
        return f"{left} {primitive.infix} {right}", primitive.precedence
    if name == "neg":
        inner, inner_prec = _text(args[0])
        # "-0.5" would read back as a constant and "--x" is unreadable: wrap both.
        if inner_prec < ATOM_PRECEDENCE or _is_unsigned_number(args[0]):
            inner = f"({inner})"
        return f"-{inner}", UNARY_PRECEDENCE
    return f"{name}({', '.join(_text(a)[0] for a in args)})", ATOM_PRECEDENCE


def _is_unsigned_number(node: Tree) -> bool:
    return not isinstance(node, (str, list)) and not format_constant(node).startswith("-")


def genome_text(genome: Genome) -> str:
    """Text of a genome for people: one expression, or three joined by '; '."""
    return "; ".join(to_text(tree) for tree in genome.trees)
