"""Factories of small and broken recording files for the reader tests (all written into tmp_path)."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def write_trc(path: Path, points: np.ndarray, names: list[str], rate_hz: float, units: str) -> Path:
    """A TRC file of (T, n, 3) ``points`` in ``units``, laid out as OpenSim writes it."""
    n_frames, n_markers = points.shape[:2]
    lines = [
        f"PathFileType\t4\t(X/Y/Z)\t{path.name}",
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames",
        f"{rate_hz:.2f}\t{rate_hz:.2f}\t{n_frames}\t{n_markers}\t{units}\t{rate_hz:.2f}\t1\t{n_frames}",
        "Frame#\tTime\t" + "\t\t\t".join(names) + "\t\t\t",
        "\t\t" + "\t".join(f"{c}{i + 1}" for i in range(n_markers) for c in "XYZ") + "\t",
        "",
    ]
    for k in range(n_frames):
        values = "\t".join("" if np.isnan(v) else f"{v:.5f}" for v in points[k].ravel())
        lines.append(f"{k + 1}\t{k / rate_hz:.6f}\t{values}\t")
    path.write_text("\n".join(lines) + "\n")
    return path


def walker_points(n_frames: int = 30, scale: float = 1000.0) -> tuple[np.ndarray, list[str]]:
    """(T, 4, 3) pelvis, knee, ankle, toe of a body 1 m tall moving forward, times ``scale``."""
    t = np.arange(n_frames)[:, None] / n_frames
    base = np.array([[0.0, 0.0, 1.0], [0.05, 0.1, 0.5], [0.0, 0.1, 0.1], [0.2, 0.1, 0.02]])
    points = base[None] + np.stack([1.2 * t, 0 * t, 0.02 * np.sin(6.0 * t)], axis=2)
    return points * scale, ["PELVIS", "KNEE", "ANKLE", "TOE"]


def truncated_copy(source: Path, target: Path, fraction: float = 0.5) -> Path:
    """The first ``fraction`` of ``source``'s bytes."""
    data = source.read_bytes()
    target.write_bytes(data[: int(len(data) * fraction)])
    return target


def corrupted_copy(source: Path, target: Path, start: int, length: int, seed: int = 0) -> Path:
    """``source`` with ``length`` bytes from ``start`` replaced by seeded random bytes."""
    data = bytearray(source.read_bytes())
    data[start : start + length] = (
        np.random.default_rng(seed).integers(0, 256, length, dtype=np.uint8).tobytes()
    )
    target.write_bytes(bytes(data))
    return target


def inverted_copy(source: Path, target: Path, start: int, seed: int) -> Path:
    """``source`` with 32 seeded bytes in ``start`` .. ``start + 4096`` bit-inverted."""
    data = bytearray(source.read_bytes())
    for i in np.random.default_rng(seed).integers(start, start + 4096, 32):
        data[i] ^= 0xFF
    target.write_bytes(bytes(data))
    return target


def flipped_copy(source: Path, target: Path, start: int, count: int, seed: int) -> Path:
    """``source`` with ``count`` seeded bytes in ``start`` .. ``start + 4096`` XOR-ed with seeded values."""
    data = bytearray(source.read_bytes())
    rng = np.random.default_rng(seed)
    for i in rng.integers(start, start + 4096, count):
        data[i] ^= int(rng.integers(1, 256))
    target.write_bytes(bytes(data))
    return target


def drop_trc_column(source: Path, target: Path, column: int) -> Path:
    """``source`` with tab-separated field ``column`` removed from the coordinate and data lines."""
    lines = source.read_text().splitlines()
    out = lines[:4]
    for line in lines[4:]:
        fields = line.split("\t")
        if len(fields) > column:
            del fields[column]
        out.append("\t".join(fields))
    target.write_text("\n".join(out) + "\n")
    return target


def set_trc_units(source: Path, target: Path, units: str) -> Path:
    """``source`` with the ``Units`` field of header line 3 replaced (the numbers unchanged)."""
    lines = source.read_text().splitlines()
    keys = lines[1].split("\t")
    values = lines[2].split("\t")
    values[keys.index("Units")] = units
    lines[2] = "\t".join(values)
    target.write_text("\n".join(lines) + "\n")
    return target
