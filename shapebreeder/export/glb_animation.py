"""One loop of a perturbation as an animated GLB: morph targets plus a weights animation.

The loop is the front end's (web/src/clock.ts): t runs over [-10, 10] at speed 1x, so
the file's clock is t + 10 seconds, 20 s per loop.  K frames are baked at evenly
spaced t; their displacements (K x 3V) are compressed into the fewest morph targets
that keep every frame within TOLERANCE, with an SVD: at most K, so every loop fits.
Each component's weights are shifted and scaled into [0, 1] (Blender's importer
clamps shape-key sliders to the first key's range, [0, 1]) and the shift,
with the frames' mean, is folded into the base POSITION, so

    POSITION(frame k) = base + sum_j weights[k, j] * target_j    (0 <= weights <= 1)

and a LINEAR sampler over the K frame times plays the loop.  Components are kept
until every frame is within TOLERANCE of the bake.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bake import displacements
from ..expr import numeric
from ..expr.tree import Genome
from ..meshes import Mesh, normalise, vertex_normals
from .errors import InvalidExport
from .glb import GlbBuilder
from .static_mesh import unit_normals

LOOP_START, LOOP_END = -10.0, 10.0  # clock.ts TIME_MIN, TIME_MAX; one second of file time per unit of t
MAX_FRAMES = 241
MAX_FRAME_VALUES = 5_000_000      # frames x vertices baked in one request (120 MB of float64 deltas)
# K frames need at most K targets, so the frames' bound is the file's (60 MB of float32
# deltas). A fixed 64 had made a 241-frame loop of a shape that jumps in time 1.3 units
# off (17 on a large genome) under a 200 (found from outside).
MAX_TARGETS = MAX_FRAMES
DEFAULT_FRAME_VALUES = 1_200_000  # the default frames' budget: 61 frames up to ~20k vertices
DEFAULT_MAX_FRAMES = 61           # 3 per second of the loop
MIN_FRAMES = 2
TOLERANCE = 1e-3                  # normalised units: 1e-4 of the model's extent


@dataclass(frozen=True)
class Animation:
    base: np.ndarray        # (V, 3) POSITION, with the offset folded in
    normals: np.ndarray     # (V, 3) unit NORMAL of the frame at t = 0
    faces: np.ndarray       # (F, 3)
    targets: np.ndarray     # (r, V, 3) POSITION deltas
    weights: np.ndarray     # (K, r), each in [0, 1]
    times: np.ndarray       # (K,) t of each frame
    max_error: float        # the largest distance of a frame's vertex from the bake

    @property
    def seconds(self) -> np.ndarray:
        return self.times - LOOP_START

    def positions(self, frame: int) -> np.ndarray:
        return self.base + np.tensordot(self.weights[frame], self.targets, axes=1)


def default_frames(vertex_count: int) -> int:
    """Frames for a model of this size: 61 (3 per second) for small models, fewer for large."""
    return int(np.clip(DEFAULT_FRAME_VALUES // max(vertex_count, 1), 9, DEFAULT_MAX_FRAMES))


def max_frames(vertex_count: int) -> int:
    return int(min(MAX_FRAMES, MAX_FRAME_VALUES // max(vertex_count, 1)))


def frame_times(frames: int) -> np.ndarray:
    return np.linspace(LOOP_START, LOOP_END, frames)


def compact_basis(deltas: np.ndarray, max_targets: int = MAX_TARGETS, tolerance: float = TOLERANCE):
    """(offset (V, 3), targets (r, V, 3), weights (K, r) in [0, 1], max error) for deltas (K, V, 3)."""
    frames, count = deltas.shape[0], deltas.shape[1]
    flat = deltas.reshape(frames, -1)
    mean = flat.mean(axis=0)
    residual = flat - mean
    u, s, vt = _svd(residual)
    kept = 0
    # Each coordinate within tolerance / sqrt(3) puts each vertex within tolerance (max and min:
    # two passes, no temporary array the size of the frames).
    while kept < min(max_targets, s.size) and max(residual.max(), -residual.min()) > tolerance / np.sqrt(3):
        for row, weight in zip(residual, u[:, kept] * s[kept]):  # row by row: no (K, 3V) temporary
            row -= weight * vt[kept]
        kept += 1
    coefficients = u[:, :kept] * s[:kept]                       # (K, r)
    low, high = coefficients.min(axis=0), coefficients.max(axis=0)
    span = np.where(high > low, high - low, 1.0)
    targets = span[:, None] * vt[:kept]                          # (r, 3V)
    weights = (coefficients - low) / span
    offset = mean + low @ vt[:kept]
    if kept == 0:  # nothing moves in time: one still target keeps the file an animation
        targets, weights = np.zeros((1, flat.shape[1])), np.zeros((frames, 1))
    return (offset.reshape(count, 3), targets.reshape(-1, count, 3), np.clip(weights, 0.0, 1.0),
            _max_distance(residual))


def _svd(matrix: np.ndarray):
    """The SVD of a short, wide matrix (K x 3V) through its K x K Gram matrix: K is at most
    241, so this is far cheaper than LAPACK's full SVD of the wide matrix (measured 100x)."""
    eigenvalues, u = np.linalg.eigh(matrix @ matrix.T)
    order = np.argsort(eigenvalues)[::-1]
    s = np.sqrt(np.clip(eigenvalues[order], 0.0, None))
    # Directions whose singular value is rounding noise are not kept.
    useful = s > max(float(s[0]), 1e-300) * 1e-7 if s.size else s > 0
    u, s = u[:, order][:, useful], s[useful]
    return u, s, (u.T @ matrix) / s[:, None]


