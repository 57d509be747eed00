"""Force-plate coverage: stance phases whose stance foot is on no plate are flagged whole."""

from __future__ import annotations

import numpy as np

from gaitlab.dynamics.measured import LOADED_N, plate_coverage


def _plate(side: str, loaded: np.ndarray) -> tuple[str, np.ndarray, np.ndarray, np.ndarray]:
    force = np.zeros((loaded.size, 3))
    force[:, 2] = np.where(loaded, 700.0, 0.0)
    return side, force, np.zeros((loaded.size, 3)), np.zeros(loaded.size)


def test_a_stance_without_its_plate_is_uncovered_exactly() -> None:
    # four stance phases of 10 frames: right, left, right, left; the right plate is hit by the
    # first right stance only (from its 3rd frame, as the force rises), the left one by both
    stance = np.repeat(["right", "left", "right", "left"], 10)
    right = np.zeros(40, bool)
    right[2:10] = True
    left = np.zeros(40, bool)
    left[10:20] = left[30:40] = True
    covered = plate_coverage(stance, [_plate("r", right), _plate("l", left)])
    expected = np.ones(40, bool)
    expected[20:30] = False  # the second right stance stands on nothing
    assert np.array_equal(covered, expected)


def test_a_foot_loaded_for_less_than_half_its_stance_is_uncovered() -> None:
    stance = np.repeat(["right"], 10)
    grazed = np.zeros(10, bool)
    grazed[:4] = True  # 4 of 10 frames above the threshold
    assert not plate_coverage(stance, [_plate("r", grazed)]).any()
    side, force, cop, moment = _plate("r", np.ones(10, bool))
    force[:, 2] = LOADED_N  # at the threshold is not loaded
    assert not plate_coverage(stance, [(side, force, cop, moment)]).any()
