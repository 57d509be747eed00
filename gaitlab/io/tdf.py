"""BTS Bioengineering TDF binary files → :class:`~gaitlab.io.recording.Recording` (file → **reader** → recording).

The layout follows BTS's own description of the format, the comments and read routines of
the MATLAB "TDF file format" functions BTS distributes with its software (``tdfFileOpen``,
``tdfReadData3D``, ``tdfReadForce3D``, Copyright BTS S.p.A.), as also implemented by the
Biomechanical ToolKit (``btkTDFFileIO``). All numbers are little-endian.

- **Head**: a 16-byte signature (``82 4B 60 41 D3 11 84 CA 60 00 B6 AC 16 68 0C 08``),
  version (uint32, 1), number of block entries (int32), 40 reserved bytes; then one 288-byte
  entry per block: type, format (uint32), offset, size (int32) in bytes, 272 bytes of dates and
  comment. Type 0 is an unused slot.
- **Data3D** (type 5; the markers): frames, rate [Hz] (int32), start time [s] (float32), number
  of tracks (int32), the calibrated volume (3 + 9 + 3 float32) and flags (4 bytes). Formats 1
  and 3 then list the stick-figure links (count, 4 bytes, 2 × int32 each; skipped). Formats 1
  and 2 store **by track**: a 256-byte name, the number of segments (int32, 4 bytes padding),
  (first frame, frame count) int32 pairs, then 3 float32 per frame of each segment; frames
  outside the segments are not seen. Formats 3 and 4 store **by frame**: all names, then
  3 float32 per track per frame, (0, 0, 0) meaning not seen. Coordinates are metres.
- **Force3D** (type 12; the ground reactions as BTS computes them, in the lab's axes): tracks,
  rate [Hz], start time [s], frames, the volume and flags as above, then the tracks by track
  (format 1) or by frame (format 2) as for Data3D but with 9 float32 per frame: point of
  application [m], force [N] and torque [N·m]. The force is the reaction on the subject.

Each Force3D track becomes a :class:`~gaitlab.io.recording.ForcePlate` named after the track;
outside its segments the force and moment are zero and the centre of pressure NaN. The foot
is taken from the track name's side word (``r``/``l``, ``right``/``left``, ``dx``/``sx``) when
it has one. Files with platform data but no Force3D block give no plates, and
``metadata["unread_blocks"]`` says so. Points are checked with
:func:`gaitlab.io.units.check_length_units`.
"""

from __future__ import annotations

import os
import re
import struct
from pathlib import Path
from typing import Literal

import numpy as np

from gaitlab.errors import FormatError
from gaitlab.io.recording import ForcePlate, Recording
from gaitlab.io.text import reader
from gaitlab.io.units import check_length_units

__all__ = ["read_tdf"]

_SIGNATURE = struct.pack("<4I", 0x41604B82, 0xCA8411D3, 0xACB60060, 0x080C6816)
_ENTRY = struct.Struct("<2I2i")
_ENTRY_STRIDE = 288
_HEAD_SIZE = 64
_DATA3D, _FORCE3D = 5, 12
#: Block types that hold data gaitlab does not read, by the names BTS gives them.
_OTHER_DATA = {4: "Data2D", 9: "PlatformData", 11: "EMG"}
#: Frames × tracks beyond any walking trial (3.7 h of 30 markers at 250 Hz): a corrupt count.
_MAX_SAMPLES = 10**8
_VOLUME_SIZE = 64  # dimensions (3), rotation (9), translation (3) float32 and 4 bytes of flags
_SIDES: dict[str, Literal["right", "left"]] = {
    "r": "right",
    "right": "right",
    "dx": "right",
    "l": "left",
    "left": "left",
    "sx": "left",
}


