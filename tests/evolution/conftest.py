"""Small runs of the GA, shared by the evolution tests."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from shapebreeder.evolution import Params, start


def small_params(**overrides) -> Params:
    return Params.from_json({"population": 40, "seed": 11, **overrides})


def sphere_model(count: int = 500) -> SimpleNamespace:
    """Points on a sphere of radius 5 (the normalised extent 10) with unit normals."""
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(count, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return SimpleNamespace(vertices=normals * 5.0, normals=normals)


@pytest.fixture
def state():
    return start(small_params())


@pytest.fixture
def model():
    return sphere_model()
