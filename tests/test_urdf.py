"""Generated URDF: the committed files never drift, and they load back identically."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

import gaitlab
from gaitlab.body.urdf import DEFAULT_BODY, default_urdf_paths, write_default_urdfs
from tests.conftest import random_states

ROOT = Path(__file__).resolve().parent.parent


def test_committed_urdfs_match_the_generator(tmp_path: Path) -> None:
    fresh = write_default_urdfs(tmp_path)
    for stance, committed in default_urdf_paths(ROOT / "urdf").items():
        assert committed.exists(), f"{committed} is missing; run scripts/generate_urdf.py"
        assert committed.read_text() == fresh[stance].read_text(), (
            f"{committed} is stale; run scripts/generate_urdf.py"
        )


def test_generate_script_check_mode() -> None:
    run = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "generate_urdf.py"), "--check"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert "up to date" in run.stdout


@pytest.mark.parametrize("stance", ["right", "left"])
def test_committed_file_loads_like_the_generated_model(stance: str) -> None:
    path = default_urdf_paths(ROOT / "urdf")[stance]
    parsed = yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    assert len(parsed.robot.joints) == 11
    assert {j.type for j in parsed.robot.joints} == {"revolute"}
    for joint in parsed.robot.joints:
        assert abs(joint.axis[1]) == 1.0 and joint.axis[0] == joint.axis[2] == 0.0
    from_file = pin.buildModelFromUrdf(str(path))
    sm = gaitlab.GaitModel.from_body(gaitlab.build_body(**DEFAULT_BODY))[stance]
    data = from_file.createData()
    q, v, a = random_states(2, 10)
    for qk, vk, ak in zip(q, v, a):
        args = [sm.to_model(x) for x in (qk, vk, ak)]
        np.testing.assert_allclose(
            pin.rnea(from_file, data, *args), pin.rnea(sm.model, sm.data, *args), atol=1e-9
        )


def test_write_urdf_via_cli(tmp_path: Path) -> None:
    from gaitlab.cli import main

    out = tmp_path / "me.urdf"
    assert (
        main(
            [
                "model",
                "--mass",
                "60",
                "--height",
                "1.6",
                "--table",
                "deleva-female",
                "--stance",
                "left",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    model = pin.buildModelFromUrdf(str(out))
    assert model.nq == 11
    assert sum(i.mass for i in model.inertias) == pytest.approx(60.0, rel=1e-9)
