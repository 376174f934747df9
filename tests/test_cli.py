import json

import numpy as np
import trimesh

from shapebreeder.cli import main
from shapebreeder.expr import numeric, validate_genome
from shapebreeder.meshes import normalise, parse_model
from shapebreeder.storage.samples import SAMPLES_DIR

GENOME = {"mode": "axes", "trees": [["sin", "y"], 0.25, ["mul", "x", "t"]]}


def test_bake_from_a_genome_file(tmp_path, capsys):
    genome_file = tmp_path / "wave.json"
    genome_file.write_text(json.dumps({"name": "wave", "genome": GENOME}))
    out = tmp_path / "out.glb"
    assert main(["bake", "--perturbation", str(genome_file), "--model", str(SAMPLES_DIR / "bunny.json"),
                 "--t", "1.5", "-o", str(out)]) == 0
    mesh = normalise(parse_model(json.loads((SAMPLES_DIR / "bunny.json").read_text())))
    expected = mesh.vertices + numeric.displacement(validate_genome(GENOME), mesh.vertices, t=1.5)
    loaded = trimesh.load(out, process=False, force="mesh")
    np.testing.assert_allclose(loaded.vertices, expected, atol=2e-5)
    assert "wrote" in capsys.readouterr().out


def test_shader_to_stdout(tmp_path, capsys):
    genome_file = tmp_path / "g.json"
    genome_file.write_text(json.dumps(GENOME))
    assert main(["shader", "--perturbation", str(genome_file), "--target", "godot"]) == 0
    code = capsys.readouterr().out
    assert code.startswith("shader_type spatial;") and "void vertex()" in code


def test_shader_from_a_saved_id(tmp_path, capsys):
    from shapebreeder.api import create_app

    url = f"sqlite:///{tmp_path / 'cli.sqlite3'}"
    client = create_app({"DATABASE_URL": url}).test_client()
    saved = client.post("/api/perturbations", json={"name": "x", "genome": GENOME}).get_json()
    assert main(["shader", "--perturbation", str(saved["id"]), "--target", "glsl", "--database", url]) == 0
    assert capsys.readouterr().out.startswith("#version 300 es")


def test_bake_animation_and_print_formats(tmp_path, capsys):
    from shapebreeder.export import glb_animation
    from consumers import glb_animation_positions
    from shapebreeder.bake import bake

    genome_file = tmp_path / "wave.json"
    genome_file.write_text(json.dumps(GENOME))
    model = SAMPLES_DIR / "bunny.json"
    out = tmp_path / "loop.glb"
    assert main(["bake", "--perturbation", str(genome_file), "--model", str(model), "--animation", "--frames", "11",
                 "-o", str(out)]) == 0
    assert "one loop" in capsys.readouterr().out
    mesh = parse_model(json.loads(model.read_text()))
    expected = bake(validate_genome(GENOME), mesh, t=glb_animation.frame_times(11)[4]).vertices
    np.testing.assert_allclose(glb_animation_positions(out.read_bytes(), 8.0), expected, atol=2e-3)
    stl = tmp_path / "part.stl"
    assert main(["bake", "--perturbation", str(genome_file), "--model", str(model), "-o", str(stl)]) == 0
    assert "folded-faces" in capsys.readouterr().out and stl.stat().st_size > 84
    try:
        main(["bake", "--perturbation", str(genome_file), "--model", str(model), "--animation", "--frames", "1",
              "-o", str(out)])
    except SystemExit as error:
        assert "frames must be between" in str(error)
    else:
        raise AssertionError("one frame was accepted")


