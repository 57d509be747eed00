"""Structural check of a C3D file's header and parameter section before ezc3d reads it (c3d → **c3d_layout**).

ezc3d trusts the byte counts a C3D file declares; on some corrupted files it reads past its
buffers and crashes the process, or loops for minutes. :func:`check_layout` walks the same
records in pure Python first and raises :class:`~gaitlab.errors.FormatError` naming the byte
at which the structure stops making sense, so a bad file is an error message and never a
crash. It checks structure only (what ezc3d would follow blindly), not values.
:func:`read_points_by_header` reads the point block with the frame size the header declares,
for files whose ANALOG parameters disagree with it (ezc3d would read every frame misaligned).

The layout (C3D file format, c3d.org): a 512-byte header block whose first byte is the block
number of the parameter section and whose second is 0x50; the parameter section starts with
four bytes (the third: its length in 512-byte blocks, the fourth: processor type 84 Intel,
85 DEC, 86 MIPS), then records of groups and parameters, each: name length (signed, negative =
locked), group id (negative: a group, positive: a parameter of that group), the name, a 16-bit
offset to the next record counted from the offset field itself (0: the last record), then for
a parameter: element type (-1 char, 1 byte, 2 int16, 4 float), dimension count (0-7), the
dimensions, the data, a description length and the description; for a group the description.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from gaitlab.errors import FormatError

__all__ = ["check_layout", "read_points_by_header"]

_BLOCK = 512
_TYPES = {-1: 1, 1: 1, 2: 2, 4: 4}
_PROCESSORS = {84: "<", 85: "<", 86: ">"}


def check_layout(path: Path, raw: bytes | None = None) -> None:
    """Raise :class:`FormatError` when the header or the parameter records are inconsistent."""
    data = path.read_bytes() if raw is None else raw
    if len(data) < _BLOCK:
        raise FormatError(path, f"truncated C3D header: {len(data)} bytes, a header block has 512")
    if data[1] != 0x50:
        raise FormatError(path, f"not a C3D file: header byte 2 is {data[1]}, expected 80 (0x50)")
    first = data[0]
    start = (first - 1) * _BLOCK
    if first < 2 or start + 4 > len(data):
        raise FormatError(
            path, f"header byte 1 puts the parameter section at block {first}, outside the file"
        )
    n_blocks, processor = data[start + 2], data[start + 3]
    if processor not in _PROCESSORS:
        raise FormatError(path, f"byte {start + 4}: processor type {processor}, expected 84, 85 or 86")
    endian = _PROCESSORS[processor]
    end = start + n_blocks * _BLOCK
    if n_blocks == 0 or end > len(data):
        raise FormatError(
            path,
            f"byte {start + 3}: the parameter section declares {n_blocks} blocks "
            f"({start}-{end}), the file has {len(data)} bytes",
        )
    records_end = _check_records(path, data, start + 4, end, endian)
    # Some writers (OptiTrack) declare more parameter blocks than their records fill and start
    # the data right after the last record; ezc3d follows the records, so the check does too.
    data_start = struct.unpack(endian + "H", data[16:18])[0]
    if data_start != 0 and (data_start - 1) * _BLOCK < records_end:
        raise FormatError(
            path,
            f"header word 9: the data start at block {data_start} (byte {(data_start - 1) * _BLOCK}), "
            f"inside the parameter records, which end at byte {records_end}",
        )


def _check_records(path: Path, data: bytes, pos: int, end: int, endian: str) -> int:
    """Walk the records from ``pos``; return the byte where the last one ends."""
    groups: set[int] = set()
    members: dict[int, int] = {}  # group id -> byte of a parameter that names it
    last = pos
    while pos + 2 <= end:
        n_name = abs(struct.unpack("b", data[pos : pos + 1])[0])
        gid = struct.unpack("b", data[pos + 1 : pos + 2])[0]
        if n_name == 0:
            break  # an end marker
        where = f"parameter record at byte {pos}"
        name_end = pos + 2 + n_name
        if name_end + 2 > end:
            raise FormatError(path, f"{where}: its name runs past the parameter section")
        raw_name = data[pos + 2 : name_end]
        if gid == 0 or any(c < 32 or c == 127 for c in raw_name):  # control bytes: misaligned
            raise FormatError(path, f"{where}: not a group or parameter name ({raw_name!r}, group id {gid})")
        name = raw_name.decode("latin-1")
        where = f"{where} ({name})"
        offset = struct.unpack(endian + "h", data[name_end : name_end + 2])[0]
        nxt = name_end + offset if offset > 0 else end
        if offset < 0 or nxt > end:
            raise FormatError(path, f"{where}: its next-record offset {offset} leaves the section")
        body = name_end + 2
        if gid > 0:  # a parameter: type, dimensions, data
            if body + 2 > nxt:
                raise FormatError(path, f"{where}: shorter than its own header")
            kind = struct.unpack("b", data[body : body + 1])[0]
            n_dims = data[body + 1]
            if kind not in _TYPES or n_dims > 7:
                raise FormatError(path, f"{where}: element type {kind} / {n_dims} dimensions")
            count = 1
            for d in data[body + 2 : body + 2 + n_dims]:
                count *= d
            body += 2 + n_dims + count * _TYPES[kind]
            members.setdefault(gid, pos)
        else:
            groups.add(-gid)
        if body + 1 > nxt or body + 1 + data[body] > nxt:
            raise FormatError(path, f"{where}: its data and description run past the next record")
        last = body + 1 + data[body]
        if offset == 0:
            break
        pos = nxt
    for gid, at in members.items():
        if gid not in groups:
            raise FormatError(path, f"parameter record at byte {at}: group id {gid} names no group")
    return last


def read_points_by_header(path: Path, n_points: int, n_frames: int) -> np.ndarray | None:
    """(4, n, T) points x, y, z, residual read with the frame size the header declares.

    For files whose ANALOG parameters disagree with header word 3 (analog values a frame):
    ezc3d sizes each frame from the parameters and reads every frame misaligned. The header
    sizes the frame ``n × 4`` point words plus word 3 analog words (C3D format, c3d.org: words
    of 4 bytes in float files, negative header scale; 2 in integer files, scaled). Returns None
    when the file's length does not match that layout either, or it uses DEC floats.
    """
    data = path.read_bytes()
    processor = data[(data[0] - 1) * _BLOCK + 3]
    if processor not in (84, 86):  # DEC floats are not IEEE
        return None
    endian = _PROCESSORS[processor]
    analog_values, data_block = (
        struct.unpack(endian + "H", data[4:6])[0],
        struct.unpack(endian + "H", data[16:18])[0],
    )
    scale = struct.unpack(endian + "f", data[12:16])[0]
    word = np.dtype(endian + ("f4" if scale < 0 else "i2"))
    per_frame = 4 * n_points + analog_values
    start = (data_block - 1) * _BLOCK
    end = start + n_frames * per_frame * word.itemsize
    if data_block < 2 or not end <= len(data) < end + _BLOCK:  # the last block is padded
        return None
    frames = np.frombuffer(data, word, n_frames * per_frame, start).reshape(n_frames, per_frame)
    points = frames[:, : 4 * n_points].reshape(n_frames, n_points, 4).astype(float)
    if scale > 0:
        points[..., :3] *= scale
    return points.transpose(2, 1, 0)
