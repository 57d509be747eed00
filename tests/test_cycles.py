"""The one gait-cycle cutter (gaitlab.kinematics.cycles): cut at right-foot contacts, normalised in time."""

from __future__ import annotations

import re

import numpy as np
import pytest

import gaitlab
from gaitlab.errors import ShapeError, TrajectoryError
from gaitlab.kinematics.cycles import CYCLE_POINTS, gait_cycles, normalised_cycles, time_normalise
from gaitlab.loads import Backpack
from gaitlab.synthesis.reference import ReferenceGait
from gaitlab.synthesis.walk import synthesize


def _sine_trajectory(synthetic: bool) -> gaitlab.Trajectory:
    """Two 1 s cycles of sin(2πt) in every column; right stance for the first half of each."""
    t = np.arange(201) / 100.0
    stance = np.where((t % 1.0) < 0.5, "right", "left")
    stance[-1] = "left"  # the walk ends as a synthesized one does, at the next right contact
    angles = np.tile(np.sin(2 * np.pi * t)[:, None], (1, 11))
    return gaitlab.Trajectory(t, stance, angles, {"synthetic": synthetic})


def test_gait_cycles_cut_at_right_contacts_and_normalise_time() -> None:
    cycles = gait_cycles(_sine_trajectory(synthetic=True))
    assert cycles.shape == (2, CYCLE_POINTS, 11)
    expected = np.sin(2 * np.pi * np.linspace(0.0, 1.0, CYCLE_POINTS))
    np.testing.assert_allclose(cycles[:, :, 4], np.stack([expected, expected]), atol=2e-3)
    # a measured trajectory's first frame is not known to be a contact: one contact, no cycle
    with pytest.raises(
        TrajectoryError, match=r"has 1 right-foot contact\(s\) .* in frames 0-200; a gait cycle needs two"
    ):
        gait_cycles(_sine_trajectory(synthetic=False))
    with pytest.raises(TrajectoryError, match=r"walk \(Trajectory\) has no torques_nm"):
        gait_cycles(_sine_trajectory(synthetic=True), "torques_nm", "walk")


def test_ground_column_holds_the_left_foot_to_the_closing_contact() -> None:
    walk = _sine_trajectory(synthetic=True)
    ground = np.where(walk.stance == "right", 1.0, 2.0)  # each foot's own value while it stands
    angles = np.array(walk.angles_rad)
    angles[:, 0] = ground
    cycles = gait_cycles(gaitlab.Trajectory(walk.time_s, walk.stance, angles, {"synthetic": True}))
    assert cycles[0, 0, 0] == 1.0 and cycles[0, -1, 0] == 2.0  # not the right foot's 1.0 at 100 %
    assert cycles[1, 0, 0] == 1.0 and cycles[1, -1, 0] == 2.0


def test_synthesized_walk_has_a_cycle_per_stride(body: gaitlab.Body, reference: ReferenceGait) -> None:
    normal = synthesize(body, reference, steps=4)
    backpack = synthesize(body, reference, Backpack(mass_kg=15.0), steps=2)
    assert gait_cycles(normal).shape[0] == 2
    assert gait_cycles(backpack.trajectory()).shape[0] == 1


def test_normalising_in_time_follows_uneven_samples() -> None:
    t = np.array([0.0, 0.1, 0.3, 1.0])
    values = 2.0 * t  # a straight line in time
    np.testing.assert_allclose(time_normalise(values, 5, time_s=t)[:, 0], 2.0 * np.linspace(0.0, 1.0, 5))
    assert not np.allclose(time_normalise(values, 5)[:, 0], 2.0 * np.linspace(0.0, 1.0, 5))
    with pytest.raises(ShapeError, match=re.escape("expected cycle time of shape (T,) with T = 4, got (3,)")):
        time_normalise(values, 5, time_s=t[:3])


def test_normalised_cycles_stack_each_frame_pair() -> None:
    values = np.column_stack([np.arange(12.0), -np.arange(12.0)])
    cycles = normalised_cycles(values, [(0, 5), (5, 11)], n=11)
    assert cycles.shape == (2, 11, 2)
    np.testing.assert_array_equal(cycles[0], time_normalise(values[0:6], 11))
    np.testing.assert_array_equal(cycles[1], time_normalise(values[5:12], 11))
    assert normalised_cycles(values, [], n=11).shape == (0, 11, 2)
