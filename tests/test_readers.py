"""File readers: synthetic files (always run) and the real recordings (skipped without GAITLAB_DATA)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitlab.errors import FormatError, FormatWarning, UnitsError
from gaitlab.io import (
    read_c3d,
    read_forces,
    read_grf_mot,
    read_opensim_table,
    read_positions_csv,
    read_recording,
    read_trc,
    read_video_csv,
    read_winter_table,
)
from gaitlab.io.forces import cop_and_free_moment
from gaitlab.io.units import check_length_units, detect_length_unit, length_factor, moment_factor
from tests._bad_files import (
    corrupted_copy,
    drop_trc_column,
    flipped_copy,
    inverted_copy,
    set_trc_units,
    truncated_copy,
    walker_points,
    write_trc,
)

G = 9.81
#: Mass of the OpenSim Gait2354 example subject (its scaled model; data README) [kg].
GAIT2354_MASS_KG = 72.6


# --- units ---------------------------------------------------------------------------------


def test_length_and_moment_factors():
    assert length_factor("mm") == 0.001 and length_factor("Millimeters") == 0.001
    assert length_factor("cm") == 0.01 and length_factor("m") == 1.0
    assert moment_factor("Nmm") == 0.001 and moment_factor("N.m") == 1.0 and moment_factor("N·mm") == 0.001
    with pytest.raises(UnitsError, match=r"unknown length unit 'inch'; expected one of m, cm, mm"):
        length_factor("inch")


def test_units_check_names_file_declared_unit_and_guess():
    points_mm, _ = walker_points(scale=1000.0)
    with pytest.raises(UnitsError) as err:
        check_length_units(points_mm * 1.0, "m", "data/walk.trc")
    assert str(err.value).startswith("walk.trc: declared units 'm' but markers span ")
    assert str(err.value).endswith(" m; the data look like millimetres")
    with pytest.raises(
        UnitsError, match=r"declared units 'mm' but markers span 0\.00\d+ m; the data look like metres"
    ):
        check_length_units(walker_points(scale=1.0)[0] * 0.001, "mm", "tiny.trc")
    assert detect_length_unit(points_mm, "x.csv") == "mm"
    assert detect_length_unit(points_mm / 10.0, "x.csv") == "cm"
    assert detect_length_unit(points_mm / 1000.0, "x.csv") == "m"
    with pytest.raises(UnitsError, match="not a walking human"):
        detect_length_unit(points_mm * 1e6, "huge.csv")


def test_cop_and_free_moment_closed_form():
    rng = np.random.default_rng(7)
    n = 50
    force = np.column_stack([rng.normal(0, 50, n), rng.normal(0, 50, n), rng.uniform(100, 900, n)])
    centre = np.array([0.3, 1.2, 0.0])
    r = np.column_stack([rng.uniform(-0.2, 0.2, n), rng.uniform(-0.25, 0.25, n), np.zeros(n)])
    tz = rng.normal(0, 5, n)
    normal = np.array([0.0, 0.0, 1.0])
    moment = np.cross(r, force) + tz[:, None] * normal
    cop, free = cop_and_free_moment(force, moment, centre, normal, 20.0)
    np.testing.assert_allclose(cop, centre + r, atol=1e-12)
    np.testing.assert_allclose(free[:, 2], tz, atol=1e-12)
    cop0, free0 = cop_and_free_moment(force * 0.0, moment * 0.0, centre, normal, 20.0)
    assert np.isnan(cop0).all() and not free0.any()


# --- synthetic files -----------------------------------------------------------------------


def test_synthetic_trc_reads_in_metres(tmp_path):
    points, names = walker_points()
    points[3, 1] = np.nan
    rec = read_trc(write_trc(tmp_path / "w.trc", points, names, 100.0, "mm"))
    assert rec.point_names == tuple(names) and rec.points_m.shape == (30, 4, 3)
    np.testing.assert_allclose(rec.points_m[0], points[0] / 1000.0, atol=1e-8)
    assert np.isnan(rec.points_m[3, 1]).all()
    assert rec.metadata["units"] == "mm" and rec.metadata["rate_hz"] == 100.0
    assert rec.rate_hz == pytest.approx(100.0)


def test_synthetic_trc_declared_metres_but_millimetres(tmp_path):
    points, names = walker_points()
    path = write_trc(tmp_path / "walk.trc", points, names, 100.0, "m")
    with pytest.raises(
        UnitsError,
        match=r"walk\.trc: declared units 'm' but markers span \d+\.\d m; the data look like millimetres",
    ):
        read_trc(path)
    assert read_trc(path, units="mm").metadata["units_source"] == "parameter"


def test_positions_csv_units_comment_parameter_and_detection(tmp_path):
    path = tmp_path / "joints.csv"
    path.write_text(
        "# pose estimate\n# units: mm\ntime,hip_x,hip_y,hip_z,ankle_x,ankle_y,ankle_z\n"
        "0.00,0,0,900,100,0,80\n0.01,10,0,905,,,\n0.02,20,0,910,120,0,82\n"
    )
    rec = read_positions_csv(path)
    assert rec.point_names == ("hip", "ankle") and rec.metadata["units"] == "mm"
    np.testing.assert_allclose(rec.point("hip")[2], [0.02, 0.0, 0.91])
    assert np.isnan(rec.point("ankle")[1]).all()
    assert rec.metadata["rate_hz"] == pytest.approx(100.0)
    path.write_text(path.read_text().replace("# units: mm\n", ""))
    detected = read_positions_csv(path)
    assert detected.metadata["units"] == "mm" and detected.metadata["units_source"] == "detected"
    with pytest.raises(UnitsError, match=r"declared units 'm' but points span"):
        read_positions_csv(path, units="m")


def test_positions_csv_errors(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("time,hip_x,hip_y\n0,1,2\n")
    with pytest.raises(FormatError, match=r"bad\.csv: points without all of _x, _y, _z: hip \(missing z\)"):
        read_positions_csv(path)
    path.write_text("time,hip_x,hip_y,hip_z\n0,1,2,900\n0.1,1,two,900\n")
    with pytest.raises(FormatError, match=r"line 3, column 'hip_y': expected a number, got 'two'"):
        read_positions_csv(path, units="mm")


def _video_csv(path: Path) -> Path:
    path.write_text(
        "frame,hip_u,hip_v,ankle_u,ankle_v\n10,400,300,420,700\n11,410,301,421,700\n13,430,302,,\n"
    )
    return path


def test_video_csv_pixels_to_vertical_plane(tmp_path):
    rec = read_video_csv(_video_csv(tmp_path / "clip.csv"), fps=25.0, metres_per_pixel=0.0025)
    np.testing.assert_allclose(rec.time_s, [0.0, 0.04, 0.12])
    np.testing.assert_allclose(rec.point("hip")[0], [1.0, 0.0, -0.75])
    np.testing.assert_allclose(rec.point("ankle")[0], [1.05, 0.0, -1.75])
    assert rec.point("hip")[0, 2] > rec.point("ankle")[0, 2]  # up is up
    assert (rec.points_m[:, :, 1][np.isfinite(rec.points_m[:, :, 1])] == 0).all()
    assert np.isnan(rec.point("ankle")[2]).all()
    up = read_video_csv(
        tmp_path / "clip.csv", fps=25.0, metres_per_pixel=0.0025, v_down=False, origin_px=(400, 0)
    )
    np.testing.assert_allclose(up.point("hip")[0], [0.0, 0.0, 0.75])
    with pytest.raises(UnitsError, match=r"clip\.csv: metres_per_pixel=1\.0 makes the points span 400 m"):
        read_video_csv(tmp_path / "clip.csv", fps=25.0, metres_per_pixel=1.0)
    with pytest.raises(FormatError, match="needs fps= and metres_per_pixel="):
        read_recording(tmp_path / "clip.csv")
    assert read_recording(tmp_path / "clip.csv", fps=25.0, metres_per_pixel=0.0025).n_frames == 3


def test_synthetic_grf_mot_prefixes_feet_and_degrees(tmp_path):
    path = tmp_path / "grf.mot"
    cols = ["time", "ground_force_vx", "ground_force_vy", "ground_force_vz", "ground_force_px"]
    cols += [
        "ground_force_py",
        "ground_force_pz",
        "1_ground_force_vx",
        "1_ground_force_vy",
        "1_ground_force_vz",
    ]
    cols += ["1_ground_force_px", "1_ground_force_py", "1_ground_force_pz"]
    rows = [
        "0\t10\t700\t0\t0.3\t0\t0.1\t0\t0\t0\t0\t0\t0",
        "0.01\t12\t650\t0\t0.31\t0\t0.1\t0\t5\t0\t0.5\t0\t-0.1",
    ]
    path.write_text(
        "grf\nversion=1\nnRows=2\nnColumns=13\ninDegrees=yes\nendheader\n"
        + "\t".join(cols)
        + "\n"
        + "\n".join(rows)
        + "\n"
    )
    right, left = read_grf_mot(path)
    assert (right.name, right.foot, left.name, left.foot) == (
        "ground_force",
        "right",
        "1_ground_force",
        "left",
    )
    assert np.isnan(left.cop_m).all() and not right.free_moment_nm.any()
    swapped = read_grf_mot(path, feet={"": "left", "1_": "right"})
    assert [p.foot for p in swapped] == ["left", "right"]
    path.write_text(path.read_text().replace("nRows=2", "nRows=3"))
    with pytest.raises(
        FormatError, match=r"grf\.mot: header says nRows=3 but the file has 2 \(truncated\?\)"
    ):
        read_grf_mot(path)


def test_opensim_table_to_radians(tmp_path):
    path = tmp_path / "ik.mot"
    path.write_text(
        "Coordinates\nnRows=1\ninDegrees=yes\nendheader\ntime\tpelvis_tx\tknee_angle_r\n0\t0.5\t90\n"
    )
    table = read_opensim_table(path)
    assert table.in_degrees and table.column("knee_angle_r")[0] == 90.0
    rad = table.to_radians()
    assert rad.column("knee_angle_r")[0] == pytest.approx(np.pi / 2) and rad.column("pelvis_tx")[0] == 0.5
    assert rad.in_degrees is False and rad.to_radians() is rad
    with pytest.raises(FormatError, match=r"no column 'hip'; the table has: time, pelvis_tx, knee_angle_r"):
        table.column("hip")


def test_synthetic_forces_file(tmp_path):
    path = tmp_path / "t.forces"
    head = "[Force Data]\nNumberOfForcePlates=1\nSampleRate=100.000000\nNumberOfSamples=3\n#Sample\tFX1\tFY1\tFZ1\tX1\tY1\tZ1\tMZ1\n"
    rows = "1\t0\t0\t0\t500\t0\t300\t0\n2\t10\t-700\t5\t510\t0\t310\t2000\n3\t12\t-710\t4\t540\t0\t330\t0\n"
    path.write_text(head + rows)
    (plate,) = read_forces(path)
    assert plate.name == "FP1" and plate.rate_hz == pytest.approx(100.0)
    np.testing.assert_allclose(plate.force_n[1], [-10, 700, -5])  # given on the plate: negated
    np.testing.assert_allclose(plate.cop_m[1], [0.51, 0.0, 0.31])
    np.testing.assert_allclose(plate.free_moment_nm[1], [0.0, 2.0, 0.0])
    assert np.isnan(plate.cop_m[0]).all()
    path.write_text(
        head.replace("NumberOfForcePlates=1", "NumberOfForcePlates=2") + "1\t0\t0\t0\t0\t0\t0\t0\n"
    )
    with pytest.raises(FormatError, match="NumberOfForcePlates=2 but the columns describe 1"):
        read_forces(path)


@pytest.mark.parametrize(
    "reader", [read_trc, read_c3d, read_opensim_table, read_forces, read_positions_csv, read_winter_table]
)
def test_empty_file_is_a_format_error(tmp_path, reader):
    path = tmp_path / "empty.dat"
    path.write_bytes(b"")
    with pytest.raises(FormatError, match=r"empty\.dat: empty file"):
        reader(path)


def test_garbage_c3d_and_unknown_extension(tmp_path):
    path = tmp_path / "noise.c3d"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8).tobytes())
    with pytest.raises(FormatError, match=r"noise\.c3d: not a C3D file"):
        read_c3d(path)
    with pytest.raises(
        FormatError, match=r"unknown extension '\.xyz'; read_recording reads \.c3d, \.csv, \.trc, \.txt"
    ):
        read_recording(tmp_path / "walk.xyz")
    with pytest.raises(FormatError, match=r"\.forces files hold forces or tables, not points"):
        read_recording(tmp_path / "walk1.forces")


# --- real recordings -----------------------------------------------------------------------

TRC_FILES = {
    "opensim-gait2354/subject01_walk1.trc": (41, 151, 60.0),
    "opensim-gait2354/subject01_static.trc": (49, 300, 60.0),
    "bmc/walk1.trc": (28, 364, 150.0),
    "bmc/walk2.trc": (28, 251, 150.0),
}


@pytest.mark.parametrize("name", sorted(TRC_FILES))
def test_real_trc(data_dir, name):
    n_markers, n_frames, rate = TRC_FILES[name]
    rec = read_recording(data_dir / name)
    assert rec.points_m.shape == (n_frames, n_markers, 3)
    assert rec.metadata["units"] == "mm" and rec.metadata["rate_hz"] == rate
    assert rec.rate_hz == pytest.approx(rate)
    assert 0.5 < np.nanmax(rec.points_m[..., 1]) < 2.0  # y up, metres


def test_real_trc_virtual_markers_dropped(data_dir):
    rec = read_trc(data_dir / "bmc/walk2.trc")
    assert len(rec.metadata["empty_markers"]) == 27 and "V_R.TT" in rec.metadata["empty_markers"]
    assert rec.metadata["trc_header"]["NumMarkers"] == "28"


def test_real_opensim_tables(data_dir):
    ik = read_opensim_table(data_dir / "opensim-gait2354/subject01_walk1_ik.mot")
    assert ik.data.shape == (73, 24) and ik.in_degrees and ik.name == "Coordinates"
    assert np.abs(ik.to_radians().column("knee_angle_r")).max() < 1.5
    sto = read_opensim_table(data_dir / "opensim-gait2354/inverse_dynamics.sto")
    assert sto.data.shape == (73, 24) and sto.in_degrees is False
    assert "knee_angle_r_moment" in sto.columns and sto.time_s[0] == pytest.approx(0.4, abs=1e-6)


def test_real_grf_mot_body_weight(data_dir):
    plates = read_grf_mot(data_dir / "opensim-gait2354/subject01_walk1_grf.mot")
    assert [(p.name, p.foot) for p in plates] == [("ground_force", "right"), ("1_ground_force", "left")]
    assert plates[0].rate_hz == pytest.approx(600.0) and plates[0].time_s.shape == (1501,)
    loaded = np.array([np.linalg.norm(p.force_n, axis=1) > 20.0 for p in plates])
    single = loaded.sum(axis=0) == 1
    vertical = sum(p.force_n[:, 1] for p in plates)  # OpenSim: y up
    assert vertical[single].mean() == pytest.approx(GAIT2354_MASS_KG * G, rel=0.10)


@pytest.mark.parametrize("name, samples", [("walk1.forces", 1092), ("walk2.forces", 753)])
def test_real_forces(data_dir, name, samples):
    plates = read_force_plates_of(data_dir / "bmc" / name)
    assert len(plates) == 7 and plates[0].time_s.shape == (samples,)
    assert plates[0].rate_hz == pytest.approx(450.0)
    used = [p for p in plates if np.isfinite(p.cop_m).any()]
    assert len(used) == 4
    peaks = sorted(p.force_n[:, 1].max() for p in used)  # y up, on the body
    assert 600.0 < peaks[1] and peaks[-1] < 1200.0  # one plate may be stepped on as the trial ends
    assert all(np.nanmax(np.abs(p.cop_m[:, 1])) == 0.0 for p in used)  # plate surface at y = 0


def read_force_plates_of(path):
    return read_recording(path.with_suffix(".trc"), forces=path).force_plates


def test_real_winter_table(data_dir):
    rec = read_recording(data_dir / "bmc/WinterTableA1.txt")
    assert rec.points_m.shape == (106, 8, 3) and rec.point_names[0] == "RIB CAGE"
    assert rec.metadata["rate_hz"] == pytest.approx(70.0, abs=0.5)
    assert (rec.points_m[..., 1] == 0.0).all()
    assert 0.9 < rec.point("RIB CAGE")[:, 2].mean() < 1.2  # cm → m, z up


C3D_FILES = {
    # name: (points, frames, rate, plates, events, mass, height)
    "walk.c3d": (58, 221, 100.0, 4, 8, 73.4, 1.639),
    "Qualisys.c3d": (55, 340, 200.0, 2, 7, None, None),
    "Eb015pr.c3d": (26, 450, 50.0, 2, 3, 82.7, 1.63),
}


@pytest.mark.parametrize("name", sorted(C3D_FILES))
def test_real_c3d(data_dir, name):
    n_points, n_frames, rate, n_plates, n_events, mass, height = C3D_FILES[name]
    rec = read_recording(data_dir / "kineticstoolkit" / name)
    assert rec.points_m.shape == (n_frames, n_points, 3)
    assert rec.metadata["units"] == "mm" and rec.metadata["rate_hz"] == rate
    assert len(rec.force_plates) == n_plates and len(rec.events) == n_events
    assert rec.metadata.get("subject_mass_kg") == mass and rec.metadata.get("subject_height_m") == height
    assert all(rec.time_s[0] <= e.time_s <= rec.time_s[-1] for e in rec.events)
    for plate in rec.force_plates:
        assert plate.corners_m.shape == (4, 3)
        loaded = plate.force_n[:, 2] > 50.0  # z up in all three
        if loaded.any():
            lo, hi = plate.corners_m.min(axis=0), plate.corners_m.max(axis=0)
            cop = plate.cop_m[loaded]
            assert (cop[:, :2] >= lo[:2] - 1e-3).all() and (cop[:, :2] <= hi[:2] + 1e-3).all()


def test_real_c3d_model_outputs(data_dir):
    rec = read_c3d(data_dir / "kineticstoolkit/walk.c3d")
    outputs, units = rec.metadata["model_outputs"], rec.metadata["model_output_units"]
    assert len(outputs) == 38 and "RKneeAngles" in outputs and "RKneeAngles" not in rec.point_names
    assert outputs["RKneeMoment"].shape == (221, 3)
    assert units["RKneeAngles"] == "deg" and units["RKneeMoment"] == "Nmm" and units["RHipPower"] == "W"
    detected = rec.metadata["model_output_units_detected"]
    assert detected["RKneeMoment"] == "Nmm/kg" and detected["RHipPower"] == "W/kg"
    assert "RKJC" in rec.point_names  # modelled joint centres are positions
    assert rec.metadata["analog_rate_hz"] == 2000.0 and "Force.Fz1" in rec.metadata["analogs"]


def test_real_c3d_body_weight_in_single_support(data_dir):
    rec = read_c3d(data_dir / "kineticstoolkit/walk.c3d")
    time = rec.force_plates[0].time_s
    vertical = sum(p.force_n[:, 2] for p in rec.force_plates)
    events = rec.events
    windows = [
        (a.time_s, b.time_s)
        for a, b in zip(events, events[1:])
        if a.kind == "toe_off" and b.kind == "heel_strike" and a.side == b.side
    ]
    assert len(windows) == 3
    for start, end in windows:
        inside = (time > start) & (time < end)
        assert vertical[inside].mean() == pytest.approx(rec.metadata["subject_mass_kg"] * G, rel=0.10)


def test_real_c3d_events(data_dir):
    walk = read_c3d(data_dir / "kineticstoolkit/walk.c3d")
    assert [(e.kind, e.side) for e in walk.events[:2]] == [("heel_strike", "right"), ("toe_off", "left")]
    assert walk.events[0].time_s == pytest.approx(1.6605, abs=1e-4)
    qualisys = read_c3d(data_dir / "kineticstoolkit/Qualisys.c3d")  # compact labels LHS, RTO, ...
    assert [(e.kind, e.side) for e in qualisys.events[:2]] == [("heel_strike", "left"), ("toe_off", "right")]


# --- broken copies of real files -----------------------------------------------------------


def test_truncated_c3d(data_dir, tmp_path):
    path = truncated_copy(data_dir / "kineticstoolkit/walk.c3d", tmp_path / "walk.c3d")
    with pytest.raises(
        FormatError, match=r"walk\.c3d: truncated: the header declares 221 frames but the file holds 109"
    ):
        read_c3d(path)
    head = truncated_copy(data_dir / "kineticstoolkit/walk.c3d", tmp_path / "head.c3d", fraction=0.00005)
    with pytest.raises(FormatError, match=r"truncated C3D header: 239 bytes, a header block has 512"):
        read_c3d(head)


def test_corrupted_c3d(data_dir, tmp_path):
    # a parameter section overwritten by noise: the layout check names the first bad byte
    path = corrupted_copy(
        data_dir / "kineticstoolkit/walk.c3d", tmp_path / "walk.c3d", start=512, length=2048
    )
    with pytest.raises(FormatError, match=r"walk\.c3d: byte 516: processor type 217, expected 84, 85 or 86"):
        read_c3d(path)
    # a consistent layout that ezc3d still cannot read: its own error, chained
    path = flipped_copy(data_dir / "kineticstoolkit/walk.c3d", tmp_path / "flipped.c3d", 512, 32, seed=17)
    with pytest.raises(FormatError, match=r"flipped\.c3d: ezc3d cannot read it") as err:
        read_c3d(path)
    assert err.value.__cause__ is not None


# Eb015pr.c3d with 32 bytes of its parameter section XOR-ed (seeded): ezc3d 1.7 segfaults on the
# first two and loops for minutes on the third
_CRASHERS = {
    28: "parameter record at byte 3350 (oHANNEL): element type 2 / 186 dimensions",
    32: "parameter record at byte 2789 (GEN_SCALE): element type 4 / 162 dimensions",
    40: "parameter record at byte 623 (DESCRIPTIONS): element type -1 / 32 dimensions",
}


@pytest.mark.parametrize("seed", sorted(_CRASHERS))
def test_c3d_that_crashes_ezc3d_is_a_clear_error(data_dir, tmp_path, seed: int):
    path = flipped_copy(data_dir / "kineticstoolkit/Eb015pr.c3d", tmp_path / "broken.c3d", 512, 32, seed=seed)
    # in a child process: were the check to let it through, ezc3d would take the test run down
    probe = subprocess.run(
        [sys.executable, "-c", f"from gaitlab.io import read_c3d\ntry: read_c3d({str(path)!r})\nexcept Exception as e: print(e)"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == f"{path}: {_CRASHERS[seed]}"


def test_c3d_layout_check_accepts_every_real_file(data_dir):
    from gaitlab.io.c3d_layout import check_layout

    files = sorted(data_dir.rglob("*.c3d"))
    assert len(files) >= 3
    for path in files:
        check_layout(path)


def test_c3d_layout_check_accepts_a_parameter_count_past_the_data(data_dir):
    # OptiTrack declares 8 parameter blocks, fills 2 and starts its data at block 4: ezc3d
    # follows the records, and so does the check
    from gaitlab.io.c3d_layout import check_layout

    check_layout(data_dir / "corpus" / "T29_optitrack_walking.c3d")


def test_trc_missing_column(data_dir, tmp_path):
    path = drop_trc_column(data_dir / "opensim-gait2354/subject01_walk1.trc", tmp_path / "walk.trc", 5)
    with pytest.raises(
        FormatError, match=r"line 5 has 122 coordinate labels for the 41 marker names of line 4"
    ):
        read_trc(path)


def test_trc_short_row(data_dir, tmp_path):
    source = data_dir / "opensim-gait2354/subject01_walk1.trc"
    lines = source.read_text().splitlines()
    lines[9] = "\t".join(lines[9].split("\t")[:-3])
    path = tmp_path / "walk.trc"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(
        FormatError, match=r"line 10 has 123 fields, expected 125 \(Frame#, Time and X/Y/Z of 41 markers\)"
    ):
        read_trc(path)


def test_trc_declared_metres_but_millimetres(data_dir, tmp_path):
    path = set_trc_units(data_dir / "opensim-gait2354/subject01_walk1.trc", tmp_path / "walk.trc", "m")
    with pytest.raises(
        UnitsError,
        match=r"walk\.trc: declared units 'm' but markers span 19\d\d\.\d m; the data look like millimetres",
    ):
        read_trc(path)


def test_truncated_trc(data_dir, tmp_path):
    path = tmp_path / "walk.trc"
    shutil.copy(data_dir / "bmc/walk1.trc", path)
    lines = path.read_text().splitlines()
    path.write_text("\n".join(lines[:100]) + "\n")
    # the rows are read as they are (issue 12: headers of real files disagree with their data)
    with pytest.warns(
        FormatWarning, match=r"header declares NumFrames=364 but 94 data rows were found \(truncated\?\)"
    ):
        assert read_trc(path).points_m.shape[0] == 94


def test_c3d_error_names_the_file_once(data_dir, tmp_path):
    # POINT:UNITS lost to the corruption and no frame to infer them from: a units error wrapped
    path = inverted_copy(data_dir / "kineticstoolkit/walk.c3d", tmp_path / "walk.c3d", 512, seed=73)
    with pytest.raises(FormatError, match="no units declared") as err:
        read_c3d(path)
    assert str(err.value) == f"{path}: no units declared and no frame has two markers seen to infer them from"
