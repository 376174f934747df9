"""numpy and GLSL compute the same displacement, checked in real WebGL2.

Each genome's ``glsl.displacement_function`` runs in Debian's Chromium (SwiftShader
WebGL2) in a vertex shader whose output goes to transform feedback (rasterizer
discarded, read back with getBufferSubData), over a few thousand points chosen so
the protections fire: coordinates 0 and exact integers, x = -z (so x + z == 0),
values at and near the protection threshold.  The result is compared with
``numeric.displacement(..., dtype=np.float32)``.

How close is close enough is not one fixed tolerance but a bound per point:
``Float32Bound`` follows the tree in float64 alongside the values and carries an
error bound that any float32 implementation stays within — a correctly rounded
operation adds an ulp, GLSL's division and sqrt a few (GLSL ES 3.00 §4.5.1 allows
them 2.5 and 3), log a few plus 2**-21, and sin/cos what SwiftShader is measured
to need (shared/BROWSER.md: ~2e-4 absolute, and range reduction loses about |a|·6e-8;
we allow 5e-4 + |a|·2**-22).  numpy and the GPU are then within twice the bound.
Where the bound straddles a discontinuity — a protection threshold, a floor/ceil
integer — both sides may legitimately take different branches, so such points are
excluded (counted, and required to be few).  An exact value (bound 0, e.g. x + z
with x == -z, or log(0)) is never excluded and must match bit for bit.
"""

from __future__ import annotations

import base64
import importlib.util
import random
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from shapebreeder.expr import glsl, numeric
from shapebreeder.expr.parse import parse
from shapebreeder.expr.primitives import PROTECTION_EPSILON, SATURATION
from shapebreeder.expr.tree import MODES, Genome

pytestmark = pytest.mark.browser

_spec = importlib.util.spec_from_file_location("strategies", Path(__file__).resolve().parents[1] / "strategies.py")
strategies = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(strategies)

FIGURE_7 = ["sin(x)", "sin(x) * sin(y)", "ceil(y)", "sin(cos(z − y))", "sin(y)", "sin(y * time)", "x / (x + z)", "x / z"]
BIG = " * 1000000" * 7  # saturates: 1e42 would be inf
TINY_DIVISORS = " / 0.000001" * 8
SPECIAL = [
    "x / (x + z)",
    "(x + y) / (z - x)",
    "log(x)",
    "log(x + z) + 1",
    "log(x * y * z)",
    "sqrt(x)",
    "sqrt(-x) + 1",
    "sqrt(x + z) * y",
    "floor(x) + ceil(y)",
    "floor(x * t) - ceil(z / 2)",
    "floor(log(x * x))",
    "x / 0 + y / 0.0000009 + z / -0.000001",
    "x / (x - x) + log(y - y) + sqrt(z - z)",
    f"x{BIG} * 0 + 1",
    f"floor(x{BIG}) * 0 + 1",
    f"sin(x{BIG}) * 0 + 1",
    f"x{TINY_DIVISORS} * 0 + 1",
    f"x{BIG} - y{BIG}",
    f"(x{BIG}) / (y{BIG})",
    "cos(t * 100) * 3",
    "sin(x * y * z * t)",
]
# (amplitude, max_displacement): the design's clamp, and one wide enough to see raw values.
CONFIGS = [(0.75, numeric.DEFAULT_MAX_DISPLACEMENT), (1.0, 1e30)]
RANDOM_GENOMES = 120

