"""Markers → joint centres → sagittal angles (gaitlab.kinematics).

A stick figure generated from known angles and lengths (2D forward kinematics embedded in 3D
with marker offsets) must give those angles back to 1e-9; on the real OpenSim Gait2354 trial
the hip, knee and ankle angles must follow OpenSim's inverse kinematics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.errors import MarkerNotFound, ShapeError, TrajectoryError
from gaitlab.io.read import read_recording
from gaitlab.io.recording import Recording
from gaitlab.joints import JOINTS, joint_index
from gaitlab.kinematics import (
    MARKER_SETS,
    MarkerSet,
    carry_points,
    detect_marker_set,
    harrington_hip_centres,
    joint_centres,
    rigid_fit,
    sagittal_kinematics,
)
from gaitlab.kinematics.axes import align
from gaitlab.trajectory import Trajectory

# -- a stick figure from known angles ---------------------------------------------------------

LENGTHS = {"trunk": 0.52, "thigh": 0.43, "shank": 0.42, "upper_arm": 0.30, "forearm_hand": 0.36}
FOOT = {"heel": 0.06, "toe": 0.19, "height": 0.075}
PW, PD = 0.24, 0.16  # pelvis width and depth [m]
# Harrington 2007 in world-like pelvis axes (x forward, y left, z up) [m]
_AX, _AY, _AZ = (-0.24 * PD * 1e3 - 9.9) / 1e3, (-0.30 * PW * 1e3 - 10.9) / 1e3, (0.33 * PW * 1e3 + 7.3) / 1e3

#: marker names of the synthetic set, by role
STICK = MarkerSet(
    "stick",
    {
        "RASI": "RASI",
        "LASI": "LASI",
        "SACR": "SACR",
        **{
            f"{S}_{role}": f"{S}{suffix}"
            for S in "RL"
            for role, suffix in {
                "knee_lat": "KNL",
                "knee_med": "KNM",
                "ankle_lat": "ANL",
                "ankle_med": "ANM",
                "heel": "HEE",
                "toe": "TOE",
                "shoulder": "SHO",
                "elbow": "ELB",
            }.items()
        },
        **{f"{S}_wrist": (f"{S}WRA", f"{S}WRB") for S in "RL"},
        **{f"{S}_thigh_cluster": tuple(f"{S}TH{k}" for k in "123") for S in "RL"},
        **{f"{S}_shank_cluster": tuple(f"{S}SH{k}" for k in "123") for S in "RL"},
    },
)


def _rot_y(p: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations about +y: a positive pitch turns +z towards +x."""
    c, s = np.cos(p), np.sin(p)
    r = np.zeros((p.size, 3, 3))
    r[:, 0, 0], r[:, 0, 2], r[:, 1, 1], r[:, 2, 0], r[:, 2, 2] = c, s, 1.0, -s, c
    return r


def _at(origin: np.ndarray, pitch: np.ndarray, local: tuple[float, float, float]) -> np.ndarray:
    return origin + np.einsum("tij,j->ti", _rot_y(pitch), np.asarray(local, dtype=float))


def known_angles(n: int = 90, seed: int = 3) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(time, (T, 11) angles, trunk pitch): smooth random walking-like curves [s, rad]."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    phase = 2 * np.pi * t / 0.9
    amp = np.array([0.0, 0.4, 0.5, 0.25, 0.4, 0.5, 0.25, 0.3, 0.3, 0.3, 0.3])
    mean = np.array([0.0, 0.1, 0.4, 0.05, 0.1, 0.4, 0.05, 0.0, 0.5, 0.0, 0.5])
    shift = rng.uniform(0, 2 * np.pi, 11)
    angles = mean + amp * np.sin(phase[:, None] + shift)
    trunk = 0.05 + 0.03 * np.sin(2 * phase)
    return t, angles, trunk


