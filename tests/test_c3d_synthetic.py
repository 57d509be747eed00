"""The C3D reader on files written here with ezc3d: every value read is compared with the value written.

No shared data needed: :mod:`tests._c3d_files` writes a small walk with markers in a chosen
unit, unseen markers, a subject-prefixed label, lab model outputs, two force platforms built
from a known load, an EMG channel, events and the subject, and returns those values in SI units.
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitlab.errors import FormatError, UnitsError
from gaitlab.io import read_c3d, read_recording
from gaitlab.io.c3d_layout import check_layout
from tests._bad_files import truncated_copy
from tests._c3d_files import (
    ANALOG_RATE_HZ,
    EXPECTED_EVENTS,
    FIRST_FRAME,
    HEIGHT_MM,
    MASS_KG,
    N_FRAMES,
    RATE_HZ,
    ZERO_FRAMES,
    WrittenC3D,
    write_walk_c3d,
)

pytest.importorskip("ezc3d", reason="the C3D reader needs ezc3d")

# ezc3d stores points, analogs and event times as float32
FLOAT32 = 1e-6


@pytest.fixture
def walk(tmp_path) -> WrittenC3D:
    return write_walk_c3d(tmp_path / "walk.c3d")


@pytest.mark.parametrize("units", ["mm", "cm", "m"])
def test_markers_come_back_in_metres(tmp_path, units: str) -> None:
    written = write_walk_c3d(tmp_path / f"walk_{units}.c3d", units=units)
    rec = read_c3d(written.path)
    assert rec.point_names == written.point_names
    assert (rec.metadata["units"], rec.metadata["units_source"]) == (units, "file")
    np.testing.assert_array_equal(np.isnan(rec.points_m), np.isnan(written.points_m))
    np.testing.assert_allclose(rec.points_m, written.points_m, rtol=FLOAT32, atol=1e-9)


def test_unseen_markers_are_nan_and_labels_are_kept_as_written(walk: WrittenC3D) -> None:
    rec = read_c3d(walk.path)
    heel = rec.point("RHEE")
    unseen = np.flatnonzero(np.isnan(heel).any(axis=1)).tolist()
    assert unseen == [10, 11, 12, 13, 14, 20, 21, 22]  # negative residual, then (0, 0, 0)
    assert np.isnan(rec.point("RTOE")).all()  # never seen: kept, all NaN
    # labels are kept as written: resolving subject prefixes is the marker sets' job (issue 12)
    np.testing.assert_allclose(rec.point("Walker:LHEE")[0], [0.0, 0.1, 0.06], atol=1e-7)


def test_undeclared_units_are_detected(tmp_path) -> None:
    written = write_walk_c3d(tmp_path / "walk.c3d", units="mm", declared_units="")
    rec = read_c3d(written.path)
    assert (rec.metadata["units"], rec.metadata["units_source"]) == ("mm", "detected")
    np.testing.assert_allclose(rec.points_m, written.points_m, rtol=FLOAT32, atol=1e-9)


def test_declared_metres_holding_millimetres_is_a_units_error(tmp_path) -> None:
    path = write_walk_c3d(tmp_path / "walk.c3d", units="mm", declared_units="m").path
    with pytest.raises(
        UnitsError,
        match=r"walk\.c3d: declared units 'm' but markers span \d+\.\d m; the data look like millimetres",
    ):
        read_c3d(path)


def test_times_start_at_the_first_frame(walk: WrittenC3D) -> None:
    rec = read_c3d(walk.path)
    assert rec.metadata["first_frame"] == FIRST_FRAME and rec.metadata["rate_hz"] == RATE_HZ
    np.testing.assert_allclose(rec.time_s, walk.time_s, atol=1e-12)
    assert rec.time_s[0] == pytest.approx((FIRST_FRAME - 1) / RATE_HZ) and rec.n_frames == N_FRAMES


def test_force_plates_give_the_load_on_the_body(walk: WrittenC3D) -> None:
    rec = read_c3d(walk.path)
    assert rec.metadata["force_plate_zero_frames"] == ZERO_FRAMES
    assert [p.name for p in rec.force_plates] == ["FP1", "FP2"]
    for got, want in zip(rec.force_plates, walk.plates, strict=True):
        np.testing.assert_allclose(got.time_s, want.time_s, atol=1e-12)
        np.testing.assert_allclose(got.corners_m, want.corners_m, atol=1e-9)
        # the channels carry a constant offset: these match only once the ZERO baseline is removed
        np.testing.assert_allclose(got.force_n, want.force_n, atol=1e-3)
        np.testing.assert_array_equal(np.isnan(got.cop_m), np.isnan(want.cop_m))
        np.testing.assert_allclose(got.cop_m, want.cop_m, atol=1e-6)
        np.testing.assert_allclose(got.free_moment_nm, want.free_moment_nm, atol=1e-5)
        assert got.foot is None  # C3D does not say which foot


def test_a_lower_threshold_keeps_more_centre_of_pressure(walk: WrittenC3D) -> None:
    default = read_c3d(walk.path).force_plates[0]
    low = read_c3d(walk.path, unloaded_threshold_n=1.0).force_plates[0]
    vertical = walk.plates[0].force_n[:, 2]
    np.testing.assert_array_equal(np.isfinite(low.cop_m[:, 0]), vertical >= 1.0 - 1e-3)
    assert np.isfinite(low.cop_m[:, 0]).sum() > np.isfinite(default.cop_m[:, 0]).sum()


def test_analog_channels_are_read_as_stored(walk: WrittenC3D) -> None:
    rec = read_c3d(walk.path)
    assert rec.metadata["analog_rate_hz"] == ANALOG_RATE_HZ
    assert rec.metadata["analog_units"] == walk.analog_units
    analogs = rec.metadata["analogs"]
    assert list(analogs) == list(walk.analogs)
    for name, values in walk.analogs.items():
        np.testing.assert_allclose(analogs[name], values, rtol=FLOAT32, atol=1e-9, err_msg=name)
        assert not analogs[name].flags.writeable
    assert "analogs" not in read_c3d(walk.path, analogs=False).metadata
    assert read_c3d(walk.path, force_plates=False).force_plates == ()


def test_model_outputs_are_kept_out_of_the_markers(walk: WrittenC3D) -> None:
    rec = read_c3d(walk.path)
    outputs = rec.metadata["model_outputs"]
    assert set(outputs) == set(walk.model_outputs) and not set(outputs) & set(rec.point_names)
    for name, values in walk.model_outputs.items():
        np.testing.assert_allclose(outputs[name], values, rtol=FLOAT32, atol=1e-9, err_msg=name)
    assert rec.metadata["model_output_units"] == walk.model_output_units
    assert rec.metadata["model_output_kinds"] == {"RKneeAngles": "angle", "RKneeMoment": "moment"}
    # peaks of 1000 N·mm are 1 N·m/kg, not 1 N·m for a 71.5 kg subject
    assert rec.metadata["model_output_units_detected"] == {"RKneeMoment": "Nmm/kg"}


def test_events_and_subject(walk: WrittenC3D) -> None:
    rec = read_c3d(walk.path)
    got = [(e.kind, e.side, e.time_s) for e in rec.events]
    assert [g[:2] for g in got] == [e[:2] for e in EXPECTED_EVENTS]
    np.testing.assert_allclose([g[2] for g in got], [e[2] for e in EXPECTED_EVENTS], atol=FLOAT32)
    assert {e.source for e in rec.events} == {"file"}
    ((label, context, time_s),) = rec.metadata["other_events"]
    assert (label, context) == ("Event", "General") and time_s == pytest.approx(0.8, abs=FLOAT32)
    assert rec.metadata["subject_mass_kg"] == MASS_KG
    assert rec.metadata["subject_height_m"] == pytest.approx(HEIGHT_MM / 1000.0)


def test_read_recording_dispatches_to_the_c3d_reader(walk: WrittenC3D) -> None:
    rec = read_recording(walk.path)
    direct = read_c3d(walk.path)
    assert rec.point_names == direct.point_names and len(rec.force_plates) == 2
    np.testing.assert_array_equal(rec.points_m, direct.points_m)


def test_layout_check_accepts_the_written_file(walk: WrittenC3D) -> None:
    check_layout(walk.path)  # raises on a broken file


def test_duplicate_labels_holding_different_samples_are_a_format_error(tmp_path) -> None:
    # copies without samples or agreeing ones are resolved (tests/test_c3d_quirks.py); two
    # different trajectories under one label cannot be
    path = write_walk_c3d(tmp_path / "dup.c3d", rename={"RPSI": "LPSI"}).path
    with pytest.raises(
        FormatError,
        match=r"dup\.c3d: duplicate point labels LPSI in POINT:LABELS: LPSI \(points 3, 4\) hold different samples",
    ):
        read_c3d(path)


def test_a_duplicate_label_without_samples_is_dropped(tmp_path) -> None:
    written = write_walk_c3d(tmp_path / "dup.c3d", rename={"RTOE": "RHEE"})  # RTOE is never seen
    rec = read_c3d(written.path)
    assert rec.point_names == written.point_names[:-1]
    assert rec.metadata["duplicate_labels"] == ("RHEE: kept point 6, dropped 1 without samples",)


def test_a_truncated_file_names_the_frames_it_lost(walk: WrittenC3D, tmp_path) -> None:
    path = truncated_copy(walk.path, tmp_path / "cut.c3d", 0.6)
    with pytest.raises(
        FormatError,
        match=rf"cut\.c3d: truncated: the header declares {N_FRAMES} frames but the file holds \d+",
    ):
        read_c3d(path)
