"""STL and 3MF for printing, read back by trimesh and (STL) admesh: the welded bake, in mm, Z up."""

import io
import json
import re
import subprocess
import zipfile

import numpy as np
import pytest
import trimesh
from lxml import etree

from shapebreeder.bake import displacements
from shapebreeder.export import print3d
from shapebreeder.export.files import export_file
from shapebreeder.expr import validate_genome
from shapebreeder.meshes import Mesh, normalise, parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

from consumers import need

WAVE = validate_genome({"mode": "axes", "trees": [["mul", 0.5, ["sin", ["mul", "y", "t"]]], 0.25, ["cos", "x"]]})
MIRROR = validate_genome({"mode": "axes", "trees": [["mul", -2.0, "x"], 0.0, 0.0]})  # x -> -x: every face flips


def _model(name):
    return parse_model(json.loads((SAMPLES_DIR / f"{name}.json").read_text()))


def _expected(genome, mesh, t, size_mm=100.0):
    rest = print3d.weld(normalise(mesh))
    moved = rest.vertices + displacements(genome, rest, t)
    return (moved * size_mm / 10.0) @ print3d.Y_UP_TO_Z_UP.T, rest.faces


def _split_seams(mesh: Mesh) -> Mesh:
    """The same surface with every face's corners as their own vertices (a model full of seams)."""
    vertices = mesh.vertices[mesh.faces.ravel()]
    return Mesh(vertices, None, np.arange(vertices.shape[0]).reshape(-1, 3))


def test_weld_makes_a_seamed_model_manifold_by_index():
    bunny = normalise(_model("bunny"))
    seamed = _split_seams(bunny)
    assert not trimesh.Trimesh(seamed.vertices, seamed.faces, process=False).is_watertight
    welded = print3d.weld(seamed)
    assert welded.vertex_count == bunny.vertex_count
    assert trimesh.Trimesh(welded.vertices, welded.faces, process=False).is_watertight
    part = print3d.printable(WAVE, seamed, t=1.0)
    assert part.watertight and part.vertices.shape == (bunny.vertex_count, 3)


@pytest.mark.parametrize("model", ["bunny", "suzanne"])
def test_stl_reads_back_in_trimesh_and_admesh(tmp_path, model):
    mesh = _model(model)
    exported = export_file(WAVE, mesh, "stl", t=2.5, size_mm=120.0)
    assert exported.data[:5] != b"solid" and len(exported.data) == 84 + 50 * len(print3d.weld(normalise(mesh)).faces)
    expected, faces = _expected(WAVE, mesh, 2.5, 120.0)
    loaded = trimesh.load(io.BytesIO(exported.data), file_type="stl", process=False)
    # Binary STL stores each triangle's corners: compare them corner by corner.
    np.testing.assert_allclose(loaded.vertices.reshape(-1, 3, 3), expected[faces], atol=1e-3)
    path = tmp_path / "part.stl"
    path.write_bytes(exported.data)
    off = tmp_path / "part.off"
    report = subprocess.run([need("admesh"), f"--write-off={off}", str(path)], capture_output=True,
                            text=True, timeout=120, check=True).stdout
    facts = {name: int(value) for name, value in re.findall(r"^(Number of facets|Backwards edges|Number of parts|"
                                                            r"Total disconnected facets|Degenerate facets)\s*:\s*(\d+)",
                                                            report, re.M)}
    assert facts["Number of facets"] == len(faces)
    assert facts["Backwards edges"] == 0 and facts["Degenerate facets"] == 0
    if model == "bunny":  # closed: admesh finds every edge shared by exactly two facets, in one part
        assert "All facets connected" in report
        assert facts["Total disconnected facets"] == 0 and facts["Number of parts"] == 1
    lines = off.read_text().split("\n")
    count = int(lines[1].split()[0])
    shared = np.loadtxt(lines[2:2 + count])
    # admesh's shared vertices are the welded bake's vertices (float32), each once.
    assert count == expected.shape[0]
    np.testing.assert_allclose(np.sort(shared, axis=0), np.sort(expected, axis=0), atol=1e-3)


def test_3mf_is_one_object_in_millimetres_and_reads_back():
    mesh = _model("bunny")
    exported = export_file(WAVE, mesh, "3mf", t=-4.0)
    expected, faces = _expected(WAVE, mesh, -4.0)
    with zipfile.ZipFile(io.BytesIO(exported.data)) as archive:
        root = etree.fromstring(archive.read("3D/3dmodel.model"))
    ns = {"m": "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"}
    assert root.get("unit") == "millimeter"
    assert len(root.findall("m:resources/m:object", ns)) == 1 and len(root.findall("m:build/m:item", ns)) == 1
    loaded = trimesh.load(io.BytesIO(exported.data), file_type="3mf", process=False, force="mesh")
    assert loaded.vertices.shape == expected.shape and loaded.is_watertight
    np.testing.assert_allclose(loaded.vertices, expected, atol=1e-3)
    np.testing.assert_array_equal(loaded.faces, faces)
    assert exported.facts["Watertight"] == "true"


def test_a_vertex_pushed_across_its_triangle_folds_it():
    rest = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]])
    faces = np.array([[0, 1, 2], [1, 3, 2]])
    pushed = rest.copy()
    pushed[0] = [2.0, 2.0, 0.0]  # across the edge 1-2: the first triangle turns over, the second does not
    assert print3d.folded_faces(rest, pushed, faces) == 1
    assert print3d.folded_faces(rest, rest * 2.0 + 1.0, faces) == 0


@pytest.mark.parametrize("genome, t", [(MIRROR, 0.0), (WAVE, 2.5), (WAVE, 0.0)])
def test_folded_faces_count_what_the_file_holds(genome, t):
    """The count the dialog shows, against trimesh's face normals of the file read back."""
    mesh = _model("bunny")
    exported = export_file(genome, mesh, "stl", t=t)
    rest = trimesh.Trimesh(*_expected(validate_genome({"mode": "uniform", "trees": [0.0]}), mesh, 0.0), process=False)
    loaded = trimesh.load(io.BytesIO(exported.data), file_type="stl", process=False)
    moved = np.cross(loaded.vertices[1::3] - loaded.vertices[0::3], loaded.vertices[2::3] - loaded.vertices[0::3])
    expected = int(np.count_nonzero(np.einsum("ij,ij->i", rest.face_normals, moved) < 0))
    assert exported.facts["Folded-Faces"] == str(expected)
    if genome is MIRROR:
        assert expected > len(rest.faces) // 4


def test_an_inside_out_part_prints_outward_and_an_open_one_is_left_alone():
    # Found from outside: a mirrored copy whose winding was not turned back printed with
    # a negative volume, under "no folded faces".
    box = trimesh.creation.box()
    inside_out = box.copy()
    inside_out.apply_translation([3, 0, 0])
    inside_out.invert()
    sheet = trimesh.Trimesh([[0, 5, 0], [1, 5, 0], [0, 6, 0]], [[0, 2, 1]])  # open: its side is its own
    both = trimesh.util.concatenate([box, inside_out, sheet])
    mesh = Mesh(np.asarray(both.vertices, float), None, np.asarray(both.faces, np.int64))
    still = validate_genome({"mode": "uniform", "trees": [0.0]})
    part = print3d.printable(still, mesh)
    bodies = trimesh.Trimesh(part.vertices, part.faces, process=False).split(only_watertight=True)
    assert len(bodies) == 2 and all(body.volume > 0 for body in bodies)
    sheet_faces = [f for f in part.faces if set(f) <= set(range(16, 19))]
    assert len(sheet_faces) == 1 and list(sheet_faces[0]) == [16, 18, 17]
