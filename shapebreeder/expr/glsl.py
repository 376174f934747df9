"""Tree -> GLSL: the expression, the displacement function, and whole shaders.

Every target shares one function,

    vec3 sb_displacement(vec3 p, vec3 n, float t, float sb_amplitude, float sb_limit)

(sb_limit is the max_displacement), built from the same primitive table as numpy
(saturating products and quotients included), with the same amplitude factor, the
same per-component clamp and the same "non-finite -> 0" rule (numeric.py).  Only
validated trees reach this module, and it splices nothing but table entries,
variable names and formatted numbers: no user text ever enters shader code.

The app's grid also gets each genome split at time (``split``, below): the same
sb_displacement, its time-free parts computed once per vertex by a prepass.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Iterator, Mapping

from . import numeric
from .numeric import DEFAULT_MAX_DISPLACEMENT
from .primitives import GLSL_HELPERS, PRIMITIVES, PROTECTION_EPSILON
from .tree import Genome, Tree, format_constant

# The line three.js needs after `#include <begin_vertex>` (transformed and
# objectNormal are three's own names; the uniforms are declared by three_snippet).
THREE_UNIFORMS = {"sbTime": 0.0, "sbAmplitude": 1.0, "sbMaxDisplacement": DEFAULT_MAX_DISPLACEMENT}
_UNIFORM_DECLARATIONS = "".join(f"uniform float {name};\n" for name in THREE_UNIFORMS)
THREE_INJECTION = "transformed += sb_displacement(transformed, objectNormal, sbTime, sbAmplitude, sbMaxDisplacement);"


def _post_order(tree: Tree) -> Iterator[Tree]:
    """Each node of ``tree``, children before parents, with an explicit stack so a
    deep tree costs no Python recursion."""
    stack: list[tuple[Tree, bool]] = [(tree, False)]
    while stack:
        node, visited = stack.pop()
        if isinstance(node, list) and not visited:
            stack.append((node, True))
            stack.extend((child, False) for child in reversed(node[1:]))
        else:
            yield node


def literal(value: float) -> str:
    """A GLSL float literal for ``value`` (always with '.' or an exponent)."""
    text = format_constant(value)
    if "." not in text and "e" not in text:
        text += ".0"
    return f"({text})" if text.startswith("-") else text


def expression(tree: Tree) -> str:
    """GLSL float expression of ``tree`` over the float variables x, y, z, t."""
    out: list[str] = []
    for node in _post_order(tree):
        if isinstance(node, list):
            arity = len(node) - 1
            args = out[-arity:]
            del out[-arity:]
            out.append(PRIMITIVES[node[0]].glsl.format(*args))
        elif isinstance(node, str):
            out.append(node)
        else:
            out.append(literal(node))
    return out[0]


# Products and quotients whose saturation cannot bite (``bounds``, below): the same
# values without the clamp, which a software rasteriser (SwiftShader) pays for on
# every vertex (docs/design-notes.md: about a tenth of a generation-30 frame on the
# rest pose's pixels).  The quotient keeps its protection.
UNSATURATED_HELPERS = f"float sb_pdiv(float a, float b) {{ return abs(b) < {PROTECTION_EPSILON:.1e} ? 1.0 : a / b; }}\n"
_UNSATURATED_GLSL = {"mul": "({} * {})", "div": "sb_pdiv({}, {})"}


def tree_function(name: str, tree: Tree, bounds: Mapping[str, float] | None = None,
                  given: Mapping[str, Tree] | None = None) -> str:
    """``float name(float x, float y, float z, float t)`` computing ``tree``, each
    repeated subtree once: a subtree used in more than one place becomes a local
    ``float sN = ...;`` (hash-consed on its structure), so the GPU does not
    compute it again.  Without repeats the body is one ``return``.  ``bounds`` and
    ``given``: see ``shared_expression``."""
    signature = f"float {name}(float x, float y, float z, float t)"
    locals_, result = shared_expression(tree, bounds, given)
    if not locals_:
        return f"{signature} {{ return {result}; }}"
    body = "".join(f"  float {local} = {text};\n" for local, text in locals_)
    return f"{signature} {{\n{body}  return {result};\n}}"


def _hash_cons(tree: Tree, ids: dict[tuple, int], keys: list[tuple], insert: bool = True) -> int | None:
    """The id of ``tree`` in the structure table (ids, keys), children before
    parents; with ``insert`` False, None when some node of it is not there."""
    out: list[int] = []
    for node in _post_order(tree):
        if isinstance(node, list):
            arity = len(node) - 1
            key: tuple = (node[0], *out[-arity:])
            del out[-arity:]
        else:
            key = ("var", node) if isinstance(node, str) else ("const", float(node))
        ident = ids.get(key)
        if ident is None:
            if not insert:
                return None
            ident = ids[key] = len(keys)
            keys.append(key)
        out.append(ident)
    return out[0]


def shared_expression(tree: Tree, bounds: Mapping[str, float] | None = None,
                      given: Mapping[str, Tree] | None = None) -> tuple[list[tuple[str, str]], str]:
    """(locals as (name, GLSL) in evaluation order, the final GLSL expression):
    every operation node used more than once in the tree's DAG gets a local.

    ``bounds``: an upper bound of |x|, |y|, |z| and |t| wherever the code will run
    (the model's vertices, the front end's time loop).  Each node then carries a
    bound (numeric.bound, as the engine's evaluator does), and a product or
    quotient bounded within numeric.SAFE_BOUND is written without its saturation,
    which cannot change its value there (UNSATURATED_HELPERS).

    ``given``: GLSL names of values computed elsewhere (``split``), each with the
    subtree it holds; wherever that subtree occurs it is read from the name, and
    what lies under it is not written."""
    ids: dict[tuple, int] = {}
    keys: list[tuple] = []
    root = _hash_cons(tree, ids, keys)
    names: dict[int, str] = {}
    for name, subtree in (given or {}).items():
        ident = _hash_cons(subtree, ids, keys, insert=False)
        if ident is not None:
            names[ident] = name
    # Uses count only what is written: nothing under a given node.
    uses = [0] * len(keys)
    written = [False] * len(keys)
    written[root] = True
    for ident in range(len(keys) - 1, -1, -1):  # parents after children: walk down
        key = keys[ident]
        if not written[ident] or ident in names or key[0] in ("var", "const"):
            continue
        for child in key[1:]:
            uses[child] += 1
            written[child] = True
    texts: list[str] = []
    locals_: list[tuple[str, str]] = []
    limits: list[float] = []  # each node's bound of |value|, with bounds only
    for ident, key in enumerate(keys):
        if bounds is not None:
            if key[0] == "var":
                limits.append(float(bounds[key[1]]))
            elif key[0] == "const":
                limits.append(abs(key[1]))
            else:
                limits.append(numeric.bound(key[0], [limits[child] for child in key[1:]]))
        if not written[ident]:
            texts.append("")
        elif ident in names:
            texts.append(names[ident])
        elif key[0] == "var":
            texts.append(key[1])
        elif key[0] == "const":
            texts.append(literal(key[1]))
        else:
            form = None
            if bounds is not None and limits[ident] <= numeric.SAFE_BOUND:
                form = _UNSATURATED_GLSL.get(key[0])
            text = (form or PRIMITIVES[key[0]].glsl).format(*(texts[child] for child in key[1:]))
            if uses[ident] > 1 and ident != root:
                local = f"s{len(locals_)}"
                locals_.append((local, text))
                text = local
            texts.append(text)
    return locals_, texts[root]


def scalar_functions(genome: Genome, bounds: Mapping[str, float] | None = None) -> str:
    """The helpers and one ``float sb_fN(float x, float y, float z, float t)`` per tree
    (``bounds``: see ``shared_expression``).

    Scalar code only, so it is HLSL as it stands: hlsl.py builds Unity's and Unreal's
    snippets from this same text.
    """
    helpers = GLSL_HELPERS + (UNSATURATED_HELPERS if bounds is not None else "")
    lines = [helpers.rstrip("\n")]
    for index, tree in enumerate(genome.trees):
        lines.append(tree_function(f"sb_f{index}", tree, bounds))
    return "\n".join(lines)


def displacement_value(genome: Genome, vector: str = "vec3", splat: str = "vec3({})") -> str:
    """The mode's displacement at p (normal n, time t) from the sb_fN, in a shader
    language whose 3-vector type is ``vector`` and that spreads a scalar over one as
    ``splat`` formats it (HLSL: ``float3``, ``{}.xxx``)."""
    calls = [f"sb_f{k}(p.x, p.y, p.z, t)" for k in range(len(genome.trees))]
    if genome.mode == "axes":
        return f"{vector}({', '.join(calls)})"
    if genome.mode == "normal":
        return f"{calls[0]} * n"
    return splat.format(calls[0])


def displacement_body(genome: Genome, vector: str = "vec3", splat: str = "vec3({})") -> str:
    """``sb_finite`` and ``sb_displacement`` (amplitude, non-finite -> 0, per-component
    clamp), the contract every target shares; GLSL, or HLSL with its vector words."""
    return (
        "float sb_finite(float v) { return (isnan(v) || isinf(v)) ? 0.0 : v; }\n"
        # Parameter names must not repeat a uniform's: Godot 4 rejects a function
        # parameter that shadows a uniform ("Redefinition of 'amplitude'").
        f"{vector} sb_displacement({vector} p, {vector} n, float t, float sb_amplitude, float sb_limit) {{\n"
        f"  {vector} d = sb_amplitude * {displacement_value(genome, vector, splat)};\n"
        f"  d = {vector}(sb_finite(d.x), sb_finite(d.y), sb_finite(d.z));\n"
        "  return clamp(d, -sb_limit, sb_limit);\n"
        "}"
    )


def displacement_function(genome: Genome, bounds: Mapping[str, float] | None = None) -> str:
    """GLSL helpers plus ``sb_displacement`` for ``genome`` (shared by all targets)."""
    return scalar_functions(genome, bounds) + "\n" + displacement_body(genome) + "\n"


def three_snippet(genome: Genome, bounds: Mapping[str, float] | None = None) -> str:
    """Declarations to put before three.js's ``void main()`` (see THREE_INJECTION).
    ``bounds`` (x, y, z, t; see ``shared_expression``) only where the code runs
    within them: the app's grid, on its model and time loop, not an export."""
    return _UNIFORM_DECLARATIONS + displacement_function(genome, bounds)


# --- the grid's split: what does not move with time, once per vertex ------------------
#
# Most of a bred tree does not depend on t (80-90 % of the operations of the nine
# after 30 picks): e.g. sin(x * floor(y)) * cos(t).  The grid computes those parts
# once per vertex and nine, in a transform-feedback pass over the model's positions
# (web/src/rendering/prepass.ts), and its per-frame shader reads them from one vec4
# attribute instead of computing them again for every vertex of every frame.

STATIC_ATTRIBUTE = "sbStatic"
STATIC_CAPACITY = 4  # one vec4 attribute; the nine after 30 picks rarely have more than 2


@dataclass(frozen=True)
class Split:
    """A genome's grid shaders split at time.  ``terms``: the time-free subtrees, the
    components of STATIC_ATTRIBUTE in order; ``static_functions``: one
    ``float sb_sK(float x, float y, float z, float t)`` per term; ``frame_functions``:
    the genome's ``sb_fN``, reading the terms from STATIC_ATTRIBUTE (both without the
    helpers, GLSL_HELPERS and UNSATURATED_HELPERS)."""

    genome: Genome
    terms: tuple[Tree, ...]
    static_functions: str
    frame_functions: str

    @property
    def prepass(self) -> str:
        """A GLSL ES 3.00 vertex shader computing the terms from ``in vec3 position``
        into ``out vec4`` STATIC_ATTRIBUTE, for transform feedback."""
        return (
            "#version 300 es\n"
            "// shapebreeder: the time-free parts of a displacement, once per vertex (transform feedback).\n"
            "precision highp float;\n"
            "in vec3 position;\n"
            f"out vec4 {STATIC_ATTRIBUTE};\n"
            f"{SPLIT_HELPERS}{self.static_functions}\n"
            "void main() {\n"
            f"  {STATIC_ATTRIBUTE} = {self.static_vector('position')};\n"
            "  gl_Position = vec4(0.0, 0.0, 0.0, 1.0);\n"
            "  gl_PointSize = 1.0;\n"
            "}\n"
        )

    def static_vector(self, point: str) -> str:
        """The GLSL vec4 of the terms at the vec3 ``point`` (unused components 0)."""
        calls = [f"sb_s{k}({point}.x, {point}.y, {point}.z, 0.0)" for k in range(len(self.terms))]
        return f"vec4({', '.join(calls + ['0.0'] * (4 - len(calls)))})"

    @property
    def snippet(self) -> str:
        """three_snippet's declarations, reading the terms from ``in vec4`` STATIC_ATTRIBUTE."""
        return (f"{_UNIFORM_DECLARATIONS}in vec4 {STATIC_ATTRIBUTE};\n{SPLIT_HELPERS}{self.frame_functions}\n"
                f"{displacement_body(self.genome)}\n")


SPLIT_HELPERS = GLSL_HELPERS + UNSATURATED_HELPERS


def static_terms(genome: Genome, capacity: int = STATIC_CAPACITY) -> list[Tree]:
    """The largest time-free operation subtrees of ``genome`` that are not inside a
    larger one (each distinct once), at most ``capacity``, largest first."""
    ids: dict[tuple, int] = {}  # one structure table for all trees: a part two trees share is one
    found: dict[int, tuple[int, int, Tree]] = {}  # id -> (-size, first seen, subtree)
    for tree in genome.trees:
        # Post-order: (id, timed, size) of each node, children before parents.
        facts: list[tuple[int, bool, int]] = []
        for node in _post_order(tree):
            if not isinstance(node, list):
                key: tuple = ("var", node) if isinstance(node, str) else ("const", float(node))
                facts.append((ids.setdefault(key, len(ids)), node == "t", 0))
                continue
            arity = len(node) - 1
            children = facts[-arity:]
            del facts[-arity:]
            timed = any(child[1] for child in children)
            if timed:
                for (ident, child_timed, size), child in zip(children, node[1:]):
                    if not child_timed and isinstance(child, list) and ident not in found:
                        found[ident] = (-size, len(found), child)
            key = (node[0], *(child[0] for child in children))
            facts.append((ids.setdefault(key, len(ids)), timed, 1 + sum(child[2] for child in children)))
        ident, timed, size = facts[0]
        if not timed and isinstance(tree, list) and ident not in found:
            found[ident] = (-size, len(found), tree)
    return [entry[2] for entry in sorted(found.values(), key=lambda entry: entry[:2])[:capacity]]


def split(genome: Genome, bounds: Mapping[str, float]) -> Split | None:
    """The grid's split of ``genome`` (see STATIC_ATTRIBUTE), or None when every
    operation depends on time.  ``bounds`` as for three_snippet: the grid's."""
    terms = static_terms(genome)
    if not terms:
        return None
    given = {f"{STATIC_ATTRIBUTE}.{'xyzw'[k]}": term for k, term in enumerate(terms)}
    return Split(
        genome, tuple(terms),
        "\n".join(tree_function(f"sb_s{k}", term, bounds) for k, term in enumerate(terms)),
        "\n".join(tree_function(f"sb_f{k}", tree, bounds, given) for k, tree in enumerate(genome.trees)),
    )  # fmt: skip


def three_export(genome: Genome) -> str:
    """A self-contained JavaScript snippet that applies ``genome`` to a three.js material."""
    declarations = three_snippet(genome).replace("\\", "\\\\").replace("`", "\\`")
    defaults = ", ".join(f"{name}: {{ value: {value!r} }}" for name, value in THREE_UNIFORMS.items())
    return f"""\
// shapebreeder perturbation for three.js: material.onBeforeCompile = applyPerturbation;
// Positions are in shapebreeder units (model centred, largest extent 10).
// Animate with material.userData.shader.uniforms.sbTime.value = seconds.
const declarations = `
{declarations}`;
export function applyPerturbation(shader) {{
  Object.assign(shader.uniforms, {{ {defaults} }});
  shader.vertexShader = shader.vertexShader
    .replace('void main() {{', declarations + '\\nvoid main() {{')
    .replace('#include <begin_vertex>', '#include <begin_vertex>\\n{THREE_INJECTION}');
  this.userData.shader = shader;
}}
"""


def standalone_vertex_shader(genome: Genome) -> str:
    """A complete GLSL ES 3.00 vertex shader (WebGL2 / OpenGL ES 3)."""
    return f"""\
#version 300 es
// shapebreeder perturbation, standalone.  (position - model_centre) * model_scale
// converts model units to shapebreeder units (model centred, largest extent 10).
precision highp float;
in vec3 position;
in vec3 normal;
uniform mat4 modelViewMatrix;
uniform mat4 projectionMatrix;
uniform mat3 normalMatrix;
uniform float time;
uniform float amplitude;
uniform float max_displacement;
uniform float model_scale;
uniform vec3 model_centre;
out vec3 vViewPosition;
out vec3 vNormal;
{displacement_function(genome)}
void main() {{
  vec3 p = position + sb_displacement((position - model_centre) * model_scale, normal, time, amplitude,
                                     max_displacement) / model_scale;
  vec4 mvPosition = modelViewMatrix * vec4(p, 1.0);
  vViewPosition = -mvPosition.xyz;
  vNormal = normalize(normalMatrix * normal);
  gl_Position = projectionMatrix * mvPosition;
}}
"""


def godot_shader(genome: Genome) -> str:
    """A Godot 4 spatial ``.gdshader`` applying the perturbation in vertex()."""
    return f"""\
shader_type spatial;
// shapebreeder perturbation for Godot 4.  (VERTEX - model_centre) * model_scale
// converts model units to shapebreeder units (model centred, largest extent 10).  Normals are not
// recomputed: use a flat-shaded material or recompute in fragment().
uniform float amplitude = 1.0;
uniform float max_displacement = {literal(DEFAULT_MAX_DISPLACEMENT)};
uniform float model_scale = 1.0;
uniform vec3 model_centre = vec3(0.0);
uniform float time_scale = 1.0;
{displacement_function(genome)}
void vertex() {{
  VERTEX += sb_displacement((VERTEX - model_centre) * model_scale, NORMAL, TIME * time_scale, amplitude,
                            max_displacement) / model_scale;
}}
"""


# What counts as one operation in emitted code: a call, or an arithmetic operator
# (a sign that is part of a literal, "(-0.5)" or "1e-07", is not one).
_NUMBER = re.compile(r"(?<![A-Za-z_0-9])(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_OPERATION = re.compile(r"[A-Za-z_][A-Za-z_0-9]*\(|[+*/]|-(?![0-9.])")
_FUNCTION = re.compile(r"float sb_f[0-9]+\(float x, float y, float z, float t\) \{(.*?)\}", re.S)


def operations(code: str) -> int:
    """Operations per vertex in the per-tree functions of ``code`` (GLSL text
    from this module): calls and arithmetic operators, each counted once."""
    total = 0
    for body in _FUNCTION.findall(code):
        total += len(_OPERATION.findall(_NUMBER.sub("0", body)))
    return total


TARGETS = {"three": three_export, "glsl": standalone_vertex_shader, "godot": godot_shader}


def with_model_units(code: str, centre: tuple[float, float, float], scale: float) -> str:
    """A GLSL ES or Godot shader with one model's ``model_scale`` and ``model_centre``
    said in a comment after its first line (GLSL's #version must come first)."""
    first, rest = code.split("\n", 1)
    values = ", ".join(literal(v) for v in centre)
    return f"{first}\n// For this model: model_scale = {literal(scale)}, model_centre = vec3({values}).\n{rest}"