def stick_figure(
    t: np.ndarray, angles: np.ndarray, trunk: np.ndarray, drop: tuple[str, ...] = ()
) -> tuple[Recording, dict[str, np.ndarray]]:
    """Markers of the stick figure (world axes) and its true joint centres."""
    col = joint_index
    mid_hip = np.stack([0.3 + 1.2 * t, 0 * t, 0.95 + 0.02 * np.sin(4 * np.pi * t)], axis=1)
    mid_asis = _at(mid_hip, trunk, (-_AX, 0.0, -_AY))
    pts = {
        "RASI": _at(mid_asis, trunk, (0, -PW / 2, 0)),
        "LASI": _at(mid_asis, trunk, (0, PW / 2, 0)),
        "SACR": _at(mid_asis, trunk, (-PD, 0, 0)),
    }
    truth = {}
    mid_shoulder = _at(mid_hip, trunk, (0, 0, LENGTHS["trunk"]))
    for s, S, y in (("r", "R", -1.0), ("l", "L", 1.0)):
        thigh = trunk - angles[:, col(f"hip_{s}")]
        shank = thigh + angles[:, col(f"knee_{s}")]
        foot = shank - angles[:, col(f"ankle_{s}")]
        upper = trunk - angles[:, col(f"shoulder_{s}")]
        fore = upper - angles[:, col(f"elbow_{s}")]
        hip = mid_hip + np.array([0, y * _AZ, 0])
        knee = _at(hip, thigh, (0, 0, -LENGTHS["thigh"]))
        ankle = _at(knee, shank, (0, 0, -LENGTHS["shank"]))
        shoulder = mid_shoulder + np.array([0, y * 0.19, 0])
        elbow = _at(shoulder, upper, (0, 0, -LENGTHS["upper_arm"]))
        wrist = _at(elbow, fore, (0, 0, -LENGTHS["forearm_hand"]))
        truth.update({f"hip_{s}": hip, f"knee_{s}": knee, f"ankle_{s}": ankle, f"wrist_{s}": wrist})
        pts.update(
            {
                f"{S}KNL": _at(knee, thigh, (0, 0.05 * y, 0)),
                f"{S}KNM": _at(knee, thigh, (0, -0.05 * y, 0)),
                f"{S}ANL": _at(ankle, shank, (0, 0.035 * y, 0)),
                f"{S}ANM": _at(ankle, shank, (0, -0.035 * y, 0)),
                f"{S}HEE": _at(ankle, foot, (-FOOT["heel"], 0, -FOOT["height"])),
                # the toe marker sits 2 cm higher than the heel's: the static trial removes it
                f"{S}TOE": _at(ankle, foot, (FOOT["toe"], 0.01 * y, -FOOT["height"] + 0.02)),
                f"{S}SHO": shoulder,
                f"{S}ELB": elbow,
                f"{S}WRA": _at(wrist, fore, (0.01, 0.02 * y, 0)),
                f"{S}WRB": _at(wrist, fore, (-0.01, -0.02 * y, 0)),
                f"{S}TH1": _at(knee, thigh, (0.05, 0.08 * y, 0.2)),
                f"{S}TH2": _at(knee, thigh, (-0.04, 0.09 * y, 0.25)),
                f"{S}TH3": _at(knee, thigh, (0.0, 0.07 * y, 0.1)),
                f"{S}SH1": _at(ankle, shank, (0.04, 0.06 * y, 0.2)),
                f"{S}SH2": _at(ankle, shank, (-0.03, 0.07 * y, 0.28)),
                f"{S}SH3": _at(ankle, shank, (0.01, 0.05 * y, 0.12)),
            }
        )
    names = [n for n in pts if n not in drop]
    rec = Recording("stick.trc", t, names, np.stack([pts[n] for n in names], axis=1))
    return rec, truth


def stance_labels(t: np.ndarray) -> np.ndarray:
    return np.where((t % 0.9) < 0.45, "right", "left")


@pytest.fixture(scope="module")
def static_trial() -> Recording:
    t = np.arange(30) / 100.0
    rec, _ = stick_figure(t, np.zeros((30, 11)), np.zeros(30))
    return rec


# -- synthetic ---------------------------------------------------------------------------------


