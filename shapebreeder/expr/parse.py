"""Infix text -> tree: a small recursive-descent parser.  Never eval.

Grammar (unary minus binds tighter than * and /, operators are left-associative):

    expr    := term (("+" | "-") term)*
    term    := unary (("*" | "/") unary)*
    unary   := "-" unary | atom
    atom    := NUMBER | NAME | NAME "(" expr ("," expr)* ")" | "(" expr ")"

``-`` directly before a number literal makes a negative constant (``-1e-3``);
``time`` is accepted for ``t``, and the typographic minus ``−`` (U+2212) for ``-``.  Recursion depth is bounded by the length limit and
by the tree's depth limit, checked as the parser descends.
"""

from __future__ import annotations

import re

import math

from .errors import ParseError
from .primitives import BINARY_OPERATORS, PRIMITIVES, VARIABLES
from .tree import MAX_CONSTANT, MAX_DEPTH, Tree, validate_tree

MAX_TEXT_LENGTH = 10_000
MAX_PARENTHESES = 64  # redundant parentheses add no depth, so they get a limit of their own
ALIASES = {"time": "t"}
OPERATOR_ALIASES = {"\u2212": "-"}  # what word processors and papers type for minus

# ASCII digits only: \d would also take other scripts' digits, which float() reads.
_TOKEN = re.compile(
    r"(?:(?P<number>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<op>[-+*/(),\u2212]))"
)


def _tokens(text: str) -> list[tuple[str, str, int]]:
    tokens = []
    position = 0
    while True:
        while position < len(text) and text[position].isspace():
            position += 1
        if position >= len(text):
            break
        if text.startswith("**", position) or text.startswith("^", position):
            raise ParseError("there is no power operator; multiply instead (x * x)", position)
        match = _TOKEN.match(text, position)
        if not match:
            raise ParseError(f"unexpected character {text[position]!r}", position)
        kind = match.lastgroup or "op"
        value = match.group(kind)
        tokens.append((kind, OPERATOR_ALIASES.get(value, value), position))
        position = match.end()
    tokens.append(("end", "", len(text)))
    return tokens


class _Parser:
    def __init__(self, text: str):
        self.tokens = _tokens(text)
        self.index = 0
        self.parentheses = 0

    def peek(self) -> tuple[str, str, int]:
        return self.tokens[self.index]

    def take(self) -> tuple[str, str, int]:
        token = self.tokens[self.index]
        self.index += 1
        return token

    def expect(self, value: str) -> None:
        kind, text, position = self.take()
        if text != value or kind != "op":
            found = f"{text!r}" if kind != "end" else "end of text"
            raise ParseError(f"expected {value!r}, found {found}", position)

    def check_depth(self, depth: int) -> None:
        if depth > MAX_DEPTH:
            raise ParseError(f"expression is nested deeper than {MAX_DEPTH}", self.peek()[2])

    def binary(self, depth: int, level: int) -> Tree:
        # level 1: + and -, level 2: * and /
        self.check_depth(depth)
        left = self.binary(depth, level + 1) if level < 2 else self.unary(depth)
        chain = 0
        while True:
            kind, text, position = self.peek()
            primitive = BINARY_OPERATORS.get(text) if kind == "op" else None
            if primitive is None or primitive.precedence != level:
                return left
            self.take()
            # Each operator of a chain nests the left side once more: past the
            # limit the tree is refused anyway, so say why and where, as typed.
            chain += 1
            if depth + chain > MAX_DEPTH:
                raise ParseError(
                    f"expression is deeper than {MAX_DEPTH}: too many operators in one chain "
                    "(a + b + c ...); group them in parentheses, as in (a + b) + (c + d)", position)  # fmt: skip
            right = self.binary(depth + 1, level + 1) if level < 2 else self.unary(depth + 1)
            left = [primitive.name, left, right]

    def unary(self, depth: int) -> Tree:
        self.check_depth(depth)
        kind, text, _ = self.peek()
        if kind == "op" and text == "-":
            self.take()
            if self.peek()[0] == "number":
                return -self.number()
            return ["neg", self.unary(depth + 1)]
        return self.atom(depth)

    def number(self) -> float:
        _, text, position = self.take()
        value = float(text)
        if not math.isfinite(value) or abs(value) > MAX_CONSTANT:
            raise ParseError(f"number {_shorten(text)} is outside ±{MAX_CONSTANT:g}", position)
        return value

    def atom(self, depth: int) -> Tree:
        if self.peek()[0] == "number":
            return self.number()
        kind, text, position = self.take()
        if kind == "name":
            name = ALIASES.get(text, text)
            if self.peek()[1] == "(" and self.peek()[0] == "op":
                if name not in PRIMITIVES:
                    raise ParseError(f"unknown function {_shorten(text)!r}", position)
                self.take()
                args = [self.binary(depth + 1, 1)]
                while self.peek()[1] == ",":
                    self.take()
                    args.append(self.binary(depth + 1, 1))
                self.expect(")")
                arity = PRIMITIVES[name].arity
                if len(args) != arity:
                    raise ParseError(f"{name} takes {arity} argument(s), got {len(args)}", position)
                return [name, *args]
            if name in VARIABLES:
                return name
            if name in PRIMITIVES:
                raise ParseError(f"function {text!r} needs its arguments in parentheses", position)
            raise ParseError(
                f"unknown name {_shorten(text)!r}; variables are {', '.join(VARIABLES)} (or time)", position
            )
        if kind == "op" and text == "(":
            self.parentheses += 1
            if self.parentheses > MAX_PARENTHESES:
                raise ParseError(f"more than {MAX_PARENTHESES} nested parentheses", position)
            inner = self.binary(depth, 1)
            self.expect(")")
            self.parentheses -= 1
            return inner
        found = f"{text!r}" if kind != "end" else "end of text"
        raise ParseError(f"expected a number, variable, function or '(', found {found}", position)


def _shorten(text: str, limit: int = 40) -> str:
    return text if len(text) <= limit else text[:limit] + "…"


def parse(text: str) -> Tree:
    """Parse infix text into a validated tree; raise ParseError or InvalidTree."""
    if not isinstance(text, str):
        raise ParseError("expression must be text", 0)
    if len(text) > MAX_TEXT_LENGTH:
        raise ParseError(f"expression is longer than {MAX_TEXT_LENGTH} characters", MAX_TEXT_LENGTH)
    parser = _Parser(text)
    tree = parser.binary(0, 1)
    kind, token, position = parser.peek()
    if kind != "end":
        raise ParseError(f"unexpected {_shorten(token)!r} after the expression", position)
    return validate_tree(tree)
