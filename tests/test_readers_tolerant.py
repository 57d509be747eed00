"""TRC files as real exporters write them: the reader follows the data, the header is only checked.

Small files generated here run everywhere; the corpus tests (``data_dir``) pin what the real
Motion Analysis, BMC, OpenSim, OpenCap and Pose2Sim files give.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.errors import FormatError, FormatWarning, PlateCalibrationMissing
from gaitlab.io import read_anc, read_force_plates, read_grf_mot, read_trc
from gaitlab.io.anc import plate_channels
from gaitlab.io.opensim import read_external_loads
from tests._bad_files import walker_points, write_trc


def _lines(tmp_path: Path, n_frames: int = 12) -> tuple[list[str], np.ndarray]:
    points, names = walker_points(n_frames)
    path = write_trc(tmp_path / "source.trc", points, names, 100.0, "mm")
    return path.read_text().splitlines(), points


def _write(tmp_path: Path, lines: list[str], name: str = "walk.trc") -> Path:
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def test_header_with_double_tabs_between_keys(tmp_path):
    lines, points = _lines(tmp_path)
    lines[1] = lines[1].replace("\t", "\t\t")
    lines[2] = lines[2].replace("\t", "  \t")
    rec = read_trc(_write(tmp_path, lines))
    assert rec.metadata["trc_header"]["NumFrames"] == "12"
    assert rec.metadata["trc_header"]["Units"] == "mm"
    np.testing.assert_allclose(rec.points_m, points / 1000.0, atol=1e-8)


def test_header_with_an_empty_value_cell(tmp_path):
    lines, _ = _lines(tmp_path)
    values = lines[2].split("\t")
    values[5] = ""  # OrigDataRate left empty
    lines[2] = "\t".join(values)
    rec = read_trc(_write(tmp_path, lines))
    assert rec.metadata["trc_header"]["Units"] == "mm"
    assert rec.metadata["trc_header"]["OrigDataRate"] == ""


def test_num_frames_that_disagree_with_the_rows_warn_and_the_rows_are_read(tmp_path):
    lines, _ = _lines(tmp_path)
    lines[2] = lines[2].replace("\t12\t", "\t900\t", 1)
    with pytest.warns(FormatWarning, match=r"walk\.trc: header declares NumFrames=900 but 12 data rows"):
        rec = read_trc(_write(tmp_path, lines))
    assert rec.points_m.shape == (12, 4, 3)


def test_num_markers_that_disagree_with_the_names_warn(tmp_path):
    lines, _ = _lines(tmp_path)
    values = lines[2].split("\t")
    values[3] = "66"
    lines[2] = "\t".join(values)
    with pytest.warns(FormatWarning, match=r"NumMarkers=66 but line 4 names 4 markers \(4 with samples\)"):
        assert read_trc(_write(tmp_path, lines)).points_m.shape[1] == 4


def test_rows_ending_early_by_whole_markers_are_nan(tmp_path):
    lines, points = _lines(tmp_path)
    first = 6  # index of the first data line
    lines[first + 3] = "\t".join(lines[first + 3].split("\t")[: 2 + 3 * 2])  # last two markers missing
    with pytest.warns(FormatWarning, match=r"1 rows end before the last of the 4 named markers .*lines 10"):
        rec = read_trc(_write(tmp_path, lines))
    assert np.isnan(rec.points_m[3, 2:]).all()
    np.testing.assert_allclose(rec.points_m[3, :2], points[3, :2] / 1000.0, atol=1e-8)


def test_unnamed_marker_columns_after_the_names_are_left_out(tmp_path):
    lines, points = _lines(tmp_path)
    for k in range(6, len(lines)):
        if k % 2:
            lines[k] = lines[k].rstrip("\t") + "\t1.0\t2.0\t3.0\t4.0\t5.0\t6.0\t"
    with pytest.warns(FormatWarning, match=r"rows carry up to 2 unnamed marker columns"):
        rec = read_trc(_write(tmp_path, lines))
    assert rec.point_names == ("PELVIS", "KNEE", "ANKLE", "TOE")
    assert rec.metadata["unnamed_markers"] == 2
    np.testing.assert_allclose(rec.points_m, points / 1000.0, atol=1e-8)


def test_more_names_than_coordinate_labels_reads_every_named_column(tmp_path):
    points, names = walker_points(10)
    lines = write_trc(tmp_path / "source.trc", points, names, 100.0, "mm").read_text().splitlines()
    lines[4] = "\t\t" + "\t".join(f"{c}{i + 1}" for i in range(2) for c in "XYZ") + "\t"
    with pytest.warns(FormatWarning, match=r"line 5 labels X/Y/Z of 2 markers but line 4 names 4"):
        rec = read_trc(_write(tmp_path, lines))
    np.testing.assert_allclose(rec.points_m, points / 1000.0, atol=1e-8)


def test_a_row_cut_inside_a_marker_is_an_error_naming_the_line(tmp_path):
    lines, _ = _lines(tmp_path)
    lines[8] = "\t".join(lines[8].split("\t")[:-2])
    with pytest.raises(
        FormatError, match=r"walk\.trc: line 9 has \d+ fields, expected 14 .*whole X/Y/Z triples"
    ):
        read_trc(_write(tmp_path, lines))


def test_coordinate_labels_not_in_triples_are_an_error(tmp_path):
    lines, _ = _lines(tmp_path)
    lines[4] = lines[4].replace("Z4", "")
    with pytest.raises(FormatError, match=r"line 5 has 11 coordinate labels for the 4 marker names"):
        read_trc(_write(tmp_path, lines))


def test_a_consistent_file_gives_no_warning(tmp_path):
    lines, _ = _lines(tmp_path)
    rec = read_trc(_write(tmp_path, lines))  # filterwarnings=error would raise on any warning
    assert rec.metadata["unnamed_markers"] == 0


def _corpus(data_dir: Path, name: str) -> Path:
    """``data_dir / name``; the test skips when the data folder lacks it."""
    if not (data_dir / name).exists():
        pytest.skip(f"{name} is not in GAITLAB_DATA")
    return data_dir / name


#: corpus file → (frames read, markers kept, header NumFrames, header NumMarkers, warns)
CORPUS_TRC = {
    "corpus/T25_mac_gait.trc": (487, 33, 487, 66, True),
    "corpus/V06_opensim_walk_free_01.trc": (73, 41, 900, 41, True),
    "corpus/V07_bmc_trimmed_walk2.trc": (184, 28, 184, 28, False),
    "corpus/T28_opencap_walk.trc": (222, 63, 222, 63, False),
    "corpus/S00_P00_T01_BalancingTrial_0-100_filt_butterworth.trc": (100, 21, 100, 21, False),
    "corpus/S00_P00_T01_BalancingTrial_0-100_filt_butterworth_LSTM.trc": (100, 64, 100, 64, False),
}


@pytest.mark.parametrize("name", sorted(CORPUS_TRC))
def test_corpus_trc(data_dir, name):
    n_frames, n_markers, declared_frames, declared_markers, warns = CORPUS_TRC[name]
    path = _corpus(data_dir, name)
    if warns:
        with pytest.warns(FormatWarning, match=r"header declares"):
            rec = read_trc(path)
    else:
        rec = read_trc(path)
    assert rec.points_m.shape == (n_frames, n_markers, 3)
    assert int(rec.metadata["trc_header"]["NumFrames"]) == declared_frames
    assert int(rec.metadata["trc_header"]["NumMarkers"]) == declared_markers
    assert np.isfinite(rec.points_m).any(axis=(0, 2)).all()


def test_corpus_motion_analysis_unnamed_columns(data_dir):
    path = _corpus(data_dir, "corpus/T25_mac_gait.trc")
    with pytest.warns(FormatWarning, match=r"rows carry up to 72 unnamed marker columns"):
        rec = read_trc(path)
    assert rec.point_names[:3] == ("R.Shoulder", "R.Offset", "R.Elbow")
    assert rec.metadata["units"] == "mm"


def _grf_mot(path: Path, sets: list[tuple[str, str]], n: int = 6) -> Path:
    """A ground-reaction .mot with one force/point/torque set per (prefix, side) [N, m, N·m]."""
    cols = ["time"]
    for prefix, side in sets:
        cols += [f"{prefix}ground_force_{side}{k}{a}" for k in "vp" for a in "xyz"]
        cols += [f"{prefix}ground_torque_{side}{a}" for a in "xyz"]
    rows = []
    for i in range(n):
        values = []
        for s in range(len(sets)):
            values += [10.0 * s, 700.0 + i, 5.0, 0.1 * i, 0.0, 0.2 * s, 0.0, 1.5 * s, 0.0]
        rows.append("\t".join([f"{0.01 * i:.2f}", *(f"{v:.3f}" for v in values)]))
    head = f"grf\nversion=1\nnRows={n}\nnColumns={len(cols)}\ninDegrees=yes\nendheader\n"
    path.write_text(head + "\t".join(cols) + "\n" + "\n".join(rows) + "\n")
    return path


def _external_loads(path: Path, datafile: str, forces: dict[str, str]) -> Path:
    items = "".join(
        f'<ExternalForce name="f{k}"><applied_to_body>{body}</applied_to_body>'
        f"<force_expressed_in_body>ground</force_expressed_in_body>"
        f"<point_identifier>{ident[:-1]}p</point_identifier><force_identifier>{ident}</force_identifier>"
        f"</ExternalForce>"
        for k, (ident, body) in enumerate(forces.items())
    )
    path.write_text(
        '<?xml version="1.0" encoding="UTF-8" ?><OpenSimDocument Version="40000">'
        f'<ExternalLoads name="loads"><objects>{items}</objects><groups />'
        f"<datafile>{datafile}</datafile></ExternalLoads></OpenSimDocument>"
    )
    return path


def test_opensim4_grf_names_with_sides(tmp_path):
    path = _grf_mot(tmp_path / "walk_grf.mot", [("", "r_"), ("", "l_")])
    right, left = read_grf_mot(path)
    assert {p.name: p.foot for p in (right, left)} == {"ground_force_r": "right", "ground_force_l": "left"}
    np.testing.assert_allclose(left.free_moment_nm[:, 1], 1.5)
    np.testing.assert_allclose(left.cop_m[:, 2], 0.2)


def test_numbered_opensim4_sets_and_old_names_read_alike(tmp_path):
    new = read_grf_mot(_grf_mot(tmp_path / "new.mot", [("1_", "r_"), ("2_", "l_")]))
    old = read_grf_mot(_grf_mot(tmp_path / "old.mot", [("", ""), ("1_", "")]))
    assert [p.name for p in new] == ["1_ground_force_r", "2_ground_force_l"]
    assert [p.foot for p in new] == ["right", "left"]
    assert [p.foot for p in old] == ["right", "left"]  # the Gait2354 example's default
    for a, b in zip(new, old):
        np.testing.assert_allclose(a.force_n, b.force_n)


def test_external_loads_beside_the_file_assign_the_feet(tmp_path):
    path = _grf_mot(tmp_path / "walk_grf.mot", [("", ""), ("1_", ""), ("2_", "")])
    _external_loads(
        tmp_path / "walk_loads.xml",
        "C:\\lab\\walk_grf.mot",
        {"ground_force_v": "calcn_l", "1_ground_force_v": "calcn_r", "2_ground_force_v": "toes_l"},
    )
    (tmp_path / "other.xml").write_text("<not-opensim/>")
    assert [p.foot for p in read_grf_mot(path)] == ["left", "right", "left"]
    assert [p.foot for p in read_grf_mot(path, feet={"2_": "right"})] == [None, None, "right"]


def test_external_loads_for_another_file_are_ignored(tmp_path):
    path = _grf_mot(tmp_path / "walk_grf.mot", [("", "r_"), ("", "l_")])
    _external_loads(tmp_path / "loads.xml", "run_grf.mot", {"ground_force_r_v": "calcn_l"})
    assert [p.foot for p in read_grf_mot(path)] == ["right", "left"]


def test_external_loads_on_a_body_without_side_is_an_error(tmp_path):
    xml = _external_loads(tmp_path / "loads.xml", "walk_grf.mot", {"ground_force_v": "platform"})
    with pytest.raises(FormatError, match=r"loads\.xml: ExternalForce 'f0' acts on body 'platform'"):
        read_external_loads(xml)


def test_opensim4_set_missing_an_axis_names_the_column(tmp_path):
    path = _grf_mot(tmp_path / "walk_grf.mot", [("", "r_")])
    text = path.read_text().replace("ground_force_r_pz", "ground_force_r_qz")
    path.write_text(text)
    with pytest.raises(FormatError, match=r"set 'r_' lacks columns ground_force_r_pz"):
        read_grf_mot(path)


def _anc(path: Path, names: list[str], counts: np.ndarray, range_mv: int = 10000) -> Path:
    head = [
        "File_Type:\tAnalog R/C ASCII\tGeneration#:\t2",
        "Board_Type:\tNational PCI-6071E\tPolarity:\tBipolar",
        f"Trial_Name:\twalk\tTrial#:\t1\tDuration(Sec.):\t{(len(counts) - 1) / 1000:.6f}\t#Channels:\t{len(names)}",
        "BitDepth:\t12\tPreciseRate:\t1000.000000",
        "",
        "Name\t" + "\t".join(names) + "\t",
        "Rate\t" + "\t".join("1000" for _ in names) + "\t",
        "Range\t" + "\t".join(str(range_mv) for _ in names) + "\t",
    ]
    rows = [f"{k / 1000:.6f}\t" + "\t".join(str(int(c)) for c in row) + "\t" for k, row in enumerate(counts)]
    path.write_text("\r\n".join(head + rows) + "\r\n")
    return path


def test_anc_counts_become_volts(tmp_path):
    counts = np.array([[2048 // 2, -2048, 7], [0, 2047, -7]])
    rec = read_anc(_anc(tmp_path / "walk.anc", ["f1x", "EMG R"], counts[:, :2]))
    assert rec.names == ("f1x", "EMG R")
    np.testing.assert_allclose(rec.volts[:, 0], [5.0, 0.0])  # half of the ±10 V range
    np.testing.assert_allclose(rec.volts[1, 1], 10.0 * 2047 / 2048)
    assert rec.metadata["rate_hz"] == 1000.0


def test_anc_forces_name_the_missing_calibration(tmp_path):
    names = [f"{k}{n}{a}" for n in (1, 2) for k in "fm" for a in "xyz"]
    path = _anc(tmp_path / "walk.anc", names, np.zeros((3, 12)))
    with pytest.raises(
        PlateCalibrationMissing,
        match=r"walk\.anc: analog channels only \(plate 1: f1x .*plate 2: .*calibration",
    ):
        read_force_plates(path)


def test_anc_row_of_the_wrong_width_names_the_line(tmp_path):
    path = _anc(tmp_path / "walk.anc", ["f1x", "f1y"], np.zeros((3, 2)))
    lines = path.read_text().splitlines()
    lines[9] = lines[9].rstrip("\t") + "\t5"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"walk\.anc: line 10 has 4 values, expected time and 2 channels"):
        read_anc(path)


def test_corpus_motion_analysis_anc(data_dir):
    path = _corpus(data_dir, "corpus/T25_mac_gait.anc")
    rec = read_anc(path)
    assert rec.volts.shape == (5346, 28)
    assert plate_channels(rec.names) == {
        n: {k: 6 * (n - 1) + j for j, k in enumerate(("FX", "FY", "FZ", "MX", "MY", "MZ"))} for n in (1, 2)
    }
    assert np.abs(rec.volts[:, :12]).max() < 10.0
    with pytest.raises(PlateCalibrationMissing, match=r"T25_mac_gait\.anc: analog channels only"):
        read_force_plates(path)
