"""The one primitive table: every function of the expression language.

Both the numpy evaluator (numeric.py) and the GLSL emitter (glsl.py) are derived
from this table, so what the GA measures and what the person sees are the same
function.  Protected operations are defined once here, for both sides.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

# Below this magnitude a divisor or a log argument counts as zero.
PROTECTION_EPSILON = 1e-6

VARIABLES: tuple[str, ...] = ("x", "y", "z", "t")
CONSTANT_RANGE: tuple[float, float] = (-1.0, 1.0)


def _protected_div(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    b = np.asarray(b)
    small = np.abs(b) < PROTECTION_EPSILON
    with np.errstate(all="ignore"):
        return np.where(small, np.ones_like(b), a / np.where(small, np.ones_like(b), b))


def _protected_log(a: np.ndarray) -> np.ndarray:
    a = np.abs(np.asarray(a))
    small = a < PROTECTION_EPSILON
    with np.errstate(all="ignore"):
        return np.where(small, np.zeros_like(a), np.log(np.where(small, np.ones_like(a), a)))


def _protected_sqrt(a: np.ndarray) -> np.ndarray:
    return np.sqrt(np.abs(a))


@dataclass(frozen=True)
class Primitive:
    """One function of the language.

    ``glsl`` is a format string over the argument expressions ``{0}``, ``{1}``.
    ``infix`` is the operator symbol for binary operators (None: printed as a call);
    ``precedence`` orders infix operators for the printer and the parser.
    """

    name: str
    arity: int
    numpy: Callable[..., np.ndarray]
    glsl: str
    infix: str | None = None
    precedence: int = 0


PRIMITIVES: dict[str, Primitive] = {
    p.name: p
    for p in (
        Primitive("add", 2, np.add, "({0} + {1})", "+", 1),
        Primitive("sub", 2, np.subtract, "({0} - {1})", "-", 1),
        Primitive("mul", 2, np.multiply, "({0} * {1})", "*", 2),
        Primitive("div", 2, _protected_div, "sb_div({0}, {1})", "/", 2),
        Primitive("neg", 1, np.negative, "(-{0})"),
        Primitive("ceil", 1, np.ceil, "ceil({0})"),
        Primitive("floor", 1, np.floor, "floor({0})"),
        Primitive("sqrt", 1, _protected_sqrt, "sqrt(abs({0}))"),
        Primitive("log", 1, _protected_log, "sb_log({0})"),
        Primitive("sin", 1, np.sin, "sin({0})"),
        Primitive("cos", 1, np.cos, "cos({0})"),
    )
}

# GLSL definitions of the protected helpers named in the table above; the
# emitter prepends them to every shader.  Same epsilon as numpy.
GLSL_HELPERS = f"""\
float sb_div(float a, float b) {{ return abs(b) < {PROTECTION_EPSILON:.1e} ? 1.0 : a / b; }}
float sb_log(float a) {{ return abs(a) < {PROTECTION_EPSILON:.1e} ? 0.0 : log(abs(a)); }}
"""

BINARY_OPERATORS: dict[str, Primitive] = {p.infix: p for p in PRIMITIVES.values() if p.infix}
