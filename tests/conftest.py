"""Shared fixture factories: named bodies, the default body and its normal-gait reference, models, seeded random states, the real-data folder."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import gaitlab
from gaitlab.synthesis.reference import ReferenceGait

#: Named small bodies reused across tests.
BODIES = {
    "default": dict(mass_kg=75.0, height_m=1.75, table="winter"),
    "deleva_female": dict(mass_kg=58.0, height_m=1.63, table="deleva-female"),
    "deleva_male": dict(mass_kg=82.0, height_m=1.84, table="deleva-male"),
    "paper": dict(mass_kg=70.0, height_m=1.70, table="paper"),
}


def make_body(name: str = "default", **overrides: object) -> gaitlab.Body:
    kw = {**BODIES[name], **overrides}
    return gaitlab.build_body(kw.pop("mass_kg"), kw.pop("height_m"), kw.pop("table"), **kw)


def random_states(seed: int, n: int, q_max: float = 1.0, v_max: float = 3.0, a_max: float = 10.0):
    """(n, 11) arrays q, v, a drawn uniformly in ±q_max, ±v_max, ±a_max."""
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-q_max, q_max, (n, 11)),
        rng.uniform(-v_max, v_max, (n, 11)),
        rng.uniform(-a_max, a_max, (n, 11)),
    )


@pytest.fixture(scope="session")
def default_model() -> gaitlab.GaitModel:
    return gaitlab.GaitModel.default()


@pytest.fixture(params=sorted(BODIES))
def any_model(request: pytest.FixtureRequest) -> gaitlab.GaitModel:
    return gaitlab.GaitModel.from_body(make_body(request.param))


@pytest.fixture(scope="session")
def body() -> gaitlab.Body:
    """The default body: 75 kg, 1.75 m, Winter table."""
    return gaitlab.build_body(75.0, 1.75)


@pytest.fixture(scope="session")
def reference(body: gaitlab.Body) -> ReferenceGait:
    """The built-in normal gait on :func:`body`, with its exact torques."""
    return ReferenceGait.from_normal_gait(gaitlab.GaitModel.from_body(body))


@pytest.fixture(scope="session")
def data_dir() -> Path:
    """The real-recordings folder from ``GAITLAB_DATA``; tests using it skip without it."""
    value = os.environ.get("GAITLAB_DATA")
    if not value:
        pytest.skip("real walking data not configured: set GAITLAB_DATA to the data folder")
    path = Path(value)
    if not (path / "opensim-gait2354").is_dir():
        pytest.skip(f"GAITLAB_DATA={path} does not hold the walking recordings (no opensim-gait2354/)")
    return path
