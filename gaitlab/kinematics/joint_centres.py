"""Joint centres from markers (marker set → **joint centres** → sagittal angles).

Every centre is a (T, 3) world position [m]. The method used for each one is recorded in
:attr:`JointCentres.methods`, and the fallbacks that lose accuracy add a flag:

- **hip**: the file's HJC points, else the Harrington et al. (2007) regression from the
  pelvis markers (J Biomech 40:595–602), else, for a set with ``functional_centres``, the
  SCoRE centre of the pelvis and thigh clusters (:mod:`~gaitlab.kinematics.functional`).
- **knee, ankle**: the file's KJC/AJC points, else the midpoint of the lateral and medial
  markers, else that midpoint located in a static trial and carried onto the segment's
  marker cluster by rigid fits (:mod:`~gaitlab.kinematics.calibration`), else the lateral
  marker alone. Its mediolateral offset from the true centre is parallel to the flexion
  axis and vanishes in the sagittal projection; only its small anteroposterior offset
  remains (flag ``S_knee_lateral_marker``). Last, where the joint has no landmark at all, the
  SCoRE centre of the thigh and shank (knee) or shank and foot (ankle) clusters (three or
  more markers each), whether or not the set asks for functional centres.
- **heel, toe**: the markers; but when the set's heel and toe markers belong to its foot
  cluster and the ankle is functional, they are no landmarks, and sole points are placed
  from the cluster: along its long axis (the cluster direction closest to world forward),
  the anthropometric heel and toe distances behind and ahead of the ankle, the ankle height
  below it (Winter table fractions of stature; flag ``foot_landmarks_from_cluster``).
- **shoulder** = acromion marker, optionally ``shoulder_drop_m`` lower along the trunk;
  **elbow** = epicondyle marker (midpoint with the medial one when present); **wrist** =
  midpoint of the wrist markers. Without arm markers the arms are left out and the flag
  ``arms_neutral`` is set.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from gaitlab.body.segments import get_table
from gaitlab.io.recording import Recording
from gaitlab.kinematics.calibration import carry_points, static_pose
from gaitlab.kinematics.functional import (
    ClusterMotion,
    FunctionalCentre,
    cluster_direction,
    cluster_motion,
    score_centre,
)
from gaitlab.kinematics.markersets import MarkerSet

__all__ = ["JointCentres", "harrington_hip_centres", "joint_centres"]

_SIDES = {"r": "R", "l": "L"}
#: The clusters on either side of a joint, for its functional centre.
_ADJACENT = {
    "knee": lambda S: (f"{S}_thigh_cluster", f"{S}_shank_cluster"),
    "ankle": lambda S: (f"{S}_shank_cluster", f"{S}_foot_cluster"),
}


@dataclass(frozen=True)
class JointCentres:
    """Joint centres and landmarks in world axes.

    Attributes:
        points_m: name (``hip_r``, ``knee_l``, ``ankle_r``, ``heel_r``, ``toe_r``,
            ``shoulder_r``, ``elbow_r``, ``wrist_r``, ...) → (T, 3) position [m].
        methods: name → how it was found (``"harrington2007"``, ``"static_cluster"``, ...).
        flags: accuracy caveats (``"arms_neutral"``, ``"knee_r_lateral_marker"``, ...).
        functional: name → the SCoRE fit of each functional centre.
    """

    points_m: Mapping[str, np.ndarray]
    methods: Mapping[str, str]
    flags: tuple[str, ...] = field(default=())
    functional: Mapping[str, FunctionalCentre] = field(default_factory=dict)

    def __post_init__(self) -> None:
        pts = {}
        for k, v in self.points_m.items():
            a = np.array(v, dtype=float, copy=True)
            a.setflags(write=False)
            pts[k] = a
        object.__setattr__(self, "points_m", MappingProxyType(pts))
        object.__setattr__(self, "methods", MappingProxyType(dict(self.methods)))
        object.__setattr__(self, "functional", MappingProxyType(dict(self.functional)))


class _Clusters:
    """Cluster poses of one trial, fitted once per cluster role and shared by the joints."""

    def __init__(self, rec: Recording, ms: MarkerSet) -> None:
        self.rec, self.ms = rec, ms
        self._fits: dict[str, ClusterMotion] = {}
        self.centres: dict[str, FunctionalCentre] = {}

    def usable(self, *roles: str) -> bool:
        """The set asks for functional centres and has every cluster of ``roles``."""
        return self.ms.functional_centres and self.present(*roles)

    def present(self, *roles: str) -> bool:
        """Every cluster of ``roles`` has at least three markers with samples."""
        return all(self.ms.has(self.rec, r) and len(self.ms.names(r)) >= 3 for r in roles)

    def motion(self, role: str) -> ClusterMotion:
        if role not in self._fits:
            self._fits[role] = cluster_motion(self.ms.cluster(self.rec, role))
        return self._fits[role]

    def centre(self, name: str, proximal: str, distal: str) -> np.ndarray:
        fit = score_centre(self.motion(proximal), self.motion(distal), name=f"{self.rec.source}: {name}")
        self.centres[name] = fit
        return fit.position_m


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def harrington_hip_centres(
    rasi: np.ndarray, lasi: np.ndarray, posterior: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Right and left hip joint centres by Harrington et al. (2007), single-variable form.

    In the pelvis frame (origin mid-ASIS, x anterior, y superior, z right) the centre is at
    x = −0.24·PD − 9.9, y = −0.30·PW − 10.9, z = ±(0.33·PW + 7.3) [mm], with PW the
    inter-ASIS width and PD the depth from the ASIS midpoint to the PSIS midpoint (or
    sacral marker). PW and PD are taken as their medians over the trial.

    Args:
        rasi, lasi: (T, 3) right and left ASIS [m].
        posterior: (T, 3) PSIS midpoint or sacral marker [m].

    Returns:
        ``(hip_r, hip_l)``, each (T, 3) [m].
    """
    mid = (rasi + lasi) / 2.0
    z = _unit(rasi - lasi)
    back = mid - posterior
    x = _unit(back - np.sum(back * z, axis=-1, keepdims=True) * z)
    y = np.cross(z, x)
    # In mirrored data (right markers on the walker's left) z × x points down; the pelvis
    # is never upside down in walking, so superior is taken as the upward one.
    y *= np.where(np.nanmedian(y[:, 2]) < 0, -1.0, 1.0)
    pw_mm = 1000.0 * float(np.nanmedian(np.linalg.norm(rasi - lasi, axis=-1)))
    pd_mm = 1000.0 * float(np.nanmedian(np.linalg.norm(back, axis=-1)))
    ax = (-0.24 * pd_mm - 9.9) / 1000.0
    ay = (-0.30 * pw_mm - 10.9) / 1000.0
    az = (0.33 * pw_mm + 7.3) / 1000.0
    right = mid + ax * x + ay * y + az * z
    left = mid + ax * x + ay * y - az * z
    return right, left


