"""Inverse dynamics of a real trial against OpenSim's reference (opensim-gait2354 subject01_walk1).

Right single support (left toe off → left heel strike), sagittal hip / knee / ankle moments in
N·m/kg. OpenSim's knee coordinate is negative in flexion, so its knee moment changes sign.
Subject mass 72.6 kg (the scaled OpenSim model), stature 1.80 m (static head marker 1.815 m).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.dynamics.trial import Trial, load_trial, subject_body, trial_inverse_dynamics
from gaitlab.io import read_opensim_table

MASS_KG = 72.6
JOINTS = ("hip_r", "knee_r", "ankle_r")


@pytest.fixture(scope="module")
def trial(data_dir: Path) -> Trial:
    d = data_dir / "opensim-gait2354"
    return load_trial(
        d / "subject01_walk1.trc", forces=d / "subject01_walk1_grf.mot", static=d / "subject01_static.trc"
    )


@pytest.fixture(scope="module")
def reference(data_dir: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    sto = read_opensim_table(data_dir / "opensim-gait2354" / "inverse_dynamics.sto")
    sign = {
        "hip_r": ("hip_flexion_r_moment", 1.0),
        "knee_r": ("knee_angle_r_moment", -1.0),
        "ankle_r": ("ankle_angle_r_moment", 1.0),
    }
    return {j: (sto.time_s, s * sto.column(c) / MASS_KG) for j, (c, s) in sign.items()}


def _single_support(trial: Trial) -> tuple[float, float]:
    ev = trial.kinematics.events
    toe_off = min(e.time_s for e in ev if e.kind == "toe_off" and e.side == "left" and e.time_s > 0.4)
    heel_strike = min(
        e.time_s for e in ev if e.kind == "heel_strike" and e.side == "left" and e.time_s > toe_off
    )
    return toe_off, heel_strike


def _compare(trial: Trial, reference: dict, mode: str) -> dict[str, tuple[float, float, float]]:
    body = subject_body(trial, MASS_KG, 1.80)
    result = trial_inverse_dynamics(trial, body, mode)
    t0, t1 = _single_support(trial)
    out = {}
    for joint in JOINTS:
        t, theirs = reference[joint]
        sel = (t >= t0) & (t <= t1)
        ours = np.interp(t[sel], result.time_s, result.torque(joint)) / MASS_KG
        diff = ours - theirs[sel]
        out[joint] = (
            float(np.corrcoef(ours, theirs[sel])[0, 1]),
            float(np.sqrt(np.mean(diff**2))),
            float(diff.mean()),
        )
    return out


def test_events_bracket_right_single_support(trial: Trial) -> None:
    t0, t1 = _single_support(trial)
    assert 0.35 < t1 - t0 < 0.55


def test_force_plate_mode_matches_opensim(trial: Trial, reference: dict) -> None:
    figures = _compare(trial, reference, "grf")
    limits = {"hip_r": 0.35, "knee_r": 0.15, "ankle_r": 0.08}
    for joint, (r, rms, _) in figures.items():
        assert r >= 0.98, f"{joint}: r = {r:.3f}"
        assert rms <= limits[joint], f"{joint}: RMS = {rms:.3f} N·m/kg"


@pytest.mark.xfail(
    strict=True,
    reason="measured ankle RMS 0.071-0.073 N·m/kg, almost all a constant +0.065 "
    "offset (r = 0.999); the issue's 0.06 target is not reached by the sagittal model",
)
def test_force_plate_ankle_rms_target(trial: Trial, reference: dict) -> None:
    assert _compare(trial, reference, "grf")["ankle_r"][1] <= 0.06


def test_study_mode_usable_without_plates(trial: Trial, reference: dict) -> None:
    for joint, (r, rms, _) in _compare(trial, reference, "study").items():
        assert r >= 0.85, f"{joint}: r = {r:.3f}"
        assert rms <= 0.3, f"{joint}: RMS = {rms:.3f} N·m/kg"


def test_force_plate_residuals_are_small(trial: Trial) -> None:
    body = subject_body(trial, MASS_KG, 1.80)
    result = trial_inverse_dynamics(trial, body, "grf")
    t0, t1 = _single_support(trial)
    ss = (result.time_s >= t0) & (result.time_s <= t1)
    weight = MASS_KG * 9.81
    assert np.sqrt(np.mean(result.root_force_n[ss] ** 2)) < 0.05 * weight
    assert np.sqrt(np.mean(result.root_moment_nm[ss] ** 2)) < 0.2 * MASS_KG


def test_angles_follow_opensim_ik_within_three_degrees_and_a_bounded_offset(trial: Trial, data_dir: Path) -> None:
    """The shape (RMS about the mean offset) within 3 degrees of OpenSim's IK, and the mean offset
    itself bounded: OpenSim's knee angle comes from its model's knee, gaitlab's from marker
    joint centres, which puts the knee 6.2 (right) and 4.5 (left) degrees more extended on
    average (measured); the hip and ankle offsets measured at most 1.9 degrees."""
    ik = read_opensim_table(data_dir / "opensim-gait2354" / "subject01_walk1_ik.mot")
    signs = {  # column, sign, largest mean offset [deg] allowed
        "hip_r": ("hip_flexion_r", 1, 2.5),
        "knee_r": ("knee_angle_r", -1, 7.0),
        "ankle_r": ("ankle_angle_r", 1, 2.5),
        "hip_l": ("hip_flexion_l", 1, 2.5),
        "knee_l": ("knee_angle_l", -1, 7.0),
        "ankle_l": ("ankle_angle_l", 1, 2.5),
    }
    kin = trial.kinematics
    for joint, (column, sign, max_offset_deg) in signs.items():
        theirs = sign * np.radians(ik.column(column)) if ik.in_degrees else sign * ik.column(column)
        ours = np.interp(ik.time_s, kin.time_s, kin.angle(joint))
        diff = np.degrees(ours - theirs)
        assert abs(diff.mean()) < max_offset_deg, f"{joint}: mean offset {diff.mean():.2f} deg"
        assert np.sqrt(np.mean((diff - diff.mean()) ** 2)) < 3.0, joint


def test_without_the_static_trial_the_clusters_find_knee_and_ankle(data_dir: Path) -> None:
    """The walking trial has no knee or ankle landmark: SCoRE centres of the thigh, shank and foot
    clusters stand in. Measured against OpenSim's IK: knee r 0.999 / 0.998, ankle 0.962 / 0.932
    (0.997 / 0.997 and 0.965 / 0.938 with the static trial's landmarks)."""
    d = data_dir / "opensim-gait2354"
    trial = load_trial(d / "subject01_walk1.trc")
    assert trial.kinematics.metadata["joint_centre_methods"]["knee_r"] == "score"
    ik = read_opensim_table(d / "subject01_walk1_ik.mot")
    kin = trial.kinematics
    for joint, column, sign, r_min in (
        ("knee_r", "knee_angle_r", -1, 0.98), ("knee_l", "knee_angle_l", -1, 0.98),
        ("ankle_r", "ankle_angle_r", 1, 0.9), ("ankle_l", "ankle_angle_l", 1, 0.9),
    ):  # fmt: skip
        theirs = sign * np.radians(ik.column(column))
        ours = np.interp(ik.time_s, kin.time_s, kin.angle(joint))
        assert np.corrcoef(ours, theirs)[0, 1] > r_min, joint
