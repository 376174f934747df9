"""Unity and Unreal snippets: HLSL that glslangValidator's HLSL front end compiles, with the
time remap and the model's normalisation, built from glsl.py's scalar functions."""

import re
import subprocess

import pytest

from shapebreeder.expr import glsl, hlsl, validate_genome

from consumers import need

GENOMES = [
    {"mode": "uniform", "trees": [["sin", ["mul", "y", "t"]]]},
    {"mode": "axes", "trees": [["div", "x", ["log", "z"]], ["sqrt", ["cos", "t"]], ["ceil", ["neg", ["floor", "y"]]]]},
    {"mode": "normal", "trees": [["mul", ["sin", ["add", "x", "t"]], ["sin", ["add", "x", "t"]]]]},
    {"mode": "uniform", "trees": [-0.5]},
]
NORM = hlsl.Normalisation((0.25, -1.5, 3.0), 0.8)

UNITY_WRAPPER = """\
#include "perturbation.hlsl"
float4 main(float3 pos : POSITION, float3 nrm : NORMAL) : SV_Position {
  float3 p, n;
  ShapebreederPerturbation_float(pos, nrm, 1.5, p, n);
  half3 hp, hn;
  ShapebreederPerturbation_half((half3)pos, (half3)nrm, (half)1.5, hp, hn);
  return float4(p + n + hp + hn, 1.0);
}
"""
# What Unreal wraps a Custom node's code in, reduced to what the code uses.
UNREAL_WRAPPER = """\
struct FMaterialVertexParameters {{ float3 WorldPosition; }};
float3 TransformLocalVectorToWorld(FMaterialVertexParameters Parameters, float3 v) {{ return v * 2.0; }}
{struct}
float3 CustomExpression0(FMaterialVertexParameters Parameters, float3 LocalPosition, float3 LocalNormal, float Time) {{
{body}
}}
float4 main(float3 pos : POSITION, float3 nrm : NORMAL) : SV_Position {{
  FMaterialVertexParameters P;
  P.WorldPosition = pos;
  return float4(CustomExpression0(P, pos, nrm, 2.0), 1.0);
}}
"""


