"""Lab axes → world axes (gaitlab.kinematics.axes) and gap filling (gaitlab.kinematics.gaps)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from gaitlab.errors import GaitlabError, GapError, MarkerNotFound, ShapeError
from gaitlab.io.c3d import read_c3d
from gaitlab.io.recording import Event, ForcePlate, Recording
from gaitlab.kinematics.axes import AxesError, align, sagittal
from gaitlab.kinematics.gaps import Gap, GapReport, TrimError, fill_gaps
from tests._c3d_files import write_walk_c3d

# -- a synthetic walker in world axes (x forward, z up, y left) ---------------------------------

#: name → (forward, lateral, height) [m] relative to the pelvis on the floor; feet are extra.
_BODY = {
    "HEAD": (0.0, 0.0, 1.70),
    "LSHO": (0.0, 0.18, 1.45),
    "RSHO": (0.0, -0.18, 1.45),
    "LASI": (0.10, 0.12, 1.00),
    "RASI": (0.10, -0.12, 1.00),
    "SACR": (-0.08, 0.0, 1.02),
}
_FOOT = {"HEE": (-0.05, 0.05), "TOE": (0.17, 0.03)}  # (forward from ankle, height)


def walker(speed: float = 1.2, treadmill: bool = False, plates: str = "none", n: int = 121) -> Recording:
    """Two seconds of stylised walking; the pelvis bob is even about mid-time (zero net slope)."""
    t = np.linspace(0.0, 2.0, n)
    omega = 2 * np.pi * 0.9
    travel = 0.0 * t if treadmill else speed * t
    bob = 0.02 * np.cos(2 * omega * (t - 1.0))
    names, tracks = [], []
    for name, (dx, dy, dz) in _BODY.items():
        names.append(name)
        tracks.append(np.stack([travel + dx, dy + 0 * t, dz + bob], axis=1))
    for side, sign, phase in (("L", 1.0, 0.0), ("R", -1.0, np.pi)):
        swing = 0.35 * np.sin(omega * t + phase)  # the foot sweeps back and forth about the pelvis
        lift = 0.06 * np.clip(np.cos(omega * t + phase), 0.0, None)
        for marker, (ahead, height) in _FOOT.items():
            names.append(side + marker)
            tracks.append(np.stack([travel + swing + ahead, sign * 0.1 + 0 * t, height + lift], axis=1))
    force_plates = ()
    if plates != "none":
        force = np.zeros((n, 3))
        force[:, 2] = 700.0 * (1.2 + np.sin(omega * t))  # pushes the body up, never unloaded
        cop = np.stack([0.2 + 0.15 * np.sin(omega * t), 0.05 * np.cos(3 * omega * t), 0 * t], axis=1)
        corners = np.array([[0.0, 0.3, 0.0], [0.6, 0.3, 0.0], [0.6, -0.3, 0.0], [0.0, -0.3, 0.0]])
        moment = np.zeros((n, 3))
        moment[:, 2] = 2.0 * np.sin(omega * t)
        if plates == "force":
            cop = cop * np.nan
        force_plates = (ForcePlate("FP1", t, force, cop, moment, corners if plates == "corners" else None),)
    return Recording("walker.trc", t, names, np.stack(tracks, axis=1), force_plates=force_plates)


def to_lab(rec: Recording, lab_from_world: np.ndarray) -> Recording:
    """The same recording seen in a lab whose axes are rotated: p_lab = Q @ p_world."""
    q = lab_from_world
    plates = tuple(
        dataclasses.replace(
            fp,
            force_n=fp.force_n @ q.T,
            cop_m=fp.cop_m @ q.T,
            free_moment_nm=fp.free_moment_nm @ q.T,
            corners_m=None if fp.corners_m is None else fp.corners_m @ q.T,
        )
        for fp in rec.force_plates
    )
    return dataclasses.replace(rec, points_m=rec.points_m @ q.T, force_plates=plates)


CASES = {
    # variant: (walker kwargs, expected vertical_from, expected forward_from)
    "names": (dict(), "marker_names", "pelvis_path"),
    "corners": (dict(plates="corners"), "plate_corners", "pelvis_path"),
    "cop": (dict(plates="cop"), "cop_plane", "pelvis_path"),
    "force": (dict(plates="force"), "plate_force", "pelvis_path"),
    "treadmill": (dict(treadmill=True, plates="corners"), "plate_corners", "feet_swing"),
}


@pytest.mark.parametrize("case", sorted(CASES))
@pytest.mark.parametrize("seed", range(5))
def test_random_rotations_align_back(case: str, seed: int) -> None:
    kwargs, vertical_from, forward_from = CASES[case]
    world = walker(**kwargs)
    q = Rotation.random(random_state=seed).as_matrix()
    aligned = align(to_lab(world, q))
    axes = aligned.metadata["axes"]
    assert (axes["vertical_from"], axes["forward_from"]) == (vertical_from, forward_from)
    np.testing.assert_allclose(axes["rotation"], q.T, atol=1e-9)
    assert np.linalg.det(axes["rotation"]) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(aligned.points_m, world.points_m, atol=1e-9)
    for back, truth in zip(aligned.force_plates, world.force_plates):
        np.testing.assert_allclose(back.force_n, truth.force_n, atol=1e-9)
        np.testing.assert_allclose(back.cop_m, truth.cop_m, atol=1e-9)
        np.testing.assert_allclose(back.free_moment_nm, truth.free_moment_nm, atol=1e-9)
        if truth.corners_m is not None:
            np.testing.assert_allclose(back.corners_m, truth.corners_m, atol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_unnamed_markers_fall_back_to_the_spread(seed: int) -> None:
    # The within-frame spread is an estimate (the swinging feet tilt it sideways), so only its
    # direction within a few degrees and its sign are checked.
    world = walker()
    world = dataclasses.replace(world, point_names=[f"m{k}" for k in range(len(world.point_names))])
    q = Rotation.random(random_state=seed).as_matrix()
    axes = align(to_lab(world, q)).metadata["axes"]
    assert (axes["vertical_from"], axes["forward_from"]) == ("marker_spread", "marker_path")
    up_in_lab = q @ [0.0, 0.0, 1.0]
    assert axes["rotation"][2] @ up_in_lab > np.cos(np.radians(3.0))
    assert axes["rotation"][0] @ (q @ [1.0, 0.0, 0.0]) > np.cos(np.radians(3.0))


def test_explicit_axes_override_detection() -> None:
    # A y-up lab whose walkway runs along -z: world x = lab -z, world z = lab +y, world y = lab -x.
    lab_from_world = np.column_stack([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    lab = to_lab(walker(), lab_from_world)
    aligned = align(lab, vertical="+y", forward=[0.0, 0.3, -1.0])  # the tilt out of the floor is dropped
    assert aligned.metadata["axes"]["vertical_from"] == "argument"
    assert aligned.metadata["axes"]["forward_from"] == "argument"
    np.testing.assert_allclose(aligned.points_m, walker().points_m, atol=1e-12)
    rotation = align(lab, vertical="y", forward="-Z").metadata["axes"]["rotation"]
    np.testing.assert_allclose(rotation, lab_from_world.T, atol=1e-15)
    assert rotation.flags.writeable is False


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(vertical="up"), "vertical must be an axis like '+y' or '-z' or a 3-vector, got 'up'"),
        (dict(vertical="+w"), "got '+w'"),
        (dict(forward=[0.0, 0.0, 0.0]), "forward must be an axis like '+y' or '-z' or a finite non-zero"),
        (dict(forward=[1.0, 2.0]), "got [1.0, 2.0]"),
        (dict(vertical="+z", forward="-z"), "forward direction [0.0, 0.0, -1.0] is parallel to the vertical"),
    ],
)
def test_bad_directions_are_named(kwargs: dict, message: str) -> None:
    with pytest.raises(AxesError) as info:
        align(walker(), **kwargs)
    assert message in str(info.value)
    assert str(info.value).startswith("walker.trc: ")


def test_undetectable_axes_say_what_to_pass() -> None:
    t = np.arange(10) / 100.0
    still = Recording("still.trc", t, ("a", "b"), np.zeros((10, 2, 3)))
    with pytest.raises(AxesError, match=r"still.trc: cannot detect the vertical.*pass vertical='\+z'"):
        align(still)
    standing = walker(treadmill=True)
    standing = dataclasses.replace(
        standing, point_names=[n.replace("TOE", "X").replace("HEE", "Y") for n in standing.point_names]
    )
    with pytest.raises(
        AxesError, match=r"walker.trc: cannot detect the walking direction.*pass forward='\+x'"
    ):
        align(standing)


def test_plate_force_pointing_down_is_refused() -> None:
    rec = walker(plates="corners")
    flipped = dataclasses.replace(rec.force_plates[0], force_n=-rec.force_plates[0].force_n)
    with pytest.raises(AxesError, match="expected ForcePlate.force_n to be the force on the body"):
        align(dataclasses.replace(rec, force_plates=(flipped,)))


def test_align_twice_composes_to_the_file_axes() -> None:
    q = Rotation.random(random_state=11).as_matrix()
    once = align(to_lab(walker(), q))
    twice = align(once)
    np.testing.assert_allclose(twice.metadata["axes"]["rotation"], q.T, atol=1e-9)
    np.testing.assert_allclose(twice.points_m, once.points_m, atol=1e-9)


def test_sagittal_takes_x_and_z() -> None:
    pts = np.arange(24.0).reshape(2, 4, 3)
    np.testing.assert_array_equal(sagittal(pts), pts[..., [0, 2]])
    with pytest.raises(ShapeError, match=r"expected points of shape \(\.\.\., 3\), got \(4, 2\)"):
        sagittal(np.zeros((4, 2)))


# -- real recordings in their labs' conventions ------------------------------------------------


def _first(rec: Recording, *fragments: str) -> np.ndarray:
    """(T, 3) mean of the markers whose names contain any fragment (case-insensitive)."""
    idx = [k for k, n in enumerate(rec.point_names) if any(f.lower() in n.lower() for f in fragments)]
    assert idx, f"no marker named like {fragments} in {rec.point_names}"
    return np.nanmean(rec.points_m[:, idx], axis=1)


def test_opensim_y_up_treadmill_trial(data_dir: Path) -> None:
    from gaitlab.io.opensim import read_grf_mot
    from gaitlab.io.trc import read_trc

    rec = read_trc(data_dir / "opensim-gait2354" / "subject01_walk1.trc")
    plates = read_grf_mot(data_dir / "opensim-gait2354" / "subject01_walk1_grf.mot")
    # The example trial is on a treadmill: the pelvis stays put, the feet sweep along the belt.
    for aligned in (align(rec), align(dataclasses.replace(rec, force_plates=plates))):
        head, heel, toe = _first(aligned, "Head"), _first(aligned, "Heel"), _first(aligned, "Toe")
        assert np.all(head[:, 2] - heel[:, 2] > 1.4)
        assert np.mean(toe[:, 0] - heel[:, 0]) > 0.1
        rotation = aligned.metadata["axes"]["rotation"]
        assert rotation[2] @ [0.0, 1.0, 0.0] > np.cos(np.radians(2.0))  # the file is y-up
    assert aligned.metadata["axes"]["vertical_from"] == "cop_plane"
    np.testing.assert_allclose(rotation[2], [0.0, 1.0, 0.0], atol=1e-9)  # the CoP lies on the floor
    assert aligned.metadata["axes"]["forward_from"] == "feet_swing"
    loaded = np.linalg.norm(np.nan_to_num(aligned.force_plates[0].force_n), axis=1) > 200
    assert np.nanmean(aligned.force_plates[0].force_n[loaded, 2]) > 500  # pushes the body up


@pytest.mark.parametrize("trial", ["walk1", "walk2"])
def test_bmc_overground_trials(data_dir: Path, trial: str) -> None:
    from gaitlab.io.forces import read_forces
    from gaitlab.io.trc import read_trc

    rec = read_trc(data_dir / "bmc" / f"{trial}.trc")
    plates = read_forces(data_dir / "bmc" / f"{trial}.forces")
    for aligned in (align(rec), align(dataclasses.replace(rec, force_plates=plates))):
        pelvis, heel = _first(aligned, "ASIS", "PSIS"), _first(aligned, "Heel")
        assert aligned.metadata["axes"]["forward_from"] == "pelvis_path"
        assert pelvis[-1, 0] - pelvis[0, 0] > 1.0
        assert abs(pelvis[-1, 1] - pelvis[0, 1]) < 0.1 * (pelvis[-1, 0] - pelvis[0, 0])
        assert np.all(pelvis[:, 2] - heel[:, 2] > 0.6)
        assert aligned.metadata["axes"]["rotation"][2] @ [0.0, 1.0, 0.0] > np.cos(np.radians(2.0))  # y-up
    assert aligned.metadata["axes"]["vertical_from"] == "cop_plane"
    np.testing.assert_allclose(aligned.metadata["axes"]["rotation"][2], [0.0, 1.0, 0.0], atol=1e-9)


def test_kineticstoolkit_z_up_c3d(data_dir: Path) -> None:
    aligned = align(read_c3d(data_dir / "kineticstoolkit" / "walk.c3d"))
    pelvis, heel = _first(aligned, "ASI", "PSI"), _first(aligned, "HEE")
    assert pelvis[-1, 0] - pelvis[0, 0] > 1.0
    assert np.all(pelvis[:, 2] - heel[:, 2] > 0.6)
    assert aligned.metadata["axes"]["rotation"][2] @ [0.0, 0.0, 1.0] > np.cos(np.radians(2.0))


@pytest.mark.parametrize("seed", range(3))
def test_a_written_c3d_in_turned_lab_axes_aligns_back(tmp_path: Path, seed: int) -> None:
    rec = read_c3d(write_walk_c3d(tmp_path / "walk.c3d").path)  # written z up, walking along +x
    q = Rotation.random(random_state=seed).as_matrix()
    aligned = align(to_lab(rec, q))
    axes = aligned.metadata["axes"]
    assert (axes["vertical_from"], axes["forward_from"]) == ("plate_corners", "pelvis_path")
    np.testing.assert_allclose(axes["rotation"], q.T, atol=1e-9)
    np.testing.assert_allclose(aligned.points_m, rec.points_m, atol=1e-9)
    for back, truth in zip(aligned.force_plates, rec.force_plates, strict=True):
        np.testing.assert_allclose(back.force_n, truth.force_n, atol=1e-9)


# -- gap filling ---------------------------------------------------------------------------------


def _track_recording(
    *tracks: np.ndarray, names: tuple[str, ...] | None = None, rate: float = 100.0
) -> Recording:
    n = tracks[0].shape[0]
    t = np.arange(n) / rate
    names = names or tuple(f"M{k}" for k in range(len(tracks)))
    return Recording("gaps.trc", t, names, np.stack(tracks, axis=1))


def _cubic(n: int = 60, rate: float = 100.0) -> np.ndarray:
    t = np.arange(n) / rate
    return np.stack([1 + 2 * t - 3 * t**2 + 4 * t**3, 0.5 - t**3, 0.2 + t + t**2], axis=1)


def test_a_filled_gap_reproduces_a_cubic() -> None:
    truth = _cubic()
    holed = truth.copy()
    holed[20:28] = np.nan
    holed[40, 1] = np.nan  # one missing coordinate hides the whole point
    filled, report = fill_gaps(_track_recording(holed), max_gap=8)
    np.testing.assert_allclose(filled.points_m[:, 0], truth, atol=1e-12)
    assert report.filled == (Gap("M0", 20, 27), Gap("M0", 40, 40))
    assert [g.length for g in report.filled] == [8, 1]
    assert report.kept is None and not report.trimmed and report.unfilled == ()
    assert "filled M0: 2 gaps, 9 frames, longest 8 frames" in report.summary()
    assert report.per_marker() == {"M0": (2, 9, 8)}


def test_the_summary_counts_per_marker_not_per_gap() -> None:
    holed = _cubic(400)
    holed[5:395:3] = np.nan  # 130 one-frame dropouts
    other = _cubic(400) + 1.0
    other[100:104] = np.nan
    _, report = fill_gaps(_track_recording(holed, other, names=("RASI", "LASI")), max_gap=10)
    lines = report.summary().splitlines()
    assert len(report.filled) == 131 and len(lines) == 3
    assert lines[0] == "gaps.trc: 131 gaps of at most 10 frames filled (134 frames) in 2 markers"
    assert lines[1:] == [
        "  filled LASI: 1 gaps, 4 frames, longest 4 frames",
        "  filled RASI: 130 gaps, 130 frames, longest 1 frames",
    ]


def test_nothing_changes_without_gaps() -> None:
    rec = _track_recording(_cubic(), _cubic() + 1.0)
    filled, report = fill_gaps(rec)
    np.testing.assert_array_equal(filled.points_m, rec.points_m)
    assert report == GapReport(source="gaps.trc", max_gap=10, n_frames=60)
    with pytest.raises(dataclasses.FrozenInstanceError):
        report.max_gap = 3  # type: ignore[misc]


def test_a_long_gap_is_an_error_naming_marker_and_frames() -> None:
    holed = _cubic()
    holed[10:22] = np.nan
    rec = _track_recording(_cubic(), holed, names=("LHEE", "RHEE"))
    with pytest.raises(GapError) as info:
        fill_gaps(rec, max_gap=10)
    assert str(info.value) == (
        "gaps.trc: marker 'RHEE' is missing in frames 10-21 (12 frames), longer than the 10-frame "
        "gaps that are filled; trim the trial or raise max_gap"
    )
    assert (info.value.marker, info.value.first, info.value.last) == ("RHEE", 10, 21)


def test_every_long_gap_of_every_marker_is_named_at_once() -> None:
    a, b, c = _cubic(100), _cubic(100) + 1.0, _cubic(100) + 2.0
    a[10:30] = np.nan
    a[60:75] = np.nan
    c[40:52] = np.nan
    b[50:53] = np.nan  # short: not blocking
    with pytest.raises(GapError) as info:
        fill_gaps(_track_recording(a, b, c, names=("RKNE", "LKNE", "RANK")), max_gap=10)
    assert info.value.gaps == (("RKNE", 10, 29), ("RANK", 40, 51), ("RKNE", 60, 74))
    assert str(info.value) == (
        "gaps.trc: 2 markers have 3 gaps ('RKNE' frames 10-29 (20 frames); 'RANK' frames 40-51 "
        "(12 frames); 'RKNE' frames 60-74 (15 frames)), each longer than the 10-frame gaps that "
        "are filled; trim the trial or raise max_gap"
    )


def test_edge_gaps_are_trimmed_without_asking() -> None:
    truth_a, truth_b = _cubic(100), _cubic(100) + 1.0
    a, b = truth_a.copy(), truth_b.copy()
    a[:7] = np.nan  # enters the volume late
    b[:3] = np.nan
    b[88:] = np.nan  # leaves it early
    a[50:54] = np.nan  # short: filled
    filled, report = fill_gaps(_track_recording(a, b), max_gap=10)
    assert report.kept == (7, 87) and report.n_frames == 100
    assert filled.n_frames == 81
    np.testing.assert_allclose(filled.time_s, _track_recording(a).time_s[7:88])
    np.testing.assert_allclose(filled.points_m[:, 0], truth_a[7:88], atol=1e-12)
    assert report.filled == (Gap("M0", 50, 53),)
    assert "trimmed to frames 7-87 (81 of 100 frames)" in report.summary()
    holed = _cubic()
    holed[-1] = np.nan
    assert fill_gaps(_track_recording(holed), max_gap=10)[1].kept == (0, 58)


def test_a_marker_never_seen_is_a_trim_error_naming_it() -> None:
    a, b = _cubic(), np.full((60, 3), np.nan)
    with pytest.raises(TrimError, match=r"blocking gaps: 'M1' frames 0-59 \(60 frames\)"):
        fill_gaps(_track_recording(a, b), max_gap=10)


def test_trim_picks_the_longest_clean_stretch() -> None:
    a, b = _cubic(100), _cubic(100) + 1.0
    a[:3] = np.nan  # leading edge gap
    a[30:45] = np.nan  # long: splits the trial into 3-29 and 45-...
    b[60:63] = np.nan  # short, inside the longer stretch: filled
    b[97:] = np.nan  # trailing edge gap: the stretch ends at 96
    rec = dataclasses.replace(
        _track_recording(a, b, names=("LASI", "RASI")),
        events=(Event("heel_strike", "right", 0.1), Event("toe_off", "left", 0.7)),
        force_plates=(
            ForcePlate(
                "FP1", np.arange(1000) / 1000, np.ones((1000, 3)), np.zeros((1000, 3)), np.zeros((1000, 3))
            ),
        ),
    )
    filled, report = fill_gaps(rec, max_gap=10, trim=True)
    assert report.kept == (45, 96) and report.trimmed and report.n_frames == 100
    assert report.filled == (Gap("RASI", 60, 62),)
    assert filled.n_frames == 52
    np.testing.assert_allclose(filled.time_s, rec.time_s[45:97])
    np.testing.assert_allclose(filled.points_m[:, 1], _cubic(100)[45:97] + 1.0, atol=1e-12)
    assert [e.time_s for e in filled.events] == [0.7]
    plate_t = filled.force_plates[0].time_s
    assert plate_t[0] == pytest.approx(0.45) and plate_t[-1] == pytest.approx(0.96)
    assert "trimmed to frames 45-96 (52 of 100 frames)" in report.summary()


def test_trim_only_looks_at_required_markers() -> None:
    a, b = _cubic(), _cubic() + 1.0
    b[5:40] = np.nan
    filled, report = fill_gaps(_track_recording(a, b), max_gap=4, trim=True, required=["M0"])
    assert report.kept is None
    assert report.unfilled == (Gap("M1", 5, 39),)
    assert np.isnan(filled.points_m[5:40, 1]).all()
    with pytest.raises(MarkerNotFound, match="missing markers LTOE"):
        fill_gaps(_track_recording(a, b), required=["LTOE"])


def test_trim_without_a_clean_stretch() -> None:
    a = _cubic()
    a[::2] = np.nan
    with pytest.raises(
        TrimError,
        match=r"gaps.trc: no stretch .* blocking gaps: 'M0' frames 0-0, 2-2, 4-4, 6-6, 8-8 and 25 more \(30 frames\)",
    ):
        fill_gaps(_track_recording(a), max_gap=0, trim=True)


@pytest.mark.parametrize("bad", [-1, 2.5, True, "3"])
def test_max_gap_must_be_a_count(bad: object) -> None:
    with pytest.raises(GaitlabError, match="max_gap must be a whole number of frames >= 0"):
        fill_gaps(_track_recording(_cubic()), max_gap=bad)  # type: ignore[arg-type]


def test_the_edge_trim_starts_where_every_required_marker_is_seen() -> None:
    # A is first seen at frame 3, where B is in a gap (frames 2-4): the kept trial must start at
    # frame 5, not at 3 with B missing in its first frames (which no interpolation can fill)
    t = np.arange(20) / 100.0
    points = np.stack([np.stack([t, 0 * t, 1 + 0 * t], axis=1)] * 2, axis=1)
    points[:3, 0] = np.nan
    points[2:5, 1] = np.nan
    points[-2:, 1] = np.nan
    filled, report = fill_gaps(Recording("edge.trc", t, ("A", "B"), points), max_gap=5)
    assert report.kept == (5, 17)
    assert np.isfinite(filled.points_m).all()
