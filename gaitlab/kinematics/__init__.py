"""Markers → joint centres → sagittal angles, gait events and cycles.

Data flow: an aligned :class:`~gaitlab.io.recording.Recording` (world axes, metres) →
:mod:`~gaitlab.kinematics.landmarks` and :mod:`~gaitlab.kinematics.markersets` (which marker
plays which role) →
:mod:`~gaitlab.kinematics.joint_centres` (with static-trial
:mod:`~gaitlab.kinematics.calibration`) → :mod:`~gaitlab.kinematics.sagittal` (segment pitches
and the 11 public angles) → :class:`~gaitlab.trajectory.Trajectory`. Gait events
(:mod:`~gaitlab.kinematics.events`) give the stance leg of each frame and the cycles
(:mod:`~gaitlab.kinematics.cycles`). See ``docs/kinematics.md``.
"""

from gaitlab.kinematics.calibration import carry_points, rigid_fit
from gaitlab.kinematics.cycles import cut_cycles, gait_cycles, normalised_cycles, time_normalise
from gaitlab.kinematics.events import (
    EventError,
    detect_events,
    file_events,
    force_plate_events,
    kinematic_events,
    stance_from_events,
)
from gaitlab.kinematics.functional import (
    ClusterMotion,
    FunctionalCentre,
    FunctionalError,
    cluster_motion,
    score_centre,
)
from gaitlab.kinematics.joint_centres import JointCentres, harrington_hip_centres, joint_centres
from gaitlab.kinematics.landmarks import Landmarks, normalise_label, read_mapping, resolve_landmarks
from gaitlab.kinematics.markersets import MARKER_SETS, MarkerSet, detect_marker_set
from gaitlab.kinematics.opensim_ik import ik_kinematics, is_ik_table
from gaitlab.kinematics.result import SagittalKinematics
from gaitlab.kinematics.sagittal import sagittal_kinematics
from gaitlab.kinematics.symmetry import half_stride_shift, one_sided_kinematics

__all__ = [
    "MARKER_SETS",
    "ClusterMotion",
    "EventError",
    "FunctionalCentre",
    "FunctionalError",
    "JointCentres",
    "Landmarks",
    "MarkerSet",
    "SagittalKinematics",
    "carry_points",
    "cluster_motion",
    "cut_cycles",
    "detect_events",
    "detect_marker_set",
    "file_events",
    "force_plate_events",
    "gait_cycles",
    "half_stride_shift",
    "harrington_hip_centres",
    "ik_kinematics",
    "is_ik_table",
    "joint_centres",
    "kinematic_events",
    "normalise_label",
    "normalised_cycles",
    "one_sided_kinematics",
    "read_mapping",
    "resolve_landmarks",
    "rigid_fit",
    "sagittal_kinematics",
    "score_centre",
    "stance_from_events",
    "time_normalise",
]
