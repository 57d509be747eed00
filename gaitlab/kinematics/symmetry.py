"""One-sided 2D data: the other leg by bilateral symmetry (marker set → **symmetry** → sagittal kinematics).

Winter's digitised stride (``bmc/WinterTableA1.txt``; Winter 2009, *Biomechanics and Motor
Control of Human Movement*, Appendix A) films one side of the body in the sagittal plane. Its
markers are the joint positions (greater trochanter for the hip, knee, ankle, heel, toe) and a
rib-cage marker; there is no pelvis to place a hip centre and no second leg. Winter's own
analyses treat the unseen leg as the seen one half a stride later, and so does
:func:`one_sided_kinematics`:

1. **Stride.** Gait events of the seen side (:func:`~gaitlab.kinematics.events.detect_events`,
   kinematic for a table) give its first two heel strikes; the output is cut to the frames
   nearest them (both included), and those two strikes are moved onto those frames, so the
   stride period P is a whole number of frames.
2. **Seen side.** Thigh hip → knee, shank knee → ankle, foot heel → toe pitches of the markers;
   the foot zeroed at the median of 20–50 % of its stance (flag ``foot_offset_from_midstance``);
   the trunk is the hip → ``trunk_top`` line (flag ``trunk_from_trunk_marker``: the rib-cage
   marker is not a shoulder, so the trunk's mean lean is approximate); no arms (flag
   ``arms_neutral``).
3. **Other side** (flag ``left_from_symmetry`` or ``right_from_symmetry``): each leg segment
   pitch is the seen one shifted by P/2, periodically over the stride. A signal's mismatch
   between the stride's two ends (the stride is not exactly periodic) is removed by a linear
   ramp first, so the shifted copy has no jump where it wraps. Because the *world* pitches are
   shifted, the other knee and ankle angles are exactly the seen ones shifted; its hip angle
   is the trunk pitch now minus the shifted thigh pitch, which differs from the shifted hip
   angle by the trunk's change over half a stride. Its events are the seen ones plus P/2
   (heel strike of the other foot half way through the stride, etc.), source ``"symmetry"``;
   the stance leg switches at each heel strike.
4. **Other side's points**, for the dynamics: the hips coincide in the sagittal plane
   (mid-hip = hip); knee, ankle, heel and toe follow by planar forward kinematics from the
   mid-hip with the seen side's mean segment lengths and foot geometry and the shifted pitches.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from gaitlab.body.anthropometry import LINKS
from gaitlab.errors import TrajectoryError
from gaitlab.io.recording import Event, Recording
from gaitlab.joints import JOINTS, N_JOINTS, other_side
from gaitlab.kinematics.events import EventError, detect_events, stance_from_events
from gaitlab.kinematics.markersets import MarkerSet
from gaitlab.kinematics.pitches import foot_geometry, pitch_down, pitch_forward, pitch_up, rotate
from gaitlab.kinematics.result import SagittalKinematics

__all__ = ["half_stride_shift", "one_sided_kinematics"]

_SIDE = {"R": "right", "L": "left"}


def half_stride_shift(time_s: np.ndarray, values: np.ndarray) -> np.ndarray:
    """``values`` half a period later, treating the samples as one period of a periodic signal.

    Args:
        time_s: (T,) uniform sample times of one period, first and last sample one period
            apart (the same phase) [s].
        values: (T,) samples.

    Returns:
        (T,) ``v(t − P/2)`` with P = ``time_s[-1] − time_s[0]``, linearly interpolated, after
        a linear ramp has made ``v`` end where it starts.

    >>> t = np.linspace(0.0, 1.0, 9)
    >>> np.round(half_stride_shift(t, np.sin(2 * np.pi * t)), 6).tolist()[1:3]
    [-0.707107, -1.0]
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(values, dtype=float)
    period = t[-1] - t[0]
    periodic = v - (v[-1] - v[0]) * (t - t[0]) / period
    phase = t[0] + np.mod(t - 0.5 * period - t[0], period)
    return np.interp(phase, t, periodic)


