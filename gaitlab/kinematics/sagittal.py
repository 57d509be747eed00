"""Sagittal segment pitches and the 11 public angles (joint centres → **sagittal** → trajectory).

Each segment's pitch (rotation about +y, ``docs/conventions.md``) comes from two points
projected on the world x–z plane:

- thigh hip → knee, shank knee → ankle, upper arm shoulder → elbow, forearm+hand
  elbow → wrist (downward vectors): p = atan2(−dx, −dz);
- trunk (head + torso + pelvis as one link) mid-hip → mid-shoulder (upward): p = atan2(dx, dz);
  without shoulder markers, the pelvis pitch from ASIS/PSIS (or sacrum; or the pelvis
  cluster's forward axis for a set with functional centres) plus its static-trial offset
  (flag ``trunk_from_pelvis``; ``trunk_from_pelvis_no_static`` when there is no static trial
  and the trial's median pelvis pitch is taken as upright);
- foot heel → toe: p = atan2(−dz, dx) minus its value in the static trial (feet flat), or with
  no static trial minus its median over foot-flat frames of mid-stance (20–50 % of each
  complete run of frames the foot is the stance foot; flag ``foot_offset_from_midstance``).

Then hip = p_trunk − p_thigh, knee = p_shank − p_thigh, ankle = p_shank − p_foot,
shoulder = p_trunk − p_upper_arm, elbow = p_upper_arm − p_forearm and ground = p_foot of the
frame's stance foot. Without arm markers both arm angles are 0 (arms hanging; flag
``arms_neutral``). Nothing is filtered here: smoothing belongs to the dynamics step.

A one-sided marker set (2D data of one leg, Winter's table) goes to
:func:`gaitlab.kinematics.symmetry.one_sided_kinematics`, which builds the other side by
bilateral symmetry.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from gaitlab.body.anthropometry import LINKS
from gaitlab.errors import ShapeError, TrajectoryError
from gaitlab.io.recording import Event, Recording
from gaitlab.joints import JOINTS, N_JOINTS, STANCES
from gaitlab.kinematics.events import detect_events, stance_from_events
from gaitlab.kinematics.functional import cluster_motion, cluster_pitch
from gaitlab.kinematics.joint_centres import JointCentres, joint_centres
from gaitlab.kinematics.markersets import MarkerSet, detect_marker_set
from gaitlab.kinematics.pitches import foot_geometry, midstance_frames, pitch_down, pitch_forward, pitch_up
from gaitlab.kinematics.result import SagittalKinematics
from gaitlab.kinematics.symmetry import one_sided_kinematics

__all__ = ["SagittalKinematics", "sagittal_kinematics"]

_S = ("r", "l")
_SIDE = {"r": "right", "l": "left"}


def _pelvis_pitch(rec: Recording, ms: MarkerSet) -> np.ndarray:
    """Pitch of the PSIS midpoint (or sacrum) → ASIS midpoint line, anterior tilt positive.

    Without ASIS markers, a set with ``functional_centres`` takes the pitch of its pelvis
    cluster's forward axis (the cluster direction closest to world forward over the trial).
    """
    purpose = "trunk pitch from the pelvis, as there are no shoulder markers"
    asis = ms.has(rec, "RASI") and ms.has(rec, "LASI")
    if not asis and ms.functional_centres and ms.has(rec, "pelvis_cluster"):
        motion = cluster_motion(ms.cluster(rec, "pelvis_cluster"))
        return cluster_pitch(motion, f"{rec.source}: pelvis cluster")
    ms.require(rec, "RASI", "LASI", purpose=purpose)
    back = ms.first_present(rec, [("RPSI", "LPSI"), ("SACR",)], purpose)
    front = (ms.point(rec, "RASI") + ms.point(rec, "LASI")) / 2.0
    return pitch_forward(np.mean([ms.point(rec, r) for r in back], axis=0), front)


def _stance(recording: Recording, ms: MarkerSet, stance: Any) -> tuple[np.ndarray, tuple[Event, ...]]:
    t = recording.time_s
    if stance is None:
        events = detect_events(recording, ms)
        return stance_from_events(t, events), events
    if isinstance(stance, Sequence) and stance and all(isinstance(e, Event) for e in stance):
        return stance_from_events(t, stance), tuple(stance)
    labels = np.asarray(stance).astype(str)
    if labels.shape != t.shape:
        raise ShapeError("stance", f"(T,) with T = {t.shape[0]}", labels.shape)
    bad = ~np.isin(labels, STANCES)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise TrajectoryError(f"stance must be 'right' or 'left', got {labels[k]!r} at frame {k}")
    return labels, ()


def _lengths(p: Mapping[str, np.ndarray], arms: bool) -> dict[str, float]:
    def mean_dist(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.nanmean(np.linalg.norm(b - a, axis=-1)))

    out = {"trunk": mean_dist(p["mid_hip"], p["mid_shoulder"])} if "mid_shoulder" in p else {}
    for s in _S:
        out[f"thigh_{s}"] = mean_dist(p[f"hip_{s}"], p[f"knee_{s}"])
        out[f"shank_{s}"] = mean_dist(p[f"knee_{s}"], p[f"ankle_{s}"])
        out.update(foot_geometry(p, s))
        if arms:
            out[f"upper_arm_{s}"] = mean_dist(p[f"shoulder_{s}"], p[f"elbow_{s}"])
            out[f"forearm_hand_{s}"] = mean_dist(p[f"elbow_{s}"], p[f"wrist_{s}"])
    return out


def _with_mids(jc: JointCentres) -> dict[str, np.ndarray]:
    p = dict(jc.points_m)
    p["mid_hip"] = (p["hip_r"] + p["hip_l"]) / 2.0
    if "shoulder_r" in p and "shoulder_l" in p:
        p["mid_shoulder"] = (p["shoulder_r"] + p["shoulder_l"]) / 2.0
    return p


def sagittal_kinematics(
    recording: Recording,
    marker_set: MarkerSet | None = None,
    static: Recording | None = None,
    stance: Any = None,
    shoulder_drop_m: float = 0.0,
) -> SagittalKinematics:
    """Segment pitches, the 11 public angles, joint-centre paths and segment lengths.

    Args:
        recording: walking trial **in world axes** (:func:`gaitlab.kinematics.axes.align`) [m].
        marker_set: resolved from the marker labels when None
            (:func:`~gaitlab.kinematics.markersets.detect_marker_set`).
        static: standing trial (feet flat), in world axes, same marker set: places knee and
            ankle centres the walking trial cannot see and zeroes the foot pitch.
        stance: (T,) ``"right"``/``"left"`` labels, or a sequence of gait events, or None to
            detect events (:func:`gaitlab.kinematics.events.detect_events`).
        shoulder_drop_m: shoulder centres this far below the acromion markers [m].

    Returns:
        For a one-sided set, the kinematics of the first complete stride of the measured side
        only, both sides (:mod:`~gaitlab.kinematics.symmetry`); else of every frame.

    Raises:
        MarkerNotFound: markers for a leg joint centre or the foot are missing.
        ShapeError, TrajectoryError: ``stance`` has the wrong length or labels.
        EventError: a one-sided trial without two heel strikes of its side.
        FunctionalError: a functional centre's clusters are seen in fewer than 10 frames.
    """
    ms = marker_set or detect_marker_set(recording)
    if len(ms.sides) == 1:
        return one_sided_kinematics(recording, ms, stance)
    jc = joint_centres(recording, ms, static, shoulder_drop_m)
    p = _with_mids(jc)
    flags = list(jc.flags)
    labels, events = _stance(recording, ms, stance)
    static_p = _with_mids(joint_centres(static, ms, None, shoulder_drop_m)) if static is not None else None

    pitch: dict[str, np.ndarray] = {}
    foot_offsets = {}
    for s in _S:
        pitch[f"thigh_{s}"] = pitch_down(p[f"hip_{s}"], p[f"knee_{s}"])
        pitch[f"shank_{s}"] = pitch_down(p[f"knee_{s}"], p[f"ankle_{s}"])
        raw = pitch_forward(p[f"heel_{s}"], p[f"toe_{s}"])
        if static_p is not None:
            offset = float(np.nanmedian(pitch_forward(static_p[f"heel_{s}"], static_p[f"toe_{s}"])))
        else:
            frames, complete = midstance_frames(labels, _SIDE[s])
            mid = raw[frames][np.isfinite(raw[frames])]
            offset = float(np.median(mid)) if mid.size else float(np.nanmedian(raw))
            if not complete:
                flags.append(f"foot_{s}_offset_from_partial_stance")
        foot_offsets[f"foot_{s}"] = offset
        pitch[f"foot_{s}"] = raw - offset
    if static_p is None:
        flags.append("foot_offset_from_midstance")

    if "mid_shoulder" in p:
        pitch["trunk"] = pitch_up(p["mid_hip"], p["mid_shoulder"])
    else:
        pelvis = _pelvis_pitch(recording, ms)
        if static is not None:
            ref = float(np.nanmedian(_pelvis_pitch(static, ms)))
            trunk0 = (
                float(np.nanmedian(pitch_up(static_p["mid_hip"], static_p["mid_shoulder"])))
                if static_p is not None and "mid_shoulder" in static_p
                else 0.0
            )
            pitch["trunk"] = pelvis - ref + trunk0
            flags.append("trunk_from_pelvis")
        else:
            pitch["trunk"] = pelvis - float(np.nanmedian(pelvis))
            flags.append("trunk_from_pelvis_no_static")

    arms = "arms_neutral" not in flags
    for s in _S:
        if arms:
            pitch[f"upper_arm_{s}"] = pitch_down(p[f"shoulder_{s}"], p[f"elbow_{s}"])
            pitch[f"forearm_hand_{s}"] = pitch_down(p[f"elbow_{s}"], p[f"wrist_{s}"])
        else:
            pitch[f"upper_arm_{s}"] = pitch[f"forearm_hand_{s}"] = pitch["trunk"].copy()

    angles = np.zeros((recording.n_frames, N_JOINTS))
    col = JOINTS.index
    for s in _S:
        angles[:, col(f"hip_{s}")] = pitch["trunk"] - pitch[f"thigh_{s}"]
        angles[:, col(f"knee_{s}")] = pitch[f"shank_{s}"] - pitch[f"thigh_{s}"]
        angles[:, col(f"ankle_{s}")] = pitch[f"shank_{s}"] - pitch[f"foot_{s}"]
        angles[:, col(f"shoulder_{s}")] = pitch["trunk"] - pitch[f"upper_arm_{s}"]
        angles[:, col(f"elbow_{s}")] = pitch[f"upper_arm_{s}"] - pitch[f"forearm_hand_{s}"]
    angles[:, col("ground")] = np.where(labels == "right", pitch["foot_r"], pitch["foot_l"])

    metadata = {
        "source": recording.source,
        "marker_set": ms.name,
        "marker_roles": {r: list(n) for r, n in ms.roles.items()},
        "marker_substitutes": dict(ms.substitutes),
        "static": static.source if static is not None else None,
        "joint_centre_methods": dict(jc.methods),
        "foot_offsets_rad": foot_offsets,
        "event_sources": sorted({e.source for e in events}),
        "functional_centres": {
            k: {
                "rms_m": f.rms_m,
                "rotation_content_rad": tuple(float(x) for x in f.rotation_content_rad),
                "frames": f.frames,
            }
            for k, f in jc.functional.items()
        },
    }
    return SagittalKinematics(
        time_s=recording.time_s,
        stance=labels,
        angles_rad=angles,
        segment_pitch_rad={k: pitch[k] for k in LINKS},
        points_m={k: v[..., [0, 2]] for k, v in p.items()},
        segment_lengths_m=_lengths(p, arms),
        events=events,
        flags=tuple(dict.fromkeys(flags)),
        metadata=metadata,
    )
