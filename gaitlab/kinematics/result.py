"""The sagittal kinematics of one trial as a value type (sagittal / symmetry → **result** → dynamics).

:class:`SagittalKinematics` is what :func:`gaitlab.kinematics.sagittal_kinematics` returns for
both the two-sided marker sets and the one-sided 2D ones (:mod:`~gaitlab.kinematics.symmetry`),
and what the measured inverse dynamics (:mod:`gaitlab.dynamics.measured`) reads.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from gaitlab.arrays import frozen_copy
from gaitlab.errors import ShapeError
from gaitlab.io.recording import Event
from gaitlab.joints import N_JOINTS, joint_index
from gaitlab.trajectory import Trajectory

__all__ = ["SagittalKinematics"]


@dataclass(frozen=True)
class SagittalKinematics:
    """Sagittal kinematics of one trial.

    Attributes:
        time_s: (T,) sample times [s].
        stance: (T,) ``"right"``/``"left"``, the foot on the ground joint.
        angles_rad: (T, 11) public angles in :data:`gaitlab.joints.JOINTS` order [rad].
        segment_pitch_rad: link (:data:`gaitlab.body.anthropometry.LINKS`) → (T,) pitch [rad].
        points_m: ``hip_r``, ``mid_hip``, ``knee_l``, ``heel_r``, ``toe_l``, ``mid_shoulder``,
            ``elbow_r``, ... → (T, 2) world (x, z) positions [m].
        segment_lengths_m: link → mean 3D length over the trial [m] (thigh hip → knee, shank
            knee → ankle, trunk mid-hip → mid-shoulder, upper arm shoulder → elbow,
            forearm_hand elbow → wrist, foot heel → toe), and per foot ``foot_heel_r``,
            ``foot_toe_r``, ``ankle_height_r`` (and ``_l``): heel behind and toe ahead of the
            ankle along the heel → toe line, and the ankle above that line, in the sagittal
            plane [m].
        events: the gait events used for ``stance`` (empty when stance was given).
        flags: accuracy caveats (``docs/kinematics.md``).
        metadata: source, marker set, joint-centre methods, foot offsets [rad].
    """

    time_s: np.ndarray
    stance: np.ndarray
    angles_rad: np.ndarray
    segment_pitch_rad: Mapping[str, np.ndarray]
    points_m: Mapping[str, np.ndarray]
    segment_lengths_m: Mapping[str, float]
    events: tuple[Event, ...] = ()
    flags: tuple[str, ...] = ()
    metadata: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        n = np.asarray(self.time_s).shape[0]
        if np.shape(self.angles_rad) != (n, N_JOINTS):
            raise ShapeError("angles", f"(T, {N_JOINTS}) with T = {n}", np.shape(self.angles_rad))
        for name in ("time_s", "stance", "angles_rad"):
            object.__setattr__(self, name, frozen_copy(getattr(self, name)))
        for name in ("segment_pitch_rad", "points_m"):
            object.__setattr__(
                self, name, MappingProxyType({k: frozen_copy(v) for k, v in getattr(self, name).items()})
            )
        lengths = {k: float(v) for k, v in self.segment_lengths_m.items()}
        object.__setattr__(self, "segment_lengths_m", MappingProxyType(lengths))
        object.__setattr__(self, "events", tuple(self.events))
        object.__setattr__(self, "flags", tuple(self.flags))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    @property
    def n_frames(self) -> int:
        return int(self.time_s.shape[0])

    def angle(self, joint: str) -> np.ndarray:
        """(T,) one public angle [rad]."""
        return self.angles_rad[:, joint_index(joint)]

    def to_trajectory(self, start_frame: int = 0, end_frame: int | None = None) -> Trajectory:
        """Frames ``start_frame`` to ``end_frame`` (inclusive) as a :class:`Trajectory`.

        Raises:
            TrajectoryError: an angle is NaN in the range (a marker unseen); the message names
                the joint and frames, so the range can be trimmed.
        """
        stop = self.n_frames if end_frame is None else end_frame + 1
        sl = slice(start_frame, stop)
        meta = {**self.metadata, "flags": self.flags, "frames": (start_frame, stop - 1)}
        return Trajectory(self.time_s[sl], self.stance[sl], self.angles_rad[sl], meta)
