"""2D points digitised in video frames → :class:`~gaitlab.io.recording.Recording` (file → **reader** → recording).

Two sources of sagittal (2D) data:

* :func:`read_video_csv` — a CSV of points hand-marked in video frames, in pixels::

      frame,hip_u,hip_v,knee_u,knee_v
      12,640.5,300.2,652.0,455.9

  ``u`` grows to the right of the image, ``v`` downward (image convention; ``v_down=False``
  for images whose ``v`` grows upward). With the scale ``metres_per_pixel`` and the video's
  ``fps`` the points become ``x = (u − u0)·s``, ``z = −(v − v0)·s`` (up is up), ``y = 0``:
  a vertical plane in which the camera looks along +y when the subject walks toward +u.
* :func:`read_winter_table` — D. A. Winter's raw sagittal marker coordinates (Biomechanics and
  Motor Control of Human Movement, Appendix A, Table A.1): quoted column names, a row of
  units (``'N' 'S' 'X' 'Y' ...``) and rows of frame, time [s] and X/Y [cm] of eight markers.
  ``X`` is forward and ``Y`` up, so ``x = X``, ``z = Y``, ``y = 0``.
"""

from __future__ import annotations

import csv
import io
import os
import shlex
from pathlib import Path

import numpy as np

from gaitlab.errors import FormatError, UnitsError
from gaitlab.io.recording import Recording
from gaitlab.io.text import parse_csv_body, parse_rows, read_text, reader, snap_uniform_time
from gaitlab.io.units import PLAUSIBLE_SPAN_M, body_span_m, check_length_units, length_factor

__all__ = ["read_video_csv", "read_winter_table"]


