"""A factory of small C3D files written with ezc3d, with the values they hold, for reader tests.

:func:`write_walk_c3d` writes a half-second walk into ``tmp_path``: pelvis and foot markers in a
chosen length unit, one marker unseen in some frames (negative residual) and at the origin in
others (the two C3D conventions for "not seen"), one never seen, one label with a subject
prefix (``Walker:LHEE``), two lab model outputs stored as points, two type-2 force platforms
(one with its axes as the lab's, one turned upside down as AMTI plates are) whose analog
channels are built from a known force on the body, centre of pressure and free moment plus a
constant offset that ``FORCE_PLATFORM:ZERO`` removes, an EMG channel, gait events and the
subject's mass and height. It returns a :class:`WrittenC3D` holding those values in SI units,
the truth the reader's output is compared with.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from gaitlab.io.recording import ForcePlate

RATE_HZ = 100.0
ANALOG_RATE_HZ = 1000.0
N_FRAMES = 50
FIRST_FRAME = 51  # 1-based, as in the file: the recording starts at 0.5 s
MASS_KG = 71.5
HEIGHT_MM = 1780.0
THRESHOLD_N = 20.0  # read_c3d's default unloaded_threshold_n
LENGTH_UNITS = {"mm": 1000.0, "cm": 100.0, "m": 1.0}  # file units per metre

#: Marker positions at t = 0 [m]; they all move forward at 1.2 m/s.
MARKERS = {
    "LASI": (0.10, 0.12, 0.95),
    "RASI": (0.10, -0.12, 0.95),
    "LPSI": (-0.08, 0.05, 0.97),
    "RPSI": (-0.08, -0.05, 0.97),
    "Walker:LHEE": (0.00, 0.10, 0.06),  # a subject prefix, as Vicon writes it
    "RHEE": (0.02, -0.10, 0.06),  # residual -1 in frames 10-14, exactly (0, 0, 0) in 20-22
    "RTOE": (0.20, -0.10, 0.03),  # never seen: (0, 0, 0) in every frame
}
UNSEEN = {"RHEE": [*range(10, 15), *range(20, 23)], "RTOE": list(range(N_FRAMES))}

#: Plate corners [m] in lab axes, in the file's order. The plate's own x axis is corner 1 →
#: corner 2 reversed and its y axis corner 1 → corner 4 reversed (ezc3d's rule), so FP1's axes
#: are the lab's and FP2's are turned half a turn about x (z down into the floor).
CORNERS_M = (
    ((0.6, 0.4, 0.0), (0.0, 0.4, 0.0), (0.0, 0.0, 0.0), (0.6, 0.0, 0.0)),
    ((1.2, 0.0, 0.0), (0.6, 0.0, 0.0), (0.6, 0.4, 0.0), (1.2, 0.4, 0.0)),
)
#: Per plate: loaded from, to [s]; peak force on the body [N]; centre of pressure relative to
#: the plate centre [m]; peak free moment on the body about +z [N·m].
LOADS = (
    (0.60, 0.85, (40.0, -25.0, 750.0), (0.05, -0.08, 0.0), 3.0),
    (0.70, 0.95, (-20.0, 15.0, 680.0), (-0.10, 0.05, 0.0), -2.0),
)
#: Constant offset added to each plate's six channels (Fx, Fy, Fz [N], Mx, My, Mz [N·mm]),
#: removed by the baseline over ZERO_FRAMES, where both plates are unloaded.
OFFSETS = (12.0, -7.0, 15.0, 300.0, -250.0, 120.0)
ZERO_FRAMES = (1, 5)
#: Events as written: (label, context, time [s]) and what the reader should make of them.
EVENTS = (
    ("Foot Strike", "Right", 0.62),
    ("Foot Off", "Left", 0.71),
    ("Event", "General", 0.80),
    ("LHS", "", 0.90),
)
EXPECTED_EVENTS = (("heel_strike", "right", 0.62), ("toe_off", "left", 0.71), ("heel_strike", "left", 0.90))


@dataclass(frozen=True)
class WrittenC3D:
    """A C3D file and the values written into it, in SI units."""

    path: Path
    time_s: np.ndarray  # (T,) [s]
    point_names: tuple[str, ...]  # markers, in file order
    points_m: np.ndarray  # (T, n, 3) [m], NaN where the file marks the marker unseen
    model_outputs: dict[str, np.ndarray]  # label → (T, 3) in the declared unit
    model_output_units: dict[str, str]
    analogs: dict[str, np.ndarray]  # channel → (Ta,) values as stored, in analog_units
    analog_units: dict[str, str]
    plates: tuple[ForcePlate, ...]  # force on the body [N], CoP [m], free moment [N·m]


def _profile(t: np.ndarray, start: float, end: float) -> np.ndarray:
    """0 outside [start, end], a half sine inside: a foot loading and leaving the plate."""
    inside = (t >= start) & (t <= end)
    return np.where(inside, np.sin(np.pi * (t - start) / (end - start)), 0.0)


def _plate_axes(corners: np.ndarray) -> np.ndarray:
    """(3, 3) rotation from plate to lab axes (columns: the plate's x, y, z in lab axes)."""
    x, y = corners[0] - corners[1], corners[0] - corners[3]
    z = np.cross(x, y)
    y = np.cross(z, x)
    return np.stack([v / np.linalg.norm(v) for v in (x, y, z)], axis=1)


def _plate(k: int, ta: np.ndarray) -> tuple[ForcePlate, np.ndarray]:
    """The truth of plate ``k`` and its six analog channels (plate axes, N and N·mm, offset)."""
    start, end, peak, cop_offset, free_peak = LOADS[k]
    corners = np.array(CORNERS_M[k])
    centre, up = corners.mean(axis=0), np.array([0.0, 0.0, 1.0])
    s = _profile(ta, start, end)[:, None]
    force_body = s * np.array(peak)
    free_body = s * free_peak * up
    # what the plate measures: the force and moment the body puts on it, about its centre
    r = np.array(cop_offset)
    force_plate = -force_body
    moment_plate = np.cross(r, force_plate) - free_body
    to_lab = _plate_axes(corners)
    local = np.hstack([force_plate @ to_lab, 1000.0 * (moment_plate @ to_lab)]) + np.array(OFFSETS)
    loaded = force_body @ up >= THRESHOLD_N
    cop = np.where(loaded[:, None], centre + r, np.nan)
    truth = ForcePlate(f"FP{k + 1}", ta, force_body, cop, np.where(loaded[:, None], free_body, 0.0), corners)
    return truth, local.T


def write_walk_c3d(
    path: Path, units: str = "mm", declared_units: str | None = None, rename: dict[str, str] | None = None
) -> WrittenC3D:
    """Write the walk described in this module's docstring to ``path`` (``.c3d``).

    Args:
        units: length unit of the stored points (``mm``, ``cm`` or ``m``); plates stay in mm.
        declared_units: what ``POINT:UNITS`` says, ``units`` by default; ``""`` writes none, so
            the reader has to detect the unit.
        rename: marker labels to write under another name (``{"RPSI": "LPSI"}`` duplicates one).
    """
    ezc3d = pytest.importorskip("ezc3d", reason="writing C3D fixtures needs ezc3d")
    t = (FIRST_FRAME - 1 + np.arange(N_FRAMES)) / RATE_HZ
    per_frame = int(ANALOG_RATE_HZ / RATE_HZ)
    ta = (FIRST_FRAME - 1) / RATE_HZ + np.arange(N_FRAMES * per_frame) / ANALOG_RATE_HZ

    names = tuple(MARKERS)
    labels_written = [(rename or {}).get(n, n) for n in names]
    walk = np.stack([1.2 * (t - t[0]), 0 * t, 0 * t], axis=1)
    truth = np.array(list(MARKERS.values()))[None] + walk[:, None, :]
    stored = truth * LENGTH_UNITS[units]
    residuals = np.zeros((1, len(names), N_FRAMES))
    truth[:, names.index("RHEE")][10:15] = np.nan
    residuals[0, names.index("RHEE"), 10:15] = -1.0
    for name, frames in UNSEEN.items():
        truth[frames, names.index(name)] = np.nan
    stored[20:23, names.index("RHEE")] = 0.0
    stored[:, names.index("RTOE")] = 0.0

    knee_deg = np.stack([60.0 * np.sin(2 * np.pi * t), 2.0 + 0 * t, -5.0 + 0 * t], axis=1)
    knee_moment = np.stack([1000.0 * np.sin(2 * np.pi * t), 0 * t, 0 * t], axis=1)  # N·mm/kg
    outputs = {"RKneeAngles": knee_deg, "RKneeMoment": knee_moment}

    c3d = ezc3d.c3d()
    params = c3d["parameters"]
    labels = [*labels_written, *outputs]
    points = np.ones((4, len(labels), N_FRAMES))
    points[:3, : len(names)] = stored.transpose(2, 1, 0)
    points[:3, len(names) :] = np.stack(list(outputs.values()), axis=1).transpose(2, 1, 0)
    params["POINT"]["RATE"]["value"] = np.array([RATE_HZ])
    params["POINT"]["LABELS"]["value"] = labels
    params["POINT"]["UNITS"]["value"] = [units if declared_units is None else declared_units]
    c3d.add_parameter("POINT", "ANGLES", ["RKneeAngles"])
    c3d.add_parameter("POINT", "ANGLE_UNITS", ["deg"])
    c3d.add_parameter("POINT", "MOMENTS", ["RKneeMoment"])
    c3d.add_parameter("POINT", "MOMENT_UNITS", ["Nmm"])
    c3d["data"]["points"] = points
    c3d["data"]["meta_points"] = {
        "residuals": np.concatenate([residuals, np.zeros((1, 2, N_FRAMES))], axis=1)
    }
    c3d["header"]["points"]["first_frame"] = FIRST_FRAME - 1  # ezc3d counts from 0

    plates, channels = zip(*(_plate(k, ta) for k in range(len(LOADS))))
    analogs = {}
    for k, block in enumerate(channels):
        for name, row in zip(("Fx", "Fy", "Fz", "Mx", "My", "Mz"), block):
            analogs[f"{name}{k + 1}"] = row
    analogs["EMG1"] = 1e-4 * np.sin(2 * np.pi * 40.0 * ta)
    analog_units = {n: "V" if n == "EMG1" else "Nmm" if n.startswith("M") else "N" for n in analogs}
    params["ANALOG"]["RATE"]["value"] = np.array([ANALOG_RATE_HZ])
    params["ANALOG"]["LABELS"]["value"] = list(analogs)
    params["ANALOG"]["UNITS"]["value"] = list(analog_units.values())
    params["ANALOG"]["SCALE"]["value"] = np.ones(len(analogs))
    params["ANALOG"]["OFFSET"]["value"] = np.zeros(len(analogs))
    c3d["data"]["analogs"] = np.stack(list(analogs.values()))[None]
    # assigned into the existing INT parameters: add_parameter would store them as floats,
    # which ezc3d's force-platform module rejects
    platform = params["FORCE_PLATFORM"]
    platform["USED"]["value"] = np.array([len(LOADS)])
    platform["TYPE"]["value"] = np.array([2] * len(LOADS))
    platform["ZERO"]["value"] = np.array(ZERO_FRAMES)
    platform["CHANNEL"]["value"] = np.arange(1, 6 * len(LOADS) + 1).reshape(len(LOADS), 6).T
    platform["CORNERS"]["value"] = 1000.0 * np.array(CORNERS_M).transpose(2, 1, 0)  # (3, 4, plates) mm
    # sensor origin at the surface centre: the sign of ORIGIN differs between vendors
    platform["ORIGIN"]["value"] = np.zeros((3, len(LOADS)))

    for label, context, time_s in EVENTS:
        c3d.add_event([0.0, time_s], context, label)
    c3d.add_parameter("PROCESSING", "Bodymass", [MASS_KG])
    c3d.add_parameter("PROCESSING", "Height", [HEIGHT_MM])
    c3d.write(str(path))
    return WrittenC3D(
        path=path,
        time_s=t,
        point_names=tuple(labels_written),
        points_m=truth,
        model_outputs=outputs,
        model_output_units={"RKneeAngles": "deg", "RKneeMoment": "Nmm"},
        analogs=analogs,
        analog_units=analog_units,
        plates=plates,
    )


def write_points_c3d(
    path: Path,
    labels: list[str],
    points_mm: np.ndarray,
    *,
    descriptions: list[str] | None = None,
    events: tuple[tuple[str, str, float], ...] = (),
    flat_event_times: bool = False,
    first_frame: int = 1,
    plate_channels: int | None = None,
) -> Path:
    """A C3D of (T, n, 3) ``points_mm`` [mm] at :data:`RATE_HZ`, NaN written as unseen.

    Args:
        descriptions: ``POINT:DESCRIPTIONS``, one a label.
        events: (label, context, time [s]) written to the EVENT group.
        flat_event_times: store ``EVENT:TIMES`` as one flat vector (minutes, seconds, minutes,
            ...), as some writers do, instead of the (2, N) array.
        first_frame: 1-based number of the first frame.
        plate_channels: write one type-2 force platform whose CHANNEL parameter points at
            channels 1-6 but only this many analog channels, so ezc3d cannot build it.
    """
    ezc3d = pytest.importorskip("ezc3d", reason="writing C3D fixtures needs ezc3d")
    n_frames = points_mm.shape[0]
    c3d = ezc3d.c3d()
    params = c3d["parameters"]
    params["POINT"]["RATE"]["value"] = np.array([RATE_HZ])
    params["POINT"]["LABELS"]["value"] = list(labels)
    params["POINT"]["UNITS"]["value"] = ["mm"]
    if descriptions is not None:
        params["POINT"]["DESCRIPTIONS"]["value"] = list(descriptions)
    data = np.ones((4, len(labels), n_frames))
    data[:3] = np.nan_to_num(points_mm, nan=0.0).transpose(2, 1, 0)
    residuals = np.where(np.isnan(points_mm).any(axis=2), -1.0, 0.0).T[None]
    c3d["data"]["points"] = data
    c3d["data"]["meta_points"] = {"residuals": residuals}
    c3d["header"]["points"]["first_frame"] = first_frame - 1
    if plate_channels is not None:
        params["ANALOG"]["RATE"]["value"] = np.array([RATE_HZ])
        params["ANALOG"]["LABELS"]["value"] = [f"F{k + 1}" for k in range(plate_channels)]
        params["ANALOG"]["SCALE"]["value"] = np.ones(plate_channels)
        params["ANALOG"]["OFFSET"]["value"] = np.zeros(plate_channels)
        params["ANALOG"]["UNITS"]["value"] = ["N"] * plate_channels
        c3d["data"]["analogs"] = np.zeros((1, plate_channels, n_frames))
        platform = params["FORCE_PLATFORM"]
        platform["USED"]["value"] = np.array([1])
        platform["TYPE"]["value"] = np.array([2])
        platform["ZERO"]["value"] = np.array([0, 0])
        platform["CHANNEL"]["value"] = np.arange(1, 7).reshape(6, 1)
        platform["CORNERS"]["value"] = 1000.0 * np.array(CORNERS_M[:1]).transpose(2, 1, 0)
        platform["ORIGIN"]["value"] = np.zeros((3, 1))
    for label, context, time_s in events:
        c3d.add_event([0.0, time_s], context, label)
    if events and flat_event_times:
        times = params["EVENT"]["TIMES"]["value"]
        params["EVENT"]["TIMES"]["value"] = np.asarray(times, dtype=float).T.ravel()
    c3d.write(str(path))
    return path


def walking_points_mm(n_markers: int, n_frames: int = N_FRAMES) -> np.ndarray:
    """(T, n, 3) markers [mm] 0.1 m apart at hip to foot height, walking forward at 1.2 m/s."""
    t = np.arange(n_frames) / RATE_HZ
    base = np.stack([np.zeros(n_markers), 100.0 * np.arange(n_markers), np.linspace(950, 50, n_markers)], 1)
    sway = np.stack([1200.0 * t, 0 * t, 10.0 * np.sin(2 * np.pi * t)], axis=1)
    return base[None] + sway[:, None, :]


def patch_int_parameter(path: Path, group: str, name: str, value: int) -> Path:
    """Overwrite the first element of the int16 parameter ``group:name`` in place (same length)."""
    data = bytearray(path.read_bytes())
    pos = (data[0] - 1) * 512 + 4
    ids: dict[str, int] = {}
    while True:
        n_name, gid = (
            abs(struct.unpack("b", data[pos : pos + 1])[0]),
            struct.unpack("b", data[pos + 1 : pos + 2])[0],
        )
        label = data[pos + 2 : pos + 2 + n_name].decode()
        offset = struct.unpack("<h", data[pos + 2 + n_name : pos + 4 + n_name])[0]
        if gid < 0:
            ids[label] = -gid
        elif label == name and ids.get(group) == gid:
            body = pos + 4 + n_name
            assert data[body] == 2, f"{group}:{name} is not int16"
            at = body + 2 + data[body + 1]
            data[at : at + 2] = struct.pack("<h", value)
            path.write_bytes(bytes(data))
            return path
        if offset == 0:
            raise KeyError(f"{group}:{name}")
        pos += 2 + n_name + offset
