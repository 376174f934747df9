"""Models as three.js JSON: validation, vertex extraction and normalisation.

Accepts three.js JSON Object format 4 (``Mesh.toJSON()``, the paper's format) and a
bare BufferGeometry JSON.  Every geometry's position, optional normal and optional
index are checked: numbers, finite, index in range, within the limits.  Knows
nothing of HTTP or the database.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

MAX_VERTICES = 500_000
MAX_GEOMETRIES = 64
NORMALISED_EXTENT = 10.0  # largest bounding-box extent after normalisation

_FLOAT_TYPES = {"Float32Array", "Float64Array"}
_INDEX_MAXIMA = {"Uint8Array": 2**8 - 1, "Uint16Array": 2**16 - 1, "Uint32Array": 2**32 - 1}
_INDEX_TYPES = set(_INDEX_MAXIMA)


class InvalidModel(ValueError):
    """A model that is not usable three.js JSON; the message names the problem."""


@dataclass(frozen=True)
class Mesh:
    """Vertices (N, 3), optional normals (N, 3) and triangle indices (M, 3), all
    geometries merged; ``areas`` (N,): each vertex's share of the surface (a third
    of each adjacent triangle's area), kept when ``subsample`` drops the faces, so
    fitness can sample the surface by area rather than by index."""

    vertices: np.ndarray
    normals: np.ndarray | None
    faces: np.ndarray
    areas: np.ndarray | None = None

    @property
    def vertex_count(self) -> int:
        return int(self.vertices.shape[0])


def _numbers(raw: Any, where: str, integer: bool = False) -> np.ndarray:
    if not isinstance(raw, list):
        raise InvalidModel(f"{where}: 'array' must be a list of numbers")
    if not raw:
        return np.zeros(0, dtype=np.int64 if integer else np.float64)
    if any(isinstance(v, list) for v in raw[:1]):
        raise InvalidModel(f"{where}: 'array' must be a flat list of numbers")
    try:
        array = np.array(raw)
    except (ValueError, TypeError, OverflowError):
        raise InvalidModel(f"{where}: 'array' must be a flat list of numbers") from None
    if array.ndim == 1 and array.dtype.kind == "O" and all(type(v) is int for v in raw):
        # numpy holds integers past 64 bits as Python objects: say so, not "not numbers".
        raise InvalidModel(f"{where}: a whole number in 'array' is too large (at most 2**63 in size)")
    if array.ndim != 1 or array.dtype.kind not in "iuf" or _has_bool(raw):
        raise InvalidModel(f"{where}: 'array' must be a flat list of numbers")
    if integer:
        if array.dtype.kind == "f":
            if not np.all(np.isfinite(array)) or np.any(array != np.floor(array)):
                raise InvalidModel(f"{where}: indices must be whole numbers")
        return array.astype(np.int64)
    array = array.astype(np.float64)
    if not np.all(np.isfinite(array)):
        raise InvalidModel(f"{where}: positions must be finite numbers (found NaN or infinity)")
    return array


def _has_bool(raw: list) -> bool:
    # numpy reads [0, true] as [0, 1]; JSON true is not a coordinate.
    return any(type(v) is bool for v in raw)


def _attribute(attributes: dict, name: str, where: str, required: bool) -> np.ndarray | None:
    raw = attributes.get(name)
    if raw is None:
        if required:
            raise InvalidModel(f"{where}: missing attribute '{name}'")
        return None
    if not isinstance(raw, dict):
        raise InvalidModel(f"{where}.{name}: must be an object with itemSize, type and array")
    if raw.get("itemSize") != 3:
        raise InvalidModel(f"{where}.{name}: itemSize must be 3")
    if raw.get("type", "Float32Array") not in _FLOAT_TYPES:
        raise InvalidModel(f"{where}.{name}: type must be Float32Array")
    array = raw.get("array")
    if isinstance(array, list) and len(array) > 3 * MAX_VERTICES:
        raise InvalidModel(f"model has more than {MAX_VERTICES:,} vertices")
    values = _numbers(array, f"{where}.{name}")
    if values.size % 3:
        raise InvalidModel(f"{where}.{name}: array length must be a multiple of 3")
    count = raw.get("count")
    if count is not None and count != values.size // 3:
        # A declared count that disagrees with the data is a lie about the size.
        raise InvalidModel(f"{where}.{name}: count {str(count)[:20]} does not match the array ({values.size // 3} items)")
    return values.reshape(-1, 3)


def _geometry(raw: Any, where: str, budget: int) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    if not isinstance(raw, dict):
        raise InvalidModel(f"{where}: must be an object")
    if raw.get("type", "BufferGeometry") != "BufferGeometry":
        raise InvalidModel(f"{where}: only BufferGeometry is supported, not {str(raw.get('type'))[:40]!r}")
    data = raw.get("data")
    if not isinstance(data, dict) or not isinstance(data.get("attributes"), dict):
        raise InvalidModel(f"{where}: missing data.attributes")
    attributes = data["attributes"]
    vertices = _attribute(attributes, "position", f"{where}.attributes", required=True)
    assert vertices is not None
    if vertices.shape[0] > budget:
        raise InvalidModel(f"model has more than {MAX_VERTICES:,} vertices")
    if vertices.shape[0] == 0:
        raise InvalidModel(f"{where}: position has no vertices")
    normals = _attribute(attributes, "normal", f"{where}.attributes", required=False)
    if normals is not None and normals.shape != vertices.shape:
        raise InvalidModel(f"{where}.attributes.normal: must have as many items as position")
    index = data.get("index")
    if index is None:
        if vertices.shape[0] % 3:
            raise InvalidModel(f"{where}: a geometry without index needs a multiple of 3 vertices")
        faces = np.arange(vertices.shape[0], dtype=np.int64).reshape(-1, 3)
    else:
        if not isinstance(index, dict):
            raise InvalidModel(f"{where}.index: must be an object with type and array")
        if index.get("type", "Uint32Array") not in _INDEX_TYPES:
            raise InvalidModel(f"{where}.index: type must be Uint8Array, Uint16Array or Uint32Array")
        array = index.get("array")
        if isinstance(array, list) and len(array) > 6 * MAX_VERTICES:
            raise InvalidModel(f"{where}.index: more than {6 * MAX_VERTICES:,} indices")
        flat = _numbers(array, f"{where}.index", integer=True)
        if flat.size % 3:
            raise InvalidModel(f"{where}.index: length must be a multiple of 3 (triangles)")
        if flat.size and (flat.min() < 0 or flat.max() >= vertices.shape[0]):
            raise InvalidModel(f"{where}.index: indices out of range 0..{vertices.shape[0] - 1}")
        # three.js reads them into that typed array, which wraps larger ones: the page
        # would draw other triangles than the server breeds (found from outside).
        most = _INDEX_MAXIMA[index.get("type", "Uint32Array")]
        if flat.size and flat.max() > most:
            raise InvalidModel(f"{where}.index: {index.get('type')} holds indices up to {most:,}, "
                               f"and one is {int(flat.max()):,}: use Uint32Array")
        faces = flat.reshape(-1, 3)
    return vertices, normals, faces


def parse_model(raw: Any) -> Mesh:
    """Validate three.js JSON (Object format 4 or a BufferGeometry) and merge its geometries."""
    if not isinstance(raw, dict):
        raise InvalidModel("model must be a three.js JSON object")
    if "geometries" in raw:
        geometries = raw["geometries"]
        if not isinstance(geometries, list) or not geometries:
            raise InvalidModel("'geometries' must be a non-empty list")
        if len(geometries) > MAX_GEOMETRIES:
            raise InvalidModel(f"more than {MAX_GEOMETRIES} geometries")
        where = "geometries[{}]"
    elif "data" in raw:
        geometries = [raw]
        where = "geometry"
    else:
        raise InvalidModel("not three.js JSON: expected 'geometries' (Object format 4) or 'data' (BufferGeometry)")
    parsed = []
    budget = MAX_VERTICES
    for index, geometry in enumerate(geometries):
        part = _geometry(geometry, where.format(index), budget)
        budget -= part[0].shape[0]
        parsed.append(part)
    if "geometries" in raw and "object" in raw:
        # The scene as three.js's ObjectLoader builds it and the page merges it: each
        # mesh's geometry in its world transform, one geometry used by two meshes
        # twice, one used by none not at all (found from outside: the server had
        # merged the geometries as listed, so it bred and baked another shape).
        uuids = {g.get("uuid"): k for k, g in enumerate(geometries) if isinstance(g, dict) and "uuid" in g}
        parts, count = [], 0
        for k, world in _scene_meshes(raw["object"], uuids):
            vertices, normals, faces = parsed[k]
            count += vertices.shape[0]
            if count > MAX_VERTICES:
                raise InvalidModel(f"model has more than {MAX_VERTICES:,} vertices (its meshes together)")
            parts.append(_transformed(vertices, normals, faces, world))
        if not parts:
            raise InvalidModel("object: the scene has no mesh (a Mesh naming one of the geometries)")
    else:
        parts = parsed
    offsets = np.cumsum([0] + [p[0].shape[0] for p in parts[:-1]])
    vertices = np.concatenate([p[0] for p in parts])
    faces = np.concatenate([p[2] + offset for p, offset in zip(parts, offsets)])
    normals = None
    if all(p[1] is not None for p in parts):
        normals = np.concatenate([p[1] for p in parts])  # type: ignore[misc]
    return Mesh(vertices, normals, faces)


MAX_SCENE_NODES = 10_000
MAX_SCENE_DEPTH = 64
_MESH_TYPES = frozenset({"Mesh", "SkinnedMesh"})


def _scene_meshes(root: Any, uuids: dict) -> list[tuple[int, np.ndarray]]:
    """(geometry index, world matrix) of each mesh in an Object-format scene, in the
    order three.js's traverse visits them."""
    out: list[tuple[int, np.ndarray]] = []
    stack = [(root, np.eye(4), 0)]
    seen = 0
    while stack:
        node, parent, depth = stack.pop()
        seen += 1
        if seen > MAX_SCENE_NODES or depth > MAX_SCENE_DEPTH:
            raise InvalidModel(f"object: more than {MAX_SCENE_NODES:,} nodes or {MAX_SCENE_DEPTH} levels")
        if not isinstance(node, dict):
            raise InvalidModel("object: each node must be an object")
        world = parent @ _local_matrix(node)
        if node.get("type") in _MESH_TYPES and "geometry" in node:
            if node["geometry"] not in uuids:
                raise InvalidModel(f"object: a mesh names geometry {str(node['geometry'])[:40]!r}, "
                                   "which is not in 'geometries'")
            out.append((uuids[node["geometry"]], world))
        children = node.get("children", [])
        if not isinstance(children, list):
            raise InvalidModel("object: children must be a list")
        stack.extend((child, world, depth + 1) for child in reversed(children))
    return out


