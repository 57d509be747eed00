"""Motion Analysis ``.anc`` analog files → :class:`AnalogChannels` (file → **reader** → analog channels).

An ANC file is tab-separated text: ``key:<tab>value`` header lines (``File_Type``,
``Board_Type``, ``Polarity``, ``Duration(Sec.)``, ``#Channels``, ``BitDepth``, ``PreciseRate``),
then a ``Name`` line of channel names, a ``Rate`` line [Hz] and a ``Range`` line [mV] (the
board's input range per channel), then one row per sample: the time [s] and one integer
analog-to-digital count per channel. A count becomes volts as
``count × range / 2^(BitDepth − 1)`` for a bipolar board (``2^BitDepth`` unipolar).

Motion Analysis names force-plate channels ``F<n>X F<n>Y F<n>Z M<n>X M<n>Y M<n>Z`` (any case).
Their volts become forces only through each plate's calibration (a 6×6 volts → N, N·m matrix
and where the plate sits in the lab), which Motion Analysis keeps in a separate ``forcepla.cal``
and never writes into the ``.anc``: :func:`anc_force_plates` says so with
:class:`~gaitlab.errors.PlateCalibrationMissing`, naming the plates and channels it found.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from gaitlab.arrays import frozen_copy
from gaitlab.errors import FormatError, PlateCalibrationMissing
from gaitlab.io.recording import ForcePlate
from gaitlab.io.text import parse_float, parse_rows, read_text, reader

__all__ = ["AnalogChannels", "anc_force_plates", "plate_channels", "read_anc"]

_PLATE_CHANNEL = re.compile(r"^(?P<kind>[fm])(?P<plate>\d+)(?P<axis>[xyz])$", re.IGNORECASE)


@dataclass(frozen=True)
class AnalogChannels:
    """Analog channels of one trial.

    Attributes:
        source: file it came from.
        time_s: (T,) sample times [s].
        names: channel names, one per column of ``volts``.
        volts: (T, n) channel voltages [V].
        metadata: header fields, ``rate_hz``, ``bit_depth``, ``polarity``, ``range_mv``.
    """

    source: str
    time_s: np.ndarray
    names: tuple[str, ...]
    volts: np.ndarray
    metadata: Mapping[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "time_s", frozen_copy(self.time_s))
        object.__setattr__(self, "volts", frozen_copy(self.volts))
        object.__setattr__(self, "names", tuple(self.names))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    def channel(self, name: str) -> np.ndarray:
        """(T,) one channel [V]; FormatError listing the channels when it is absent."""
        if name not in self.names:
            raise FormatError(
                self.source, f"no analog channel {name!r}; the file has: {', '.join(self.names)}"
            )
        return self.volts[:, self.names.index(name)]


def _header_fields(lines: list[str]) -> dict[str, str]:
    """``key:`` cells followed by their value cell, from every header line."""
    fields: dict[str, str] = {}
    for line in lines:
        cells = [c.strip() for c in line.split("\t")]
        for key, value in zip(cells, cells[1:]):
            if key.endswith(":"):
                fields[key[:-1]] = value
    return fields


@reader
def read_anc(path: str | os.PathLike[str]) -> AnalogChannels:
    """Read a Motion Analysis ``.anc`` file (layout in the module docstring).

    Raises:
        FormatError: no ``Name``/``Rate``/``Range`` lines, a row of the wrong width, a count that
            is not a number, or a header without ``BitDepth``.
    """
    path = Path(path)
    lines = read_text(path).splitlines()
    starts = {line.split("\t", 1)[0].strip(): k for k, line in enumerate(lines[:40])}
    if not all(key in starts for key in ("Name", "Rate", "Range")):
        raise FormatError(path, "no 'Name', 'Rate' and 'Range' lines: not a Motion Analysis .anc file")
    header = _header_fields(lines[: starts["Name"]])
    names = [n.strip() for n in lines[starts["Name"]].split("\t")[1:] if n.strip()]

    def per_channel(key: str) -> np.ndarray:
        cells = [c for c in lines[starts[key]].split("\t")[1:] if c.strip()]
        if len(cells) != len(names):
            raise FormatError(path, f"the {key} line has {len(cells)} values for {len(names)} channels")
        return np.array([parse_float(c, path, f"{key} of {n}") for c, n in zip(cells, names)])

    rates, range_mv = per_channel("Rate"), per_channel("Range")
    if "BitDepth" not in header:
        raise FormatError(path, "the header has no BitDepth: counts cannot be turned into volts")
    bits = int(parse_float(header["BitDepth"], path, "header BitDepth"))
    bipolar = header.get("Polarity", "Bipolar").strip().lower() != "unipolar"
    first = max(starts["Name"], starts["Rate"], starts["Range"]) + 1
    rows = []
    for number, line in enumerate(lines[first:], start=first + 1):
        if not line.strip():
            continue
        cells = line.rstrip("\t\r\n ").split("\t")
        if len(cells) != len(names) + 1:
            raise FormatError(
                path, f"line {number} has {len(cells)} values, expected time and {len(names)} channels"
            )
        rows.append(cells)
    if not rows:
        raise FormatError(path, "header only, no samples")
    data = parse_rows(rows, path, first + 1, ["time", *names])
    volts = data[:, 1:] * (range_mv / 1000.0) / 2.0 ** (bits - 1 if bipolar else bits)
    rate = float(parse_float(header.get("PreciseRate", ""), path, "header PreciseRate"))
    return AnalogChannels(
        source=str(path),
        time_s=data[:, 0],
        names=tuple(names),
        volts=volts,
        metadata={
            **header,
            "rate_hz": rate if np.isfinite(rate) else float(rates[0]),
            "bit_depth": bits,
            "polarity": "bipolar" if bipolar else "unipolar",
            "range_mv": dict(zip(names, range_mv.tolist())),
        },
    )


def plate_channels(names: tuple[str, ...] | list[str]) -> dict[int, dict[str, int]]:
    """Plate number → ``{"FX": column, ..., "MZ": column}`` of the force-plate channels named
    ``F<n>X ... M<n>Z`` (any case); plates with some of the six are listed too."""
    plates: dict[int, dict[str, int]] = {}
    for j, name in enumerate(names):
        match = _PLATE_CHANNEL.match(name.strip())
        if match:
            key = f"{match['kind']}{match['axis']}".upper()
            plates.setdefault(int(match["plate"]), {})[key] = j
    return dict(sorted(plates.items()))


def anc_force_plates(path: str | os.PathLike[str]) -> tuple[ForcePlate, ...]:
    """Force plates of an ``.anc`` file: an ANC file never carries the plate calibration.

    Raises:
        PlateCalibrationMissing: always, naming the plates and channels found (or none), and
            what forces would need (each plate's 6×6 calibration matrix and its position).
    """
    channels = read_anc(path)
    plates = plate_channels(channels.names)
    if not plates:
        found = "no force-plate channels (F<n>X ... M<n>Z)"
    else:
        found = "; ".join(
            f"plate {n}: {' '.join(channels.names[j] for j in cols.values())}" for n, cols in plates.items()
        )
    raise PlateCalibrationMissing(
        path,
        f"analog channels only ({found}, as volts); forces need each plate's calibration "
        "(the 6x6 volts -> N, N·m matrix and the plate's position in the lab, Motion Analysis "
        "forcepla.cal), which an .anc file does not hold",
    )
