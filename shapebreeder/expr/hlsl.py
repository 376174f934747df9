"""Tree -> HLSL for game engines: a Unity Shader Graph Custom Function file and an Unreal
Custom node body for World Position Offset.

Both are built from the scalar functions glsl.py emits (helpers and one
``float sb_fN(float x, float y, float z, float t)`` per tree), so a change there (common
subexpressions, a new primitive) reaches the engines too; ``to_hlsl`` renames the few
GLSL words HLSL spells differently and refuses any word it does not know.  Both
snippets carry:

- the time remap: engine seconds -> the front end's loop, t = -10..10 at 1x, starting at 0;
- the model's normalisation: object position -> shapebreeder units (centre the bounding
  box, scale its largest extent to 10), and back for the offset;
- a note to enlarge the bounds, since the displaced mesh leaves its rest bounds.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from . import glsl
from .numeric import DEFAULT_MAX_DISPLACEMENT
from .tree import Genome

# GLSL -> HLSL for the words glsl.py's scalar code may use; the rest are the same in both.
_RENAMES = {"vec2": "float2", "vec3": "float3", "vec4": "float4", "fract": "frac", "mix": "lerp",
            "inversesqrt": "rsqrt", "atan": "atan2"}
COMMON_WORDS = frozenset({"float", "return", "abs", "clamp", "log", "sqrt", "ceil", "floor", "sin", "cos", "exp",
                          "pow", "min", "max", "sign", "isnan", "isinf"})
_WORD = re.compile(r"[A-Za-z_][A-Za-z_0-9]*")
_DECLARED = re.compile(r"\bfloat\s+([A-Za-z_][A-Za-z_0-9]*)")  # functions, parameters, locals


@dataclass(frozen=True)
class Normalisation:
    """How a model's object position becomes shapebreeder units: ``(p - centre) * scale``."""

    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 1.0


def to_hlsl(code: str) -> str:
    """glsl.py's scalar GLSL as HLSL; ValueError on a word neither list knows (so a new GLSL
    built-in cannot slip through untranslated)."""
    declared = set(_DECLARED.findall(code))

    def rename(match: re.Match) -> str:
        word = match.group(0)
        if word in _RENAMES:
            return _RENAMES[word]
        if word in COMMON_WORDS or word in declared:
            return word
        raise ValueError(f"no HLSL spelling known for GLSL {word!r}")

    # Numbers' exponents (1.0e-06) are not words: mask them before renaming.
    masked = re.sub(r"(?<=[0-9.])e(?=[+-]?[0-9])", "\0", code)
    return _WORD.sub(rename, masked).replace("\0", "e")


def _num(value: float) -> str:
    return glsl.literal(float(value))


def _displacement(genome: Genome) -> str:
    """HLSL ``sb_displacement``: the same contract as glsl.py's (amplitude, per-component
    clamp, non-finite -> 0), from the same text with HLSL's vector words."""
    return (
        f"{to_hlsl(glsl.scalar_functions(genome))}\n"
        f"{glsl.displacement_body(genome, 'float3', '{}.xxx')}\n"
        "// The front end's loop: t runs -10..10 at one unit per second, starting at 0.\n"
        "float sb_loop_time(float seconds) { return -10.0 + 20.0 * frac((seconds + 10.0) / 20.0); }\n"
    )


def _constants(norm: Normalisation, prefix: str) -> str:
    cx, cy, cz = (_num(v) for v in norm.centre)
    return (
        f"{prefix}static const float3 SB_CENTRE = float3({cx}, {cy}, {cz});\n"
        f"{prefix}static const float SB_SCALE = {_num(norm.scale)};\n"
        f"{prefix}static const float SB_AMPLITUDE = 1.0;\n"
        f"{prefix}static const float SB_LIMIT = {_num(DEFAULT_MAX_DISPLACEMENT)};\n"
    )