HARNESS = """
(() => {
  const gl = document.createElement('canvas').getContext('webgl2');
  if (!gl) throw new Error('no WebGL2');
  const decode = (b64) => new Float32Array(Uint8Array.from(atob(b64), (c) => c.charCodeAt(0)).buffer);
  const encode = (f32) => {
    const bytes = new Uint8Array(f32.buffer);
    let text = '';
    for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    return btoa(text);
  };
  function compile(type, source) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) {
      throw new Error('compile: ' + gl.getShaderInfoLog(shader) + '\\n' + source);
    }
    return shader;
  }
  const fragment = compile(gl.FRAGMENT_SHADER,
    '#version 300 es\\nprecision highp float;\\nout vec4 color;\\nvoid main() { color = vec4(0.0); }\\n');
  let count = 0, output = null;
  const feedback = gl.createTransformFeedback();
  window.sbSetPoints = ({ points, normals, times }) => {
    const columns = [[decode(points), 3], [decode(normals), 3], [decode(times), 1]];
    count = columns[2][0].length;
    columns.forEach(([data, size], index) => {
      gl.bindBuffer(gl.ARRAY_BUFFER, gl.createBuffer());
      gl.bufferData(gl.ARRAY_BUFFER, data, gl.STATIC_DRAW);
      gl.enableVertexAttribArray(index);
      gl.vertexAttribPointer(index, size, gl.FLOAT, false, 0, 0);
    });
    output = gl.createBuffer();
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, output);
    gl.bufferData(gl.TRANSFORM_FEEDBACK_BUFFER, count * 12, gl.STATIC_READ);
    gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, null);
    return count;
  };
  window.sbRun = ({ sources, configs }) => {
    const results = [];
    gl.enable(gl.RASTERIZER_DISCARD);
    for (const source of sources) {
      const vertex = compile(gl.VERTEX_SHADER, source);
      const program = gl.createProgram();
      gl.attachShader(program, vertex);
      gl.attachShader(program, fragment);
      ['sb_p', 'sb_n', 'sb_t'].forEach((name, index) => gl.bindAttribLocation(program, index, name));
      gl.transformFeedbackVaryings(program, ['sb_out'], gl.SEPARATE_ATTRIBS);
      gl.linkProgram(program);
      if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error('link: ' + gl.getProgramInfoLog(program));
      gl.useProgram(program);
      const perConfig = [];
      for (const [amplitude, maxDisplacement] of configs) {
        gl.uniform1f(gl.getUniformLocation(program, 'sb_amplitude_in'), amplitude);
        gl.uniform1f(gl.getUniformLocation(program, 'sb_max_displacement_in'), maxDisplacement);
        gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, feedback);
        gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, output);
        gl.beginTransformFeedback(gl.POINTS);
        gl.drawArrays(gl.POINTS, 0, count);
        gl.endTransformFeedback();
        gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, null);
        gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, null);
        const result = new Float32Array(count * 3);
        gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, output);
        gl.getBufferSubData(gl.TRANSFORM_FEEDBACK_BUFFER, 0, result);
        gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, null);
        perConfig.push(encode(result));
      }
      results.push(perConfig);
      gl.deleteProgram(program);
      gl.deleteShader(vertex);
    }
    gl.disable(gl.RASTERIZER_DISCARD);
    const error = gl.getError();
    if (error !== gl.NO_ERROR) throw new Error('GL error 0x' + error.toString(16));
    return results;
  };
})();
"""


def feedback_shader(genome: Genome, bounds=None, split: bool = False) -> str:
    """``split``: the grid's split form (glsl.split; bounds required), its time-free
    parts computed first into the global it reads them from, as the prepass does."""
    cut = glsl.split(genome, bounds) if split else None
    if cut is None:
        functions, first = glsl.displacement_function(genome, bounds), ""
    else:
        functions = (f"vec4 {glsl.STATIC_ATTRIBUTE};\n{glsl.SPLIT_HELPERS}{cut.static_functions}\n"
                     f"{cut.frame_functions}\n{glsl.displacement_body(genome)}\n")
        first = f"  {glsl.STATIC_ATTRIBUTE} = {cut.static_vector('sb_p')};\n"
    return (
        "#version 300 es\nprecision highp float;\n"
        "in vec3 sb_p;\nin vec3 sb_n;\nin float sb_t;\n"
        "uniform float sb_amplitude_in;\nuniform float sb_max_displacement_in;\n"
        "out vec3 sb_out;\n"
        f"{functions}"
        "void main() {\n"
        f"{first}"
        "  sb_out = sb_displacement(sb_p, sb_n, sb_t, sb_amplitude_in, sb_max_displacement_in);\n"
        "  gl_Position = vec4(0.0, 0.0, 0.0, 1.0);\n"
        "  gl_PointSize = 1.0;\n"
        "}\n"
    )


# --- the points ------------------------------------------------------------------


@dataclass(frozen=True)
class Points:
    xyz: np.ndarray  # (n, 3) float32
    normals: np.ndarray  # (n, 3) float32
    t: np.ndarray  # (n,) float32