def _posterior(rec: Recording, ms: MarkerSet) -> np.ndarray:
    roles = ms.first_present(rec, [("RPSI", "LPSI"), ("SACR",)], "pelvis depth for the hip joint centres")
    return np.mean([ms.point(rec, r) for r in roles], axis=0)


def _hips(rec: Recording, ms: MarkerSet, clusters: _Clusters, pts: dict, methods: dict) -> None:
    if ms.has(rec, "R_HJC") and ms.has(rec, "L_HJC"):
        for s, S in _SIDES.items():
            pts[f"hip_{s}"] = ms.point(rec, f"{S}_HJC")
            methods[f"hip_{s}"] = "file"
        return
    asis = ms.has(rec, "RASI") and ms.has(rec, "LASI")
    if not asis and clusters.usable("pelvis_cluster", "R_thigh_cluster", "L_thigh_cluster"):
        for s, S in _SIDES.items():
            pts[f"hip_{s}"] = clusters.centre(f"hip_{s}", "pelvis_cluster", f"{S}_thigh_cluster")
            methods[f"hip_{s}"] = "score"
        return
    ms.require(rec, "RASI", "LASI", purpose="hip joint centres")
    rasi, lasi = ms.point(rec, "RASI"), ms.point(rec, "LASI")
    pts["hip_r"], pts["hip_l"] = harrington_hip_centres(rasi, lasi, _posterior(rec, ms))
    methods["hip_r"] = methods["hip_l"] = "harrington2007"


