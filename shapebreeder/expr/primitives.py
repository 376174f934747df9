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

# Products and quotients saturate at this magnitude instead of overflowing.  GPU
# compilers assume there is no inf or NaN (SwiftShader folds ``v * 0.0`` to 0 even
# when v is inf, where numpy says NaN), so the language never makes one: with every
# product and quotient within ±SATURATION, sums of a depth-17 tree stay below
# 2**17 * SATURATION, far inside float32, and no operation sees an inf.
SATURATION = 1e20

VARIABLES: tuple[str, ...] = ("x", "y", "z", "t")
CONSTANT_RANGE: tuple[float, float] = (-1.0, 1.0)


def _saturate(value: np.ndarray) -> np.ndarray:
    # minimum/maximum rather than np.clip: the same values (inf saturates), cheaper.
    return np.minimum(np.maximum(value, -SATURATION), SATURATION)


def _saturating_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        return _saturate(np.multiply(a, b))


def _protected_div(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    b = np.asarray(b)
    small = np.abs(b) < PROTECTION_EPSILON
    with np.errstate(all="ignore"):
        quotient = _saturate(a / np.where(small, np.ones_like(b), b))
    return np.where(small, np.ones_like(quotient), quotient)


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
        Primitive("mul", 2, _saturating_mul, "sb_mul({0}, {1})", "*", 2),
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
# emitter prepends them to every shader.  Same epsilon and saturation as numpy.
GLSL_HELPERS = f"""\
float sb_mul(float a, float b) {{ return clamp(a * b, -{SATURATION:.1e}, {SATURATION:.1e}); }}
float sb_div(float a, float b) {{ return abs(b) < {PROTECTION_EPSILON:.1e} ? 1.0 : clamp(a / b, -{SATURATION:.1e}, {SATURATION:.1e}); }}
float sb_log(float a) {{ return abs(a) < {PROTECTION_EPSILON:.1e} ? 0.0 : log(abs(a)); }}
"""

BINARY_OPERATORS: dict[str, Primitive] = {p.infix: p for p in PRIMITIVES.values() if p.infix}
