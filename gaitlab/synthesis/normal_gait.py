"""The built-in normal gait: a Fourier series per joint, fitted by gaitlab to real recordings.

The coefficients in ``gaitlab/data/normal_gait.json`` come from
``scripts/fit_normal_gait.py`` (provenance and fit residuals in ``docs/normal_gait.md``). The
curve is a fitted normative gait, not a measured trial, and its metadata says so. One stride
runs from right heel strike (phase 0) to the next right heel strike; the right foot is in
stance until the left heel strike, the left foot after it (double support is instantaneous).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any

import numpy as np

from gaitlab.errors import GaitlabError
from gaitlab.joints import BODY_JOINTS, JOINTS
from gaitlab.trajectory import Trajectory, from_trunk_pitch

__all__ = ["NormalGait", "load_normal_gait", "normal_gait"]


@dataclass(frozen=True)
class NormalGait:
    """Fourier coefficients of one stride [rad], phase φ ∈ [0, 1)."""

    name: str
    label: str
    stride_time_s: float
    left_heel_strike_phase: float
    coefficients: dict[str, tuple[float, np.ndarray, np.ndarray]]
    info: dict[str, Any]

    def evaluate(self, phase: np.ndarray, coordinate: str, derivative: int = 0) -> np.ndarray:
        """A coordinate (``trunk_pitch`` or a body joint) or its phase derivative at ``phase``."""
        mean, cos, sin = self.coefficients[coordinate]
        k = np.arange(1, cos.size + 1)
        w = 2 * np.pi * np.outer(np.asarray(phase, dtype=float), k)
        c, s = np.cos(w), np.sin(w)
        if derivative == 0:
            return mean + c @ cos + s @ sin
        f = (2 * np.pi * k) ** derivative
        # d^n/dφ^n cos = cos(w + nπ/2) etc.
        shift = derivative * np.pi / 2
        return (np.cos(w + shift) * f) @ cos + (np.sin(w + shift) * f) @ sin

    def evaluate_many(
        self, phase: np.ndarray, coordinates: tuple[str, ...], derivatives: tuple[int, ...] = (0,)
    ) -> list[np.ndarray]:
        """Per derivative order, (N, len(coordinates)) values or phase derivatives; one
        trigonometric table serves all coordinates and orders."""
        means = np.array([self.coefficients[c][0] for c in coordinates])
        cos = np.column_stack([self.coefficients[c][1] for c in coordinates])
        sin = np.column_stack([self.coefficients[c][2] for c in coordinates])
        k = np.arange(1, cos.shape[0] + 1)
        w = 2 * np.pi * np.outer(np.asarray(phase, dtype=float), k)
        c, s = np.cos(w), np.sin(w)
        out = []
        for d in derivatives:
            # d^n/dφ^n: cos(w) -> cos(w + nπ/2), sin(w) -> sin(w + nπ/2), a quarter turn each
            cd, sd = [(c, s), (-s, c), (-c, -s), (s, -c)][d % 4]
            f = (2 * np.pi * k) ** d
            values = (cd * f) @ cos + (sd * f) @ sin
            out.append(values + means if d == 0 else values)
        return out

    def stance_at(self, phase: np.ndarray) -> np.ndarray:
        frac = np.mod(phase, 1.0)
        return np.where(frac < self.left_heel_strike_phase, "right", "left")


@lru_cache(maxsize=1)
def load_normal_gait() -> NormalGait:
    """Read the packaged coefficients."""
    try:
        raw = json.loads(resources.files("gaitlab").joinpath("data/normal_gait.json").read_text())
        coefficients = {
            name: (float(c["mean"]), np.asarray(c["cos"], dtype=float), np.asarray(c["sin"], dtype=float))
            for name, c in raw["coordinates"].items()
        }
        gait = NormalGait(
            name=raw["name"],
            label=raw["label"],
            stride_time_s=float(raw["stride_time_s"]),
            left_heel_strike_phase=float(raw["left_heel_strike_phase"]),
            coefficients=coefficients,
            info={k: v for k, v in raw.items() if k != "coordinates"},
        )
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise GaitlabError(
            f"the packaged normal gait (gaitlab/data/normal_gait.json) is unreadable: {exc}"
        ) from exc
    missing = [n for n in ("trunk_pitch", *BODY_JOINTS) if n not in gait.coefficients]
    if missing:
        raise GaitlabError(f"the packaged normal gait lacks coordinates: {', '.join(missing)}")
    return gait


def normal_gait(strides: int = 1, rate_hz: float = 100.0, stride_time_s: float | None = None) -> Trajectory:
    """The built-in normal gait sampled at ``rate_hz`` for ``strides`` strides.

    Args:
        strides: number of strides (each right heel strike to right heel strike).
        rate_hz: sampling rate [Hz].
        stride_time_s: stride duration [s]; default the fitted subject's.

    The first and last samples are right heel strikes: ``strides`` strides span exactly
    ``strides * stride_time_s`` seconds in ``round(strides * stride_time_s * rate_hz) + 1``
    uniformly spaced frames, so the actual rate is within half a frame per stride of
    ``rate_hz``. The ``ground`` column is derived from the trunk pitch and the stance leg.
    """
    if strides < 1 or not rate_hz > 0:
        raise GaitlabError(f"need strides >= 1 and rate_hz > 0, got strides={strides}, rate_hz={rate_hz}")
    gait = load_normal_gait()
    period = gait.stride_time_s if stride_time_s is None else float(stride_time_s)
    if not period > 0:
        raise GaitlabError(f"stride_time_s must be positive, got {stride_time_s}")
    n = int(round(strides * period * rate_hz)) + 1
    time = np.linspace(0.0, strides * period, n)
    phase = time / period
    stance = gait.stance_at(phase)
    values = np.empty((n, len(JOINTS)))
    values[:, 0] = gait.evaluate(phase, "trunk_pitch")
    for k, name in enumerate(JOINTS[1:], start=1):
        values[:, k] = gait.evaluate(phase, name)
    angles = from_trunk_pitch(values, stance)
    meta = {
        "source": gait.name,
        "label": gait.label,
        "synthetic": False,
        "fitted": True,
        "stride_time_s": period,
        "left_heel_strike_phase": gait.left_heel_strike_phase,
    }
    return Trajectory(time, stance, angles, meta)
