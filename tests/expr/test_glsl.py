"""GLSL: golden expression text, and every emitted shader compiles (glslangValidator).

Debian's glslangValidator (package glslang-tools) is required: missing, these tests
fail, never skip.  Shaders are validated in batches, many files per process and
two processes at a time (the machine has two cores), so hundreds take seconds.
"""

from __future__ import annotations

import random
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

from shapebreeder.expr import glsl, validate_genome
from shapebreeder.expr.parse import parse
from shapebreeder.expr.primitives import PRIMITIVES, VARIABLES
from shapebreeder.expr.tree import MAX_CONSTANT, MAX_DEPTH, MAX_NODES, MODES, Genome, size
from strategies import random_genome, trees

GLSLANG = "/usr/bin/glslangValidator"
FILES_PER_PROCESS = 150

# The paper's Figure 7.
FIGURE_7 = ["sin(x)", "sin(x) * sin(y)", "ceil(y)", "sin(cos(z − y))", "sin(y)", "sin(y * time)", "x / (x + z)", "x / z"]


def figure_7_genomes() -> dict[str, Genome]:
    """Every Figure 7 example in every mode (axes: three consecutive examples)."""
    examples = [parse(text) for text in FIGURE_7]
    out = {}
    for i, text in enumerate(FIGURE_7):
        out[f"fig7-{i}-uniform"] = Genome("uniform", (examples[i],))
        out[f"fig7-{i}-normal"] = Genome("normal", (examples[i],))
        out[f"fig7-{i}-axes"] = Genome("axes", tuple(examples[(i + k) % len(examples)] for k in range(3)))
    return out


def edge_genomes() -> dict[str, Genome]:
    """Trees at the limits: deepest, largest, extreme and odd constants."""
    deepest = "x"
    for k in range(MAX_DEPTH):
        deepest = [("sin", "neg", "sqrt", "log", "floor", "ceil", "cos")[k % 7], deepest]
    largest = balanced(MAX_NODES)
    constants = [MAX_CONSTANT, -MAX_CONSTANT, 0.0, -0.0, 5e-324, 1e-45, -1e-3, 3.0, 123456.789, 0.1]
    trees_ = {"deepest": deepest, "largest": largest}
    for i, value in enumerate(constants):
        trees_[f"constant-{i}"] = ["add", ["mul", value, "x"], ["div", value, "t"]]
    out = {name: validate_genome({"mode": "uniform", "trees": [tree]}) for name, tree in trees_.items()}
    assert size(out["largest"].trees[0]) == MAX_NODES
    return out


def balanced(nodes: int, k: int = 0):
    """A tree of exactly ``nodes`` nodes, height about log2(nodes), mixing primitives."""
    if nodes == 1:
        return VARIABLES[k % len(VARIABLES)]
    if nodes == 2:
        return [("sin", "log", "floor", "sqrt")[k % 4], VARIABLES[k % len(VARIABLES)]]
    left = (nodes - 1) // 2
    return [("add", "mul", "sub", "div")[k % 4], balanced(left, k + 1), balanced(nodes - 1 - left, k + 2)]


def random_genomes(count: int = 300, seed: int = 7) -> dict[str, Genome]:
    rng = random.Random(seed)
    modes = sorted(MODES)
    return {f"random-{i}": random_genome(rng, modes[i % len(modes)], max_depth=7) for i in range(count)}


def shared_genomes(count: int = 60, seed: int = 11) -> dict[str, Genome]:
    """Trees that repeat subtrees (as additive steps make them): locals in the shader."""
    rng = random.Random(seed)
    out = {}
    for i in range(count):
        inner = random_genome(rng, "uniform", max_depth=3).trees[0]
        other = random_genome(rng, "uniform", max_depth=3).trees[0]
        tree = ["add", inner, ["mul", 0.3, ["mul", ["sin", inner], ["add", inner, other]]]]
        modes = sorted(MODES)
        mode = modes[i % len(modes)]
        out[f"shared-{i}"] = Genome(mode, (tree,) * MODES[mode])
    return out