def _from_static(
    rec: Recording, static: Recording, ms: MarkerSet, roles: tuple[str, str], clusters: tuple[str, ...]
) -> np.ndarray | None:
    """Midpoint of two static-trial markers carried onto the first usable cluster(s)."""
    if not all(ms.has(static, r) for r in roles):
        return None
    mid = static_pose((ms.point(static, roles[0]) + ms.point(static, roles[1])) / 2.0)
    found = []
    for c in clusters:
        if ms.has(rec, c) and ms.has(static, c):
            ref = static_pose(ms.cluster(static, c))
            found.append(carry_points(ref, mid[None], ms.cluster(rec, c))[:, 0])
    if not found:
        return None
    stack = np.stack(found)
    seen = np.isfinite(stack).all(axis=-1, keepdims=True)
    count = seen.sum(axis=0)
    total = np.where(seen, stack, 0.0).sum(axis=0)
    # Mean of the clusters seen in each frame; NaN where none is.
    return np.divide(total, count, out=np.full(total.shape, np.nan), where=count > 0)


def _distal(
    rec: Recording,
    static: Recording | None,
    ms: MarkerSet,
    joint: str,
    clusters: tuple[str, ...],
    functional: _Clusters,
    pts: dict,
    methods: dict,
    flags: list,
) -> None:
    for s, S in _SIDES.items():
        name = f"{joint}_{s}"
        lat, med = f"{S}_{joint}_lat", f"{S}_{joint}_med"
        jc = f"{S}_{'KJC' if joint == 'knee' else 'AJC'}"
        if ms.has(rec, jc):
            pts[name], methods[name] = ms.point(rec, jc), "file"
            continue
        if ms.has(rec, lat) and ms.has(rec, med):
            pts[name] = (ms.point(rec, lat) + ms.point(rec, med)) / 2.0
            methods[name] = "epicondyle_midpoint" if joint == "knee" else "malleolus_midpoint"
            continue
        carried = None
        if static is not None:
            carried = _from_static(rec, static, ms, (lat, med), tuple(f"{S}_{c}" for c in clusters))
        if carried is not None:
            pts[name], methods[name] = carried, "static_cluster"
        elif ms.has(rec, lat):
            pts[name], methods[name] = ms.point(rec, lat), "lateral_marker"
            flags.append(f"{name}_lateral_marker")
        elif functional.present(*_ADJACENT[joint](S)):
            # no landmark of this joint at all: the clusters on either side find it (SCoRE)
            pts[name], methods[name] = functional.centre(name, *_ADJACENT[joint](S)), "score"
        else:
            pair = " + ".join(ms.names(lat) + ms.names(med))
            raise ms.missing(
                rec, [(jc,), (lat, med), (lat,)], f"{name} centre, or a static trial with {pair}"
            )


def _feet_are_cluster(ms: MarkerSet, S: str) -> bool:
    """True when the set's heel and toe markers are members of its foot cluster."""
    members = set(ms.names(f"{S}_foot_cluster"))
    return bool(members) and set(ms.names(f"{S}_heel") + ms.names(f"{S}_toe")) <= members


def _stature(rec: Recording, pts: dict) -> float:
    """The file's stature, else (thigh + shank) over its Winter-table fraction of stature [m]."""
    height = rec.metadata.get("subject_height_m")
    if height:
        return float(height)
    table = get_table("winter")
    leg = np.mean(
        [
            np.nanmean(np.linalg.norm(pts[f"knee_{s}"] - pts[f"hip_{s}"], axis=-1))
            + np.nanmean(np.linalg.norm(pts[f"ankle_{s}"] - pts[f"knee_{s}"], axis=-1))
            for s in _SIDES
        ]
    )
    return float(leg / (table.rows["thigh"].length + table.rows["shank"].length))