def _max_distance(residual: np.ndarray) -> float:
    return float(np.sqrt((residual.reshape(residual.shape[0], -1, 3) ** 2).sum(axis=2).max())) if residual.size else 0.0


def animate(genome: Genome, mesh: Mesh, frames: int | None = None, amplitude: float = 1.0,
            max_displacement: float = numeric.DEFAULT_MAX_DISPLACEMENT) -> Animation:
    """Bake ``frames`` frames of one loop onto ``mesh`` (normalised first) and compress them."""
    mesh = normalise(mesh)
    count = mesh.vertex_count
    frames = default_frames(count) if frames is None else frames
    if not MIN_FRAMES <= frames <= max_frames(count):
        raise InvalidExport(f"frames must be between {MIN_FRAMES} and {max_frames(count)} for a model of "
                            f"{count:,} vertices (got {frames})")
    times = frame_times(frames)
    deltas = displacements(genome, mesh, times, amplitude, max_displacement)
    offset, targets, weights, error = compact_basis(deltas, frames)
    still = mesh.vertices + displacements(genome, mesh, 0.0, amplitude, max_displacement)
    return Animation(mesh.vertices + offset, unit_normals(vertex_normals(still, mesh.faces)), mesh.faces,
                     targets, weights, times, error)


def to_glb(animation: Animation) -> bytes:
    """The animation as GLB: one node, one mesh with r targets, one LINEAR weights animation."""
    builder = GlbBuilder()
    count = animation.base.shape[0]
    position = builder.floats(animation.base)
    normal = builder.floats(animation.normals, bounds=False)
    indices = builder.indices(animation.faces, count)
    targets = [{"POSITION": builder.floats(target)} for target in animation.targets]
    times = builder.floats(animation.seconds, target=None)
    values = builder.floats(animation.weights.ravel(), target=None, bounds=False)
    names = [f"basis {j:02d}" for j in range(len(targets))]
    start = [float(np.interp(0.0, animation.times, column)) for column in animation.weights.T]  # the shape at t = 0
    document = {
        "asset": {"version": "2.0", "generator": "shapebreeder",
                  "extras": {"loop": {"t_start": LOOP_START, "t_end": LOOP_END, "seconds_per_unit_t": 1.0,
                                      "frames": int(animation.times.size), "max_error": animation.max_error}}},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "perturbation"}],
        "meshes": [{"name": "perturbation", "weights": start, "extras": {"targetNames": names},
                    "primitives": [{"attributes": {"POSITION": position, "NORMAL": normal}, "indices": indices,
                                    "mode": 4, "targets": targets}]}],
        "animations": [{"name": "loop",
                        "samplers": [{"input": times, "output": values, "interpolation": "LINEAR"}],
                        "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}],
    }
    return builder.pack(document)
