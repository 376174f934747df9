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