def test_stick_figure_angles_recovered(static_trial: Recording) -> None:
    t, angles, trunk = known_angles()
    rec, truth = stick_figure(t, angles, trunk)
    stance = stance_labels(t)
    kin = sagittal_kinematics(rec, STICK, static=static_trial, stance=stance)
    expected = angles.copy()
    foot = {
        s: trunk
        - angles[:, joint_index(f"hip_{s}")]
        + angles[:, joint_index(f"knee_{s}")]
        - angles[:, joint_index(f"ankle_{s}")]
        for s in "rl"
    }
    expected[:, 0] = np.where(stance == "right", foot["r"], foot["l"])
    np.testing.assert_allclose(kin.angles_rad, expected, atol=1e-9)
    np.testing.assert_allclose(kin.segment_pitch_rad["trunk"], trunk, atol=1e-9)
    np.testing.assert_allclose(kin.segment_pitch_rad["foot_l"], foot["l"], atol=1e-9)
    for name in ("hip_r", "knee_l", "ankle_r", "wrist_l"):
        np.testing.assert_allclose(kin.points_m[name], truth[name][:, [0, 2]], atol=1e-9)
    assert kin.flags == ()
    assert kin.metadata["joint_centre_methods"]["hip_r"] == "harrington2007"
    assert kin.metadata["joint_centre_methods"]["knee_r"] == "epicondyle_midpoint"


def test_segment_lengths_and_foot_geometry(static_trial: Recording) -> None:
    t, angles, trunk = known_angles()
    rec, _ = stick_figure(t, angles, trunk)
    kin = sagittal_kinematics(rec, STICK, static=static_trial, stance=stance_labels(t))
    for link, length in LENGTHS.items():
        key = link if link == "trunk" else f"{link}_r"
        assert kin.segment_lengths_m[key] == pytest.approx(length, abs=1e-9)
    # Heel and toe markers: toe 2 cm higher, so the heel → toe line tilts; check the heel end.
    assert kin.segment_lengths_m["foot_heel_l"] + kin.segment_lengths_m["foot_toe_l"] == pytest.approx(
        np.hypot(FOOT["heel"] + FOOT["toe"], 0.02), abs=1e-9
    )


def test_static_cluster_calibration_carries_knee_and_ankle(static_trial: Recording) -> None:
    t, angles, trunk = known_angles()
    hidden = tuple(f"{S}{m}" for S in "RL" for m in ("KNL", "KNM", "ANL", "ANM"))
    rec, truth = stick_figure(t, angles, trunk, drop=hidden)
    jc = joint_centres(rec, STICK, static=static_trial)
    assert jc.methods["knee_l"] == "static_cluster" and jc.methods["ankle_r"] == "static_cluster"
    for name in ("knee_r", "knee_l", "ankle_r", "ankle_l"):
        np.testing.assert_allclose(jc.points_m[name], truth[name], atol=1e-9)
    kin = sagittal_kinematics(rec, STICK, static=static_trial, stance=stance_labels(t))
    np.testing.assert_allclose(kin.angles_rad[:, 1:7], angles[:, 1:7], atol=1e-9)


def test_lateral_marker_fallback_is_exact_in_the_sagittal_plane(static_trial: Recording) -> None:
    t, angles, trunk = known_angles()
    medial = tuple(f"{S}{m}" for S in "RL" for m in ("KNM", "ANM"))
    rec, _ = stick_figure(t, angles, trunk, drop=medial)
    kin = sagittal_kinematics(rec, STICK, static=None, stance=stance_labels(t))
    np.testing.assert_allclose(kin.angles_rad[:, 1:3], angles[:, 1:3], atol=1e-9)
    assert "knee_r_lateral_marker" in kin.flags and "foot_offset_from_midstance" in kin.flags


def test_arms_absent_are_neutral(static_trial: Recording) -> None:
    t, angles, trunk = known_angles()
    arms = tuple(f"{S}{m}" for S in "RL" for m in ("ELB", "WRA", "WRB"))
    rec, _ = stick_figure(t, angles, trunk, drop=arms)
    kin = sagittal_kinematics(rec, STICK, static=static_trial, stance=stance_labels(t))
    assert "arms_neutral" in kin.flags
    arm_cols = [joint_index(j) for j in ("shoulder_r", "elbow_r", "shoulder_l", "elbow_l")]
    assert np.all(kin.angles_rad[:, arm_cols] == 0.0)
    assert "elbow_r" not in kin.points_m and "upper_arm_r" not in kin.segment_lengths_m