def make_points(seed: int = 2024) -> Points:
    rng = np.random.default_rng(seed)
    lattice = np.array([-10, -3, -2, -1, 0, 1, 2, 3, 10], dtype=np.float64)
    grid = np.stack(np.meshgrid(lattice, lattice, lattice, indexing="ij"), axis=-1).reshape(-1, 3)  # 729
    opposite = rng.uniform(-10, 10, size=(400, 3))
    opposite[:, 2] = -opposite[:, 0]  # x + z == 0 exactly (negation is exact)
    opposite[:100, 1] = -opposite[:100, 0]
    threshold = np.float32(PROTECTION_EPSILON)
    small_values = np.array([0.0, -0.0, threshold, -threshold, np.nextafter(threshold, np.float32(0)), 1e-7, -5e-7,
                             2e-6, 1e-5, 0.5, -0.5])  # fmt: skip
    small = rng.choice(small_values, size=(300, 3))
    small[::3, 1] = rng.uniform(-10, 10, size=100)
    uniform = rng.uniform(-10, 10, size=(1800, 3))
    xyz = np.concatenate([grid, opposite, small, uniform]).astype(np.float32)
    n = len(xyz)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[:60] = np.eye(3)[np.arange(60) % 3]
    normals[60:70] = 0.0
    t = np.where(rng.random(n) < 0.3, rng.choice([0.0, 1.0, 2.0, 5.0, 10.0], size=n), rng.uniform(0, 10, size=n))
    return Points(xyz, normals.astype(np.float32), t.astype(np.float32))


POINTS = make_points()


# --- the error model -------------------------------------------------------------

F64 = np.float64
ULP = 2.0**-23  # one float32 ulp, relative: twice the error of a correctly rounded operation
SMALLEST = float(np.finfo(np.float32).tiny)  # a GPU may flush anything below to zero
LARGEST = float(np.finfo(np.float32).max)
THRESHOLD = float(np.float32(PROTECTION_EPSILON))  # both sides compare in float32
LIMIT = float(np.float32(SATURATION))
TRIG_ABSOLUTE = 5e-4
TRIG_RELATIVE = 2.0**-22
LOG_ABSOLUTE = 2.0**-21
SAFETY = 2.0  # how far past the bound a discontinuity must lie to count as safe


@dataclass
class Bound:
    value: np.ndarray  # the float32 computation's value, followed in float64
    error: np.ndarray  # every float32 implementation is within this of value
    unstable: np.ndarray  # a discontinuity lies within the error: the branch may differ


def rounding(result: np.ndarray, exact: np.ndarray, ulps: float, correctly_rounded: bool) -> np.ndarray:
    """Error added by rounding ``result`` to float32: none when the inputs were exact
    and the result is representable (and the operation is correctly rounded, or the
    result is 0 from an exact 0, as in 0 / b and sqrt(0))."""
    representable = (result.astype(np.float32).astype(F64) == result) & ((result == 0) | (np.abs(result) >= SMALLEST))
    free = exact & representable if correctly_rounded else exact & (result == 0)
    return np.where(free, 0.0, ulps * ULP * np.abs(result) + SMALLEST)