def test_engine_shaders_carry_the_model_normalisation(tmp_path, capsys):
    genome_file = tmp_path / "g.json"
    genome_file.write_text(json.dumps(GENOME))
    assert main(["shader", "--perturbation", str(genome_file), "--target", "unity",
                 "--model", str(SAMPLES_DIR / "bunny.json")]) == 0
    from shapebreeder.meshes import normalisation

    centre, scale = normalisation(parse_model(json.loads((SAMPLES_DIR / "bunny.json").read_text())))
    code = capsys.readouterr().out
    assert "ShapebreederPerturbation_float" in code and f"SB_SCALE = {scale!r}"[:20] in code
    assert main(["shader", "--perturbation", str(genome_file), "--target", "unreal"]) == 0
    assert "TransformLocalVectorToWorld" in capsys.readouterr().out
    # GLSL ES and Godot take them as uniforms: the model's values are said on the second line.
    assert main(["shader", "--perturbation", str(genome_file), "--target", "godot",
                 "--model", str(SAMPLES_DIR / "bunny.json")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "shader_type spatial;" and lines[1].startswith("// For this model: model_scale = ")


# --- bad input: one line and a failing status, nothing written (found from outside) ---------


def _fails(argv, capsys, says: str) -> None:
    try:
        status = main(argv)
    except SystemExit as stop:  # argparse, and the commands' own refusals
        status = stop.code if isinstance(stop.code, int) else 1
        message = str(stop.code) if not isinstance(stop.code, int) else ""
    else:
        message = ""
    err = capsys.readouterr().err + message
    assert status not in (0, None), argv
    assert says in err and "Traceback" not in err, err


def test_bad_input_is_one_line_and_leaves_no_file(tmp_path, capsys):
    genome = tmp_path / "g.json"
    genome.write_text(json.dumps({"mode": "uniform", "trees": [["sin", "x"]]}))
    bunny = str(SAMPLES_DIR / "bunny.json")
    out = tmp_path / "out.stl"
    bake = ["bake", "--perturbation", str(genome), "--model", bunny, "-o", str(out)]
    _fails(["bake", "--perturbation", str(genome), "--model", "/dev/zero", "-o", str(out)], capsys, "is not a file")
    _fails(bake + ["--size-mm", "nan"], capsys, "size_mm must be a number from 1 to 10000")
    _fails(bake + ["--size-mm", "-100"], capsys, "size_mm must be a number")
    _fails(bake + ["--t", "inf"], capsys, "t must be a number")
    (tmp_path / "axes.json").write_text(json.dumps({"mode": "axes", "trees": [["sin", "x"]]}))
    _fails(["bake", "--perturbation", str(tmp_path / "axes.json"), "--model", bunny, "-o", str(out)], capsys,
           "needs 3 tree(s)")
    (tmp_path / "not.json").write_text("{nope")
    _fails(["bake", "--perturbation", str(tmp_path / "not.json"), "--model", bunny, "-o", str(out)], capsys, "is not JSON")
    (tmp_path / "flat.json").write_text(json.dumps({"type": "BufferGeometry", "data": {"attributes": {"position": {
        "itemSize": 3, "type": "Float32Array", "array": [0, 0, 0, 1, 0, 0, 2, 0, 0]}}}}))
    _fails(["bake", "--perturbation", str(genome), "--model", str(tmp_path / "flat.json"), "-o", str(out)], capsys,
           "area")
    _fails(bake[:-1] + [str(tmp_path)], capsys, "is a directory")
    _fails(bake[:-1] + [str(tmp_path / "no" / "x.stl")], capsys, "no directory")
    missing = tmp_path / "none" / "db.sqlite3"
    _fails(["bake", "--perturbation", "99999", "--model", bunny, "-o", str(out), "--database", f"sqlite:///{missing}"],
           capsys, "no database at")
    assert not missing.parent.exists(), "a lookup created a database"
    _fails(["serve", "--workers", "0"], capsys, "must be at least 1")
    _fails(["serve", "--port", "99999"], capsys, "1..65535")
    assert not out.exists()


def test_a_write_that_fails_leaves_no_cut_file(tmp_path, capsys):
    import resource

    genome = tmp_path / "g.json"
    genome.write_text(json.dumps({"mode": "uniform", "trees": [["sin", "x"]]}))
    out = tmp_path / "part.stl"
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (50_000, hard))  # the bunny's STL is larger
    try:
        status = main(["bake", "--perturbation", str(genome), "--model", str(SAMPLES_DIR / "bunny.json"), "-o", str(out)])
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    assert status == 1 and "File too large" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == [genome], "no cut file, no temporary left"