ALL_GENOMES = {**figure_7_genomes(), **edge_genomes(), **random_genomes(), **shared_genomes()}


# --- glslangValidator ------------------------------------------------------------


@pytest.fixture(scope="session")
def glslang() -> str:
    path = shutil.which("glslangValidator") or (GLSLANG if Path(GLSLANG).exists() else None)
    if path is None:
        pytest.fail(
            "glslangValidator is missing: apt-get install -y glslang-tools "
            "(these tests fail rather than skip, so a broken shader can never pass unnoticed)"
        )
    return path


def compile_errors(glslang: str, folder: Path, sources: dict[str, str]) -> dict[str, str]:
    """Validate each source as its own vertex shader; {name: error text} of those that fail."""
    paths = {}
    for name, source in sources.items():
        path = folder / f"{name}.vert"
        path.write_text(source)
        paths[str(path)] = name
    chunks = [list(paths)[i : i + FILES_PER_PROCESS] for i in range(0, len(paths), FILES_PER_PROCESS)]

    def run(chunk: list[str]) -> tuple[list[str], subprocess.CompletedProcess]:
        return chunk, subprocess.run([glslang, *chunk], capture_output=True, text=True, timeout=120)

    errors: dict[str, list[str]] = {}
    with ThreadPoolExecutor(max_workers=2) as pool:
        for chunk, result in pool.map(run, chunks):
            # glslangValidator prints each file's name on a line of its own, then its messages.
            current = None
            for line in (result.stdout + result.stderr).splitlines():
                if line.strip() in paths:
                    current = paths[line.strip()]
                elif current and ("ERROR" in line or "error" in line):
                    errors.setdefault(current, []).append(line)
            if result.returncode != 0 and not any(paths[p] in errors for p in chunk):
                raise AssertionError(f"glslangValidator failed without naming a file:\n{result.stdout}{result.stderr}")
    return {name: "\n".join(lines) for name, lines in errors.items()}


def assert_all_compile(glslang, folder, sources):
    errors = compile_errors(glslang, folder, sources)
    if errors:
        name, error = next(iter(errors.items()))
        raise AssertionError(f"{len(errors)} of {len(sources)} shaders fail; first, {name}:\n{error}\n\n{sources[name]}")


def test_the_validator_catches_a_broken_shader(glslang, tmp_path):
    good = glsl.standalone_vertex_shader(Genome("uniform", ("x",)))
    errors = compile_errors(glslang, tmp_path, {"good": good, "bad": good.replace("return", "retrun", 1)})
    assert list(errors) == ["bad"]


# --- the three targets ---------------------------------------------------------------


def three_harness(genome: Genome, bounds=None, snippet: str | None = None) -> str:
    """What three.js builds from a material with our onBeforeCompile hook, reduced to
    the names the hook relies on (three's prefix declares position and normal;
    beginnormal_vertex and begin_vertex declare objectNormal and transformed)."""
    return f"""\
#version 300 es
precision highp float;
uniform mat4 modelViewMatrix;
uniform mat4 projectionMatrix;
in vec3 position;
in vec3 normal;
{snippet or glsl.three_snippet(genome, bounds)}
void main() {{
  vec3 objectNormal = vec3(normal);
  vec3 transformed = vec3(position);
  {glsl.THREE_INJECTION}
  gl_Position = projectionMatrix * modelViewMatrix * vec4(transformed, 1.0);
}}
"""


GODOT_BUILTINS = ("VERTEX", "NORMAL", "TIME")


