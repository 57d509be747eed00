"""Codamotion MDF binary files → :class:`~gaitlab.io.recording.Recording` (file → **reader** → recording).

MDF ("Movement Data File") is the binary format of CODAmotion Analysis (Charnwood Dynamics).
The layout is the one of the open-source Open3DMotion library (``FileFormatMDF``,
``MDFDescriptor``, ``ForcePlateMDF``), which the Biomechanical ToolKit also uses for MDF; the
force-plate equations are Kistler's published ones for its 8-channel piezoelectric plates.
All numbers are little-endian.

- **Head**: ``CODA``, version (uint16: 2 or 3), number of variables (uint16), then one uint16
  pair per variable: a type word (variable id in the low byte, element size in bytes in bits
  8–11, dimensions in bits 12–15; the force-plate type string has 32-byte elements) and a
  channel count.
- **Data**: for every variable in head order and each of its channels, an element count
  (uint16) and that many elements.
- Variables read (by id): 2 marker positions (version 3: float32 x, y, z [mm]; version 2: int16
  × the position resolution of variable 13 [µm]); 5 in-view flags (one bit per frame, most
  significant bit first in big-endian 16-bit words); 7 marker rate [Hz]; 22 marker names;
  3 force channels (int16, 8 per plate) × 18 their resolution [N per unit, default 0.05];
  8 force rate [Hz]; 20 Kistler sensor constants (int16 × 0.1 mm); 21 plate corners (int16
  × 0.1 mm, 4 per plate); 32 plate flags (plate id in the high byte, 0 = Kistler 9821B);
  27 subject data (gender, birth, age, mass [kg], height [mm], ...); 17 gait cycles (left, right,
  left, ...: three int16 times, heel strike, toe off, heel strike, in units of 1 / the rate of
  variable 11; negative when not set).

A Kistler plate's eight channels (fx12, fx34, fy14, fy23, fz1–fz4, in the plate's axes, as
action on the plate) give F = (fx12 + fx34, fy14 + fy23, Σfz), Mx = X·(fz1 + fz2 − fz3 − fz4),
My = Y·(−fz1 + fz2 + fz3 − fz4), Mz = X·(fx34 − fx12) + Y·(fy14 − fy23) with the sensor
constants (X, Y, Z); the centre of pressure ax = −(My + Z·Fx)/Fz, ay = (Mx − Z·Fy)/Fz; the
free moment −(Mz − Fy·ax + Fx·ay). The plate's axes come from its corners (x from the mean of
corners 2 + 3 − 1 − 4, y from 3 + 4 − 1 − 2, z = x × y pointing down), and the channels are
re-ordered for plates mounted at 90°, 180° or 270° as ``ForcePlateMDF`` documents. AMTI
plates in MDF files are not read (``metadata["unread_plates"]``).
"""

from __future__ import annotations

import os
import struct
from pathlib import Path

import numpy as np

from gaitlab.errors import FormatError
from gaitlab.io.recording import Event, ForcePlate, Recording
from gaitlab.io.text import reader
from gaitlab.io.units import check_length_units, length_factor

__all__ = ["read_mdf"]

_COMMENT, _MARKERS, _FORCE, _IN_VIEW, _MARKER_RATE, _FORCE_RATE, _CURSOR_RATE = 0, 2, 3, 5, 7, 8, 11
_GAIT_CYCLES = 17
_POSITION_RESOLUTION, _FORCE_RESOLUTION, _PLATE_CONSTANTS, _PLATE_CORNERS = 13, 18, 20, 21
_MARKER_NAMES, _SUBJECT, _VIDEO, _PLATE_TYPE, _PLATE_FLAGS = 22, 27, 30, 31, 32
#: Kistler plate ids of ``ForcePlateMDF`` (AMTI ids are 7 and above).
_KISTLER_IDS = {1, 2, 3, 4, 5, 6}
_OLD_FORCE_RESOLUTION = 0.05
#: Per mounting (0°, 90°, 180°, 270°) and file channel: ± (1 + the Kistler channel it holds).
_KISTLER_REMAP = (
    (1, 2, 3, 4, 5, 6, 7, 8),
    (-3, -4, 2, 1, 8, 5, 6, 7),
    (-2, -1, -4, -3, 7, 8, 5, 6),
    (4, 3, -1, -2, 6, 7, 8, 5),
)

