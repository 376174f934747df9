"""The sample models shipped with the package, present from the first start."""

from __future__ import annotations

import json
from pathlib import Path

from sqlalchemy.exc import IntegrityError

from ..meshes import parse_model
from .db import Database
from .tables import Model

SAMPLES_DIR = Path(__file__).resolve().parent.parent / "models"
SAMPLES = {"human": "Human (MakeHuman, CC0)", "bunny": "Stanford bunny", "suzanne": "Suzanne"}
DEFAULT_MODEL_ID = "human"


def ensure_sample_models(database: Database) -> None:
    """Insert each sample model that is missing (idempotent, safe to race)."""
    with database.session() as session:
        present = {row for (row,) in session.query(Model.id).filter(Model.id.in_(list(SAMPLES)))}
    for model_id, name in SAMPLES.items():
        if model_id in present:
            continue
        text = (SAMPLES_DIR / f"{model_id}.json").read_text()
        mesh = parse_model(json.loads(text))
        try:
            with database.session(write=True) as session:
                session.add(Model(id=model_id, name=name, geometry=text, vertex_count=mesh.vertex_count, sample=True))
        except IntegrityError:
            pass  # another process inserted it first
