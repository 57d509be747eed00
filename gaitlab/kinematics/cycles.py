"""Gait cycles: cut a trial at heel strikes and resample each cycle (events → **cycles** → features).

A cycle of one foot runs from its heel strike to its next heel strike. Frames are the samples
nearest the event times; a cycle includes both ends, so consecutive cycles share a frame.

>>> import numpy as np
>>> from gaitlab.io.recording import Event
>>> t = np.arange(0, 3.0, 0.01)
>>> strikes = [Event("heel_strike", "right", x) for x in (0.2, 1.3, 2.4)]
>>> cut_cycles(t, strikes, "right")
[(20, 130), (130, 240)]
>>> time_normalise(np.arange(11.0), n=3).ravel().tolist()
[0.0, 5.0, 10.0]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitlab.errors import ShapeError
from gaitlab.io.recording import Event
from gaitlab.joints import STANCES
from gaitlab.kinematics.events import EventError

__all__ = ["cut_cycles", "time_normalise"]


def cut_cycles(time_s: np.ndarray, events: Sequence[Event], side: str) -> list[tuple[int, int]]:
    """``(start_frame, end_frame)`` of each complete cycle of ``side``, in time order.

    Args:
        time_s: (T,) sample times [s].
        events: gait events; only heel strikes of ``side`` inside the sampled time count.
        side: ``"right"`` or ``"left"``.

    Returns:
        One pair per pair of successive heel strikes (empty with fewer than two).
    """
    if side not in STANCES:
        raise EventError(f"side must be 'right' or 'left', got {side!r}")
    t = np.asarray(time_s, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ShapeError("time", "(T,) with T >= 2", t.shape)
    half = 0.5 * float(np.median(np.diff(t)))
    strikes = sorted(
        e.time_s
        for e in events
        if e.kind == "heel_strike" and e.side == side and t[0] - half <= e.time_s <= t[-1] + half
    )
    frames = [int(np.argmin(np.abs(t - x))) for x in strikes]
    return [(a, b) for a, b in zip(frames[:-1], frames[1:]) if b > a]


def time_normalise(values: np.ndarray, n: int = 101) -> np.ndarray:
    """Resample one cycle to ``n`` points evenly spread from its first to its last frame.

    Args:
        values: (T,) or (T, d) samples of one cycle, uniformly sampled; T >= 2.
        n: number of output points (101 gives 0, 1, ..., 100 % of the cycle).

    Returns:
        (n, d) linearly interpolated values ((n, 1) for a 1-D input).
    """
    v = np.asarray(values, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    if v.ndim != 2 or v.shape[0] < 2:
        raise ShapeError("cycle values", "(T, d) with T >= 2", np.shape(values))
    if n < 2:
        raise ShapeError("normalised cycle", "n >= 2 points", (n,))
    src = np.linspace(0.0, 1.0, v.shape[0])
    dst = np.linspace(0.0, 1.0, n)
    return np.stack([np.interp(dst, src, v[:, j]) for j in range(v.shape[1])], axis=1)