def test_trunk_falls_back_to_pelvis_with_static_offset(static_trial: Recording) -> None:
    t, angles, trunk = known_angles()
    shoulders = tuple(f"{S}{m}" for S in "RL" for m in ("SHO", "ELB", "WRA", "WRB"))
    rec, _ = stick_figure(t, angles, trunk, drop=shoulders)
    static, _ = stick_figure(np.arange(5) / 100.0, np.zeros((5, 11)), np.zeros(5), drop=shoulders)
    kin = sagittal_kinematics(rec, STICK, static=static, stance=stance_labels(t))
    np.testing.assert_allclose(kin.segment_pitch_rad["trunk"], trunk, atol=1e-9)
    assert "trunk_from_pelvis" in kin.flags


def test_to_trajectory() -> None:
    t, angles, trunk = known_angles()
    rec, _ = stick_figure(t, angles, trunk)
    kin = sagittal_kinematics(rec, STICK, stance=stance_labels(t))
    traj = kin.to_trajectory(5, 50)
    assert isinstance(traj, Trajectory) and traj.n_frames == 46
    np.testing.assert_allclose(traj.trunk_pitch(), trunk[5:51], atol=1e-9)
    assert traj.metadata["marker_set"] == "stick"


def test_missing_marker_message_lists_needed_and_present() -> None:
    t, angles, trunk = known_angles(n=20)
    rec, _ = stick_figure(t, angles, trunk, drop=("RKNL", "RKNM"))
    # without clusters either (their SCoRE centre would stand in for the knee landmarks)
    no_clusters = MarkerSet("stick", {r: n for r, n in STICK.roles.items() if not r.endswith("_cluster")})
    with pytest.raises(MarkerNotFound) as err:
        joint_centres(rec, no_clusters)
    text = str(err.value)
    assert "knee_r" in text and "RKNL" in text and "RKNM" in text
    assert "the file has: RASI, LASI, SACR" in text
    rec2, _ = stick_figure(t, angles, trunk, drop=("SACR",))
    with pytest.raises(
        MarkerNotFound,
        match="hip joint centres.*missing markers RPSI \\+ LPSI, or SACR; the file has: RASI, LASI",
    ):
        joint_centres(rec2, MarkerSet("pelvis", {**STICK.roles, "RPSI": "RPSI", "LPSI": "LPSI"}))


def test_stance_argument_is_validated() -> None:
    t, angles, trunk = known_angles(n=20)
    rec, _ = stick_figure(t, angles, trunk)
    with pytest.raises(ShapeError, match=r"expected stance of shape \(T,\) with T = 20, got \(19,\)"):
        sagittal_kinematics(rec, STICK, stance=stance_labels(t)[:-1])


def test_rigid_fit_recovers_a_random_pose() -> None:
    rng = np.random.default_rng(7)
    ref = rng.normal(size=(5, 3))
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.linalg.det(q))
    cur = ref @ q.T + [0.1, -0.2, 0.3]
    cur[2] = np.nan  # one marker unseen: the other four still fit
    rot, shift = rigid_fit(ref, cur[None])
    np.testing.assert_allclose(rot[0], q, atol=1e-12)
    np.testing.assert_allclose(carry_points(ref, ref[:1], cur[None])[0, 0], ref[0] @ q.T + [0.1, -0.2, 0.3])
    assert np.isnan(rigid_fit(ref, np.full((1, 5, 3), np.nan))[0]).all()