class _Block:
    """Bounds-checked reading inside one block, for messages that name the block and offset."""

    def __init__(self, path: Path, raw: bytes, name: str, offset: int, size: int) -> None:
        if offset < 0 or size < 0 or offset + size > len(raw):
            raise FormatError(
                path,
                f"{name} block at byte {offset} of {size} bytes runs past the end "
                f"of the file ({len(raw)} bytes): truncated",
            )
        self.path, self.raw, self.name, self.at, self.end = path, raw, name, offset, offset + size

    def take(self, n: int, what: str) -> bytes:
        if n < 0 or self.at + n > self.end:
            raise FormatError(
                self.path,
                f"{self.name} block: {what} at byte {self.at} needs {n} bytes, "
                f"{self.end - self.at} remain in the block",
            )
        chunk = self.raw[self.at : self.at + n]
        self.at += n
        return chunk

    def ints(self, n: int, what: str) -> tuple[int, ...]:
        return struct.unpack(f"<{n}i", self.take(4 * n, what))

    def floats(self, n: int, what: str) -> np.ndarray:
        return np.frombuffer(self.take(4 * n, what), "<f4").astype(float)

    def label(self) -> str:
        return self.take(256, "a track name").split(b"\x00")[0].decode("latin-1").strip()


def _entries(path: Path, raw: bytes) -> list[tuple[int, int, int, int]]:
    if len(raw) < _HEAD_SIZE:
        raise FormatError(path, f"truncated: {len(raw)} bytes, a TDF head has {_HEAD_SIZE}")
    if raw[:16] != _SIGNATURE:
        raise FormatError(path, "not a TDF file: the 16-byte BTS signature is missing")
    version, count = struct.unpack_from("<Ii", raw, 16)
    if version != 1:
        raise FormatError(path, f"TDF version {version}; only version 1 is documented")
    if count < 0 or _HEAD_SIZE + count * _ENTRY_STRIDE > len(raw):
        raise FormatError(path, f"{count} block entries do not fit in the file ({len(raw)} bytes): truncated")
    return [_ENTRY.unpack_from(raw, _HEAD_SIZE + i * _ENTRY_STRIDE) for i in range(count)]


def _tracks(
    block: _Block, n_tracks: int, n_frames: int, width: int, fmt: int, by_track: bool
) -> tuple[list[str], np.ndarray]:
    """Names and (n_frames, n_tracks, width) values, NaN where a track is not recorded."""
    if n_tracks < 0 or n_frames < 0:
        raise FormatError(
            block.path, f"{block.name} block: negative counts ({n_tracks} tracks, {n_frames} frames)"
        )
    if n_tracks * 256 > block.end - block.at:
        raise FormatError(block.path, f"{block.name} block: {n_tracks} track names do not fit in the block")
    if n_frames * n_tracks > _MAX_SAMPLES:
        raise FormatError(
            block.path, f"{block.name} block: {n_frames} frames × {n_tracks} tracks is not a recording's size"
        )
    values = np.full((n_frames, n_tracks, width), np.nan)
    names: list[str] = []
    if by_track:
        for k in range(n_tracks):
            names.append(block.label())
            n_segments = block.ints(2, f"the segment count of track {names[-1]!r}")[0]
            if n_segments < 0:
                raise FormatError(
                    block.path, f"{block.name} block: track {names[-1]!r} has {n_segments} segments"
                )
            segments = block.ints(2 * n_segments, f"the segments of track {names[-1]!r}")
            for first, length in zip(segments[::2], segments[1::2]):
                if first < 0 or length < 0 or first + length > n_frames:
                    raise FormatError(
                        block.path,
                        f"{block.name} block: track {names[-1]!r} segment of frames "
                        f"{first}–{first + length - 1} lies outside the {n_frames} frames",
                    )
                data = block.floats(width * length, f"the samples of track {names[-1]!r}")
                values[first : first + length, k] = data.reshape(length, width)
    else:
        names = [block.label() for _ in range(n_tracks)]
        data = block.floats(width * n_tracks * n_frames, f"{n_frames} frames of format {fmt}")
        values[:] = data.reshape(n_frames, n_tracks, width)
        values[np.all(values[..., :3] == 0.0, axis=2)] = np.nan
    return names, values


def _head(block: _Block) -> tuple[int, float, float, int]:
    """(count, rate [Hz], start [s], count) of a Data3D/Force3D head, the volume skipped."""
    first, rate = block.ints(2, "the block head")
    start = float(block.floats(1, "the start time")[0])
    second = block.ints(1, "the block head")[0]
    block.take(_VOLUME_SIZE, "the calibrated volume")
    if rate <= 0:
        raise FormatError(block.path, f"{block.name} block: rate {rate} Hz is not positive")
    return first, float(rate), start, second


