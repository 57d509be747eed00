"""Segment pitches and foot geometry from sagittal point pairs (joint centres → **pitches** → angles).

Shared by the two-sided (:mod:`~gaitlab.kinematics.sagittal`) and the one-sided
(:mod:`~gaitlab.kinematics.symmetry`) kinematics. Every function takes (..., 3) or (..., 2)
world points whose first and last coordinates are x (forward) and z (up) [m]; pitch is the
rotation about +y (``docs/conventions.md``).

>>> import numpy as np
>>> round(float(pitch_forward(np.array([0.0, 0, 0]), np.array([1.0, 0, -1]))), 4)  # toe down
0.7854
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["foot_geometry", "midstance_frames", "pitch_down", "pitch_forward", "pitch_up", "rotate"]


def _xz(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return d[..., 0], d[..., -1]


def pitch_down(top: np.ndarray, bottom: np.ndarray) -> np.ndarray:
    """Pitch of a hanging segment top → bottom [rad]: atan2(−dx, −dz)."""
    dx, dz = _xz(bottom - top)
    return np.arctan2(-dx, -dz)


def pitch_up(bottom: np.ndarray, top: np.ndarray) -> np.ndarray:
    """Pitch of an upright segment bottom → top [rad], forward lean positive: atan2(dx, dz)."""
    dx, dz = _xz(top - bottom)
    return np.arctan2(dx, dz)


def pitch_forward(back: np.ndarray, front: np.ndarray) -> np.ndarray:
    """Pitch of a forward-pointing vector, front down positive [rad]: atan2(−dz, dx)."""
    dx, dz = _xz(front - back)
    return np.arctan2(-dz, dx)


def rotate(pitch: np.ndarray, vec: ArrayLike) -> np.ndarray:
    """(T, 2) sagittal (x, z) vectors ``vec`` turned by ``pitch`` [rad] about +y.

    ``rotate(p, (1, 0))`` points forward and ``p`` down, so a forward vector of pitch 0 turned
    by p has :func:`pitch_forward` p.
    """
    c, s = np.cos(pitch), np.sin(pitch)
    vec = np.broadcast_to(vec, (*np.shape(pitch), 2))
    return np.stack([vec[..., 0] * c + vec[..., 1] * s, -vec[..., 0] * s + vec[..., 1] * c], axis=-1)


def midstance_frames(stance: np.ndarray, side: str) -> tuple[np.ndarray, bool]:
    """Frames 20–50 % into each complete stance run of ``side``; False when none is complete."""
    on = np.concatenate([[False], stance == side, [False]])
    starts = np.flatnonzero(~on[:-1] & on[1:])
    ends = np.flatnonzero(on[:-1] & ~on[1:])
    complete = [(a, b) for a, b in zip(starts, ends) if a > 0 and b < stance.shape[0]]
    runs = complete or list(zip(starts, ends))
    frames = [np.arange(a + int(0.2 * (b - a)), a + max(1, int(np.ceil(0.5 * (b - a))))) for a, b in runs]
    return (np.concatenate(frames) if frames else np.arange(0)), bool(complete)


def foot_geometry(p: Mapping[str, np.ndarray], s: str) -> dict[str, float]:
    """``foot_s`` (heel → toe length), ``foot_heel_s``, ``foot_toe_s``, ``ankle_height_s`` [m].

    The heel lies ``foot_heel`` behind and the toe ``foot_toe`` ahead of the ankle along the
    heel → toe line, the ankle ``ankle_height`` above that line, in the sagittal plane; means
    over the frames.
    """
    heel, toe, ankle = (np.asarray(p[f"{k}_{s}"])[..., [0, -1]] for k in ("heel", "toe", "ankle"))
    u = (toe - heel) / np.linalg.norm(toe - heel, axis=-1, keepdims=True)
    n = np.stack([-u[:, 1], u[:, 0]], axis=-1)  # u turned +90°: up for a forward foot
    return {
        f"foot_{s}": float(np.nanmean(np.linalg.norm(p[f"toe_{s}"] - p[f"heel_{s}"], axis=-1))),
        f"foot_heel_{s}": float(np.nanmean(np.sum((ankle - heel) * u, axis=-1))),
        f"foot_toe_{s}": float(np.nanmean(np.sum((toe - ankle) * u, axis=-1))),
        f"ankle_height_{s}": float(np.nanmean(np.sum((ankle - heel) * n, axis=-1))),
    }