def saturate(value: np.ndarray, error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    surely = (value - error > LIMIT) | (value + error < -LIMIT)
    return np.clip(value, -LIMIT, LIMIT), np.where(surely, 0.0, error)


def threshold_test(magnitude: np.ndarray, error: np.ndarray):
    """(surely below THRESHOLD, surely not below, undecided) for |b| < THRESHOLD."""
    below = magnitude + SAFETY * error < THRESHOLD
    above = magnitude - SAFETY * error >= THRESHOLD
    return below, above, ~(below | above)


def bound_of(tree, env: dict[str, np.ndarray]) -> Bound:
    n = len(env["x"])
    if isinstance(tree, str):
        return Bound(env[tree], np.zeros(n), np.zeros(n, bool))
    if not isinstance(tree, list):
        return Bound(np.full(n, float(np.float32(tree))), np.zeros(n), np.zeros(n, bool))
    name, *args = tree
    bounds = [bound_of(arg, env) for arg in args]
    unstable = np.logical_or.reduce([b.unstable for b in bounds])
    exact = np.logical_and.reduce([b.error == 0 for b in bounds])
    a = bounds[0]
    with np.errstate(all="ignore"):
        if name in ("add", "sub"):
            b = bounds[1]
            value = a.value + b.value if name == "add" else a.value - b.value
            error = a.error + b.error + rounding(value, exact, 1, True)
        elif name == "mul":
            b = bounds[1]
            value = a.value * b.value
            error = np.abs(a.value) * b.error + np.abs(b.value) * a.error + a.error * b.error
            value, error = saturate(value, error + rounding(value, exact, 1, True))
        elif name == "div":
            b = bounds[1]
            below, above, undecided = threshold_test(np.abs(b.value), b.error)
            unstable |= undecided
            divisor = np.where(above, np.abs(b.value), 1.0)
            quotient = a.value / np.where(above, b.value, 1.0)
            error = (a.error + np.abs(quotient) * b.error) / np.maximum(divisor - b.error, SMALLEST)
            quotient, error = saturate(quotient, error + rounding(quotient, exact, 3, False))
            value = np.where(below, 1.0, quotient)
            error = np.where(below, 0.0, error)
        elif name == "neg":
            value, error = -a.value, a.error
        elif name in ("floor", "ceil"):
            value = np.floor(a.value) if name == "floor" else np.ceil(a.value)
            integral = np.abs(a.value) >= 2.0**23  # every float32 this large is an integer
            near = (a.error > 0) & (np.abs(a.value - np.round(a.value)) <= SAFETY * a.error)
            unstable |= near & ~integral
            error = np.where(integral, a.error, 0.0)
        elif name == "sqrt":
            magnitude = np.abs(a.value)
            value = np.sqrt(magnitude)
            error = np.sqrt(magnitude + a.error) - np.sqrt(np.maximum(magnitude - a.error, 0.0))
            error = error + rounding(value, exact, 3, False)
        elif name == "log":
            magnitude = np.abs(a.value)
            below, above, undecided = threshold_test(magnitude, a.error)
            unstable |= undecided
            safe = np.where(above, magnitude, 1.0)
            logarithm = np.log(safe)
            error = np.log(safe / np.maximum(safe - a.error, SMALLEST)) + 4 * ULP * np.abs(logarithm) + LOG_ABSOLUTE
            value = np.where(above, logarithm, 0.0)
            error = np.where(above, error, 0.0)
        elif name in ("sin", "cos"):
            value = np.sin(a.value) if name == "sin" else np.cos(a.value)
            error = np.minimum(a.error + TRIG_ABSOLUTE + TRIG_RELATIVE * np.abs(a.value), 2.0)
        else:  # a new primitive needs its own rule here
            raise AssertionError(f"no error rule for {name!r}")
    return Bound(value, np.where(np.isnan(error), np.inf, error), unstable)


def displacement_bound(genome: Genome, points: Points, amplitude: float, max_displacement: float) -> Bound:
    """Bound of sb_displacement / numeric.displacement, shape (n, 3)."""
    xyz = points.xyz.astype(F64)
    env = {"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2], "t": points.t.astype(F64)}
    trees = [bound_of(tree, env) for tree in genome.trees]
    if genome.mode == "axes":
        value = np.stack([b.value for b in trees], axis=1)
        error = np.stack([b.error for b in trees], axis=1)
        unstable = np.stack([b.unstable for b in trees], axis=1)
    else:
        value = np.repeat(trees[0].value[:, None], 3, axis=1)
        error = np.repeat(trees[0].error[:, None], 3, axis=1)
        unstable = np.repeat(trees[0].unstable[:, None], 3, axis=1)
    with np.errstate(all="ignore"):
        if genome.mode == "normal":
            normals = points.normals.astype(F64)
            value = value * normals
            error = error * np.abs(normals) + ULP * np.abs(value) + SMALLEST
        # The last products may be reassociated by a compiler: never count them exact.
        value = value * float(np.float32(amplitude))
        error = error * abs(float(np.float32(amplitude))) + ULP * np.abs(value) + SMALLEST
    unstable |= np.abs(value) + SAFETY * error >= LARGEST  # the non-finite -> 0 rule might fire
    limit = float(np.float32(max_displacement))
    surely = (value - error > limit) | (value + error < -limit)
    return Bound(np.clip(value, -limit, limit), np.where(surely, 0.0, error), unstable)


# --- running on the GPU --------------------------------------------------------------


def encode(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype=np.float32).tobytes()).decode("ascii")


@pytest.fixture(scope="module")
def gl_page(browser):
    page = browser.new_page()
    problems: list[str] = []
    page.on("pageerror", lambda error: problems.append(str(error)))
    page.on("console", lambda message: message.type == "error" and problems.append(message.text))
    page.set_content("<!doctype html><meta charset=utf-8><title>webgl agreement</title>")
    page.add_script_tag(content=HARNESS)
    count = page.evaluate(
        "(data) => sbSetPoints(data)",
        {"points": encode(POINTS.xyz), "normals": encode(POINTS.normals), "times": encode(POINTS.t)},
    )
    assert count == len(POINTS.t)
    yield page
    page.close()
    harmful = [p for p in problems if "GPU stall due to ReadPixels" not in p and "favicon" not in p]
    assert not harmful, harmful


def run_on_gpu(page, genomes: list[Genome], bounds=None, split: bool = False) -> list[list[np.ndarray]]:
    """[genome][config] -> (n, 3) float32 displacements from WebGL (``bounds``: the
    grid's form, glsl.shared_expression; ``split``: see feedback_shader)."""
    encoded = page.evaluate(
        "(args) => sbRun(args)",
        {"sources": [feedback_shader(g, bounds, split) for g in genomes], "configs": [list(c) for c in CONFIGS]},
    )
    n = len(POINTS.t)
    return [[np.frombuffer(base64.b64decode(e), dtype=np.float32).reshape(n, 3) for e in row] for row in encoded]


@dataclass
class Comparison:
    compared: int
    excluded: int
    worst: float  # largest |gpu - numpy| / allowed over compared components (allowed 0 counts as exact)
    failures: list[str]


def compare(genome: Genome, gpu: np.ndarray, amplitude: float, max_displacement: float) -> Comparison:
    cpu = numeric.displacement(
        genome, POINTS.xyz, t=POINTS.t, normals=POINTS.normals, amplitude=amplitude,
        max_displacement=max_displacement, dtype=np.float32,
    )  # fmt: skip
    model = displacement_bound(genome, POINTS, amplitude, max_displacement)
    allowed = 2 * model.error  # both sides are within error of the value
    checked = ~model.unstable
    difference = np.abs(gpu.astype(F64) - cpu.astype(F64))
    bad = checked & ~(difference <= allowed)
    ratio = np.where(allowed > 0, difference / np.where(allowed > 0, allowed, 1.0), np.where(difference > 0, np.inf, 0.0))
    failures = []
    for point, component in zip(*np.nonzero(bad)):
        if len(failures) == 5:
            break
        x, y, z = POINTS.xyz[point]
        failures.append(
            f"point {point} (x={x!r}, y={y!r}, z={z!r}, t={POINTS.t[point]!r}, n={POINTS.normals[point].tolist()}) "
            f"component {component}: webgl {gpu[point, component]!r}, numpy {cpu[point, component]!r}, "
            f"allowed ±{allowed[point, component]:.3g}"
        )
    return Comparison(int(checked.sum()), int((~checked).sum()), float(ratio[checked].max(initial=0.0)), failures)


def check(genome: Genome, gpu_rows: list[np.ndarray], min_compared: float) -> list[Comparison]:
    results = []
    for (amplitude, max_displacement), gpu in zip(CONFIGS, gpu_rows):
        result = compare(genome, gpu, amplitude, max_displacement)
        label = f"{genome.mode} {genome.trees!r}, amplitude {amplitude}, max {max_displacement}"
        assert not result.failures, f"{label}: numpy and WebGL disagree\n" + "\n".join(result.failures)
        total = result.compared + result.excluded
        assert result.compared >= min_compared * total, f"{label}: only {result.compared} of {total} compared"
        results.append(result)
    return results


# --- the tests ------------------------------------------------------------------


def figure_7_genomes() -> dict[str, Genome]:
    examples = [parse(text) for text in FIGURE_7]
    out = {}
    for i, text in enumerate(FIGURE_7):
        out[f"{text} uniform"] = Genome("uniform", (examples[i],))
        out[f"{text} normal"] = Genome("normal", (examples[i],))
        out[f"{text} axes"] = Genome("axes", tuple(examples[(i + k) % len(examples)] for k in range(3)))
    return out


FIGURE_7_GENOMES = figure_7_genomes()
SPECIAL_GENOMES = {f"{text} {mode}": Genome(mode, (parse(text),) * MODES[mode]) for text in SPECIAL for mode in MODES}


def test_webgl2_runs_on_this_machine(gl_page):
    renderer = gl_page.evaluate(
        "() => { const gl = document.createElement('canvas').getContext('webgl2');"
        " const info = gl.getExtension('WEBGL_debug_renderer_info');"
        " return info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER); }"
    )
    assert renderer, "no WebGL2 renderer"


@pytest.mark.parametrize("name", list(FIGURE_7_GENOMES))
def test_figure_7_agrees(gl_page, name):
    genome = FIGURE_7_GENOMES[name]
    check(genome, run_on_gpu(gl_page, [genome])[0], min_compared=0.9)


@pytest.mark.parametrize("name", list(SPECIAL_GENOMES))
def test_protections_and_saturation_agree(gl_page, name):
    genome = SPECIAL_GENOMES[name]
    check(genome, run_on_gpu(gl_page, [genome])[0], min_compared=0.5)


def test_protections_fire_on_exact_zeros(gl_page):
    """Points where a divisor or a log argument is exactly 0 are compared, never excluded."""
    genomes = [Genome("uniform", (parse(text),)) for text in ("x / (x + z)", "log(x + z)", "sqrt(x + z) + 1")]
    rows = run_on_gpu(gl_page, genomes)
    opposite = (POINTS.xyz[:, 0] == -POINTS.xyz[:, 2]) & (POINTS.xyz[:, 0] != 0)
    assert opposite.sum() > 300
    amplitude, _ = CONFIGS[0]
    for genome, expected, gpu in zip(genomes, (1.0, 0.0, 1.0), (row[0] for row in rows)):
        model = displacement_bound(genome, POINTS, *CONFIGS[0])
        assert not model.unstable[opposite].any()
        np.testing.assert_array_equal(gpu[opposite], np.float32(amplitude * expected))


# The points lie within these (|x|, |y|, |z| <= 10, t in [0, 10]), as the grid's
# vertices and time loop lie within api/evolutions.GRID_BOUNDS.
POINT_BOUNDS = {"x": 10.0, "y": 10.0, "z": 10.0, "t": 10.0}


@pytest.mark.parametrize(("bounds", "split"), [(None, False), (POINT_BOUNDS, False), (POINT_BOUNDS, True)],
                         ids=["saturated", "the grid's unsaturated form", "the grid's split at time"])
def test_random_trees_agree(gl_page, bounds, split):
    rng = random.Random(20240607)
    modes = sorted(MODES)
    genomes = [strategies.random_genome(rng, modes[i % 3], max_depth=6) for i in range(RANDOM_GENOMES)]
    if split:
        cuts = [glsl.split(g, bounds) for g in genomes]
        # The form is exercised: most trees have time-free parts, some all four.
        assert sum(cut is not None for cut in cuts) >= len(genomes) // 2
        assert any(cut is not None and len(cut.terms) == glsl.STATIC_CAPACITY for cut in cuts)
    if bounds is not None:
        assert np.abs(POINTS.xyz).max() <= 10.0 and np.abs(POINTS.t).max() <= 10.0
        trees = [feedback_shader(g, bounds) for g in genomes]
        trees = [src[src.index("float sb_f0"):src.index("float sb_finite")] for src in trees]
        unsaturated = sum("sb_pdiv(" in body or " * " in body for body in trees)
        assert unsaturated >= len(genomes) // 4, unsaturated  # the form is exercised, not only emitted
    rows = run_on_gpu(gl_page, genomes, bounds, split)
    failures, compared, excluded = [], 0, 0
    for genome, row in zip(genomes, rows):
        for (amplitude, max_displacement), gpu in zip(CONFIGS, row):
            result = compare(genome, gpu, amplitude, max_displacement)
            compared += result.compared
            excluded += result.excluded
            if result.failures:
                failures.append(f"{genome.mode} {genome.trees!r} (amplitude {amplitude}):\n  " + "\n  ".join(result.failures))
    assert not failures, f"{len(failures)} genome/config pairs disagree; first:\n" + "\n".join(failures[:3])
    assert excluded <= 0.1 * (compared + excluded), f"{excluded} of {compared + excluded} components excluded"