def godot_harness(shader: str) -> str:
    """A Godot 4 spatial shader as GLSL ES 3.00: its built-ins declared, uniform
    initialisers dropped (GLSL ES refuses them), vertex() called from main()."""
    first, _, body = shader.partition("\n")
    assert first == "shader_type spatial;"
    body = re.sub(r"^(uniform\s+\w+\s+\w+)\s*=\s*[^;]+;", r"\1;", body, flags=re.MULTILINE)
    return (
        "#version 300 es\nprecision highp float;\n"
        "uniform float TIME;\nvec3 VERTEX;\nvec3 NORMAL;\n"
        f"{body}\n"
        "void main() { vertex(); gl_Position = vec4(VERTEX, 1.0); }\n"
    )


def godot_problems(shader: str) -> list[str]:
    """Godot rules glslang cannot check."""
    problems = []
    uniforms = set(re.findall(r"^uniform\s+\w+\s+(\w+)", shader, flags=re.MULTILINE))
    for match in re.finditer(r"^\w+\s+(\w+)\s*\(([^)]*)\)\s*\{(.*)$", shader, flags=re.MULTILINE):
        function, parameters, rest = match.groups()
        names = {p.split()[-1] for p in parameters.split(",") if p.strip()}
        # Godot 4 rejects a parameter that shadows a uniform (godotengine/godot#74817).
        if names & uniforms:
            problems.append(f"{function}: parameter(s) {sorted(names & uniforms)} shadow uniforms")
        if function != "vertex":
            body = rest if rest.rstrip().endswith("}") else shader[match.end() : shader.find("\n}", match.end())]
            used = [b for b in GODOT_BUILTINS if re.search(rf"\b{b}\b", body)]
            if used:  # built-ins exist only inside the processor functions
                problems.append(f"{function} uses {used}")
    for name, default in re.findall(r"^uniform\s+float\s+(\w+)\s*=\s*([^;]+);", shader, flags=re.MULTILINE):
        if not re.fullmatch(r"-?[0-9]+\.[0-9]*(e[-+]?[0-9]+)?", default):
            problems.append(f"uniform {name} default {default!r} is not a float literal")
    return problems


# The app's grid: products and quotients that cannot saturate on a normalised model
# over the time loop written without saturation (api/evolutions.GRID_BOUNDS).
GRID_BOUNDS = {"x": 10.0, "y": 10.0, "z": 10.0, "t": 20.0}

TARGETS = {
    "standalone": glsl.standalone_vertex_shader,
    "three": three_harness,
    "three, the grid's bounds": lambda genome: three_harness(genome, GRID_BOUNDS),
    "godot": lambda genome: godot_harness(glsl.godot_shader(genome)),
    # The grid's split (glsl.split): its per-frame snippet in three, and its prepass.
    "three, the grid's split": lambda genome: three_harness(genome, GRID_BOUNDS, split_of(genome).snippet),
    "the grid's prepass": lambda genome: split_of(genome).prepass,
}


def split_of(genome: Genome) -> glsl.Split:
    cut = glsl.split(genome, GRID_BOUNDS)
    # A genome whose every operation depends on time has no split: compile its time-free twin.
    return cut or glsl.split(validate_genome({"mode": "uniform", "trees": [parse("sin(x) * y")]}), GRID_BOUNDS)


@pytest.mark.parametrize("target", TARGETS)
def test_every_shader_compiles(target, glslang, tmp_path):
    emit = TARGETS[target]
    sources = {name: emit(genome) for name, genome in ALL_GENOMES.items()}
    assert len(sources) > 300
    assert_all_compile(glslang, tmp_path, sources)


def test_godot_shaders_keep_godot_rules():
    for name, genome in ALL_GENOMES.items():
        assert godot_problems(glsl.godot_shader(genome)) == [], name


def test_the_godot_rule_check_would_catch_shadowing():
    shader = "shader_type spatial;\nuniform float amplitude = 1.0;\nfloat f(float amplitude) { return TIME; }\n"
    assert len(godot_problems(shader)) == 2