def _events(recording: Recording, ms: MarkerSet, stance: Any) -> tuple[Event, ...]:
    if stance is None:
        return detect_events(recording, ms)
    if isinstance(stance, Sequence) and stance and all(isinstance(e, Event) for e in stance):
        return tuple(stance)
    raise TrajectoryError(
        f"{recording.source}: one-sided marker set {ms.name!r} needs gait events (two heel strikes of "
        "its side) to build the other side, not stance labels"
    )


def _stride(recording: Recording, events: Sequence[Event], side: str) -> tuple[int, int]:
    t = recording.time_s
    strikes = sorted(e.time_s for e in events if e.kind == "heel_strike" and e.side == side)
    frames = sorted({int(np.argmin(np.abs(t - x))) for x in strikes})
    if len(frames) < 2:
        raise EventError(
            f"{recording.source}: one-sided data need two {side} heel strikes to define the stride "
            f"for bilateral symmetry, found {len(frames)} ({len(events)} events)"
        )
    return frames[0], frames[1]


def _stride_events(t: np.ndarray, events: Sequence[Event], side: str) -> tuple[Event, ...]:
    """The seen side's events in the stride (strikes on its end frames) and their half-stride copies."""
    t0, t1 = float(t[0]), float(t[-1])
    period = t1 - t0
    own = [e for e in events if e.side == side and e.kind == "toe_off" and t0 < e.time_s < t1]
    source = next((e.source for e in events if e.side == side and e.kind == "heel_strike"), "kinematic")
    own += [Event("heel_strike", side, t0, source), Event("heel_strike", side, t1, source)]  # type: ignore[arg-type]
    other = other_side(side)  # type: ignore[arg-type]
    mirrored = {(e.kind, round(t0 + float(np.mod(e.time_s + 0.5 * period - t0, period)), 9)) for e in own}
    copies = [Event(kind, other, when, "symmetry") for kind, when in mirrored]  # type: ignore[arg-type]
    return tuple(sorted(own + copies, key=lambda e: e.time_s))


