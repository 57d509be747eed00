"""OpenSim ``.mot``/``.sto`` tables and ground-reaction files (file → **reader** → recording / force plates).

Both formats are text: a header of ``key=value`` lines (``nRows``, ``nColumns``,
``inDegrees``) and free text, closed by ``endheader``; then a line of column names and rows of
numbers separated by tabs or spaces. :func:`read_opensim_table` returns them as a
:class:`OpenSimTable`; :func:`read_grf_mot` turns the ground-reaction columns of an external
loads file into :class:`~gaitlab.io.recording.ForcePlate` values.

OpenSim writes SI units: forces [N], centres of pressure [m], torques [N·m]; rotational
coordinates in degrees when ``inDegrees=yes`` (translations such as ``pelvis_tx`` are metres
either way). Ground-reaction columns in OpenSim are forces **applied to the body**.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np

from gaitlab.errors import FormatError
from gaitlab.io.recording import ForcePlate
from gaitlab.io.text import parse_float, parse_rows, read_text, reader, snap_uniform_time

__all__ = ["DEFAULT_GRF_FEET", "OpenSimTable", "read_grf_mot", "read_opensim_table"]

#: Which foot each ground-force prefix acts on in the OpenSim Gait2354 example
#: (``subject01_walk1_grf.mot``): the unprefixed set on ``calcn_r``, ``1_`` on ``calcn_l``.
DEFAULT_GRF_FEET: Mapping[str, str] = MappingProxyType({"": "right", "1_": "left"})

_TRANSLATION_SUFFIXES = ("_tx", "_ty", "_tz")
_GRF = re.compile(r"^(?P<prefix>.*?)ground_(?P<kind>force_v|force_p|torque_)(?P<axis>[xyz])$")


@dataclass(frozen=True)
class OpenSimTable:
    """A ``.mot``/``.sto`` table.

    Attributes:
        source: file it came from.
        name: the first header line (``"Coordinates"``, ``"Inverse Dynamics Generalized Forces"``).
        header: ``key=value`` header fields (``nRows``, ``nColumns``, ``inDegrees``, ...).
        columns: column names, ``time`` first.
        data: (T, k) values, one column per name.
    """

    source: str
    name: str
    header: Mapping[str, str]
    columns: tuple[str, ...]
    data: np.ndarray
    comments: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        data = np.array(self.data, dtype=float, copy=True)
        data.setflags(write=False)
        object.__setattr__(self, "data", data)
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(self, "header", MappingProxyType(dict(self.header)))

    @property
    def time_s(self) -> np.ndarray:
        """(T,) the ``time`` column [s]."""
        return self.column("time")

    @property
    def in_degrees(self) -> bool | None:
        """``inDegrees`` of the header (None when the header does not say)."""
        value = self.header.get("inDegrees")
        return None if value is None else value.strip().lower() in ("yes", "true", "1")

    def column(self, name: str) -> np.ndarray:
        """(T,) one column; FormatError listing the columns when it is absent."""
        if name not in self.columns:
            raise FormatError(self.source, f"no column {name!r}; the table has: {', '.join(self.columns)}")
        return self.data[:, self.columns.index(name)]

    def to_radians(self) -> OpenSimTable:
        """The table with rotational columns in radians and ``inDegrees=no``.

        Every column except ``time`` and translations (names ending in ``_tx``, ``_ty``,
        ``_tz``) is taken as an angle. A table already in radians is returned unchanged.
        """
        if not self.in_degrees:
            return self
        data = np.array(self.data)
        for j, name in enumerate(self.columns):
            if name != "time" and not name.endswith(_TRANSLATION_SUFFIXES):
                data[:, j] = np.deg2rad(data[:, j])
        return replace(self, data=data, header={**self.header, "inDegrees": "no"})


@reader
def read_opensim_table(path: str | os.PathLike[str]) -> OpenSimTable:
    """Read a ``.mot`` or ``.sto`` file.

    Raises:
        FormatError: no ``endheader``, a row with the wrong number of values, a non-number,
            or ``nRows``/``nColumns`` that disagree with the data.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    try:
        end = next(i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader")
    except StopIteration:
        raise FormatError(path, "no 'endheader' line: not an OpenSim .mot/.sto file (or truncated)") from None
    header: dict[str, str] = {}
    comments: list[str] = []
    for line in lines[1:end]:
        text = line.strip()
        if "=" in text:
            key, value = text.split("=", 1)
            header[key.strip()] = value.strip()
        elif text:
            comments.append(text)
    body = [(i + 1, ln) for i, ln in enumerate(lines[end + 1 :], start=end + 1) if ln.strip()]
    if not body:
        raise FormatError(path, "no column-name line after 'endheader'")
    columns = body[0][1].split()
    if not columns or columns[0].lower() != "time":
        raise FormatError(
            path, f"line {body[0][0]}: expected column names starting with 'time', got {columns[:3]}"
        )
    rows = []
    for number, line in body[1:]:
        fields = line.split()
        if len(fields) != len(columns):
            raise FormatError(
                path, f"line {number} has {len(fields)} values, the header names {len(columns)} columns"
            )
        rows.append(fields)
    if not rows:
        raise FormatError(path, "header only, no data rows")
    data = parse_rows(rows, path, body[1][0], columns)
    for key, actual in (("nRows", len(rows)), ("nColumns", len(columns))):
        if key in header and int(parse_float(header[key], path, f"header {key}")) != actual:
            raise FormatError(path, f"header says {key}={header[key]} but the file has {actual} (truncated?)")
    if np.any(np.diff(data[:, 0]) <= 0):
        raise FormatError(path, "the time column is not strictly increasing")
    name = lines[0].strip() if end > 0 else ""
    return OpenSimTable(str(path), name, header, tuple(columns), data, tuple(comments))


@reader
def read_grf_mot(
    path: str | os.PathLike[str],
    *,
    feet: Mapping[str, str] = DEFAULT_GRF_FEET,
    unloaded_threshold_n: float = 10.0,
) -> tuple[ForcePlate, ...]:
    """Force plates of an OpenSim ground-reaction file (``ground_force_v[xyz]``, ...).

    Each set of columns ``<prefix>ground_force_v[xyz]`` (force [N]), ``<prefix>ground_force_p[xyz]``
    (centre of pressure [m]) and optionally ``<prefix>ground_torque_[xyz]`` (free moment [N·m])
    becomes one plate named ``<prefix>ground_force``; prefixes are e.g. ``""`` and ``"1_"``.

    Args:
        path: the ``.mot`` file.
        feet: foot (``"right"``/``"left"``) each prefix acts on; prefixes not listed get
            ``foot=None``. The default is the Gait2354 example's assignment.
        unloaded_threshold_n: below this force magnitude [N] the centre of pressure is NaN.

    Raises:
        FormatError: no ground-force columns, or a set lacks some of its x/y/z columns.
    """
    table = read_opensim_table(path)
    groups: dict[str, dict[str, dict[str, int]]] = {}
    for j, name in enumerate(table.columns):
        match = _GRF.match(name)
        if match:
            kinds = groups.setdefault(match["prefix"], {})
            kinds.setdefault(match["kind"], {})[match["axis"]] = j
    if not groups:
        raise FormatError(path, "no ground_force_v[xyz] columns: not a ground-reaction file")
    time = snap_uniform_time(table.time_s)
    plates = []
    for prefix in sorted(groups, key=lambda p: (p != "", p)):
        kinds = groups[prefix]
        arrays = {}
        for kind in ("force_v", "force_p", "torque_"):
            axes = kinds.get(kind, {})
            if kind == "torque_" and not axes:
                arrays[kind] = np.zeros((table.data.shape[0], 3))
                continue
            missing = [f"{prefix}ground_{kind}{a}" for a in "xyz" if a not in axes]
            if missing:
                raise FormatError(path, f"ground-reaction set {prefix!r} lacks columns {', '.join(missing)}")
            arrays[kind] = table.data[:, [axes[a] for a in "xyz"]]
        force = arrays["force_v"]
        cop = np.where(
            (np.linalg.norm(force, axis=1) < unloaded_threshold_n)[:, None], np.nan, arrays["force_p"]
        )
        foot = feet.get(prefix)
        if foot not in (None, "right", "left"):
            raise FormatError(path, f"feet[{prefix!r}] must be 'right' or 'left', got {foot!r}")
        plates.append(
            ForcePlate(
                name=f"{prefix}ground_force",
                time_s=time,
                force_n=force,
                cop_m=cop,
                free_moment_nm=arrays["torque_"],
                foot=foot,  # type: ignore[arg-type]
            )
        )
    return tuple(plates)