def test_harrington_formula_in_pelvis_frame() -> None:
    rasi = np.array([[0.0, -0.12, 1.0]])
    lasi = np.array([[0.0, 0.12, 1.0]])
    sacr = np.array([[-0.15, 0.0, 1.0]])
    hip_r, hip_l = harrington_hip_centres(rasi, lasi, sacr)
    # PW = 240 mm, PD = 150 mm: x = -45.9, z(up) = -82.9, lateral = 86.5 mm
    np.testing.assert_allclose(hip_r[0], [-0.0459, -0.0865, 1.0 - 0.0829], atol=1e-12)
    np.testing.assert_allclose(hip_l[0], [-0.0459, 0.0865, 1.0 - 0.0829], atol=1e-12)


def test_detect_marker_set_picks_each_shipped_set() -> None:
    for name, mset in MARKER_SETS.items():
        names = mset.all_names()
        rec = Recording("x", np.arange(2.0), names, np.zeros((2, len(names), 3)))
        assert detect_marker_set(rec).name == name
    rec = Recording("odd.trc", np.arange(2.0), ("A", "B"), np.zeros((2, 2, 3)))
    with pytest.raises(MarkerNotFound, match="odd.trc: no known marker set matches .*the file has: A, B"):
        detect_marker_set(rec)


def test_joint_names_cover_public_order() -> None:
    t, angles, trunk = known_angles(n=10)
    rec, _ = stick_figure(t, angles, trunk)
    kin = sagittal_kinematics(rec, STICK, stance=stance_labels(t))
    assert kin.angles_rad.shape == (10, len(JOINTS))
    assert set(kin.segment_pitch_rad) == set(__import__("gaitlab").LINKS)


# -- real data ---------------------------------------------------------------------------------


def _ik_table(path: Path) -> dict[str, np.ndarray]:
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip() == "endheader") + 1
    names = lines[start].split()
    data = np.array([[float(v) for v in line.split()] for line in lines[start + 1 :] if line.strip()])
    return {n: data[:, j] for j, n in enumerate(names)}


def _compare(ours_deg: np.ndarray, ref_deg: np.ndarray) -> tuple[float, float, float]:
    """RMS of the difference once its mean is removed, that mean (ours − theirs) [°], and r."""
    diff = ours_deg - ref_deg
    offset = float(diff.mean())
    return float(np.sqrt(np.mean((diff - offset) ** 2))), offset, float(np.corrcoef(ours_deg, ref_deg)[0, 1])


#: Measured mean of gaitlab − OpenSim IK on subject01_walk1 [°] (docs/kinematics.md): the hip
#: is referenced to the trunk line, not the pelvis, and the knee centres differ. A change of
#: more than OFFSET_TOLERANCE_DEG in any of them is a change of the angle definitions.
IK_OFFSETS_DEG = {"hip_r": 1.5, "knee_r": -6.2, "ankle_r": -1.7, "hip_l": 1.8, "knee_l": -4.5, "ankle_l": 0.2}
#: Measured mean of gaitlab − the lab's Plug-in-Gait angles of kineticstoolkit walk.c3d [°]:
#: Plug-in Gait's hip is relative to its pelvis (tilted about 11° here), gaitlab's to a trunk
#: line that, with no static trial, is the pelvis with its median pitch counted as upright;
#: the knee and ankle zeros follow each model's segment axes.
CGM_OFFSETS_DEG = {
    "hip_r": -7.6,
    "knee_r": 2.9,
    "ankle_r": -0.7,
    "hip_l": -7.5,
    "knee_l": 3.1,
    "ankle_l": 2.6,
}
OFFSET_TOLERANCE_DEG = 0.5