def one_sided_kinematics(recording: Recording, ms: MarkerSet, stance: Any = None) -> SagittalKinematics:
    """Sagittal kinematics of one stride of one-sided 2D data, the other side by symmetry.

    Args:
        recording: in world axes (x forward, z up) [m]; the set's joint-centre roles of its one
            side (``R_HJC``, ``R_KJC``, ``R_AJC``), its heel and toe and ``trunk_top``.
        ms: a one-sided marker set (:attr:`MarkerSet.sides` of length 1).
        stance: None to detect events, or a sequence of gait events.

    Returns:
        The frames of the first complete stride of the seen side (heel strike to heel strike),
        both sides filled; ``metadata["stride_frames"]`` gives them in the recording.

    Raises:
        MarkerNotFound: a needed role's markers are missing.
        EventError: fewer than two heel strikes of the seen side.
        TrajectoryError: ``stance`` is given as labels.
    """
    (S,) = ms.sides
    s, o = S.lower(), {"R": "l", "L": "r"}[S]
    side = _SIDE[S]
    roles = (f"{S}_HJC", f"{S}_KJC", f"{S}_AJC", f"{S}_heel", f"{S}_toe", "trunk_top")
    ms.require(recording, *roles, purpose="one-sided sagittal kinematics")
    found = _events(recording, ms, stance)
    a, b = _stride(recording, found, side)
    events = _stride_events(recording.time_s[a : b + 1], found, side)
    t = recording.time_s[a : b + 1]
    cut = {
        name: ms.point(recording, role)[a : b + 1]
        for name, role in zip(("hip", "knee", "ankle", "heel", "toe", "trunk_top"), roles)
    }
    labels = stance_from_events(t, events)

    pitch: dict[str, np.ndarray] = {"trunk": pitch_up(cut["hip"], cut["trunk_top"])}
    pitch[f"thigh_{s}"] = pitch_down(cut["hip"], cut["knee"])
    pitch[f"shank_{s}"] = pitch_down(cut["knee"], cut["ankle"])
    raw = pitch_forward(cut["heel"], cut["toe"])
    first_run = int(np.argmax(labels != side)) or labels.size
    mid = raw[int(0.2 * first_run) : max(1, int(np.ceil(0.5 * first_run)))]
    offset = float(np.median(mid))
    pitch[f"foot_{s}"] = raw - offset
    for seg in ("thigh", "shank", "foot"):
        pitch[f"{seg}_{o}"] = half_stride_shift(t, pitch[f"{seg}_{s}"])
    for k in "rl":
        pitch[f"upper_arm_{k}"] = pitch[f"forearm_hand_{k}"] = pitch["trunk"].copy()

    points = {f"{name}_{s}": p[:, [0, 2]] for name, p in cut.items() if name != "trunk_top"}
    points["trunk_top"] = cut["trunk_top"][:, [0, 2]]
    points["mid_hip"] = points[f"hip_{o}"] = points[f"hip_{s}"]
    lengths = {
        f"thigh_{s}": float(np.mean(np.linalg.norm(cut["knee"] - cut["hip"], axis=-1))),
        f"shank_{s}": float(np.mean(np.linalg.norm(cut["ankle"] - cut["knee"], axis=-1))),
        **foot_geometry(points, s),
    }
    lengths.update({k[:-1] + o: v for k, v in list(lengths.items())})
    points[f"knee_{o}"] = points["mid_hip"] + rotate(pitch[f"thigh_{o}"], (0.0, -lengths[f"thigh_{o}"]))
    points[f"ankle_{o}"] = points[f"knee_{o}"] + rotate(pitch[f"shank_{o}"], (0.0, -lengths[f"shank_{o}"]))
    sole = pitch[f"foot_{o}"] + offset
    drop = -lengths[f"ankle_height_{o}"]
    points[f"heel_{o}"] = points[f"ankle_{o}"] + rotate(sole, (-lengths[f"foot_heel_{o}"], drop))
    points[f"toe_{o}"] = points[f"ankle_{o}"] + rotate(sole, (lengths[f"foot_toe_{o}"], drop))

    angles = np.zeros((t.size, N_JOINTS))
    col = JOINTS.index
    for k in "rl":
        angles[:, col(f"hip_{k}")] = pitch["trunk"] - pitch[f"thigh_{k}"]
        angles[:, col(f"knee_{k}")] = pitch[f"shank_{k}"] - pitch[f"thigh_{k}"]
        angles[:, col(f"ankle_{k}")] = pitch[f"shank_{k}"] - pitch[f"foot_{k}"]
    angles[:, col("ground")] = np.where(labels == "right", pitch["foot_r"], pitch["foot_l"])

    other = _SIDE[o.upper()]
    return SagittalKinematics(
        time_s=t,
        stance=labels,
        angles_rad=angles,
        segment_pitch_rad={k: pitch[k] for k in LINKS},
        points_m=points,
        segment_lengths_m=lengths,
        events=events,
        flags=(
            f"{other}_from_symmetry",
            "arms_neutral",
            "foot_offset_from_midstance",
            "trunk_from_trunk_marker",
        ),
        metadata={
            "source": recording.source,
            "marker_set": ms.name,
            "marker_roles": {r: list(n) for r, n in ms.roles.items()},
            "marker_substitutes": dict(ms.substitutes),
            "one_sided": side,
            "static": None,
            "joint_centre_methods": {f"{k}_{s}": "marker" for k in ("hip", "knee", "ankle", "heel", "toe")}
            | {f"{k}_{o}": "symmetry" for k in ("hip", "knee", "ankle", "heel", "toe")},
            "foot_offsets_rad": {f"foot_{s}": offset, f"foot_{o}": offset},
            "event_sources": sorted({e.source for e in events}),
            "stride_frames": (a, b),
            "stride_s": float(t[-1] - t[0]),
        },
    )
