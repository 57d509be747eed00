"""CSV files of 3D joint or marker positions → :class:`~gaitlab.io.recording.Recording` (file → **reader** → recording).

The format, comma-separated, one row per frame::

    # units: mm
    time,hip_r_x,hip_r_y,hip_r_z,knee_r_x,knee_r_y,knee_r_z
    0.000,102.1,-85.0,912.4,131.0,-90.2,480.7
    0.010,...

``time`` [s] first, then one ``<name>_x, <name>_y, <name>_z`` triple per point (pose
estimators and spreadsheets write this shape). Lines starting with ``#`` are comments; a
comment ``# units: mm`` (or ``cm``, ``m``) declares the length unit. Without it, and without
``units=``, the unit is detected from the size of the point cloud. Empty cells are NaN.
"""

from __future__ import annotations

import csv
import io
import os
import re
from pathlib import Path

import numpy as np

from gaitlab.errors import FormatError
from gaitlab.io.recording import Recording
from gaitlab.io.text import parse_csv_body, read_text, reader, snap_uniform_time
from gaitlab.io.units import check_length_units, detect_length_unit, length_factor, normalise_length_unit

__all__ = ["read_positions_csv"]

_UNITS_COMMENT = re.compile(r"^#\s*units?\s*[:=]\s*(\S+)", re.IGNORECASE)


@reader
def read_positions_csv(
    path: str | os.PathLike[str], *, units: str | None = None, what: str = "points"
) -> Recording:
    """Read a CSV of 3D positions.

    Args:
        path: the ``.csv`` file.
        units: length unit of the values (mm, cm or m); overrides a ``# units:`` comment.
        what: what the points are, for messages (``"joint positions"``, ``"markers"``).

    Returns:
        A :class:`Recording` [m]; metadata ``units``, ``units_source`` (``"parameter"``,
        ``"file"`` or ``"detected"``) and ``rate_hz``.

    Raises:
        FormatError: header not ``time`` + x/y/z triples, wrong row widths, non-numbers,
            time not strictly increasing.
        UnitsError: the unit does not fit the size of the point cloud.
    """
    path = Path(path)
    text = read_text(path)
    declared = None
    numbered = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("#"):
            match = _UNITS_COMMENT.match(stripped)
            if match:
                declared = match[1]
        elif stripped:
            numbered.append((number, line))
    if not numbered:
        raise FormatError(path, "no header line: expected time,<name>_x,<name>_y,<name>_z,...")
    rows = list(csv.reader(io.StringIO("\n".join(ln for _, ln in numbered))))
    header = [h.strip() for h in rows[0]]
    if header[0].lower() != "time":
        raise FormatError(path, f"line {numbered[0][0]}: the first column must be 'time', got {header[0]!r}")
    names: list[str] = []
    column: dict[tuple[str, str], int] = {}
    for j, col in enumerate(header[1:], start=1):
        base, _, axis = col.rpartition("_")
        if not base or axis.lower() not in ("x", "y", "z"):
            raise FormatError(path, f"column {col!r} is not <name>_x, <name>_y or <name>_z")
        if (base, axis.lower()) in column:
            raise FormatError(path, f"duplicate column {col!r}")
        if base not in names:
            names.append(base)
        column[(base, axis.lower())] = j
    incomplete = [
        f"{n} (missing {', '.join(a for a in 'xyz' if (n, a) not in column)})"
        for n in names
        if any((n, a) not in column for a in "xyz")
    ]
    if incomplete:
        raise FormatError(path, f"points without all of _x, _y, _z: {'; '.join(incomplete)}")
    data = parse_csv_body(rows[1:], [n for n, _ in numbered[1:]], header, path)
    time = data[:, 0]
    if not np.all(np.isfinite(time)) or np.any(np.diff(time) <= 0):
        raise FormatError(path, "the time column is not finite and strictly increasing")
    raw = np.stack([data[:, [column[(n, a)] for a in "xyz"]] for n in names], axis=1)

    if units is not None:
        unit, source = normalise_length_unit(units, str(path)), "parameter"
    elif declared is not None:
        unit, source = normalise_length_unit(declared, str(path)), "file"
    else:
        unit, source = detect_length_unit(raw, str(path), what), "detected"
    points_m = raw * length_factor(unit)
    check_length_units(points_m, unit, str(path), what)
    time = snap_uniform_time(time)
    rate = float((len(time) - 1) / (time[-1] - time[0])) if len(time) > 1 else float("nan")
    return Recording(
        source=str(path),
        time_s=time,
        point_names=tuple(names),
        points_m=points_m,
        metadata={"units": unit, "units_source": source, "rate_hz": rate},
    )