_Data = dict[int, tuple[int, list[bytes]]]


def _variables(path: Path, raw: bytes) -> tuple[int, _Data]:
    """(version, variable id → (element size, channel bytes))."""
    if len(raw) < 8:
        raise FormatError(path, f"truncated: {len(raw)} bytes, an MDF head has 8")
    if raw[:4] != b"CODA" or raw.startswith(b"CODAmotion Analysis Text"):
        raise FormatError(path, f"not a binary MDF file: starts with {raw[:4]!r}, expected b'CODA'")
    version, count = struct.unpack_from("<2H", raw, 4)
    if version not in (2, 3):
        raise FormatError(path, f"MDF version {version}; versions 2 and 3 are documented")
    at = 8 + 4 * count
    if at > len(raw):
        raise FormatError(
            path, f"truncated: the {count} variable entries need {at} bytes, the file has {len(raw)}"
        )
    data: _Data = {}
    for i in range(count):
        word, channels = struct.unpack_from("<2H", raw, 8 + 4 * i)
        kind = word & 0xFF
        size = 256 if kind == _VIDEO else 32 if kind == _PLATE_TYPE else (word >> 8) & 0xF
        arrays = []
        for j in range(channels):
            if at + 2 > len(raw):
                raise FormatError(
                    path, f"truncated: variable {kind} channel {j + 1} at byte {at} has no element count"
                )
            n = struct.unpack_from("<H", raw, at)[0]
            if at + 2 + n * size > len(raw):
                raise FormatError(
                    path,
                    f"truncated: variable {kind} channel {j + 1} at byte {at} needs "
                    f"{n * size} bytes, {len(raw) - at - 2} remain",
                )
            arrays.append(raw[at + 2 : at + 2 + n * size])
            at += 2 + n * size
        data.setdefault(kind, (size, arrays))
    return version, data


def _scalar(path: Path, data: _Data, kind: int, index: int, fmt: str, what: str) -> float | None:
    arrays = data.get(kind, (0, []))[1]
    if index >= len(arrays):
        return None
    if len(arrays[index]) < struct.calcsize(fmt):
        raise FormatError(path, f"{what} (variable {kind}, channel {index + 1}) holds no value")
    return float(struct.unpack_from(fmt, arrays[index])[0])


def _text(data: _Data, kind: int, index: int) -> str:
    arrays = data.get(kind, (0, []))[1]
    return arrays[index].split(b"\x00")[0].decode("latin-1").strip() if index < len(arrays) else ""