def test_standalone_shader_declares_what_a_host_binds():
    source = glsl.standalone_vertex_shader(Genome("uniform", ("x",)))
    assert source.startswith("#version 300 es\n")
    for declaration in ["in vec3 position;", "in vec3 normal;", "uniform float time;", "uniform float amplitude;",
                        "uniform float max_displacement;", "uniform float model_scale;"]:  # fmt: skip
        assert declaration in source


def test_three_export_embeds_the_snippet_and_the_injection():
    genome = Genome("normal", (["sin", ["mul", "y", "t"]],))
    exported = glsl.three_export(genome)
    assert glsl.three_snippet(genome) in exported
    assert glsl.THREE_INJECTION in exported
    assert "export function applyPerturbation(shader)" in exported
    assert exported.count("`") == 2  # one template literal, nothing to escape in it
    assert set(glsl.THREE_UNIFORMS) <= set(re.findall(r"uniform float (\w+);", glsl.three_snippet(genome)))


def test_targets_name_every_emitter():
    genome = Genome("uniform", ("x",))
    assert set(glsl.TARGETS) == {"three", "glsl", "godot"}
    for emit in glsl.TARGETS.values():
        assert "sb_displacement" in emit(genome)


# --- golden text --------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, expression",
    [
        ("sin(x)", "sin(x)"),
        ("sin(x) * sin(y)", "sb_mul(sin(x), sin(y))"),
        ("ceil(y)", "ceil(y)"),
        ("sin(cos(z - y))", "sin(cos((z - y)))"),
        ("sin(y * time)", "sin(sb_mul(y, t))"),
        ("x / (x + z)", "sb_div(x, (x + z))"),
        ("x / z", "sb_div(x, z)"),
        ("-(-0.5)", "(-(-0.5))"),
        ("x - -0.5", "(x - (-0.5))"),
        ("sqrt(log(3))", "sqrt(abs(sb_log(3.0)))"),
        ("floor(2.5 + t) - 1e-05", "(floor((2.5 + t)) - 1e-05)"),
        ("-x * 1000000", "sb_mul((-x), 1000000.0)"),
    ],
)
def test_golden_expressions(text, expression):
    assert glsl.expression(parse(text)) == expression


@pytest.mark.parametrize(
    "value, text",
    [(3.0, "3.0"), (-0.5, "(-0.5)"), (1e-05, "1e-05"), (1e6, "1000000.0"), (-0.0, "(-0.0)"), (0.1, "0.1"), (5e-324, "5e-324")],
)
def test_literals_always_read_as_floats(value, text):
    assert glsl.literal(value) == text


GOLDEN_UNIFORM_SIN_X = """\
float sb_mul(float a, float b) { return clamp(a * b, -1.0e+20, 1.0e+20); }
float sb_div(float a, float b) { return abs(b) < 1.0e-06 ? 1.0 : clamp(a / b, -1.0e+20, 1.0e+20); }
float sb_log(float a) { return abs(a) < 1.0e-06 ? 0.0 : log(abs(a)); }
float sb_f0(float x, float y, float z, float t) { return sin(x); }
float sb_finite(float v) { return (isnan(v) || isinf(v)) ? 0.0 : v; }
vec3 sb_displacement(vec3 p, vec3 n, float t, float sb_amplitude, float sb_limit) {
  vec3 d = sb_amplitude * vec3(sb_f0(p.x, p.y, p.z, t));
  d = vec3(sb_finite(d.x), sb_finite(d.y), sb_finite(d.z));
  return clamp(d, -sb_limit, sb_limit);
}
"""


def test_golden_displacement_function():
    assert glsl.displacement_function(Genome("uniform", (["sin", "x"],))) == GOLDEN_UNIFORM_SIN_X


