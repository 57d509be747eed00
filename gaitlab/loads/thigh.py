"""Loaded right thigh: a mass strapped to the thigh."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

from gaitlab.body.anthropometry import Body, PointMass
from gaitlab.loads.base import Condition, LoadError

__all__ = ["ThighLoad"]


@dataclass(frozen=True)
class ThighLoad(Condition):
    """A mass on one thigh.

    Attributes:
        mass_kg: load [kg] (default 4).
        side: ``right`` (default) or ``left``.
        along: position along the thigh from hip (0) to knee (1) (default 0.5).
        forward_m: in front of the thigh's axis [m] (default 0.06: strapped on the front).
    """

    name: ClassVar[str] = "thigh"
    mass_kg: float = 4.0
    side: str = "right"
    along: float = 0.5
    forward_m: float = 0.06

    def __post_init__(self) -> None:
        if self.side not in ("right", "left"):
            raise LoadError(f"thigh load side must be 'right' or 'left', got {self.side!r}")
        if not 0 <= self.mass_kg <= 50:
            raise LoadError(f"thigh load must be in [0, 50] kg, got {self.mass_kg}")
        if not 0 <= self.along <= 1:
            raise LoadError(f"thigh load position 'along' must be in [0, 1], got {self.along}")

    def apply(self, body: Body) -> Body:
        link = f"thigh_{self.side[0]}"
        length = body.segments[link].length_m
        load = PointMass(link, self.mass_kg, (self.forward_m, -self.along * length), "thigh load")
        return replace(body, point_masses=(*body.point_masses, load))