def test_gait2354_matches_opensim_ik(data_dir: Path) -> None:
    folder = data_dir / "opensim-gait2354"
    walk = align(read_recording(folder / "subject01_walk1.trc", forces=folder / "subject01_walk1_grf.mot"))
    static = align(read_recording(folder / "subject01_static.trc"))
    kin = sagittal_kinematics(walk, static=static)
    assert kin.metadata["marker_set"] == "opensim-gait2354"
    assert kin.metadata["joint_centre_methods"]["knee_r"] == "static_cluster"
    ik = _ik_table(folder / "subject01_walk1_ik.mot")
    frames = np.array([int(np.argmin(np.abs(kin.time_s - x))) for x in ik["time"]])
    assert np.allclose(kin.time_s[frames], ik["time"], atol=1e-6)
    for s in "rl":
        for joint, ref in (
            ("hip", ik[f"hip_flexion_{s}"]),
            ("knee", -ik[f"knee_angle_{s}"]),
            ("ankle", ik[f"ankle_angle_{s}"]),
        ):
            name = f"{joint}_{s}"
            rms, offset, r = _compare(np.degrees(kin.angle(name))[frames], ref)
            assert rms < 3.0, f"{name}: {rms:.2f} deg RMS against OpenSim IK"
            assert r > 0.9, f"{name}: correlation {r:.3f} against OpenSim IK"
            assert abs(offset - IK_OFFSETS_DEG[name]) < OFFSET_TOLERANCE_DEG, (
                f"{name}: mean offset {offset:.2f} deg against OpenSim IK, measured {IK_OFFSETS_DEG[name]}"
            )


def test_conventional_gait_model_matches_lab_angles(data_dir: Path) -> None:
    rec = align(read_recording(data_dir / "kineticstoolkit" / "walk.c3d"))
    kin = sagittal_kinematics(rec)
    assert kin.metadata["marker_set"] == "cgm-helen-hayes"
    lab = rec.metadata["model_outputs"]
    for s, S in (("r", "R"), ("l", "L")):
        for joint, label, limit in (
            ("hip", "HipAngles", 1.5),
            ("knee", "KneeAngles", 1.5),
            ("ankle", "AnkleAngles", 3.0),
        ):
            name = f"{joint}_{s}"
            ref = np.asarray(lab[f"{S}{label}"])[:, 0]
            rms, offset, r = _compare(np.degrees(kin.angle(name)), ref)
            assert rms < limit and r > 0.99, f"{name}: {rms:.2f} deg RMS, r = {r:.4f}"
            assert abs(offset - CGM_OFFSETS_DEG[name]) < OFFSET_TOLERANCE_DEG, (
                f"{name}: mean offset {offset:.2f} deg against the lab, measured {CGM_OFFSETS_DEG[name]}"
            )


@pytest.mark.parametrize(
    "trial, forces, marker_set",
    [
        ("bmc/walk1.trc", "bmc/walk1.forces", "bmc"),
        ("bmc/walk2.trc", "bmc/walk2.forces", "bmc"),
        ("kineticstoolkit/Qualisys.c3d", None, "qualisys-full-body"),
    ],
)
def test_real_trials_give_plausible_angles(
    data_dir: Path, trial: str, forces: str | None, marker_set: str
) -> None:
    rec = align(read_recording(data_dir / trial, forces=data_dir / forces if forces else None))
    kin = sagittal_kinematics(rec)
    assert kin.metadata["marker_set"] == marker_set
    assert np.isfinite(kin.angles_rad).all()
    knee = np.degrees(kin.angles_rad[:, [joint_index("knee_r"), joint_index("knee_l")]])
    assert 45 < np.ptp(knee[:, 0]) < 80 and 45 < np.ptp(knee[:, 1]) < 80
    for s in "rl":
        assert 0.3 < kin.segment_lengths_m[f"thigh_{s}"] < 0.55
        assert 0.3 < kin.segment_lengths_m[f"shank_{s}"] < 0.55


def test_unseen_markers_give_nan_frames_that_to_trajectory_names() -> None:
    t, angles, trunk = known_angles()
    rec, _ = stick_figure(t, angles, trunk)
    points = np.array(rec.points_m)
    points[40:44, rec.point_names.index("LKNL")] = np.nan
    gappy = Recording(rec.source, rec.time_s, rec.point_names, points)
    kin = sagittal_kinematics(gappy, STICK, stance=stance_labels(t))
    bad = ~np.isfinite(kin.angles_rad).all(axis=1)
    assert np.flatnonzero(bad).tolist() == [40, 41, 42, 43]
    with pytest.raises(TrajectoryError, match="angles of joint 'hip_l' are NaN or infinite at frames 40-43"):
        kin.to_trajectory()
    assert kin.to_trajectory(44).n_frames == t.size - 44
