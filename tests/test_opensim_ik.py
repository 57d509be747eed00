"""OpenSim IK results as kinematics: signs against the file's own columns, the knee convention,
stance from the foot paths, and the trial pipeline (``gaitlab id walk_ik.mot``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.dynamics.trial import load_trial
from gaitlab.errors import FormatError, TrialCutWarning
from gaitlab.io import read_opensim_table
from gaitlab.kinematics.opensim_ik import cut_ik_to_straight, ik_kinematics, is_ik_table

RATE_HZ = 100.0


def _coordinates(knee_flexion_sign: float, n: int = 300) -> dict[str, np.ndarray]:
    """Two strides of a sinusoidal walk [deg, m]; the left leg half a cycle behind the right."""
    t = np.arange(n) / RATE_HZ
    phase = 2 * np.pi * t / 1.1
    out = {"time": t, "pelvis_tilt": 3.0 + np.sin(2 * phase), "pelvis_tx": 1.3 * t, "pelvis_ty": 1.0 + 0 * t}
    out["pelvis_tz"] = 0 * t
    out["lumbar_extension"] = -5.0 + 0 * t
    for s, shift in (("r", 0.0), ("l", np.pi)):
        out[f"hip_flexion_{s}"] = 10.0 + 22.0 * np.cos(phase + shift)
        out[f"knee_angle_{s}"] = knee_flexion_sign * (30.0 + 28.0 * np.cos(phase + shift + 1.2))
        out[f"ankle_angle_{s}"] = 4.0 * np.sin(phase + shift)
        out[f"arm_flex_{s}"] = -15.0 * np.cos(phase + shift)
        out[f"elbow_flex_{s}"] = 25.0 + 0 * t
    return out


def _write_mot(path: Path, coords: dict[str, np.ndarray], in_degrees: str | None = "yes") -> Path:
    names = list(coords)
    head = ["Coordinates", "version=1", f"nRows={len(coords['time'])}", f"nColumns={len(names)}"]
    if in_degrees is not None:
        head.append(f"inDegrees={in_degrees}")
    rows = ["\t".join(f"{coords[c][k]:.8f}" for c in names) for k in range(len(coords["time"]))]
    path.write_text("\n".join([*head, "endheader", "\t".join(names), *rows]) + "\n")
    return path


@pytest.mark.parametrize(("sign", "convention"), [(-1.0, "flexion negative"), (1.0, "flexion positive")])
def test_angles_follow_the_documented_signs(tmp_path, sign, convention):
    coords = _coordinates(sign)
    kin = ik_kinematics(read_opensim_table(_write_mot(tmp_path / "walk_ik.mot", coords)))
    assert kin.metadata["knee_convention"].startswith(convention)
    deg = np.rad2deg
    for s in "rl":
        np.testing.assert_allclose(deg(kin.angle(f"knee_{s}")), sign * coords[f"knee_angle_{s}"], atol=1e-6)
        hip = coords[f"hip_flexion_{s}"] - coords["lumbar_extension"]
        np.testing.assert_allclose(deg(kin.angle(f"hip_{s}")), hip, atol=1e-6)
        np.testing.assert_allclose(deg(kin.angle(f"ankle_{s}")), coords[f"ankle_angle_{s}"], atol=1e-6)
        np.testing.assert_allclose(deg(kin.angle(f"shoulder_{s}")), coords[f"arm_flex_{s}"], atol=1e-6)
        np.testing.assert_allclose(deg(kin.angle(f"elbow_{s}")), 25.0, atol=1e-6)
    trunk = -(coords["pelvis_tilt"] + coords["lumbar_extension"])
    np.testing.assert_allclose(deg(kin.segment_pitch_rad["trunk"]), trunk, atol=1e-6)
    # the public chain closes: ground = p_trunk − hip + knee − ankle of the stance side
    for s, stance in (("r", "right"), ("l", "left")):
        on = kin.stance == stance
        chain = (
            trunk - deg(kin.angle(f"hip_{s}")) + deg(kin.angle(f"knee_{s}")) - deg(kin.angle(f"ankle_{s}"))
        )
        np.testing.assert_allclose(deg(kin.angle("ground"))[on], chain[on], atol=1e-6)


def test_stance_from_the_foot_paths_alternates(tmp_path):
    kin = ik_kinematics(read_opensim_table(_write_mot(tmp_path / "walk_ik.mot", _coordinates(-1.0))))
    strikes = [e for e in kin.events if e.kind == "heel_strike"]
    assert len(strikes) >= 3
    assert all(a.side != b.side for a, b in zip(strikes, strikes[1:]))
    # Zeni: a heel strikes when it is furthest ahead of the pelvis
    for e in strikes:
        s = e.side[0]
        k = int(round(e.time_s * RATE_HZ))
        lo = max(0, k - 30)
        ahead = kin.points_m[f"heel_{s}"][lo : k + 30, 0] - kin.points_m["mid_hip"][lo : k + 30, 0]
        assert abs(lo + int(np.argmax(ahead)) - k) <= 1


def test_radians_table_and_missing_unit(tmp_path):
    coords = _coordinates(-1.0)
    in_rad = {
        k: (v if k in ("time", "pelvis_tx", "pelvis_ty", "pelvis_tz") else np.deg2rad(v))
        for k, v in coords.items()
    }
    kin = ik_kinematics(read_opensim_table(_write_mot(tmp_path / "rad.mot", in_rad, "no")))
    np.testing.assert_allclose(np.rad2deg(kin.angle("knee_r")), -coords["knee_angle_r"], atol=1e-6)
    with pytest.raises(FormatError, match=r"nounit\.mot: the header has no inDegrees"):
        ik_kinematics(read_opensim_table(_write_mot(tmp_path / "nounit.mot", coords, None)))


def test_a_table_without_leg_coordinates_is_named(tmp_path):
    coords = _coordinates(-1.0)
    del coords["ankle_angle_l"]
    table = read_opensim_table(_write_mot(tmp_path / "walk_ik.mot", coords))
    assert not is_ik_table(table.columns)
    with pytest.raises(FormatError, match=r"walk_ik\.mot: not an OpenSim IK table: no column ankle_angle_l"):
        ik_kinematics(table)


def test_no_arm_coordinates_means_arms_neutral(tmp_path):
    coords = {k: v for k, v in _coordinates(1.0).items() if "arm" not in k and "elbow" not in k}
    kin = ik_kinematics(read_opensim_table(_write_mot(tmp_path / "walk_ik.mot", coords)))
    assert "arms_neutral" in kin.flags
    assert not kin.angle("shoulder_r").any()


def test_load_trial_sends_an_ik_table_to_the_ik_path(tmp_path):
    trial = load_trial(_write_mot(tmp_path / "walk_ik.mot", _coordinates(-1.0)))
    assert trial.kinematics.metadata["marker_set"] == "opensim-ik"
    assert trial.recording.force_plates == ()
    assert "height_from_pelvis" in trial.kinematics.flags


def _corpus(data_dir: Path, name: str) -> Path:
    """``data_dir / name``; the test skips when the data folder lacks it."""
    if not (data_dir / name).exists():
        pytest.skip(f"{name} is not in GAITLAB_DATA")
    return data_dir / name


def _ik(data_dir: Path, name: str):
    return read_opensim_table(_corpus(data_dir, name))


@pytest.mark.parametrize(
    ("name", "knee_sign"),
    [("opensim-gait2354/subject01_walk1_ik.mot", -1.0), ("corpus/T28_opencap_walk_ik.mot", 1.0)],
)
def test_corpus_ik_angles_are_the_files_columns(data_dir, name, knee_sign):
    table = _ik(data_dir, name)
    kin = ik_kinematics(table)
    assert kin.metadata["knee_sign"] == knee_sign
    deg = np.rad2deg
    for s in "rl":
        np.testing.assert_allclose(
            deg(kin.angle(f"knee_{s}")), knee_sign * table.column(f"knee_angle_{s}"), atol=1e-9
        )
        hip = table.column(f"hip_flexion_{s}") - table.column("lumbar_extension")
        np.testing.assert_allclose(deg(kin.angle(f"hip_{s}")), hip, atol=1e-9)
        np.testing.assert_allclose(deg(kin.angle(f"ankle_{s}")), table.column(f"ankle_angle_{s}"), atol=1e-9)
    assert {e.side for e in kin.events} == {"right", "left"}


def test_gait2354_ik_knee_matches_the_marker_knee(data_dir):
    base = data_dir / "opensim-gait2354"
    ik = ik_kinematics(read_opensim_table(base / "subject01_walk1_ik.mot"))
    markers = load_trial(base / "subject01_walk1.trc", static=base / "subject01_static.trc").kinematics
    for joint in ("knee_r", "knee_l"):
        marker_knee = np.interp(ik.time_s, markers.time_s, markers.angle(joint))
        assert np.corrcoef(ik.angle(joint), marker_knee)[0, 1] >= 0.98
    # the same heel strikes as the marker pipeline, within two frames
    for e in (e for e in ik.events if e.kind == "heel_strike"):
        near = [m for m in markers.events if m.kind == e.kind and m.side == e.side]
        assert min(abs(m.time_s - e.time_s) for m in near) < 2.5 / 60.0


def test_a_turn_at_the_start_is_cut_with_a_warning(tmp_path):
    coords = _coordinates(-1.0, n=400)
    t = coords["time"]
    coords["pelvis_rotation"] = np.where(t < 1.0, -60.0 * (1.0 - t), 0.0)  # turning into the walkway
    table = read_opensim_table(_write_mot(tmp_path / "turn_ik.mot", coords))
    with pytest.warns(
        TrialCutWarning, match=r"turn_ik\.mot: pelvis_rotation turns by more than 20°; kept rows"
    ):
        cut = cut_ik_to_straight(table)
    assert 0.3 < cut.time_s[0] < 1.0 and cut.time_s[-1] == pytest.approx(t[-1])
    straight = read_opensim_table(_write_mot(tmp_path / "straight_ik.mot", _coordinates(-1.0)))
    assert cut_ik_to_straight(straight) is straight


def test_corpus_opencap_trial_is_cut_at_its_turn(data_dir):
    with pytest.warns(TrialCutWarning, match=r"dropped 0\.00-0\.4\d s"):
        trial = load_trial(_corpus(data_dir, "corpus/T28_opencap_walk_ik.mot"))
    assert trial.kinematics.metadata["knee_convention"].startswith("flexion positive")
    assert trial.kinematics.time_s[0] == pytest.approx(0.5, abs=0.05)
