"""Velocities and accelerations from sampled angles (trajectory → **differentiate** → dynamics).

Central finite differences (the study's method) after optional zero-lag smoothing:

* ``butterworth`` (default, 6 Hz): a low-pass Butterworth filter run forward and backward
  (``filtfilt``), its cut-off raised so that the *two-pass* response is −3 dB at the requested
  frequency (Winter 2009, §3.4.4.3: C = (2^(1/2) − 1)^(1/(2n)) for two passes of order n).
* ``savgol``: Savitzky–Golay polynomial fits, which return the derivatives directly.
* ``none``: differences of the raw samples.

Sampling must be uniform (within 0.1 %); resample irregular data first.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy import signal

from gaitlab.errors import TrajectoryError

__all__ = ["DEFAULT_SMOOTHING", "MIN_FRAMES", "Smoothing", "central_differences", "derivatives"]

#: Fewest frames the one-sided end formulas of :func:`central_differences` need.
MIN_FRAMES = 4


@dataclass(frozen=True)
class Smoothing:
    """How angles are smoothed before differentiation.

    Attributes:
        method: ``butterworth`` (default), ``savgol`` or ``none``.
        cutoff_hz: Butterworth cut-off of the two-pass response [Hz] (default 6 Hz, as in
            OpenSim's gait examples).
        order: Butterworth order of each pass (default 2: a 4th-order zero-lag filter).
        window: Savitzky–Golay window [frames], odd (default 11).
        polyorder: Savitzky–Golay polynomial order (default 3).
    """

    method: Literal["butterworth", "savgol", "none"] = "butterworth"
    cutoff_hz: float = 6.0
    order: int = 2
    window: int = 11
    polyorder: int = 3

    def __post_init__(self) -> None:
        if self.method not in ("butterworth", "savgol", "none"):
            raise TrajectoryError(
                f"smoothing method must be 'butterworth', 'savgol' or 'none', got {self.method!r}"
            )
        if self.method == "butterworth" and not (self.cutoff_hz > 0 and self.order >= 1):
            raise TrajectoryError(f"Butterworth needs cutoff_hz > 0 and order >= 1, got {self}")
        if self.method == "savgol" and (
            self.window % 2 == 0 or self.polyorder >= self.window or self.polyorder < 2
        ):
            raise TrajectoryError(
                f"Savitzky-Golay needs an odd window > polyorder >= 2, got window={self.window}, "
                f"polyorder={self.polyorder}"
            )


#: Butterworth 6 Hz, two passes of order 2.
DEFAULT_SMOOTHING = Smoothing()


def _uniform_step(time_s: np.ndarray) -> float:
    n = time_s.shape[0]
    if n < MIN_FRAMES:
        raise TrajectoryError(f"too few frames to differentiate: got {n}, need at least {MIN_FRAMES}")
    steps = np.diff(time_s)
    h = float(np.median(steps))
    off = np.abs(steps - h) > 1e-3 * h
    if off.any():
        k = int(np.flatnonzero(off)[0])
        raise TrajectoryError(
            f"sampling is not uniform: step {steps[k]:.6g} s between frames {k} and {k + 1}, "
            f"median step {h:.6g} s; resample the trajectory first"
        )
    return h


def central_differences(values: np.ndarray, step_s: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second derivatives of (T, d) uniform samples.

    Interior: (x[i+1] − x[i−1]) / 2h and (x[i+1] − 2x[i] + x[i−1]) / h². Ends: second-order
    one-sided formulas, so a quadratic is differentiated exactly everywhere.
    """
    x = np.asarray(values, dtype=float)
    h = step_s
    vel = np.empty_like(x)
    acc = np.empty_like(x)
    vel[1:-1] = (x[2:] - x[:-2]) / (2 * h)
    vel[0] = (-3 * x[0] + 4 * x[1] - x[2]) / (2 * h)
    vel[-1] = (3 * x[-1] - 4 * x[-2] + x[-3]) / (2 * h)
    acc[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / h**2
    acc[0] = (2 * x[0] - 5 * x[1] + 4 * x[2] - x[3]) / h**2
    acc[-1] = (2 * x[-1] - 5 * x[-2] + 4 * x[-3] - x[-4]) / h**2
    return vel, acc


def _butterworth(x: np.ndarray, h: float, s: Smoothing) -> np.ndarray:
    fs = 1.0 / h
    # Two passes square the magnitude response; widen the design so the product is −3 dB at
    # cutoff_hz, with the bilinear pre-warp done on the corrected analogue frequency.
    correction = (2 ** (1 / 2) - 1) ** (1 / (2 * s.order))
    warped = np.tan(np.pi * s.cutoff_hz / fs) / correction
    design_hz = np.arctan(warped) * fs / np.pi
    if not design_hz < 0.95 * 0.5 * fs:
        raise TrajectoryError(
            f"Butterworth cut-off {s.cutoff_hz:g} Hz is too close to the Nyquist frequency "
            f"{fs / 2:g} Hz of data sampled at {fs:g} Hz"
        )
    b, a = signal.butter(s.order, design_hz / (0.5 * fs))
    padlen = 3 * max(len(a), len(b))
    if x.shape[0] <= padlen:
        raise TrajectoryError(
            f"too few frames to filter: got {x.shape[0]}, Butterworth needs more than {padlen}; "
            "use smoothing 'none' for short sequences"
        )
    return signal.filtfilt(b, a, x, axis=0)


def derivatives(
    time_s: np.ndarray, values: np.ndarray, smoothing: Smoothing = DEFAULT_SMOOTHING
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Smoothed positions, velocities and accelerations of (T, d) samples at times (T,).

    Returns ``(x, dx/dt, d²x/dt²)`` in the units of ``values`` per second and per second².
    """
    time_s = np.asarray(time_s, dtype=float)
    x = np.asarray(values, dtype=float)
    h = _uniform_step(time_s)
    if smoothing.method == "savgol":
        if x.shape[0] < smoothing.window:
            raise TrajectoryError(
                f"too few frames for a Savitzky-Golay window of {smoothing.window}: got {x.shape[0]}"
            )
        kw = dict(
            window_length=smoothing.window, polyorder=smoothing.polyorder, delta=h, axis=0, mode="interp"
        )
        return (
            signal.savgol_filter(x, deriv=0, **kw),
            signal.savgol_filter(x, deriv=1, **kw),
            signal.savgol_filter(x, deriv=2, **kw),
        )
    if smoothing.method == "butterworth":
        x = _butterworth(x, h, smoothing)
    vel, acc = central_differences(x, h)
    return x, vel, acc
