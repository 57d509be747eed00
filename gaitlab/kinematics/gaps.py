"""Marker gaps: fill the short ones, refuse or cut away the long ones (io recording → axes → **gaps** → sagittal).

Motion capture loses markers for a few frames when they are hidden. :func:`fill_gaps` fills each
run of missing frames (a *gap*: NaN in any coordinate) of at most ``max_gap`` frames inside a
marker's trajectory by a cubic spline through the nearest seen samples, per coordinate, and
reports it. A longer gap, or missing frames at the start or end of the trial (extrapolation is
not filling), is an error, or, with ``trim=True``, the trial is cut to its longest stretch in
which every required marker is seen at both ends and has no gap longer than ``max_gap``.

Frames are numbered from 0 in the recording given to :func:`fill_gaps`; the report uses those
numbers, also after a trim.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy.interpolate import CubicSpline

from gaitlab.errors import GaitlabError, GapError, TrimError
from gaitlab.io.recording import ForcePlate, Recording

__all__ = ["Gap", "GapReport", "TrimError", "fill_gaps"]


@dataclass(frozen=True)
class Gap:
    """A run of frames in which one marker is missing.

    Attributes:
        marker: the marker's name.
        first: first missing frame (0-based, in the recording given to :func:`fill_gaps`).
        last: last missing frame (inclusive).
    """

    marker: str
    first: int
    last: int

    @property
    def length(self) -> int:
        """Number of missing frames."""
        return self.last - self.first + 1


@dataclass(frozen=True)
class GapReport:
    """What :func:`fill_gaps` did.

    Attributes:
        source: the recording's source file.
        max_gap: longest gap that was filled [frames].
        filled: gaps filled by cubic interpolation.
        unfilled: gaps of markers that are not required, left as NaN (too long or at an edge).
        kept: ``(first, last)`` frames kept (inclusive) when the trial was trimmed, else None.
        n_frames: number of frames of the recording given to :func:`fill_gaps`.
    """

    source: str
    max_gap: int
    filled: tuple[Gap, ...] = ()
    unfilled: tuple[Gap, ...] = ()
    kept: tuple[int, int] | None = None
    n_frames: int = 0

    @property
    def trimmed(self) -> bool:
        return self.kept is not None

    def summary(self) -> str:
        """One line per event, for logs and the command line."""
        lines = [f"{self.source}: {len(self.filled)} gaps of at most {self.max_gap} frames filled"]
        lines += [f"  filled {g.marker} frames {g.first}-{g.last} ({g.length} frames)" for g in self.filled]
        lines += [
            f"  left missing {g.marker} frames {g.first}-{g.last} ({g.length} frames)" for g in self.unfilled
        ]
        if self.kept is not None:
            first, last = self.kept
            lines.append(f"  trimmed to frames {first}-{last} ({last - first + 1} of {self.n_frames} frames)")
        return "\n".join(lines)


def fill_gaps(
    recording: Recording,
    max_gap: int = 10,
    *,
    trim: bool = False,
    required: Sequence[str] | None = None,
) -> tuple[Recording, GapReport]:
    """Fill marker gaps of at most ``max_gap`` frames by cubic interpolation.

    Args:
        recording: points [m] with NaN where a marker is not seen.
        max_gap: longest run of missing frames that is filled [frames], >= 0.
        trim: cut the trial to its longest clean stretch instead of raising on a long gap.
        required: markers that must be complete; default all. Long or edge gaps of the other
            markers are left as NaN and reported as ``unfilled``.

    Returns:
        The filled (and maybe trimmed) recording, with force plates and events cut to the same
        time span, and the report.

    Raises:
        GapError: a required marker has a gap longer than ``max_gap`` or at the start or end
            (``trim=False``); the message names the marker and the frames.
        TrimError: with ``trim=True``, no stretch of at least 2 frames is clean.
        MarkerNotFound: a required marker is not in the recording.

    Example:
        >>> import numpy as np
        >>> from gaitlab.io.recording import Recording
        >>> t = np.arange(8) / 100.0
        >>> x = np.stack([t**3, t, 0 * t], axis=1)
        >>> x[3:5] = np.nan
        >>> filled, report = fill_gaps(Recording("demo", t, ("LHEE",), x[:, None]), max_gap=2)
        >>> [(g.marker, g.first, g.last) for g in report.filled]
        [('LHEE', 3, 4)]
        >>> bool(np.allclose(filled.point("LHEE")[3:5, 0], t[3:5] ** 3))
        True
    """
    if isinstance(max_gap, bool) or not isinstance(max_gap, (int, np.integer)) or max_gap < 0:
        raise GaitlabError(f"max_gap must be a whole number of frames >= 0, got {max_gap!r}")
    max_gap = int(max_gap)
    names, n_input = recording.point_names, recording.n_frames
    if required is None:
        required_idx = list(range(len(names)))
    else:
        recording.require(*required)
        required_idx = sorted({names.index(n) for n in required})
    missing = ~np.all(np.isfinite(recording.points_m), axis=2)  # (T, n)

    kept = None
    if trim:
        first, last = _longest_clean_stretch(missing[:, required_idx], max_gap)
        if last - first + 1 < 2:
            raise TrimError(_no_stretch_message(recording, missing, required_idx, max_gap))
        if (first, last) != (0, recording.n_frames - 1):
            kept = (first, last)
            recording = _cut(recording, first, last)
            missing = missing[first : last + 1]
    offset = kept[0] if kept else 0

    points = np.array(recording.points_m)
    filled, unfilled = [], []
    is_required = set(required_idx)
    for k, name in enumerate(names):
        for first, last in _runs(missing[:, k]):
            gap = Gap(name, first + offset, last + offset)
            inside = first > 0 and last < recording.n_frames - 1
            if inside and gap.length <= max_gap:
                points[first : last + 1, k] = _interpolate(
                    recording.time_s, points[:, k], missing[:, k], first, last
                )
                filled.append(gap)
            elif k in is_required:
                raise GapError(name, gap.first, gap.last, max_gap, recording.source)
            else:
                unfilled.append(gap)
    report = GapReport(
        source=recording.source,
        max_gap=max_gap,
        filled=tuple(sorted(filled, key=lambda g: (g.first, g.marker))),
        unfilled=tuple(sorted(unfilled, key=lambda g: (g.first, g.marker))),
        kept=kept,
        n_frames=n_input,
    )
    return dataclasses.replace(recording, points_m=points), report


def _runs(missing: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) of every run of True in a 1-D boolean array."""
    padded = np.concatenate([[False], missing, [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def _interpolate(
    time_s: np.ndarray, track: np.ndarray, missing: np.ndarray, first: int, last: int
) -> np.ndarray:
    """Cubic-spline values of one (T, 3) track in frames first..last from nearby seen samples."""
    seen = np.flatnonzero(~missing)
    context = max(4, last - first + 1)  # seen samples taken on each side
    around = np.concatenate([seen[seen < first][-context:], seen[seen > last][:context]])
    spline = CubicSpline(time_s[around], track[around], axis=0)
    return spline(time_s[first : last + 1])


def _longest_clean_stretch(missing: np.ndarray, max_gap: int) -> tuple[int, int]:
    """Longest (first, last) in which every column is seen at both ends and has no long gap."""
    n_frames = missing.shape[0]
    blocked = np.zeros(n_frames, dtype=bool)
    for k in range(missing.shape[1]):
        for first, last in _runs(missing[:, k]):
            at_edge = first == 0 or last == n_frames - 1
            if at_edge or last - first + 1 > max_gap:
                blocked[first : last + 1] = True
    # (T,): numpy's stubs type any(axis=...) as a bool or an array, whatever the input's rank
    complete = cast(np.ndarray, ~missing.any(axis=1))
    best = (0, -1)
    for first, last in _runs(~blocked):
        # Inside an unblocked run only short gaps remain; the ends must see every marker.
        seen = np.flatnonzero(complete[first : last + 1])
        if seen.size and seen[-1] - seen[0] > best[1] - best[0]:
            best = (first + int(seen[0]), first + int(seen[-1]))
    return best


def _no_stretch_message(
    recording: Recording, missing: np.ndarray, required_idx: list[int], max_gap: int
) -> str:
    worst = max(
        (
            (last - first + 1, recording.point_names[k], first, last)
            for k in required_idx
            for first, last in _runs(missing[:, k])
        ),
        key=lambda gap: (gap[0], -gap[2]),  # the longest, the earliest of equals
        default=None,
    )
    what = (
        f"; the longest gap is {worst[1]!r} in frames {worst[2]}-{worst[3]} ({worst[0]} frames)"
        if worst
        else ""
    )
    return (
        f"{recording.source}: no stretch of at least 2 of the {recording.n_frames} frames has every "
        f"required marker seen at both ends and gaps of at most {max_gap} frames{what}"
    )


def _cut(recording: Recording, first: int, last: int) -> Recording:
    """Frames first..last (inclusive), with force-plate samples and events in that time span."""
    start, stop = float(recording.time_s[first]), float(recording.time_s[last])
    plates = tuple(_cut_plate(fp, start, stop) for fp in recording.force_plates)
    events = tuple(e for e in recording.events if start <= e.time_s <= stop)
    return dataclasses.replace(
        recording,
        time_s=recording.time_s[first : last + 1],
        points_m=recording.points_m[first : last + 1],
        force_plates=plates,
        events=events,
    )


def _cut_plate(plate: ForcePlate, start: float, stop: float) -> ForcePlate:
    tolerance = 1e-9 * max(1.0, abs(stop))
    keep = (plate.time_s >= start - tolerance) & (plate.time_s <= stop + tolerance)
    return dataclasses.replace(
        plate,
        time_s=plate.time_s[keep],
        force_n=plate.force_n[keep],
        cop_m=plate.cop_m[keep],
        free_moment_nm=plate.free_moment_nm[keep],
    )
