"""The built-in normal gait: labelled, periodic, consistent, and reproducible from the data."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import gaitlab
from gaitlab.synthesis.normal_gait import load_normal_gait

ROOT = Path(__file__).resolve().parent.parent


def test_labelled_as_fitted_not_measured() -> None:
    gait = gaitlab.normal_gait()
    assert "not itself a measured trial" in gait.metadata["label"]
    assert gait.metadata["fitted"] is True
    assert load_normal_gait().info["sources"], "provenance must list the source files"


def test_one_stride_is_periodic_and_switches_once() -> None:
    gait = gaitlab.normal_gait(strides=1, rate_hz=200)
    trunk = gait.trunk_pitch()
    np.testing.assert_allclose(gait.angles_rad[-1, 1:], gait.angles_rad[0, 1:], atol=1e-12)
    assert trunk[-1] == pytest.approx(trunk[0], abs=1e-12)
    switches = gait.stance_switches()
    assert len(switches) == 2  # right -> left at left heel strike, left -> right at the end
    assert gait.stance[0] == "right" and gait.stance[switches[0]] == "left"
    phase = gait.time_s[switches[0]] / gait.metadata["stride_time_s"]
    assert 0.4 < phase < 0.6
    assert phase == pytest.approx(gait.metadata["left_heel_strike_phase"], abs=1 / 200)


def test_stance_foot_is_flat_in_mid_stance() -> None:
    gait = gaitlab.normal_gait(strides=1, rate_hz=200)
    lhs = gait.metadata["left_heel_strike_phase"]
    phase = gait.time_s / gait.metadata["stride_time_s"]
    for centre in (0.5 * lhs, 0.5 * (lhs + 1)):
        k = int(np.argmin(np.abs(phase - centre)))
        assert abs(np.degrees(gait.angles_rad[k, 0])) < 5.0


def test_angles_in_normal_walking_ranges() -> None:
    deg = np.degrees(gaitlab.normal_gait(rate_hz=200).angles_rad)
    ranges = {"knee_r": (55, 75), "hip_r": (35, 55), "ankle_r": (15, 35)}
    for name, (lo, hi) in ranges.items():
        col = deg[:, gaitlab.joint_index(name)]
        assert lo < col.max() - col.min() < hi, f"{name} range {col.max() - col.min():.1f} deg"


def test_derivatives_match_the_series() -> None:
    gait = load_normal_gait()
    phase = np.linspace(0, 1, 2001)
    h = phase[1] - phase[0]
    for name in ("knee_r", "trunk_pitch"):
        value = gait.evaluate(phase, name)
        np.testing.assert_allclose(
            np.gradient(value, h)[5:-5], gait.evaluate(phase, name, 1)[5:-5], rtol=1e-3, atol=1e-3
        )


def test_fit_script_reproduces_the_packaged_coefficients(data_dir: Path) -> None:
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "scripts" / "fit_normal_gait.py"),
            "--data",
            str(data_dir),
            "--check",
            "-q",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 0, run.stdout + run.stderr


def test_evaluate_many_equals_evaluate_for_every_order() -> None:
    from gaitlab.joints import BODY_JOINTS
    from gaitlab.synthesis.normal_gait import load_normal_gait

    gait = load_normal_gait()
    phase = np.linspace(0.0, 1.0, 57)
    names = ("trunk_pitch", *BODY_JOINTS)
    for d, many in enumerate(gait.evaluate_many(phase, names, (0, 1, 2, 3))):
        one = np.column_stack([gait.evaluate(phase, c, d) for c in names])
        scale = np.abs(one).max()
        np.testing.assert_allclose(many, one, rtol=0, atol=1e-13 * scale, err_msg=f"derivative {d}")
