"""Recordings: the one in-memory shape every file reader returns (readers → **recording** → kinematics).

A :class:`Recording` holds named 3D points (markers or joint centres) sampled at one rate, in
metres, in the laboratory's own axes as read; force platforms at their own rate; gait events;
and metadata (subject mass and height when the file has them, units found, lab-computed
variables). :func:`gaitlab.kinematics.axes.align` turns a recording into gaitlab's world axes
(x forward, z up).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal

import numpy as np

from gaitlab.arrays import frozen_copy
from gaitlab.errors import MarkerNotFound, ShapeError

__all__ = ["Event", "ForcePlate", "Recording"]


@dataclass(frozen=True)
class ForcePlate:
    """One force platform, in the recording's axes.

    Attributes:
        name: label (``"FP1"``, or the foot it is assigned to in the source file).
        time_s: (Tf,) sample times [s], usually a multiple of the marker rate.
        force_n: (Tf, 3) force the plate exerts **on the body** [N] (vertical component up).
        cop_m: (Tf, 3) centre of pressure [m]; NaN where the plate is unloaded.
        free_moment_nm: (Tf, 3) moment about the centre of pressure [N·m] (vertical in
            practice).
        corners_m: (4, 3) plate corners [m] when known, else None.
        foot: ``"right"``/``"left"`` when the file says which foot stands on it, else None.
    """

    name: str
    time_s: np.ndarray
    force_n: np.ndarray
    cop_m: np.ndarray
    free_moment_nm: np.ndarray
    corners_m: np.ndarray | None = None
    foot: Literal["right", "left"] | None = None

    def __post_init__(self) -> None:
        n = np.asarray(self.time_s).shape[0]
        for name in ("force_n", "cop_m", "free_moment_nm"):
            arr = np.asarray(getattr(self, name))
            if arr.shape != (n, 3):
                raise ShapeError(f"force plate {self.name!r} {name}", f"({n}, 3)", arr.shape)
            object.__setattr__(self, name, frozen_copy(arr, float))
        object.__setattr__(self, "time_s", frozen_copy(self.time_s, float))
        if self.corners_m is not None:
            object.__setattr__(self, "corners_m", frozen_copy(self.corners_m, float))

    @property
    def rate_hz(self) -> float:
        return float(1.0 / np.median(np.diff(self.time_s)))


@dataclass(frozen=True)
class Event:
    """A gait event: ``heel_strike`` or ``toe_off`` of one foot at a time [s]."""

    kind: Literal["heel_strike", "toe_off"]
    side: Literal["right", "left"]
    time_s: float
    source: str = "file"


@dataclass(frozen=True)
class Recording:
    """Named points over time plus force platforms, events and metadata.

    Attributes:
        source: file it came from (for error messages).
        time_s: (T,) sample times [s].
        point_names: names of the n points, in column order.
        points_m: (T, n, 3) positions [m], NaN where a point is not seen.
        force_plates: force platforms, possibly at another rate.
        events: gait events found in the file (or detected later).
        metadata: free-form: ``subject_mass_kg``, ``subject_height_m``, ``units``, ``axes``, ...
    """

    source: str
    time_s: np.ndarray
    point_names: tuple[str, ...]
    points_m: np.ndarray
    force_plates: tuple[ForcePlate, ...] = ()
    events: tuple[Event, ...] = ()
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        time = np.asarray(self.time_s, dtype=float)
        points = np.asarray(self.points_m, dtype=float)
        names = tuple(str(n) for n in self.point_names)
        if points.shape != (time.shape[0], len(names), 3):
            raise ShapeError("points", f"(T, n, 3) = ({time.shape[0]}, {len(names)}, 3)", points.shape)
        object.__setattr__(self, "point_names", names)
        object.__setattr__(self, "time_s", frozen_copy(time, float))
        object.__setattr__(self, "points_m", frozen_copy(points, float))
        object.__setattr__(self, "force_plates", tuple(self.force_plates))
        object.__setattr__(self, "events", tuple(self.events))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    @property
    def n_frames(self) -> int:
        return int(self.time_s.shape[0])

    @property
    def rate_hz(self) -> float:
        return float(1.0 / np.median(np.diff(self.time_s)))

    def has(self, *names: str) -> bool:
        return all(n in self.point_names for n in names)

    def require(self, *names: str) -> None:
        """Raise :class:`MarkerNotFound` listing the missing names and the available ones."""
        missing = [n for n in names if n not in self.point_names]
        if missing:
            raise MarkerNotFound(missing, self.point_names, self.source)

    def point(self, name: str) -> np.ndarray:
        """(T, 3) trajectory of one point [m]."""
        self.require(name)
        return self.points_m[:, self.point_names.index(name)]
