"""Turns: the pelvis heading, the longest straight stretch, and the cut of a trial that turns."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.errors import TrialCutWarning
from gaitlab.io.recording import Recording
from gaitlab.kinematics.markersets import MarkerSet
from gaitlab.kinematics.turns import cut_to_straight, pelvis_heading, straight_stretch

RATE = 100.0
PELVIS = MarkerSet("test-pelvis", {"RASI": "RASI", "LASI": "LASI"})


def _walk(heading_deg: np.ndarray, speed: float = 1.2, seed: int = 0) -> Recording:
    """ASIS markers of a pelvis walking along ``heading_deg`` (per frame), with a ±5° yaw
    oscillation per stride and 1 mm noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(heading_deg.size) / RATE
    yaw = np.radians(heading_deg + 5.0 * np.sin(2 * np.pi * t / 1.1))
    path = np.radians(heading_deg)
    centre = np.zeros((t.size, 3))
    centre[1:, 0] = np.cumsum(speed * np.cos(path[1:]) / RATE)
    centre[1:, 1] = np.cumsum(speed * np.sin(path[1:]) / RATE)
    centre[:, 2] = 0.95
    left = 0.12 * np.stack([-np.sin(yaw), np.cos(yaw), 0 * yaw], axis=1)
    points = np.stack([centre - left, centre + left], axis=1) + rng.normal(0, 0.001, (t.size, 2, 3))
    return Recording("walk.c3d", t, ("RASI", "LASI"), points)


def _turn(n_straight: int, n_turn: int, n_after: int, turn_deg: float) -> np.ndarray:
    return np.r_[np.zeros(n_straight), np.linspace(0, turn_deg, n_turn), np.full(n_after, turn_deg)]


def test_a_straight_walk_is_not_cut() -> None:
    rec = _walk(np.full(400, 30.0))
    heading = pelvis_heading(rec, PELVIS)
    assert heading is not None
    np.testing.assert_allclose(np.degrees(heading), 30.0, atol=2.0)
    out, stretch = cut_to_straight(rec, PELVIS)  # no warning (warnings are errors here)
    assert out is rec and stretch is not None and not stretch.cut


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_90_degree_turn_at_the_end_is_cut_where_the_heading_leaves_the_band(seed: int) -> None:
    heading = _turn(300, 100, 100, 90.0)  # turn over frames 300-399
    truth = 300 + int(round(20 / 90 * 99))  # last frame within 20° of the straight part's 0°
    stretch = straight_stretch(np.radians(heading))
    assert (stretch.first, stretch.last) == (0, truth)
    rec = _walk(heading, seed=seed)
    with pytest.warns(TrialCutWarning) as record:
        out, found = cut_to_straight(rec, PELVIS)
    # the one-stride smoothing moves the edge of a sharp turn by a few frames
    assert found is not None and found.first == 0 and abs(found.last - truth) <= 6
    assert found.dropped[0][1] == 499 and found.dropped[0][2] == pytest.approx(90, abs=6)
    assert out.n_frames == found.last + 1
    message = str(record[0].message)
    assert message.startswith(f"walk.c3d: the walking direction changes; kept frames 0-{found.last} (0.00-")
    assert f"dropped frames {found.last + 1}-499 (" in message and "heading turns up to 9" in message
    # the cut trial is aligned again: it walks along +x
    assert abs(float(np.degrees(np.median(pelvis_heading(out, PELVIS))))) < 3.0  # type: ignore[arg-type]


def test_a_turn_at_the_start_is_cut_and_numbered_as_in_the_file() -> None:
    heading = np.r_[np.linspace(-90.0, 0.0, 120), np.zeros(380)]  # turning into the walkway
    rec = _walk(heading)
    with pytest.warns(TrialCutWarning, match=r"kept frames 1\d\d-509 .* dropped frames 10-1\d\d"):
        _, found = cut_to_straight(rec, PELVIS, first_frame=10)
    assert found is not None and abs(found.first - 93) <= 6


def test_the_longest_of_two_straight_stretches_is_kept() -> None:
    heading = np.r_[np.zeros(150), np.linspace(0, 180, 60), np.full(290, 180.0)]
    stretch = straight_stretch(np.radians(heading))
    assert stretch.last == 499 and 150 < stretch.first < 210
    assert stretch.heading_deg == pytest.approx(180.0)
    assert stretch.dropped[0][:2] == (0, stretch.first - 1)


def test_without_a_pelvis_pair_nothing_is_cut() -> None:
    rec = _walk(_turn(100, 50, 100, 90.0))
    one_sided = MarkerSet("one", {"RASI": "RASI"})
    assert pelvis_heading(rec, one_sided) is None
    assert cut_to_straight(rec, one_sided) == (rec, None)


def test_a_turning_overground_trial_is_cut(data_dir: Path) -> None:
    path = data_dir / "corpus" / "T30_smk_nexus_overground.c3d"
    if not path.exists():
        pytest.skip(f"{path.name} not in the data directory")
    from gaitlab.dynamics.trial import load_trial

    with pytest.warns(TrialCutWarning, match="T30_smk_nexus_overground.c3d: the walking direction changes"):
        trial = load_trial(path)
    # after the cut the ground and hip angles are those of walking, not of a projected turn
    assert np.degrees(np.abs(trial.kinematics.angles_rad[:, :2])).max() < 60.0
    assert trial.kinematics.n_frames < trial.gaps.n_frames
