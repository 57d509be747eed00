"""Joint-angle trajectories: the value type between kinematics and dynamics.

A :class:`Trajectory` is ``T`` frames of the 11 public angles [rad] with time [s] and the stance
leg of each frame. The ``ground`` angle belongs to whichever foot is in stance, so it jumps at
a stance switch; :func:`to_trunk_pitch` swaps it for the trunk's pitch, which is continuous
and can be differentiated and filtered across switches.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from gaitlab.arrays import frozen_copy
from gaitlab.errors import ShapeError, TrajectoryError
from gaitlab.joints import JOINTS, N_JOINTS, STANCES, joint_index

__all__ = ["Trajectory", "from_trunk_pitch", "to_trunk_pitch"]

_G = joint_index("ground")
# Columns of (hip, knee, ankle) per stance side.
_LEG = {s: np.array([joint_index(f"{j}_{s[0]}") for j in ("hip", "knee", "ankle")]) for s in STANCES}


def _frame_ranges(bad: np.ndarray) -> str:
    """``[2, 3, 4, 9]`` → ``'2-4, 9'`` (frame numbers from 0)."""
    frames = np.flatnonzero(bad)
    parts, start = [], frames[0]
    for a, b in zip(frames, np.append(frames[1:], -1)):
        if b != a + 1:
            parts.append(f"{start}" if start == a else f"{start}-{a}")
            start = b
    return ", ".join(parts[:5]) + (" ..." if len(parts) > 5 else "")


def _leg_sign_sum(angles: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """hip_s − knee_s + ankle_s per frame (the stance leg's contribution to trunk pitch)."""
    out = np.zeros(angles.shape[:-1])
    for s, cols in _LEG.items():
        m = stance == s
        out[m] = angles[m][:, cols] @ np.array([1.0, -1.0, 1.0])
    return out


def to_trunk_pitch(angles: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """Replace column ``ground`` by the trunk pitch: trunk = ground + hip_s − knee_s + ankle_s.

    Linear in the angles, so it maps velocities and accelerations the same way.
    """
    out = np.array(angles, dtype=float, copy=True)
    out[:, _G] = angles[:, _G] + _leg_sign_sum(angles, np.asarray(stance))
    return out


def from_trunk_pitch(values: np.ndarray, stance: np.ndarray) -> np.ndarray:
    """Inverse of :func:`to_trunk_pitch`: ground = trunk − hip_s + knee_s − ankle_s."""
    out = np.array(values, dtype=float, copy=True)
    out[:, _G] = values[:, _G] - _leg_sign_sum(values, np.asarray(stance))
    return out


@dataclass(frozen=True)
class Trajectory:
    """Public joint angles over time.

    Attributes:
        time_s: (T,) strictly increasing times [s].
        stance: (T,) ``"right"`` or ``"left"``: the foot on the ground joint in each frame.
        angles_rad: (T, 11) angles in :data:`gaitlab.joints.JOINTS` order [rad].
        metadata: free-form provenance (source file, synthetic spec, ...).
    """

    time_s: np.ndarray
    stance: np.ndarray
    angles_rad: np.ndarray
    metadata: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        time = np.asarray(self.time_s, dtype=float)
        angles = np.asarray(self.angles_rad, dtype=float)
        stance = np.asarray(self.stance).astype(str)
        if time.ndim != 1:
            raise ShapeError("time", "(T,)", time.shape)
        n = time.shape[0]
        if angles.shape != (n, N_JOINTS):
            raise ShapeError("angles", f"(T, {N_JOINTS}) with T = {n}", angles.shape)
        if stance.shape != (n,):
            raise ShapeError("stance", f"(T,) with T = {n}", stance.shape)
        if n == 0:
            raise TrajectoryError("trajectory has no frames")
        if not np.all(np.isfinite(time)):
            raise TrajectoryError(f"time is not finite at frames {_frame_ranges(~np.isfinite(time))}")
        steps = np.diff(time)
        if np.any(steps <= 0):
            k = int(np.flatnonzero(steps <= 0)[0]) + 1
            raise TrajectoryError(
                f"time must be strictly increasing: frame {k} has t = {time[k]:.6g} s "
                f"after t = {time[k - 1]:.6g} s"
            )
        finite = np.isfinite(angles)
        if not finite.all():
            j = int(np.flatnonzero(~finite.all(axis=0))[0])
            raise TrajectoryError(
                f"angles of joint {JOINTS[j]!r} are NaN or infinite at frames {_frame_ranges(~finite[:, j])}"
            )
        bad = ~np.isin(stance, STANCES)
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise TrajectoryError(f"stance must be 'right' or 'left', got {str(stance[k])!r} at frame {k}")
        object.__setattr__(self, "time_s", frozen_copy(time))
        object.__setattr__(self, "angles_rad", frozen_copy(angles))
        object.__setattr__(self, "stance", frozen_copy(stance))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    @property
    def n_frames(self) -> int:
        return int(self.time_s.shape[0])

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def rate_hz(self) -> float:
        """Median sampling rate [Hz] (nan for a single frame)."""
        return float(1.0 / np.median(np.diff(self.time_s))) if self.n_frames > 1 else float("nan")

    def angle(self, joint: str) -> np.ndarray:
        """(T,) angle of one public joint [rad]."""
        return self.angles_rad[:, joint_index(joint)]

    def trunk_pitch(self) -> np.ndarray:
        """(T,) pitch of the trunk [rad], positive leaning forward; continuous across switches."""
        return to_trunk_pitch(self.angles_rad, self.stance)[:, _G]

    def stance_switches(self) -> np.ndarray:
        """Frame indices k where ``stance[k] != stance[k - 1]``."""
        return np.flatnonzero(self.stance[1:] != self.stance[:-1]) + 1