def _local_matrix(node: dict) -> np.ndarray:
    """A node's matrix (16 numbers, column-major, as Object3D.toJSON writes it), or
    its position, quaternion or rotation and scale, as ObjectLoader reads them."""
    if "matrix" in node:
        values = node["matrix"]
        if not isinstance(values, list) or len(values) != 16 or not all(_finite_number(v) for v in values):
            raise InvalidModel("object: a matrix must be 16 finite numbers")
        matrix = np.array(values, dtype=np.float64).reshape(4, 4).T
        if not np.allclose(matrix[3], [0, 0, 0, 1]):
            raise InvalidModel("object: a matrix must be affine (a last row of 0, 0, 0, 1)")
        return matrix
    matrix = np.eye(4)
    rotation = np.eye(3)
    if "quaternion" in node:
        x, y, z, w = _numbers_of(node["quaternion"], 4, "quaternion")  # as given: three.js does not normalise it
        rotation = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                             [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                             [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    elif "rotation" in node:
        raw = node["rotation"]
        order = raw[3] if isinstance(raw, list) and len(raw) == 4 else "XYZ"
        if order not in ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"):
            raise InvalidModel("object: a rotation's order must be one of XYZ, XZY, YXZ, YZX, ZXY, ZYX")
        angles = dict(zip("XYZ", _numbers_of(raw[:3] if isinstance(raw, list) else raw, 3, "rotation")))
        for axis in order:  # three.js: order "XYZ" is Rx Ry Rz
            c, s_ = np.cos(angles[axis]), np.sin(angles[axis])
            turn = {"X": [[1, 0, 0], [0, c, -s_], [0, s_, c]], "Y": [[c, 0, s_], [0, 1, 0], [-s_, 0, c]],
                    "Z": [[c, -s_, 0], [s_, c, 0], [0, 0, 1]]}[axis]
            rotation = rotation @ np.array(turn)
    scale = _numbers_of(node["scale"], 3, "scale") if "scale" in node else (1.0, 1.0, 1.0)
    matrix[:3, :3] = rotation * np.array(scale)
    if "position" in node:
        matrix[:3, 3] = _numbers_of(node["position"], 3, "position")
    return matrix


def _finite_number(value: Any) -> bool:
    return type(value) in (int, float) and np.isfinite(value)


def _numbers_of(value: Any, count: int, name: str) -> tuple[float, ...]:
    if not isinstance(value, list) or len(value) != count or not all(_finite_number(v) for v in value):
        raise InvalidModel(f"object: a {name} must be {count} finite numbers")
    return tuple(float(v) for v in value)


def _transformed(vertices: np.ndarray, normals: np.ndarray | None, faces: np.ndarray, world: np.ndarray):
    """A geometry in ``world`` as BufferGeometry.applyMatrix4 moves it (no change of
    winding, as the page does), exactly itself under the identity."""
    if np.array_equal(world, np.eye(4)):
        return vertices, normals, faces
    linear = world[:3, :3]
    moved = vertices @ linear.T + world[:3, 3]
    if not np.all(np.isfinite(moved)):
        raise InvalidModel("object: a transform takes the model's coordinates past what a number holds")
    if normals is not None:
        try:
            turned = normals @ np.linalg.inv(linear)  # the inverse transpose, applied to rows
        except np.linalg.LinAlgError:
            raise InvalidModel("object: a transform flattens its mesh (a scale of 0)") from None
        length = np.linalg.norm(turned, axis=1, keepdims=True)
        normals = np.divide(turned, length, out=np.zeros_like(turned), where=length > 0)
    return moved, normals, faces


# WebGL draws in float32 (24 bits): past this ratio of distance from the origin to
# extent, a model's detail is lost to rounding before it is centred (at 10^4, steps of
# about 1/1000 of its size; the browser would draw it faceted or flat).
MAX_OFFSET_TO_EXTENT = 1e4
# The browser computes normals from products of coordinates into float32 arrays: past
# about 1.8e19 those overflow to infinity and the model's box turns NaN.
MAX_COORDINATE = 1e18
# ...and below about 1e-38 float32 holds no normal number: a model that small is one point there.
MIN_EXTENT = 1e-30


def require_surface(mesh: Mesh) -> None:
    """Refuse a model there is nothing of to see or deform: every vertex at one
    point (each displacement then moves it whole, and the showcase finds no live
    shape to show), or no triangle with any area (nothing is drawn); and one the
    browser cannot draw as the server measures it: vertices no triangle uses (they
    would stretch the bounding box everything is normalised by), coordinates whose
    products overflow float32, or a model so far from the origin for its size that
    float32 loses its detail."""
    used = np.unique(mesh.faces) if len(mesh.faces) else np.zeros(0, dtype=np.int64)
    unused = mesh.vertex_count - len(used)
    if unused:
        raise InvalidModel(f"{unused:,} of its {mesh.vertex_count:,} vertices are used by no triangle: remove them "
                           "(they would stretch the box the model is centred and scaled by)")
    far = float(np.abs(mesh.vertices).max(initial=0.0))
    if not far <= MAX_COORDINATE:
        raise InvalidModel(f"a coordinate is {far:.3g}, beyond ±{MAX_COORDINATE:.0e}: the browser's float32 "
                           "arithmetic on it overflows; scale the model down first")
    extent = float(np.ptp(mesh.vertices, axis=0).max()) if mesh.vertex_count else 0.0
    if 0 < extent < MIN_EXTENT:
        raise InvalidModel(f"the model is {extent:.3g} across: in float32, what the browser reads it in, that is "
                           "one point; scale it up first")
    if extent > 0 and far / extent > MAX_OFFSET_TO_EXTENT:
        raise InvalidModel(f"the model is {far:.3g} units from the origin but only {extent:.3g} across: in float32, "
                           "what WebGL draws with, its detail would be lost; centre it at the origin first")
    # Measured once normalised, so neither a tiny nor a huge model under- or overflows.
    centre, scale = normalisation(mesh)
    vertices = (mesh.vertices - np.array(centre)) * scale
    if not float(np.ptp(vertices, axis=0).max()) > 0:
        raise InvalidModel("the model's vertices are all at one point: there is no shape to show or deform")
    if len(mesh.faces) == 0 or not vertex_areas(vertices, mesh.faces).sum() > 0:
        raise InvalidModel("the model has no surface: none of its triangles has any area, so nothing would be drawn")


def normalisation(mesh: Mesh) -> tuple[tuple[float, float, float], float]:
    """(centre, scale) with normalised = (vertex - centre) * scale."""
    low, high = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    extent = float((high - low).max())
    centre = (low + high) / 2
    return (float(centre[0]), float(centre[1]), float(centre[2])), NORMALISED_EXTENT / extent if extent > 0 else 1.0


def source_normalisation(raw: Any) -> tuple[tuple[float, float, float], float] | None:
    """(centre, scale) that take the file a model was made from into shapebreeder
    units, as its uploader's page recorded them (``userData.source``: the file's box
    centre and largest extent, before it normalised the model), or None. The stored
    model is already normalised, so its own box says only centre 0, scale 1."""
    geometries = raw.get("geometries") if isinstance(raw, dict) else None
    first = geometries[0] if isinstance(geometries, list) and geometries else raw
    user = first.get("userData") if isinstance(first, dict) else None
    source = user.get("source") if isinstance(user, dict) else None
    if not isinstance(source, dict):
        return None
    centre, extent = source.get("centre"), source.get("extent")
    numbers = centre + [extent] if isinstance(centre, list) and len(centre) == 3 else None
    if numbers is None or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in numbers):
        return None
    if not all(math.isfinite(v) and abs(v) < 1e18 for v in numbers) or not extent > 0:
        return None
    return (float(centre[0]), float(centre[1]), float(centre[2])), NORMALISED_EXTENT / float(extent)


def normalise(mesh: Mesh) -> Mesh:
    """Centre the bounding box at the origin and scale its largest extent to 10.

    The web client does the same on load, so x, y, z mean the same in both.
    """
    centre, scale = normalisation(mesh)
    vertices = (mesh.vertices - np.array(centre)) * scale
    normals = mesh.normals if mesh.normals is not None else vertex_normals(vertices, mesh.faces)
    return Mesh(vertices, normals, mesh.faces, vertex_areas(vertices, mesh.faces))


def vertex_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Each vertex's share of the surface: a third of each adjacent triangle's area."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    third = np.linalg.norm(np.cross(b - a, c - a), axis=1) / 6
    areas = np.zeros(len(vertices))
    for i in range(3):
        np.add.at(areas, faces[:, i], third)
    return areas


def vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals (unit length; zero where a vertex has no face)."""
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    face_normals = np.cross(b - a, c - a)
    normals = np.zeros_like(vertices)
    for i in range(3):
        np.add.at(normals, faces[:, i], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def fitness_mesh(geometry: str) -> Mesh:
    """A stored model's JSON text as the engine measures it: parsed, normalised,
    at most 10,000 vertices."""
    return subsample(normalise(parse_model(json.loads(geometry))))


def subsample(mesh: Mesh, limit: int = 10_000) -> Mesh:
    """At most ``limit`` vertices, chosen evenly (deterministic), for fitness."""
    if mesh.vertex_count <= limit:
        return mesh
    chosen = np.linspace(0, mesh.vertex_count - 1, limit).round().astype(np.int64)
    normals = mesh.normals[chosen] if mesh.normals is not None else None
    areas = mesh.areas[chosen] if mesh.areas is not None else None
    return Mesh(mesh.vertices[chosen], normals, np.zeros((0, 3), dtype=np.int64), areas)