def _sole_points(rec: Recording, clusters: _Clusters, s: str, pts: dict, methods: dict) -> None:
    """Heel and toe sole points carried by the foot cluster (no landmarks on the foot)."""
    foot = clusters.motion(f"{_SIDES[s]}_foot_cluster")
    forward = cluster_direction(foot, np.array([1.0, 0.0, 0.0]), f"{rec.source}: foot_{s}")
    up = cluster_direction(foot, np.array([0.0, 0.0, 1.0]), f"{rec.source}: foot_{s}")
    up = up - np.dot(up, forward) * forward
    up /= np.linalg.norm(up)
    table, height = get_table("winter"), _stature(rec, pts)
    ankle = pts[f"ankle_{s}"]
    below = -table.ankle_height * height * foot.direction(up)
    pts[f"heel_{s}"] = ankle + below - table.heel * height * foot.direction(forward)
    pts[f"toe_{s}"] = ankle + below + table.toe * height * foot.direction(forward)
    methods[f"heel_{s}"] = methods[f"toe_{s}"] = "foot_cluster_anthropometry"


def _arms(rec: Recording, ms: MarkerSet, shoulder_drop_m: float, pts: dict, methods: dict, flags: list):
    shoulders = all(ms.has(rec, f"{S}_shoulder") for S in "RL")
    if shoulders:
        sh = {s: ms.point(rec, f"{S}_shoulder") for s, S in _SIDES.items()}
        if shoulder_drop_m:
            mid_hip = (pts["hip_r"] + pts["hip_l"]) / 2.0
            down = _unit(mid_hip - (sh["r"] + sh["l"]) / 2.0)
            sh = {s: p + shoulder_drop_m * down for s, p in sh.items()}
        for s in _SIDES:
            pts[f"shoulder_{s}"], methods[f"shoulder_{s}"] = sh[s], "acromion"
    arms = shoulders and all(ms.has(rec, f"{S}_{r}") for S in "RL" for r in ("elbow", "wrist"))
    if not arms:
        flags.append("arms_neutral")
        return
    for s, S in _SIDES.items():
        pts[f"elbow_{s}"] = ms.point(rec, f"{S}_elbow")
        pts[f"wrist_{s}"] = ms.point(rec, f"{S}_wrist")
        methods[f"elbow_{s}"] = "epicondyle" if len(ms.names(f"{S}_elbow")) == 1 else "epicondyle_midpoint"
        methods[f"wrist_{s}"] = "wrist_markers"


def joint_centres(
    recording: Recording,
    marker_set: MarkerSet,
    static: Recording | None = None,
    shoulder_drop_m: float = 0.0,
) -> JointCentres:
    """Hip, knee, ankle, shoulder, elbow and wrist centres plus heel and toe landmarks.

    Args:
        recording: walking trial in world axes [m].
        marker_set: roles of its markers.
        static: standing trial with the same marker set, for centres the walking trial
            cannot see.
        shoulder_drop_m: move the shoulder centres this far below the acromion markers,
            along the mid-shoulder → mid-hip line [m].

    Raises:
        MarkerNotFound: the markers for a leg joint centre are missing (the message lists
            which would do and which the file has).
    """
    pts: dict[str, np.ndarray] = {}
    methods: dict[str, str] = {}
    flags: list[str] = []
    clusters = _Clusters(recording, marker_set)
    _hips(recording, marker_set, clusters, pts, methods)
    if np.nanmedian(pts["hip_r"][:, 1] - pts["hip_l"][:, 1]) > 0:
        flags.append("mirrored_sides")  # right markers on the walker's left (+y)
    knee_clusters = ("thigh_cluster", "shank_cluster")
    _distal(recording, static, marker_set, "knee", knee_clusters, clusters, pts, methods, flags)
    _distal(recording, static, marker_set, "ankle", ("shank_cluster",), clusters, pts, methods, flags)
    for s, S in _SIDES.items():
        marker_set.require(recording, f"{S}_heel", f"{S}_toe", purpose="foot")
        if methods[f"ankle_{s}"] == "score" and _feet_are_cluster(marker_set, S):
            _sole_points(recording, clusters, s, pts, methods)
            flags.append("foot_landmarks_from_cluster")
            continue
        for part in ("heel", "toe"):
            pts[f"{part}_{s}"] = marker_set.point(recording, f"{S}_{part}")
            methods[f"{part}_{s}"] = "marker"
    _arms(recording, marker_set, shoulder_drop_m, pts, methods, flags)
    return JointCentres(pts, methods, tuple(dict.fromkeys(flags)), clusters.centres)