def _markers(block: _Block, fmt: int) -> tuple[list[str], np.ndarray, float, float]:
    if fmt not in (1, 2, 3, 4):
        raise FormatError(block.path, f"Data3D block: unknown format {fmt} (1–4 are documented)")
    n_frames, rate, start, n_tracks = _head(block)
    if fmt in (1, 3):
        n_links = block.ints(2, "the link count")[0]
        block.take(8 * max(n_links, 0), "the links")
    names, points = _tracks(block, n_tracks, n_frames, 3, fmt, by_track=fmt in (1, 2))
    return names, points, rate, start


def _foot(label: str) -> Literal["right", "left"] | None:
    words = [w for w in re.split(r"[\s_.\-:]+", label.lower()) if w]
    return _SIDES.get(words[0]) if words else None


def _plates(block: _Block, fmt: int) -> tuple[ForcePlate, ...]:
    if fmt not in (1, 2):
        raise FormatError(block.path, f"Force3D block: unknown format {fmt} (1 by track, 2 by frame)")
    n_tracks, rate, start, n_frames = _head(block)
    names, values = _tracks(block, n_tracks, n_frames, 9, fmt, by_track=fmt == 1)
    time = start + np.arange(n_frames) / rate
    plates = []
    for k, name in enumerate(names):
        track = values[:, k]
        recorded = np.isfinite(track).all(axis=1)
        loaded = recorded & (np.abs(track[:, 3:6]).sum(axis=1) > 0)
        plates.append(
            ForcePlate(
                name=name or f"Force3D{k + 1}",
                time_s=time,
                force_n=np.where(recorded[:, None], track[:, 3:6], 0.0),
                cop_m=np.where(loaded[:, None], track[:, 0:3], np.nan),
                free_moment_nm=np.where(recorded[:, None], track[:, 6:9], 0.0),
                foot=_foot(name),
            )
        )
    return tuple(plates)


@reader
def read_tdf(path: str | os.PathLike[str]) -> Recording:
    """Read the markers and BTS's ground reactions of a ``.tdf`` file (layout in the module docstring).

    Returns:
        A :class:`Recording` of the Data3D tracks [m] in the lab's axes (BTS labels are
        usually y up), one :class:`ForcePlate` per Force3D track; ``metadata["units"] = "m"``,
        ``"start_time_s"``, ``"empty_markers"``, ``"unread_blocks"``.

    Raises:
        FormatError: not a TDF file, a block past the end of the file, a segment outside the
            block's frames, no Data3D block (names the blocks the file has).
        UnitsError: the marker cloud is not the size of a person in metres.
    """
    path = Path(path)
    raw = path.read_bytes()  # a missing or unreadable file is a FormatError through @reader
    entries = [e for e in _entries(path, raw) if e[0] != 0]
    by_type = {kind: (fmt, offset, size) for kind, fmt, offset, size in reversed(entries)}
    if _DATA3D not in by_type:
        kinds = ", ".join(str(kind) for kind, *_ in entries) or "none"
        raise FormatError(path, f"no Data3D (marker) block, type 5; the file has block types {kinds}")
    fmt, offset, size = by_type[_DATA3D]
    names, points, rate, start = _markers(_Block(path, raw, "Data3D", offset, size), fmt)
    plates: tuple[ForcePlate, ...] = ()
    if _FORCE3D in by_type:
        fmt, offset, size = by_type[_FORCE3D]
        plates = _plates(_Block(path, raw, "Force3D", offset, size), fmt)
    unread = [name for kind, name in _OTHER_DATA.items() if kind in by_type]
    seen = np.isfinite(points).all(axis=2).any(axis=0)
    if not seen.any():
        raise FormatError(path, "Data3D block: no marker is seen in any frame")
    check_length_units(points[:, seen], "m", str(path))
    return Recording(
        source=str(path),
        time_s=start + np.arange(points.shape[0]) / rate,
        point_names=tuple(n for n, s in zip(names, seen) if s),
        points_m=points[:, seen],
        force_plates=plates,
        metadata={
            "units": "m",
            "units_source": "file",
            "rate_hz": rate,
            "format": "BTS TDF",
            "start_time_s": start,
            "empty_markers": tuple(n for n, s in zip(names, seen) if not s),
            "unread_blocks": tuple(unread),
        },
    )