def _markers(path: Path, version: int, data: _Data) -> tuple[list[str], np.ndarray, float]:
    size, arrays = data.get(_MARKERS, (0, []))
    if not arrays:
        raise FormatError(path, "no marker positions (variable 2)")
    expected = 12 if version == 3 else 6
    if size != expected:
        raise FormatError(path, f"marker elements of {size} bytes; MDF version {version} has {expected}")
    n_frames = max(len(a) // size for a in arrays)
    points = np.full((n_frames, len(arrays), 3), np.nan)
    names: list[str] = []
    rate = None
    flags = data.get(_IN_VIEW, (0, []))[1]
    for i, chunk in enumerate(arrays):
        name = _text(data, _MARKER_NAMES, i)
        names.append(name if name and name not in names else f"Marker{i + 1}")
        marker_rate = _scalar(path, data, _MARKER_RATE, i, "<H", f"the rate of marker {names[-1]!r}")
        if marker_rate is None or marker_rate <= 0:
            raise FormatError(path, f"marker {names[-1]!r} has no positive rate (variable 7)")
        if rate is not None and marker_rate != rate:
            raise FormatError(path, f"markers at different rates ({rate:g} and {marker_rate:g} Hz)")
        rate = marker_rate
        if version == 3:
            xyz = np.frombuffer(chunk, "<f4").astype(float).reshape(-1, 3)
        else:
            micrometres = (
                _scalar(path, data, _POSITION_RESOLUTION, i, "<h", "a position resolution") or 1000.0
            )
            xyz = np.frombuffer(chunk, "<i2").astype(float).reshape(-1, 3) * (1e-3 * micrometres)
        if i < len(flags):
            seen = np.unpackbits(np.frombuffer(flags[i], np.uint8))[: len(xyz)].astype(bool)
            seen = np.concatenate([seen, np.zeros(len(xyz) - len(seen), bool)])
            xyz[~seen] = np.nan
        points[: len(xyz), i] = xyz
    assert rate is not None
    return names, points * length_factor("mm"), rate


def _axes(corners_mm: np.ndarray) -> tuple[np.ndarray, int | None]:
    """(plate → lab rotation, mounting 0–3 or None) from the four corners of a plate."""
    c = corners_mm
    x = -c[0] + c[1] + c[2] - c[3]
    y = -c[0] - c[1] + c[2] + c[3]
    x = x / np.linalg.norm(x)
    z = np.cross(x, y)
    z = z / np.linalg.norm(z)
    rotation = np.column_stack([x, np.cross(z, x), z])
    if abs(rotation[2, 2] + 1.0) > 0.0017:  # a plate lies level, its z axis down
        return rotation, None
    angle = np.degrees(np.arctan2(rotation[0, 1], rotation[0, 0])) % 360.0
    # Codamotion's mounting angle is a quarter turn from the matrix angle, in the other sense
    for matrix_angle, mounting in ((90.0, 0), (0.0, 1), (270.0, 2), (180.0, 3)):
        if min(abs(angle - matrix_angle), 360.0 - abs(angle - matrix_angle)) < 0.5:
            return rotation, mounting
    return rotation, None


def _plates(path: Path, data: _Data, n_plates: int) -> tuple[tuple[ForcePlate, ...], tuple[str, ...]]:
    channels = data.get(_FORCE, (0, []))[1]
    corners = data.get(_PLATE_CORNERS, (0, []))[1]
    rate = _scalar(path, data, _FORCE_RATE, 0, "<H", "the force rate") or _scalar(
        path, data, _MARKER_RATE, 0, "<H", "the marker rate"
    )
    if not rate or rate <= 0:
        raise FormatError(path, "force channels without a positive rate (variables 8 or 7)")
    plates, unread = [], []
    for p in range(n_plates):
        name = f"FP{p + 1}"
        flags = _scalar(path, data, _PLATE_FLAGS, p, "<H", f"the type of plate {p + 1}")
        plate_id = (int(flags) >> 8) if flags else 1
        if plate_id not in _KISTLER_IDS:
            unread.append(f"{name} (plate id {plate_id}, not a Kistler plate)")
            continue
        if 4 * p + 3 < len(corners):
            outline = np.array([struct.unpack_from("<3h", corners[4 * p + k]) for k in range(4)], float) * 0.1
        else:  # Codamotion's default 600 × 400 mm outline about the origin
            outline = np.array([[-300, -200, 0], [-300, 200, 0], [300, 200, 0], [300, -200, 0]], float)
        rotation, mounting = _axes(outline)
        if mounting is None:
            unread.append(f"{name} (corners not level and square to the lab axes)")
            continue
        constants = data.get(_PLATE_CONSTANTS, (0, []))[1]
        if p < len(constants):
            sx, sy, sz = (0.1 * v for v in struct.unpack_from("<3h", constants[p]))
        else:
            sx, sy, sz = 120.0, 200.0, 54.0  # Kistler 9821B, Codamotion's default plate
        file_channels = channels[8 * p : 8 * p + 8]
        n = min(len(c) // 2 for c in file_channels)
        kistler = np.zeros((n, 8))
        for m, code in enumerate(_KISTLER_REMAP[mounting]):
            res = _scalar(path, data, _FORCE_RESOLUTION, 8 * p + m, "<f", "a force resolution")
            values = np.frombuffer(file_channels[m][: 2 * n], "<i2").astype(float)
            kistler[:, abs(code) - 1] = np.sign(code) * values * (res or _OLD_FORCE_RESOLUTION)
        fx12, fx34, fy14, fy23, fz1, fz2, fz3, fz4 = kistler.T
        force = np.column_stack([fx12 + fx34, fy14 + fy23, fz1 + fz2 + fz3 + fz4])
        mx = sx * (fz1 + fz2 - fz3 - fz4)
        my = sy * (-fz1 + fz2 + fz3 - fz4)
        mz = sx * (fx34 - fx12) + sy * (fy14 - fy23)
        loaded = np.abs(force[:, 2]) > 1.0  # [N]; below it the centre of pressure is noise
        fz = np.where(loaded, force[:, 2], 1.0)
        ax = np.where(loaded, -(my + sz * force[:, 0]) / fz, 0.0)
        ay = np.where(loaded, (mx - sz * force[:, 1]) / fz, 0.0)
        free = np.where(loaded, -(mz - force[:, 1] * ax + force[:, 0] * ay), 0.0)
        local_cop = np.column_stack([ax, ay, np.zeros(n)])
        centre = outline.mean(axis=0)
        cop_mm = centre + local_cop @ rotation.T
        plates.append(
            ForcePlate(
                name=name,
                time_s=np.arange(n) / rate,
                force_n=-force @ rotation.T,
                cop_m=np.where(loaded[:, None], cop_mm * 1e-3, np.nan),
                free_moment_nm=(np.column_stack([np.zeros(n), np.zeros(n), free]) @ rotation.T) * 1e-3,
                corners_m=outline * 1e-3,
            )
        )
    return tuple(plates), tuple(unread)


def _events(path: Path, data: _Data) -> tuple[Event, ...]:
    cycles = data.get(_GAIT_CYCLES, (0, []))[1]
    rate = _scalar(path, data, _CURSOR_RATE, 0, "<H", "the gait-cycle time resolution")
    if not cycles or not rate:
        return ()
    events: set[tuple[str, str, float]] = set()
    for i, chunk in enumerate(cycles):
        if len(chunk) < 6:
            continue
        side = "left" if i % 2 == 0 else "right"
        times = sorted(t / rate for t in struct.unpack_from("<3h", chunk) if t >= 0)
        if len(times) == 3:  # heel strike, toe off, heel strike in time order
            kinds = ("heel_strike", "toe_off", "heel_strike")
            events.update((kind, side, round(t, 6)) for kind, t in zip(kinds, times))
    return tuple(Event(kind, side, t) for kind, side, t in sorted(events, key=lambda e: e[2]))  # type: ignore[arg-type]


@reader
def read_mdf(path: str | os.PathLike[str]) -> Recording:
    """Read the markers, Kistler plates and subject data of a Codamotion ``.mdf`` file.

    Returns:
        A :class:`Recording` of the named markers [m] in the lab's axes (Codamotion: z up),
        NaN where a marker is out of view; one :class:`ForcePlate` per Kistler plate;
        ``metadata`` with ``units``, ``subject_mass_kg`` and ``subject_height_m`` when the
        file has them, ``empty_markers`` and ``unread_plates``.

    Raises:
        FormatError: not a binary MDF file, a variable cut off by the end of the file (names
            the variable and the byte), markers without a rate or at different rates.
        UnitsError: the marker cloud is not the size of a person in millimetres.
    """
    path = Path(path)
    raw = path.read_bytes()  # a missing or unreadable file is a FormatError through @reader
    version, data = _variables(path, raw)
    names, points, rate = _markers(path, version, data)
    seen = np.isfinite(points).all(axis=2).any(axis=0)
    if not seen.any():
        raise FormatError(path, "no marker is in view in any frame")
    check_length_units(points[:, seen], "mm", str(path))
    n_force = len(data.get(_FORCE, (0, []))[1])
    plates, unread = _plates(path, data, n_force // 8) if n_force else ((), ())
    metadata: dict[str, object] = {
        "units": "mm",
        "units_source": "file",
        "rate_hz": rate,
        "format": f"Codamotion MDF version {version}",
        "comment": _text(data, _COMMENT, 0),
        "empty_markers": tuple(n for n, s in zip(names, seen) if not s),
        "unread_plates": unread,
    }
    mass = _scalar(path, data, _SUBJECT, 3, "<h", "the subject's mass")
    height = _scalar(path, data, _SUBJECT, 4, "<h", "the subject's height")
    if mass and mass > 0:
        metadata["subject_mass_kg"] = mass
    if height and height > 0:
        metadata["subject_height_m"] = height * 1e-3
    return Recording(
        source=str(path),
        time_s=np.arange(points.shape[0]) / rate,
        point_names=tuple(n for n, s in zip(names, seen) if s),
        points_m=points[:, seen],
        force_plates=plates,
        events=_events(path, data),
        metadata=metadata,
    )