def unity_custom_function(genome: Genome, norm: Normalisation = Normalisation()) -> str:
    """A Shader Graph Custom Function file (Type File, Name ShapebreederPerturbation)."""
    reach = DEFAULT_MAX_DISPLACEMENT / norm.scale
    return f"""\
// shapebreeder perturbation for Unity Shader Graph (URP/HDRP): a Custom Function node,
// Type File, this file, Name ShapebreederPerturbation, Precision Float.
//   inputs:  PositionOS (Vector3) <- Position node, Object space
//            NormalOS   (Vector3) <- Normal Vector node, Object space
//            Time       (Float)   <- Time node, Time
//   outputs: PositionOut (Vector3) -> Vertex Position;  NormalOut (Vector3) -> Vertex Normal
// SB_CENTRE and SB_SCALE turn this model's object position into shapebreeder units
// (bounding box centred, largest extent 10), as the grid did; they assume the model was
// imported without rescaling or mirroring (for an importer that mirrors X, such as glTFast,
// negate PositionOS.x on the way in and PositionOut.x and NormalOut.x on the way out).
// Enlarge the mesh bounds (Mesh.bounds, or the renderer's local bounds) by up to
// {_num(reach)} object units on every side, or Unity culls the model while it is displaced.
#ifndef SHAPEBREEDER_PERTURBATION_INCLUDED
#define SHAPEBREEDER_PERTURBATION_INCLUDED
{_constants(norm, "")}{_displacement(genome)}
void ShapebreederPerturbation_float(float3 PositionOS, float3 NormalOS, float Time,
                                    out float3 PositionOut, out float3 NormalOut) {{
  float t = sb_loop_time(Time);
  float3 p = (PositionOS - SB_CENTRE) * SB_SCALE;
  float3 d = sb_displacement(p, NormalOS, t, SB_AMPLITUDE, SB_LIMIT);
  PositionOut = PositionOS + d / SB_SCALE;
  // Normals rebuilt from the displacement's differences: move two nearby points in the
  // surface's tangent plane and take the cross product of the displaced edges.
  float3 n = normalize(NormalOS);
  float3 tangent = normalize(cross(n, abs(n.y) < 0.99 ? float3(0.0, 1.0, 0.0) : float3(1.0, 0.0, 0.0)));
  float3 bitangent = cross(n, tangent);
  const float h = 0.01;
  float3 pu = p + tangent * h;
  float3 pv = p + bitangent * h;
  float3 edgeU = pu + sb_displacement(pu, NormalOS, t, SB_AMPLITUDE, SB_LIMIT) - (p + d);
  float3 edgeV = pv + sb_displacement(pv, NormalOS, t, SB_AMPLITUDE, SB_LIMIT) - (p + d);
  float3 rebuilt = cross(edgeU, edgeV);  // tangent x bitangent = n, so a flat surface keeps its normal
  NormalOut = dot(rebuilt, rebuilt) > 1e-20 ? normalize(rebuilt) : n;
}}
void ShapebreederPerturbation_half(half3 PositionOS, half3 NormalOS, half Time,
                                   out half3 PositionOut, out half3 NormalOut) {{
  float3 position, normal;
  ShapebreederPerturbation_float(PositionOS, NormalOS, Time, position, normal);
  PositionOut = position;
  NormalOut = normal;
}}
#endif
"""


UNREAL_FUNCTIONS = "SBPerturbation"


def unreal_custom_node(genome: Genome, norm: Normalisation = Normalisation()) -> str:
    """The body of an Unreal material Custom node whose output goes to World Position Offset.

    A Custom node's code is the body of one function, so the helpers live as methods of a
    local struct (the usual way to give a Custom node functions of its own).
    """
    reach = DEFAULT_MAX_DISPLACEMENT / norm.scale * 100.0
    functions = "\n".join("  " + line if line else line for line in _displacement(genome).splitlines())
    cx, cy, cz = (_num(v) for v in norm.centre)
    return f"""\
// shapebreeder perturbation for Unreal Engine: the Code of a material Custom node.
//   Output Type: CMOT Float 3, wired into World Position Offset.
//   Inputs: LocalPosition <- Local Position node, "Excluding Material Shader Offsets"
//             (the pre-offset position: the perturbation is evaluated where the vertex was)
//           LocalNormal <- VertexNormalWS through Transform Vector (World to Local)
//           Time <- Time node
// Unreal is Z up in centimetres; shapebreeder is Y up in the model's units (glTF metres).
// The model's normalisation (centre and scale: bounding box centred, largest extent 10)
// assumes it was imported from glTF or FBX at scale 1 (1 unit = 1 m = 100 cm).
// Enlarge the bounds: on the mesh, Positive and Negative Bounds Extension of about
// {_num(reach)} cm, or the model is culled while it is displaced.
struct {UNREAL_FUNCTIONS} {{
{functions}
  float3 Centre() {{ return float3({cx}, {cy}, {cz}); }}
  float Scale() {{ return {_num(norm.scale)}; }}
  // Unreal local (X, Y, Z up, cm) <-> shapebreeder (x, y up, z, metres): swap Y and Z.
  float3 LocalOffset(float3 local, float3 normal, float seconds) {{
    float3 p = (local.xzy / 100.0 - Centre()) * Scale();
    float3 d = sb_displacement(p, normalize(normal.xzy), sb_loop_time(seconds), 1.0, {_num(DEFAULT_MAX_DISPLACEMENT)});
    return d.xzy / Scale() * 100.0;
  }}
}};
{UNREAL_FUNCTIONS} sb;
return TransformLocalVectorToWorld(Parameters, sb.LocalOffset(LocalPosition, LocalNormal, Time));
"""