def test_a_repeated_subtree_is_computed_once():
    tree = parse("sin(x * y) + 0.3 * sin(x * y) * (x * y)")
    assert glsl.tree_function("sb_f0", tree) == (
        "float sb_f0(float x, float y, float z, float t) {\n"
        "  float s0 = sb_mul(x, y);\n"
        "  float s1 = sin(s0);\n"
        "  return (s1 + sb_mul(sb_mul(0.3, s1), s0));\n"
        "}"
    )
    # mul, sin, mul, mul, add: five, where the tree written out has eight.
    assert glsl.operations(glsl.displacement_function(Genome("uniform", (tree,)))) == 5
    assert glsl.operations(f"float sb_f0(float x, float y, float z, float t) {{ return {glsl.expression(tree)}; }}") == 8


def test_operations_count_calls_and_operators_not_signs_of_literals():
    code = glsl.displacement_function(Genome("axes", (parse("x - -0.5"), parse("-x * 1e-07"), parse("sqrt(y)"))))
    assert glsl.operations(code) == 1 + 2 + 2  # "-" ; neg and sb_mul ; sqrt and abs


def test_modes_combine_the_trees_as_the_design_says():
    axes = glsl.displacement_function(Genome("axes", ("x", "y", "z")))
    assert "vec3(sb_f0(p.x, p.y, p.z, t), sb_f1(p.x, p.y, p.z, t), sb_f2(p.x, p.y, p.z, t))" in axes
    assert "sb_f0(p.x, p.y, p.z, t) * n" in glsl.displacement_function(Genome("normal", ("x",)))


# Everything an expression may contain: the table's spellings, variables and numbers.
ALLOWED_WORDS = set(VARIABLES) | {"abs"} | {
    word for primitive in PRIMITIVES.values() for word in re.findall(r"[A-Za-z_]\w*", primitive.glsl)
}
TOKEN = re.compile(r"\s*(?:([A-Za-z_]\w*)|([0-9]+\.[0-9]*(?:e[-+]?[0-9]+)?|[0-9]+e[-+]?[0-9]+)|([-+*/(),]))")


@settings(deadline=None)
@given(trees(7))
def test_expressions_contain_only_table_text_variables_and_numbers(tree):
    expression = glsl.expression(tree)
    position = 0
    while position < len(expression):
        match = TOKEN.match(expression, position)
        assert match, f"unexpected text at {position}: {expression[position:position + 20]!r}"
        assert match.group(1) is None or match.group(1) in ALLOWED_WORDS
        position = match.end()


def test_the_grid_drops_saturation_only_where_it_cannot_bite():
    genome = validate_genome({"mode": "uniform", "trees": [parse("x * y / z + t * 1e6 * x * 1e6 * y * 1e6")]})
    plain = glsl.three_snippet(genome)
    bounded = glsl.three_snippet(genome, GRID_BOUNDS)
    body = bounded[bounded.index("float sb_f0"):]
    # x y and (x y) / z are bounded (10 x 10; 100 / 1e-6 at most): no saturation.
    assert "(x * y)" in body and "sb_pdiv((x * y), z)" in body
    # t 1e6 x 1e6 y 1e6 may reach 2e21: that product keeps its saturation.
    assert body.count("sb_mul(") == 1
    plain_body = plain[plain.index("float sb_f0"):]
    assert "sb_pdiv" not in plain_body and plain_body.count("sb_mul(") == 6 and "sb_div(" in plain_body
    assert glsl.operations(bounded) == glsl.operations(plain)  # the same operations, fewer clamps


@settings(max_examples=200, deadline=None)
@given(trees(6))
def test_an_unsaturated_node_never_reaches_saturation_within_the_bounds(tree):
    """Where the grid's code skips a clamp, the value anywhere within the bounds stays
    far inside it: each such product or quotient evaluated by numpy at random points
    and at the corners of the bounds."""
    from shapebreeder.expr.numeric import SAFE_BOUND, Evaluator

    rng = np.random.default_rng(7)
    places = [
        {name: rng.uniform(-bound, bound, 2000).astype(np.float32) for name, bound in GRID_BOUNDS.items()},
        {name: np.array([-bound, bound, 0.0, 1e-7], dtype=np.float32) for name, bound in GRID_BOUNDS.items()},
    ]
    stack = [tree]
    while stack:
        node = stack.pop()
        if not isinstance(node, list):
            continue
        stack.extend(node[1:])
        text = glsl.shared_expression(node, GRID_BOUNDS)[1]
        if node[0] not in ("mul", "div") or text.startswith(("sb_mul(", "sb_div(")):
            continue
        for variables in places:
            with np.errstate(all="ignore"):
                values = np.broadcast_to(Evaluator(variables, np.float32).evaluate(node), (len(variables["x"]),))
            assert np.isfinite(values).all() and np.abs(values).max() <= SAFE_BOUND, glsl.expression(node)