def compile_hlsl(folder, name, text, extra=None):
    for file_name, content in (extra or {}).items():
        (folder / file_name).write_text(content)
    source = folder / name
    source.write_text(text)
    return subprocess.run([need("glslangValidator"), "-D", "-V", "-S", "vert", "-e", "main", "-o",
                           str(folder / "out.spv"), str(source)], capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("genome", GENOMES, ids=lambda g: g["mode"] + str(len(str(g))))
def test_unity_custom_function_compiles(tmp_path, genome):
    code = hlsl.unity_custom_function(validate_genome(genome), NORM)
    assert "void ShapebreederPerturbation_float(float3 PositionOS, float3 NormalOS, float Time, " \
           "out float3 PositionOut, out float3 NormalOut)" in " ".join(code.split())
    done = compile_hlsl(tmp_path, "wrapper.hlsl", UNITY_WRAPPER, {"perturbation.hlsl": code})
    assert done.returncode == 0, done.stdout + done.stderr + code


@pytest.mark.parametrize("genome", GENOMES, ids=lambda g: g["mode"] + str(len(str(g))))
def test_unreal_custom_node_compiles(tmp_path, genome):
    code = hlsl.unreal_custom_node(validate_genome(genome), NORM)
    # glslang's HLSL front end reports a struct declared inside a function whose methods call
    # each other as recursion (DXC, Unreal's compiler, takes it); check the struct at file scope.
    struct, _, body = code.rpartition("};\n")
    done = compile_hlsl(tmp_path, "wrapper.hlsl", UNREAL_WRAPPER.format(struct=struct + "};", body=body))
    assert done.returncode == 0, done.stdout + done.stderr + code
    assert body.strip().startswith("SBPerturbation sb;") and "return TransformLocalVectorToWorld(Parameters," in body


def test_the_compiler_check_can_fail(tmp_path):
    broken = hlsl.unity_custom_function(validate_genome(GENOMES[0]), NORM).replace("float3 d =", "float3 d ==")
    assert compile_hlsl(tmp_path, "wrapper.hlsl", UNITY_WRAPPER, {"perturbation.hlsl": broken}).returncode != 0


def test_both_carry_the_time_remap_normalisation_and_bounds_note():
    genome = validate_genome(GENOMES[1])
    unity, unreal = hlsl.unity_custom_function(genome, NORM), hlsl.unreal_custom_node(genome, NORM)
    for code in (unity, unreal):
        assert "sb_loop_time" in code and "float3(0.25, (-1.5), 3.0)" in code and "0.8" in code
        assert "Bounds" in code or "bounds" in code
        # The same per-tree functions as every GLSL target (so glsl.py's work reaches the engines).
        for line in glsl.scalar_functions(genome).splitlines():
            assert line.strip() in code
    assert "xzy" in unreal and "100.0" in unreal  # Z up, centimetres


def test_loop_time_matches_the_front_end_clock():
    # sb_loop_time(s) = -10 + 20 * frac((s + 10) / 20): 0 at start, 9.5 after 9.5 s, -10 after 10 s.
    def loop(seconds):
        value = (seconds + 10.0) / 20.0
        return -10.0 + 20.0 * (value - __import__("math").floor(value))

    assert [loop(s) for s in (0.0, 9.5, 10.0, 29.0)] == [0.0, 9.5, -10.0, 9.0]
    assert "-10.0 + 20.0 * frac((seconds + 10.0) / 20.0)" in hlsl.unity_custom_function(validate_genome(GENOMES[0]))


def test_unknown_glsl_words_are_refused():
    assert hlsl.to_hlsl("float f(float a) { return fract(a) + 1.0e-06; }") == \
        "float f(float a) { return frac(a) + 1.0e-06; }"
    with pytest.raises(ValueError, match="textureLod"):
        hlsl.to_hlsl("float f(float a) { return textureLod(a); }")
    assert not re.search(r"\bvec[234]\b", hlsl.unity_custom_function(validate_genome(GENOMES[1])))


def test_unity_normal_rebuild_keeps_the_outside_out():
    """The snippet's tangent frame, transcribed: with no displacement the rebuilt normal is
    the normal itself (not its opposite); a shear tilts it the way the surface tilts."""
    code = hlsl.unity_custom_function(validate_genome(GENOMES[0]))
    assert "cross(n, abs(n.y) < 0.99 ? float3(0.0, 1.0, 0.0) : float3(1.0, 0.0, 0.0))" in code
    assert "float3 bitangent = cross(n, tangent);" in code and "float3 rebuilt = cross(edgeU, edgeV);" in code
    import numpy as np

    def rebuilt(n, displacement, p=np.zeros(3), h=0.01):
        n = n / np.linalg.norm(n)
        up = np.array([0.0, 1.0, 0.0]) if abs(n[1]) < 0.99 else np.array([1.0, 0.0, 0.0])
        tangent = np.cross(n, up) / np.linalg.norm(np.cross(n, up))
        bitangent = np.cross(n, tangent)
        d = displacement(p)
        edge_u = p + tangent * h + displacement(p + tangent * h) - (p + d)
        edge_v = p + bitangent * h + displacement(p + bitangent * h) - (p + d)
        out = np.cross(edge_u, edge_v)
        return out / np.linalg.norm(out)

    for n in (np.array([0.0, 0.0, 1.0]), np.array([0.3, 0.5, 0.8]), np.array([0.0, 1.0, 0.0])):
        np.testing.assert_allclose(rebuilt(n, lambda p: np.zeros(3)), n / np.linalg.norm(n), atol=1e-9)
    # The plane z = 0 (normal +z) sheared to z = 0.5 x: its normal is (-0.5, 0, 1) normalised.
    sheared = rebuilt(np.array([0.0, 0.0, 1.0]), lambda p: np.array([0.0, 0.0, 0.5 * p[0]]))
    np.testing.assert_allclose(sheared, np.array([-0.5, 0.0, 1.0]) / np.sqrt(1.25), atol=1e-9)
