"""Motion Analysis TRB binary marker files → :class:`~gaitlab.io.recording.Recording` (file → **reader** → recording).

TRB is the binary twin of TRC written by Motion Analysis Corp. (EVaRT/Cortex). Motion Analysis
publishes no specification; the layout below is the one documented by the Biomechanical
ToolKit (BTK, ``btkTRBFileIO``), checked here against the files. All numbers are little-endian.

- **Magic** (8 bytes): ``00 00 00 00 FF FF FF FF``.
- **Data address**: two uint16, high word first; the data start at ``4 × address`` bytes.
- **Header records** up to the data: ``key`` (uint16), ``size`` (uint16, in 4-byte words),
  then ``size`` words of value. Known keys: ``0x0103`` data rate [Hz] (float32), ``0x0104``
  camera rate, ``0x0105`` time of the first frame [s], ``0x010C`` one marker (uint16 number,
  uint16 colour, then its name padded with NUL/space to the record's end), ``0x010D`` one link
  (stick-figure segment; ignored). Other keys are skipped by their size.
- **Frame records** to the end of the file: ``0, 0, 0x0600`` (uint16 each), frame number
  (uint16, 1-based), record size in words (uint16, the 12-byte head included), ``0``; then one
  24-byte entry per marker seen: marker number (uint16), ``0`` (uint16), x, y, z [mm] and
  residual (float32), a mask (uint32). Markers not listed in a frame are not seen (NaN).

Lengths are millimetres (the format has no unit field), checked with
:func:`gaitlab.io.units.check_length_units`; axes are the lab's own (z up in Motion Analysis
labs). Markers that are never seen are dropped and listed in ``metadata["empty_markers"]``.
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from gaitlab.errors import FormatError
from gaitlab.io.recording import Recording
from gaitlab.io.text import reader
from gaitlab.io.units import check_length_units, length_factor

__all__ = ["read_trb"]

_MAGIC = b"\x00\x00\x00\x00\xff\xff\xff\xff"
_KEY_RATE, _KEY_CAMERA_RATE, _KEY_FIRST_TIME, _KEY_MARKER = 0x0103, 0x0104, 0x0105, 0x010C
_FRAME_HEAD = struct.Struct("<6H")
_ENTRY = np.dtype(
    [("marker", "<u2"), ("pad", "<u2"), ("xyz", "<f4", 3), ("residual", "<f4"), ("mask", "<u4")]
)


def _header(path: Path, raw: bytes) -> tuple[int, dict[int, bytes], dict[int, str]]:
    """(data offset, first value of each key, marker number → name)."""
    if len(raw) < 12:
        raise FormatError(path, f"truncated: {len(raw)} bytes, a TRB file starts with a 12-byte head")
    if raw[:8] != _MAGIC:
        raise FormatError(
            path, f"not a TRB file: starts with {raw[:8].hex(' ')}, expected 00 00 00 00 ff ff ff ff"
        )
    high, low = struct.unpack_from("<2H", raw, 8)
    data_at = 4 * (high << 16 | low)
    if not 12 <= data_at <= len(raw):
        raise FormatError(path, f"data address {data_at} lies outside the file ({len(raw)} bytes)")
    values: dict[int, bytes] = {}
    markers: dict[int, str] = {}
    at = 12
    while at < data_at:
        if at + 4 > data_at:
            raise FormatError(path, f"header record at byte {at} runs past the data address {data_at}")
        key, words = struct.unpack_from("<2H", raw, at)
        value = raw[at + 4 : at + 4 + 4 * words]
        if at + 4 + 4 * words > data_at:
            raise FormatError(
                path, f"header record 0x{key:04X} at byte {at} runs past the data address {data_at}"
            )
        if key == _KEY_MARKER:
            if words < 1:
                raise FormatError(path, f"marker record at byte {at} is empty")
            number = struct.unpack_from("<H", value)[0]
            name = value[4:].split(b"\x00")[0].decode("latin-1").strip()
            markers[number] = name or f"M{number:03d}"
        else:
            values.setdefault(key, value)
        at += 4 + 4 * words
    return data_at, values, markers


def _float(path: Path, values: dict[int, bytes], key: int, what: str) -> float | None:
    value = values.get(key)
    if value is None:
        return None
    if len(value) < 4:
        raise FormatError(path, f"header record 0x{key:04X} ({what}) holds no value")
    return float(struct.unpack_from("<f", value)[0])


def _frames(path: Path, raw: bytes, data_at: int) -> list[tuple[int, np.ndarray]]:
    frames = []
    at = data_at
    while at < len(raw):
        if at + _FRAME_HEAD.size > len(raw):
            raise FormatError(path, f"truncated: frame record at byte {at} is cut off by the end of the file")
        zero0, zero1, tag, number, words, _ = _FRAME_HEAD.unpack_from(raw, at)
        if (zero0, zero1, tag) != (0, 0, 0x0600):
            raise FormatError(
                path,
                f"corrupt frame record at byte {at}: expected 0000 0000 0600, got "
                f"{zero0:04x} {zero1:04x} {tag:04x}",
            )
        size = 4 * words
        if size < _FRAME_HEAD.size or (size - _FRAME_HEAD.size) % _ENTRY.itemsize:
            raise FormatError(
                path, f"frame {number} at byte {at}: record size {size} bytes is not 12 + 24 × markers"
            )
        if at + size > len(raw):
            raise FormatError(
                path, f"truncated: frame {number} at byte {at} needs {size} bytes, {len(raw) - at} remain"
            )
        entries = np.frombuffer(
            raw, _ENTRY, (size - _FRAME_HEAD.size) // _ENTRY.itemsize, at + _FRAME_HEAD.size
        )
        frames.append((number, entries))
        at += size
    if not frames:
        raise FormatError(path, "no frame records after the header")
    return frames


@reader
def read_trb(path: str | os.PathLike[str]) -> Recording:
    """Read a Motion Analysis ``.trb`` marker file (layout in the module docstring).

    Returns:
        A :class:`Recording` of the named markers [m] in the lab's axes, one sample per frame
        number from 1 to the highest; ``metadata["units"] = "mm"``, ``"first_time_s"``,
        ``"empty_markers"``.

    Raises:
        FormatError: not a TRB file, truncated or corrupt records (names the byte offset), no
            data rate, a frame naming a marker the header does not define.
        UnitsError: the marker cloud is not the size of a person in millimetres.
    """
    path = Path(path)
    raw = path.read_bytes()  # a missing or unreadable file is a FormatError through @reader
    data_at, values, markers = _header(path, raw)
    rate = _float(path, values, _KEY_RATE, "data rate") or _float(
        path, values, _KEY_CAMERA_RATE, "camera rate"
    )
    if rate is None or not np.isfinite(rate) or rate <= 0:
        raise FormatError(path, f"no positive data rate in the header (key 0x0103), got {rate}")
    if not markers:
        raise FormatError(path, "the header defines no markers (no 0x010C records)")
    first_time = _float(path, values, _KEY_FIRST_TIME, "first time") or 0.0
    frames = _frames(path, raw, data_at)
    numbers = sorted(markers)
    column = {number: i for i, number in enumerate(numbers)}
    n_frames = max(number for number, _ in frames)
    if n_frames < 1 or min(number for number, _ in frames) < 1:
        raise FormatError(path, "frame numbers must start at 1")
    points = np.full((n_frames, len(numbers), 3), np.nan)
    for number, entries in frames:
        unknown = set(entries["marker"].tolist()) - column.keys()
        if unknown:
            raise FormatError(
                path,
                f"frame {number} holds marker number(s) {sorted(unknown)} that the "
                f"header does not define (it defines {numbers[0]}–{numbers[-1]})",
            )
        cols = [column[m] for m in entries["marker"].tolist()]
        points[number - 1, cols] = entries["xyz"]
    points *= length_factor("mm")
    seen = np.isfinite(points).all(axis=2).any(axis=0)
    names = [markers[n] for n in numbers]
    if not seen.any():
        raise FormatError(path, "no marker is seen in any frame")
    check_length_units(points[:, seen], "mm", str(path))
    return Recording(
        source=str(path),
        time_s=first_time + np.arange(n_frames) / rate,
        point_names=tuple(n for n, s in zip(names, seen) if s),
        points_m=points[:, seen],
        metadata={
            "units": "mm",
            "units_source": "file",
            "rate_hz": rate,
            "format": "Motion Analysis TRB",
            "first_time_s": first_time,
            "empty_markers": tuple(n for n, s in zip(names, seen) if not s),
        },
    )
