"""Force-plate (bottom-up) and study (top-down) inverse dynamics agree on consistent data.

A synthetic single-support motion is made by forward kinematics of the sliding right-stance
model; its exact ground reaction (the root forces of the study mode) is fed back as a force
plate. Bottom-up torques must then equal top-down torques, and the residuals vanish.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import pytest

import gaitlab
from gaitlab.body.model import StanceModel
from gaitlab.dynamics.measured import inverse_dynamics_grf, inverse_dynamics_study
from gaitlab.io.recording import ForcePlate
from gaitlab.trajectory import to_trunk_pitch


@dataclass(frozen=True)
class Motion:
    time_s: np.ndarray
    stance: np.ndarray
    angles_rad: np.ndarray
    segment_pitch_rad: dict
    points_m: dict
    segment_lengths_m: dict = field(default_factory=dict)


def _synthetic_motion(body: gaitlab.Body, n: int = 801, rate: float = 1000.0) -> Motion:
    t = np.arange(n) / rate
    rng = np.random.default_rng(12)
    amp, freq, ph = rng.uniform(0.05, 0.3, 11), rng.uniform(0.5, 1.5, 11), rng.uniform(0, 6, 11)
    angles = amp * np.sin(2 * np.pi * freq * t[:, None] + ph)
    pivot = np.column_stack([0.3 * t + 0.02 * np.sin(3 * t), 0.01 * np.sin(5 * t)])
    sm = StanceModel.from_body(body, "right", root="sliding")
    fid = {name: sm.model.getFrameId(name) for name in ("trunk", "shank_r", "foot_l")}
    points = {name: np.empty((n, 2)) for name in ("mid_hip", "ankle_r", "ankle_l")}
    for k in range(n):
        q = sm.to_model(np.concatenate([pivot[k], angles[k]]))
        pin.framesForwardKinematics(sm.model, sm.data, q)
        for key, frame in (("mid_hip", "trunk"), ("ankle_r", "shank_r"), ("ankle_l", "foot_l")):
            points[key][k] = sm.data.oMf[fid[frame]].translation[[0, 2]]
    stance = np.full(n, "right")
    trunk = to_trunk_pitch(angles, stance)[:, 0]
    j = {name: angles[:, gaitlab.joint_index(name)] for name in gaitlab.JOINTS}
    pitch = {"trunk": trunk, "foot_r": j["ground"], "foot_l": trunk - j["hip_l"] + j["knee_l"] - j["ankle_l"]}
    return Motion(t, stance, angles, pitch, points)


def test_bottom_up_equals_top_down_with_consistent_reactions() -> None:
    body = gaitlab.build_body(70.0, 1.72)
    motion = _synthetic_motion(body)
    smooth = gaitlab.Smoothing("none")
    study = inverse_dynamics_study(body, motion, smooth, personalise=False)
    force_xz, moment = study.root_force_n, study.root_moment_nm
    # the ground reaction acts through the sole point below the ankle
    pitch = motion.segment_pitch_rad["foot_r"]
    sole = motion.points_m["ankle_r"] + body.ankle_height_m * np.column_stack(
        [-np.sin(pitch), -np.cos(pitch)]
    )
    pivot = motion.points_m["ankle_r"]  # the default pivot: at the ankle
    # put the reaction on the horizontal line through the sole point where its moment about
    # the pivot matches: M = r_z F_x - r_x F_z
    r_z = sole[:, 1] - pivot[:, 1]
    cop_x = pivot[:, 0] + (r_z * force_xz[:, 0] - moment) / force_xz[:, 1]
    n = motion.time_s.size
    plate = ForcePlate(
        "synthetic",
        motion.time_s,
        np.column_stack([force_xz[:, 0], np.zeros(n), force_xz[:, 1]]),
        np.column_stack([cop_x, np.zeros(n), sole[:, 1]]),
        np.zeros((n, 3)),
        foot="right",
    )
    assert force_xz[:, 1].min() > 100  # the synthetic walker presses on the floor throughout
    grf = inverse_dynamics_grf(body, motion, [plate], smooth, personalise=False)
    inner = slice(5, -5)  # one-sided difference formulas differ at the ends
    scale = np.abs(study.torques_nm[inner]).max()
    np.testing.assert_allclose(grf.torques_nm[inner], study.torques_nm[inner], atol=2e-3 * scale)
    assert np.abs(grf.root_force_n[inner]).max() < 2e-3 * np.abs(force_xz).max()
    assert np.abs(grf.root_moment_nm[inner]).max() < 2e-3 * scale


def test_force_plate_mode_needs_plates() -> None:
    body = gaitlab.build_body(70.0, 1.72)
    motion = _synthetic_motion(body, n=50)
    with pytest.raises(gaitlab.GaitlabError, match="force-plate mode needs at least one force plate"):
        inverse_dynamics_grf(body, motion, [], personalise=False)