def _plane(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(T, n, 3) points ``(u, 0, v)`` of a vertical x–z plane; all NaN where a point is unseen."""
    points = np.stack([u, np.zeros_like(u), v], axis=2)
    points[~np.isfinite(points).all(axis=2)] = np.nan
    return points


@reader
def read_video_csv(
    path: str | os.PathLike[str],
    *,
    fps: float,
    metres_per_pixel: float,
    v_down: bool = True,
    origin_px: tuple[float, float] = (0.0, 0.0),
) -> Recording:
    """Read a CSV of 2D pixel coordinates marked in video frames.

    Args:
        path: the ``.csv`` file (header ``frame`` then ``<name>_u, <name>_v`` pairs).
        fps: video frame rate [Hz]; sample times are ``(frame − first frame) / fps``.
        metres_per_pixel: image scale [m/px] in the plane of walking.
        v_down: True when ``v`` grows downward in the image (the usual convention).
        origin_px: pixel ``(u0, v0)`` that becomes the origin (e.g. a floor mark).

    Returns:
        A :class:`Recording` with ``y = 0``; metadata ``units`` (``"px"``), ``rate_hz``,
        ``metres_per_pixel``, ``frames`` (the frame numbers of the rows).

    Raises:
        FormatError: header, row widths, numbers or frame numbers are wrong.
        UnitsError: ``fps`` or the scale is not positive, or the scale makes the body
            implausibly large or small.
    """
    path = Path(path)
    if not fps > 0:
        raise UnitsError(f"{path.name}: fps must be a positive frame rate [Hz], got {fps}")
    if not metres_per_pixel > 0:
        raise UnitsError(f"{path.name}: metres_per_pixel must be positive [m/px], got {metres_per_pixel}")
    numbered = [
        (k, ln)
        for k, ln in enumerate(read_text(path).splitlines(), start=1)
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not numbered:
        raise FormatError(path, "no header line: expected frame,<name>_u,<name>_v,...")
    rows = list(csv.reader(io.StringIO("\n".join(ln for _, ln in numbered))))
    header = [h.strip() for h in rows[0]]
    if header[0].lower() != "frame" or len(header) % 2 != 1:
        raise FormatError(
            path, f"header must be 'frame' then <name>_u,<name>_v pairs, got {','.join(header[:5])}"
        )
    names = []
    for u_col, v_col in zip(header[1::2], header[2::2]):
        if not (u_col.endswith("_u") and v_col.endswith("_v") and u_col[:-2] == v_col[:-2]):
            raise FormatError(path, f"columns {u_col!r}, {v_col!r} are not a <name>_u, <name>_v pair")
        names.append(u_col[:-2])
    if len(set(names)) != len(names):
        raise FormatError(path, f"duplicate point names in the header: {', '.join(names)}")
    data = parse_csv_body(rows[1:], [n for n, _ in numbered[1:]], header, path)
    frames = data[:, 0]
    if not np.all(np.isfinite(frames)) or np.any(frames != np.round(frames)) or np.any(np.diff(frames) <= 0):
        raise FormatError(path, "the frame column must hold strictly increasing whole frame numbers")
    u = (data[:, 1::2] - origin_px[0]) * metres_per_pixel
    v = (data[:, 2::2] - origin_px[1]) * metres_per_pixel
    points_m = _plane(u, -v if v_down else v)
    span = body_span_m(points_m)
    if np.isfinite(span) and not PLAUSIBLE_SPAN_M[0] <= span <= PLAUSIBLE_SPAN_M[1]:
        raise UnitsError(
            f"{path.name}: metres_per_pixel={metres_per_pixel} makes the points span {span:.3g} m; "
            f"a walking human spans {PLAUSIBLE_SPAN_M[0]}-{PLAUSIBLE_SPAN_M[1]} m"
        )
    return Recording(
        source=str(path),
        time_s=(frames - frames[0]) / fps,
        point_names=tuple(names),
        points_m=points_m,
        metadata={
            "units": "px",
            "units_source": "parameter",
            "rate_hz": float(fps),
            "metres_per_pixel": float(metres_per_pixel),
            "frames": tuple(int(f) for f in frames),
            "v_down": bool(v_down),
        },
    )


@reader
def read_winter_table(path: str | os.PathLike[str], *, units: str = "cm") -> Recording:
    """Read Winter's Table A.1 of raw 2D marker coordinates.

    Args:
        path: the text file (quoted names line, quoted units line, rows of numbers).
        units: length unit of the X/Y columns; Winter's table is in centimetres.

    Returns:
        A :class:`Recording` with the file's marker names (``"RIB CAGE"``, ``"RIGHT HIP"``, ...),
        points ``(X, 0, Y)`` [m]; metadata ``units``, ``rate_hz`` (from the time column,
        about 70 Hz) and ``time_column_s`` (the file's rounded times).

    Raises:
        FormatError: the layout differs from the one above.
        UnitsError: the unit does not fit the size of the body.
    """
    path = Path(path)
    lines = [(k, ln) for k, ln in enumerate(read_text(path).splitlines(), start=1) if ln.strip()]
    if len(lines) < 3:
        raise FormatError(path, f"{len(lines)} lines; expected a names line, a units line and data rows")
    try:
        names = shlex.split(lines[0][1])
        unit_row = shlex.split(lines[1][1])
    except ValueError as exc:
        raise FormatError(path, f"lines 1-2: unbalanced quotes in the names or units line ({exc})") from exc
    if len(names) < 3 or [n.upper() for n in names[:2]] != ["FRAME", "TIME"]:
        raise FormatError(path, f"line 1: expected 'FRAME' 'TIME' then marker names, got {names[:3]}")
    markers = names[2:]
    width = 2 + 2 * len(markers)
    if len(unit_row) != width or unit_row[2:] != ["X", "Y"] * len(markers):
        raise FormatError(
            path,
            f"line 2: expected 'N' 'S' then 'X' 'Y' for each of {len(markers)} markers, got {len(unit_row)} labels",
        )
    rows = []
    for number, line in lines[2:]:
        fields = line.split()
        if len(fields) != width:
            raise FormatError(
                path,
                f"line {number} has {len(fields)} values, expected {width} (frame, time, X/Y of {len(markers)} markers)",
            )
        rows.append(fields)
    columns = ["FRAME", "TIME", *(f"{m} {a}" for m in markers for a in "XY")]
    data = parse_rows(rows, path, lines[2][0], columns)
    file_time = data[:, 1]
    if np.any(np.diff(file_time) <= 0):
        raise FormatError(path, "the TIME column is not strictly increasing")
    factor = length_factor(units, str(path))
    points_m = _plane(data[:, 2::2] * factor, data[:, 3::2] * factor)
    check_length_units(points_m, units, str(path))
    time = snap_uniform_time(file_time)
    file_time.setflags(write=False)
    return Recording(
        source=str(path),
        time_s=time,
        point_names=tuple(markers),
        points_m=points_m,
        metadata={
            "units": units,
            "units_source": "parameter",
            "rate_hz": float((len(time) - 1) / (time[-1] - time[0])),
            "time_column_s": file_time,
        },
    )
