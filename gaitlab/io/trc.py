"""OpenSim/Motion Analysis TRC marker files → :class:`~gaitlab.io.recording.Recording` (file → **reader** → recording).

A TRC file is tab-separated text::

    PathFileType  4  (X/Y/Z)  walk.trc
    DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  ...
    60.00     60.00       151        41          mm     60.00         ...
    Frame#  Time  R.ASIS        L.ASIS        ...
                  X1  Y1  Z1    X2  Y2  Z2    ...
    (optional blank line)
    1       0.000 617.2 1055.3 170.8 ...

Points come back in metres in the file's own axes (OpenSim files are y-up); empty cells are
NaN. Markers that have no sample at all (some exporters list virtual markers they never
filled) are dropped and listed in ``metadata["empty_markers"]``. The declared ``Units`` are
checked against the size of the marker cloud (:func:`gaitlab.io.units.check_length_units`).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from gaitlab.errors import FormatError
from gaitlab.io.recording import Recording
from gaitlab.io.text import parse_float, parse_rows, read_text, reader, snap_uniform_time
from gaitlab.io.units import check_length_units, detect_length_unit, length_factor, normalise_length_unit

__all__ = ["read_trc"]


def _header(path: Path, lines: list[str]) -> dict[str, str]:
    if len(lines) < 5:
        raise FormatError(path, f"truncated header: {len(lines)} lines, a TRC header has 5")
    if not lines[0].startswith("PathFileType"):
        raise FormatError(path, f"line 1: expected 'PathFileType ...', got {lines[0][:40]!r}")
    keys = [k.strip() for k in lines[1].split("\t") if k.strip()]
    values = [v.strip() for v in lines[2].split("\t")]
    if len(values) < len(keys):
        raise FormatError(path, f"line 3 has {len(values)} values for the {len(keys)} keys of line 2")
    header = dict(zip(keys, values))
    for key in ("DataRate", "NumFrames", "NumMarkers"):
        if key not in header:
            raise FormatError(path, f"header line 2 has no {key}; it has {', '.join(keys)}")
    return header


def _marker_names(path: Path, lines: list[str]) -> list[str]:
    names_row = lines[3].rstrip("\r\n").split("\t")
    if len(names_row) < 2 or names_row[0].strip() != "Frame#":
        raise FormatError(path, f"line 4: expected 'Frame#<tab>Time<tab>names...', got {lines[3][:40]!r}")
    names = [n.strip() for n in names_row[2:] if n.strip()]
    coords = [c.strip() for c in lines[4].split("\t") if c.strip()]
    if len(coords) != 3 * len(names):
        raise FormatError(
            path,
            f"line 5 has {len(coords)} coordinate labels for the {len(names)} marker names of line 4 "
            f"(expected {3 * len(names)}: X/Y/Z of each)",
        )
    return names


@reader
def read_trc(path: str | os.PathLike[str], *, units: str | None = None) -> Recording:
    """Read a TRC marker file.

    Args:
        path: the ``.trc`` file.
        units: override the header's ``Units`` (mm, cm or m), for files that declare it wrongly;
            also used when the header has none (otherwise the unit is detected).

    Returns:
        A :class:`Recording` with points [m]; metadata ``units`` (as declared or detected),
        ``units_source`` (``"file"``, ``"parameter"`` or ``"detected"``), ``rate_hz``,
        ``trc_header`` (all header fields) and ``empty_markers``.

    Raises:
        FormatError: the file does not follow the layout above (names the line and field).
        UnitsError: the declared unit does not fit the size of the marker cloud.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    header = _header(path, lines)
    names = _marker_names(path, lines)
    n_declared = int(parse_float(header["NumFrames"], path, "header NumFrames"))
    rate_hz = parse_float(header["DataRate"], path, "header DataRate")
    if not rate_hz > 0:
        raise FormatError(path, f"header DataRate must be a positive rate [Hz], got {header['DataRate']!r}")

    width = 2 + 3 * len(names)
    rows: list[list[str]] = []
    first_line = 0
    for number, line in enumerate(lines[5:], start=6):
        if not line.strip():
            if rows:
                raise FormatError(path, f"line {number}: blank line inside the data")
            continue
        fields = line.rstrip("\r\n").split("\t")
        if len(fields) == width + 1 and not fields[-1].strip():
            fields = fields[:-1]  # trailing tab
        if len(fields) != width:
            raise FormatError(
                path,
                f"line {number} has {len(fields)} fields, expected {width} "
                f"(Frame#, Time and X/Y/Z of {len(names)} markers)",
            )
        if not rows:
            first_line = number
        rows.append(fields)
    if not rows:
        raise FormatError(path, "header only, no data rows")
    if len(rows) != n_declared:
        raise FormatError(
            path, f"header declares NumFrames={n_declared} but {len(rows)} data rows were found (truncated?)"
        )
    data = parse_rows(rows, path, first_line, ["Frame#", "Time", *(f"{n}.{c}" for n in names for c in "XYZ")])
    time = data[:, 1]
    if not np.all(np.isfinite(time)) or np.any(np.diff(time) <= 0):
        raise FormatError(path, "the Time column is not finite and strictly increasing")
    time = snap_uniform_time(time, rate_hz)
    raw = data[:, 2:].reshape(len(rows), len(names), 3)

    seen = np.isfinite(raw).any(axis=(0, 2))
    empty = [n for n, s in zip(names, seen) if not s]
    keep = [n for n, s in zip(names, seen) if s]
    duplicates = sorted({n for n in keep if keep.count(n) > 1})
    if duplicates:
        raise FormatError(path, f"duplicate marker names {', '.join(duplicates)} in line 4")
    raw = raw[:, seen]

    declared = header.get("Units", "").strip()
    if units is not None:
        unit, unit_source = normalise_length_unit(units, str(path)), "parameter"
    elif declared:
        unit, unit_source = normalise_length_unit(declared, str(path)), "file"
    else:
        unit, unit_source = detect_length_unit(raw, str(path)), "detected"
    points_m = raw * length_factor(unit)
    check_length_units(points_m, unit, str(path))

    return Recording(
        source=str(path),
        time_s=time,
        point_names=tuple(keep),
        points_m=points_m,
        metadata={
            "units": unit,
            "units_source": unit_source,
            "rate_hz": float(rate_hz),
            "trc_header": dict(header),
            "empty_markers": tuple(empty),
        },
    )