# --- the grid's split at time --------------------------------------------------------


def test_the_split_reads_each_time_free_part_from_the_attribute():
    genome = validate_genome({"mode": "uniform", "trees": [parse("sin(x * y) * cos(t) + floor(z)")]})
    cut = glsl.split(genome, GRID_BOUNDS)
    assert [glsl.expression(term) for term in cut.terms] == ["sin(sb_mul(x, y))", "floor(z)"]  # largest first
    assert "return ((sbStatic.x * cos(t)) + sbStatic.y);" in cut.frame_functions
    assert "float sb_s0(float x, float y, float z, float t) { return sin((x * y)); }" in cut.static_functions
    assert "sbStatic = vec4(sb_s0(position.x, position.y, position.z, 0.0), " \
           "sb_s1(position.x, position.y, position.z, 0.0), 0.0, 0.0);" in cut.prepass
    assert glsl.operations(cut.snippet) == 3 < glsl.operations(glsl.three_snippet(genome, GRID_BOUNDS)) == 6


def test_a_time_free_tree_is_one_value_and_a_timed_one_has_no_split():
    still = validate_genome({"mode": "axes", "trees": [parse("sin(x) * y"), parse("t"), parse("sin(x) * y")]})
    cut = glsl.split(still, GRID_BOUNDS)
    assert len(cut.terms) == 1  # the same part in two trees is computed once
    assert cut.frame_functions.count("return sbStatic.x;") == 2
    assert glsl.split(validate_genome({"mode": "uniform", "trees": [parse("sin(t) * t + 2")]}), GRID_BOUNDS) is None


def test_at_most_four_parts_split_the_largest():
    genome = validate_genome({"mode": "uniform", "trees": [
        parse("t * (sin(x) + cos(y) * t + floor(z) * t + sin(x * y * z) * t + ceil(cos(x + y)) * t)")]})
    cut = glsl.split(genome, GRID_BOUNDS)
    texts = [glsl.expression(term) for term in cut.terms]
    assert len(texts) == glsl.STATIC_CAPACITY == 4
    assert texts[0] == "sin(sb_mul(sb_mul(x, y), z))" and "floor(z)" not in texts  # floor(z) is the smallest of five
    assert "floor(z)" in cut.frame_functions


@settings(max_examples=150, deadline=None)
@given(trees(7), trees(5))
def test_split_terms_are_time_free_maximal_parts(first, second):
    genome = validate_genome({"mode": "axes", "trees": [first, second, ["mul", first, "t"]]})
    cut = glsl.split(genome, GRID_BOUNDS)
    if cut is None:
        return
    texts = [glsl.expression(term) for term in cut.terms]
    assert 1 <= len(texts) <= glsl.STATIC_CAPACITY and len(set(texts)) == len(texts)
    for term in cut.terms:
        assert isinstance(term, list) and "t" not in re.findall(r"[a-z_]+", glsl.expression(term))
    # Each attribute component is read, and only those that exist.
    used = set(re.findall(r"sbStatic\.([xyzw])", cut.frame_functions))
    assert used == set("xyzw"[: len(texts)])
    # No more operations per frame than the whole; the per-frame text names no part it reads.
    assert glsl.operations(cut.snippet) <= glsl.operations(glsl.three_snippet(genome, GRID_BOUNDS))
