"""Laboratory axes → gaitlab world axes (io recording → **axes** → gaps → sagittal).

Every lab names its axes differently (OpenSim TRC files are Y-up, most C3D files Z-up, the
walking direction is whichever way the walkway runs). :func:`align` rotates a
:class:`~gaitlab.io.recording.Recording` into gaitlab's world axes of ``docs/conventions.md``:
x in the walking direction, z up, y = z × x to the walker's left.

The vertical comes, in this order of preference, from

1. the force plates: the normal of the floor plane through the plate corners (or, without
   corners, through the centres of pressure while loaded), signed by the mean loaded force,
   which pushes the body up; without a usable plane, the mean loaded force direction itself.
   If head/pelvis markers say the opposite, the plates' force sign is wrong and that is an
   error rather than a guess;
2. the markers: the mean offset of head/shoulder/pelvis-named markers above foot-named ones;
   else (no names recognised, the weakest rule) the axis of largest within-frame spread of
   the marker cloud, its bottom being the end whose markers' speed varies most (the feet).

A vertical estimated from a mean (force, names, spread) is made perpendicular to the walker's
net travel when the walk is overground, since travel on a level floor is horizontal. Floor
planes are exact and are kept as they are.

The forward direction is the horizontal net travel of the pelvis-named markers (or of all
markers) when it exceeds 0.3 m. Else (a treadmill) it comes from the feet: the horizontal axis
along which the heels sweep, signed by the mean heel → toe direction, or that direction itself
when the sweep is unclear (it is biased by the toe-out angle). Explicit ``vertical``/``forward`` arguments override detection.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence

import numpy as np

from gaitlab.errors import AxesError, ShapeError
from gaitlab.io.recording import ForcePlate, Recording

__all__ = ["AxesError", "align", "sagittal"]

#: A lab direction: ``"+y"``, ``"-z"``, ``"x"`` or a 3-vector in the recording's axes.
Direction = str | Sequence[float] | np.ndarray

# Substrings of lower-cased marker names. Beside the common Plug-in-Gait/OpenSim names, the
# ISB-style abbreviations of Qualisys marker sets (IAS/IPS, HDF/HDB, CV7, FCC, FM1) are known.
_PELVIS = ("asis", "asi", "psis", "psi", "sacral", "sacr", "pelvis", "ias", "ips")
_HEAD = ("head", "hdf", "hdb", "fhd", "bhd")
_UPPER = (*_PELVIS, *_HEAD, "iliac", "c7", "cv7", "clav", "strn", "stern", "acrom", "sho")
_HEEL = ("heel", "hee", "fcc")
_TOE = ("toe", "mt", "fm1", "fm2", "fm5")
_FEET = (*_HEEL, *_TOE, "midfoot")

_MIN_TRAVEL_M = 0.3  # overground walk: the pelvis travels farther than this
_MIN_FOOT_M = 0.05  # a heel → toe vector shorter than this says nothing
_MIN_HEIGHT_M = 0.2  # upper markers must sit this far above the feet
_MIN_LOAD_N = 20.0  # below this a plate is unloaded (noise)
_PLANE_AGREES_DEG = 20.0  # a floor plane must be this close to the mean force


def align(
    recording: Recording, *, vertical: Direction | None = None, forward: Direction | None = None
) -> Recording:
    """Rotate points and force plates into gaitlab's world axes (x forward, z up, y left).

    Args:
        recording: as read, in the laboratory's axes [m].
        vertical: the lab direction that points up (``"+y"``, ``"-z"``, or a 3-vector);
            detected when None.
        forward: the lab direction of walking; detected when None. It need not be exactly
            horizontal: its component along the vertical is removed.

    Returns:
        A new recording with points, forces, centres of pressure, free moments and plate
        corners rotated, and ``metadata["axes"] = {"rotation": R, "vertical_from": ...,
        "forward_from": ...}`` where ``world = R @ lab`` and R is a proper rotation (3, 3).
        Aligning an aligned recording composes the rotations, so R always maps the file's
        axes to the world. ``vertical_from`` is one of ``argument``, ``plate_corners``,
        ``cop_plane``, ``plate_force``, ``marker_names``, ``marker_spread``; ``forward_from``
        one of ``argument``, ``pelvis_path``, ``marker_path``, ``feet_swing``, ``feet``.

    Raises:
        AxesError: a direction is malformed, the two are parallel, or one cannot be detected;
            the message says which and how to pass it.

    Example:
        >>> import numpy as np
        >>> from gaitlab.io.recording import Recording
        >>> t = np.arange(3) / 100.0
        >>> head = np.stack([np.zeros(3), 1.7 + 0 * t, t], axis=1)  # Y-up lab, walks along +z
        >>> heel = np.stack([np.zeros(3), 0 * t, t], axis=1)
        >>> rec = Recording("demo", t, ("HEAD", "Heel"), np.stack([head, heel], axis=1))
        >>> world = align(rec, forward="+z")
        >>> np.round(world.point("HEAD")[0], 6).tolist()
        [0.0, 0.0, 1.7]
        >>> world.metadata["axes"]["vertical_from"]
        'marker_names'
    """
    source = recording.source
    if vertical is not None:
        up, vertical_from = _direction(vertical, "vertical", source), "argument"
    else:
        up, vertical_from = _detect_vertical(recording)
    if forward is not None:
        ahead, forward_from = _direction(forward, "forward", source), "argument"
    else:
        ahead, forward_from = _detect_forward(recording, up)
    rotation = _rotation(up, ahead, source)

    previous = recording.metadata.get("axes")
    total = rotation @ np.asarray(previous["rotation"]) if previous else rotation
    total = np.array(total, dtype=float)
    total.setflags(write=False)
    metadata = dict(recording.metadata)
    metadata["axes"] = {"rotation": total, "vertical_from": vertical_from, "forward_from": forward_from}
    return dataclasses.replace(
        recording,
        points_m=recording.points_m @ rotation.T,
        force_plates=tuple(_rotate_plate(fp, rotation) for fp in recording.force_plates),
        metadata=metadata,
    )


def sagittal(points: np.ndarray) -> np.ndarray:
    """The sagittal-plane coordinates (x, z) [m] of world-axes points of shape (..., 3).

    >>> sagittal(np.array([[1.0, 2.0, 3.0]])).tolist()
    [[1.0, 3.0]]
    """
    arr = np.asarray(points, dtype=float)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ShapeError("points", "(..., 3)", arr.shape)
    return arr[..., [0, 2]].copy()


# -- directions --------------------------------------------------------------------------------

_AXIS_RE = re.compile(r"^\s*([+-]?)\s*([xyz])\s*$", re.IGNORECASE)


def _direction(spec: Direction, what: str, source: str) -> np.ndarray:
    if isinstance(spec, str):
        match = _AXIS_RE.match(spec)
        if not match:
            raise AxesError(f"{source}: {what} must be an axis like '+y' or '-z' or a 3-vector, got {spec!r}")
        vec = np.zeros(3)
        vec["xyz".index(match.group(2).lower())] = -1.0 if match.group(1) == "-" else 1.0
        return vec
    vec = np.asarray(spec, dtype=float)
    if vec.shape != (3,) or not np.all(np.isfinite(vec)) or np.linalg.norm(vec) < 1e-12:
        raise AxesError(
            f"{source}: {what} must be an axis like '+y' or '-z' or a finite non-zero 3-vector, "
            f"got {np.asarray(spec).tolist()!r}"
        )
    return vec / np.linalg.norm(vec)


def _rotation(up: np.ndarray, ahead: np.ndarray, source: str) -> np.ndarray:
    z = up / np.linalg.norm(up)
    x = ahead - (ahead @ z) * z
    if np.linalg.norm(x) < 1e-6 * np.linalg.norm(ahead):
        raise AxesError(
            f"{source}: the forward direction {np.round(ahead, 6).tolist()} is parallel to the "
            f"vertical {np.round(z, 6).tolist()}; expected a horizontal walking direction"
        )
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(z, x), z])  # rows: world x, y, z in lab axes; det = +1


def _rotate_plate(plate: ForcePlate, rotation: np.ndarray) -> ForcePlate:
    corners = None if plate.corners_m is None else plate.corners_m @ rotation.T
    return dataclasses.replace(
        plate,
        force_n=plate.force_n @ rotation.T,
        cop_m=plate.cop_m @ rotation.T,
        free_moment_nm=plate.free_moment_nm @ rotation.T,
        corners_m=corners,
    )


# -- detection -----------------------------------------------------------------------------------


def _named(names: Sequence[str], tokens: Sequence[str]) -> list[int]:
    return [k for k, name in enumerate(names) if any(tok in name.lower() for tok in tokens)]


def _centroid(points: np.ndarray) -> np.ndarray:
    """(T, 3) mean of the points seen in each frame of (T, n, 3); NaN where none is seen."""
    seen = np.all(np.isfinite(points), axis=2)
    count = seen.sum(axis=1)
    total = np.where(seen[..., None], points, 0.0).sum(axis=1)
    out = np.full(total.shape, np.nan)
    np.divide(total, count[:, None], out=out, where=count[:, None] > 0)
    return out


def _mean_velocity(points: np.ndarray, time_s: np.ndarray) -> np.ndarray | None:
    """Mean velocity [m/s] of (T, n, 3) points: least-squares slopes, averaged over markers."""
    slopes, weights = [], []
    for k in range(points.shape[1]):
        seen = np.all(np.isfinite(points[:, k]), axis=1)
        if seen.sum() < 2 or np.ptp(time_s[seen]) <= 0:
            continue
        t = time_s[seen] - time_s[seen].mean()
        slopes.append(t @ (points[seen, k] - points[seen, k].mean(axis=0)) / (t @ t))
        weights.append(seen.sum())
    if not slopes:
        return None
    return np.average(np.array(slopes), axis=0, weights=weights)


def _travel(recording: Recording) -> tuple[np.ndarray | None, str]:
    """Net displacement [m] of the pelvis-named markers (else all markers) over the trial.

    It is the mean velocity (least-squares slope) times the duration, so the bob of the pelvis
    within a stride hardly tilts it.
    """
    pelvis = _named(recording.point_names, _PELVIS)
    points, method = (
        (recording.points_m[:, pelvis], "pelvis_path") if pelvis else (recording.points_m, "marker_path")
    )
    velocity = _mean_velocity(points, recording.time_s)
    if velocity is None:
        return None, method
    return velocity * float(recording.time_s[-1] - recording.time_s[0]), method


def _horizontal(vec: np.ndarray, up: np.ndarray) -> np.ndarray:
    return vec - (vec @ up) * up


def _plane_normal(points: np.ndarray, min_spread_m: float, max_rms_m: float) -> np.ndarray | None:
    """Unit normal of the plane through (N, 3) points when they span one, else None."""
    if points.shape[0] < 3:
        return None
    centred = points - points.mean(axis=0)
    _, sv, vt = np.linalg.svd(centred, full_matrices=False)
    rms = sv / np.sqrt(points.shape[0])
    if rms.shape[0] < 3 or rms[1] < min_spread_m or rms[2] > max_rms_m:
        return None
    return vt[2]


def _vertical_from_plates(plates: Sequence[ForcePlate]) -> tuple[np.ndarray, str] | None:
    norms = [np.linalg.norm(np.nan_to_num(fp.force_n), axis=1) for fp in plates]
    peak = max((float(n.max()) for n in norms if n.size), default=0.0)
    if peak < _MIN_LOAD_N:
        return None
    threshold = max(_MIN_LOAD_N, 0.05 * peak)
    loaded = [(fp, (n > threshold) & np.all(np.isfinite(fp.force_n), axis=1)) for fp, n in zip(plates, norms)]
    push = sum(fp.force_n[mask].sum(axis=0) for fp, mask in loaded)
    if np.linalg.norm(push) < _MIN_LOAD_N:
        return None
    up = push / np.linalg.norm(push)
    corners = [
        fp.corners_m for fp in plates if fp.corners_m is not None and np.all(np.isfinite(fp.corners_m))
    ]
    cops = [fp.cop_m[mask] for fp, mask in loaded]
    cop = np.concatenate(cops) if cops else np.empty((0, 3))
    cop = cop[np.all(np.isfinite(cop), axis=1)]
    for points, method, spread in (
        (np.concatenate(corners) if corners else np.empty((0, 3)), "plate_corners", 0.1),
        (cop, "cop_plane", 0.03),
    ):
        normal = _plane_normal(points, spread, 0.003)
        if normal is not None:
            normal = normal if normal @ up > 0 else -normal
            if np.degrees(np.arccos(np.clip(normal @ up, -1.0, 1.0))) < _PLANE_AGREES_DEG:
                return normal, method
    return up, "plate_force"


def _vertical_from_names(recording: Recording) -> np.ndarray | None:
    upper = _named(recording.point_names, _UPPER)
    feet = _named(recording.point_names, _FEET)
    if not upper or not feet:
        return None
    rise = _centroid(recording.points_m[:, upper]) - _centroid(recording.points_m[:, feet])
    rise = rise[np.all(np.isfinite(rise), axis=1)]
    if not rise.size:
        return None
    mean = rise.mean(axis=0)
    return mean / np.linalg.norm(mean) if np.linalg.norm(mean) > _MIN_HEIGHT_M else None


def _vertical_from_spread(recording: Recording) -> np.ndarray | None:
    points = recording.points_m
    scatter = np.zeros((3, 3))
    for frame in points:
        seen = frame[np.all(np.isfinite(frame), axis=1)]
        if seen.shape[0] >= 3:
            centred = seen - seen.mean(axis=0)
            scatter += centred.T @ centred
    if not scatter.any():
        return None
    axis = np.linalg.eigh(scatter)[1][:, -1]
    # Sign: the feet swing (their speed goes from 0 to several m/s), the top of the body moves
    # smoothly; so the markers at the end whose speed varies more are the bottom.
    height, unsteady = [], []
    for k in range(points.shape[1]):
        seen = np.all(np.isfinite(points[:, k]), axis=1)
        both = seen[1:] & seen[:-1]
        if both.sum() < 2:
            continue
        speed = np.linalg.norm(np.diff(points[:, k], axis=0)[both], axis=1) / np.diff(recording.time_s)[both]
        height.append(float(points[seen, k].mean(axis=0) @ axis))
        unsteady.append(float(speed.std()))
    if len(height) < 2:
        return axis
    order = np.argsort(height)
    end = max(1, len(order) // 5)
    bottom, top = np.mean(np.array(unsteady)[order[:end]]), np.mean(np.array(unsteady)[order[-end:]])
    return axis if bottom >= top else -axis


def _belt_axis(heels: np.ndarray, up: np.ndarray) -> np.ndarray | None:
    """Horizontal axis along which (T, n, 3) heel markers swing on a treadmill, when clear."""
    tracks = []
    for k in range(heels.shape[1]):
        track = heels[np.all(np.isfinite(heels[:, k]), axis=1), k]
        if track.shape[0] >= 3:
            tracks.append(_horizontal_rows(track - track.mean(axis=0), up))
    if not tracks:
        return None
    _, sv, vt = np.linalg.svd(np.concatenate(tracks), full_matrices=False)
    rms = sv / np.sqrt(sum(t.shape[0] for t in tracks))
    if rms[0] < 0.1 or rms[1] > 0.3 * rms[0]:  # a stride sweeps the heel over half a metre
        return None
    return vt[0]


def _horizontal_rows(vectors: np.ndarray, up: np.ndarray) -> np.ndarray:
    return vectors - np.outer(vectors @ up, up)


def _detect_vertical(recording: Recording) -> tuple[np.ndarray, str]:
    named = _vertical_from_names(recording)
    plates = _vertical_from_plates(recording.force_plates) if recording.force_plates else None
    if plates is not None:
        up, method = plates
        if named is not None and named @ up < 0:
            raise AxesError(
                f"{recording.source}: the force plates push along {np.round(up, 3).tolist()} but the "
                f"head/pelvis markers are above the feet along {np.round(named, 3).tolist()}; expected "
                "ForcePlate.force_n to be the force on the body (check the reader's force sign)"
            )
    elif named is not None:
        up, method = named, "marker_names"
    else:
        spread = _vertical_from_spread(recording)
        if spread is None:
            raise AxesError(
                f"{recording.source}: cannot detect the vertical: no loaded force plate, no "
                "head/pelvis- and foot-named markers, and fewer than 3 points seen in any frame; "
                "pass vertical='+z' (the lab axis that points up)"
            )
        up, method = spread, "marker_spread"
    if method not in ("plate_corners", "cop_plane"):
        travel, _ = _travel(recording)
        if travel is not None and np.linalg.norm(travel) > _MIN_TRAVEL_M:
            up = _horizontal(up, travel / np.linalg.norm(travel))  # travel on a level floor is horizontal
            up /= np.linalg.norm(up)
    return up, method


def _detect_forward(recording: Recording, up: np.ndarray) -> tuple[np.ndarray, str]:
    travel, method = _travel(recording)
    if travel is not None:
        step = _horizontal(travel, up)
        if np.linalg.norm(step) > _MIN_TRAVEL_M:
            return step / np.linalg.norm(step), method
    heel = _named(recording.point_names, _HEEL)
    toe = _named(recording.point_names, _TOE)
    if heel and toe:
        foot = _centroid(recording.points_m[:, toe]) - _centroid(recording.points_m[:, heel])
        foot = foot[np.all(np.isfinite(foot), axis=1)]
        if foot.size:
            step = _horizontal(foot.mean(axis=0), up)
            if np.linalg.norm(step) > _MIN_FOOT_M:
                step /= np.linalg.norm(step)
                belt = _belt_axis(recording.points_m[:, heel], up)
                if belt is not None:  # feet toe out; the belt line they swing along does not
                    return (belt if belt @ step > 0 else -belt), "feet_swing"
                return step, "feet"
    raise AxesError(
        f"{recording.source}: cannot detect the walking direction: the markers travel less than "
        f"{_MIN_TRAVEL_M} m horizontally and no heel- and toe-named markers (Heel/HEE, Toe/TOE/MT) "
        "give a foot direction; pass forward='+x' (the lab axis of walking)"
    )
