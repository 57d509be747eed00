"""Dimensionless segment tables: the first layer of the data flow (segments → body → urdf → model).

A :class:`SegmentTable` holds, for each of the six segment kinds of the 11-link model, the mass
as a fraction of body mass and all lengths as fractions of body height, so that scaling by mass
and height (:func:`gaitlab.build_body`) is a multiplication. Positions are sagittal (x forward,
z up) in the segment's own frame at the upright reference pose, with the origin at the
segment's proximal joint (the hip for the trunk, the ankle for the foot).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

from gaitlab.errors import AnthropometryError

__all__ = ["SEGMENT_KINDS", "SegmentRow", "SegmentTable", "combine_rows"]

#: Segment kinds of the 11-link model; arms and legs exist once per side.
SEGMENT_KINDS: tuple[str, ...] = ("trunk", "upper_arm", "forearm_hand", "thigh", "shank", "foot")


@dataclass(frozen=True)
class SegmentRow:
    """One segment kind, dimensionless.

    Attributes:
        mass: segment mass / body mass [-].
        length: proximal-to-distal joint distance / height [-] (trunk: hip to shoulder;
            foot: unused, see :class:`SegmentTable` foot geometry).
        com_x: centre of mass forward of the proximal joint / height [-].
        com_z: centre of mass above the proximal joint / height [-] (negative for limbs, which
            hang down from their proximal joint).
        gyration: radius of gyration about the centre of mass for sagittal-plane rotation
            (mediolateral axis) / height [-].
    """

    mass: float
    length: float
    com_x: float
    com_z: float
    gyration: float


def combine_rows(parts: list[tuple[SegmentRow, float, float]]) -> SegmentRow:
    """Merge rigidly joined parts into one row.

    Args:
        parts: ``(row, dx, dz)`` per part, where ``(dx, dz)`` is the part's proximal joint in the
            combined segment's frame [fractions of height]. The first part's length is kept.

    Mass adds, the centre of mass is the mass-weighted mean and the inertia follows the
    parallel-axis theorem; being dimensionless, the result scales like any other row.
    """
    mass = sum(row.mass for row, _, _ in parts)
    cx = sum(row.mass * (dx + row.com_x) for row, dx, _ in parts) / mass
    cz = sum(row.mass * (dz + row.com_z) for row, _, dz in parts) / mass
    inertia = sum(
        row.mass * (row.gyration**2 + (dx + row.com_x - cx) ** 2 + (dz + row.com_z - cz) ** 2)
        for row, dx, dz in parts
    )
    return SegmentRow(mass, parts[0][0].length, cx, cz, (inertia / mass) ** 0.5)


@dataclass(frozen=True)
class SegmentTable:
    """A complete dimensionless body description for the 11-link sagittal model.

    Attributes:
        name: registry name (``winter``, ``deleva-male``, ``deleva-female``, ``paper``).
        citation: where the figures come from (details in ``docs/anthropometry.md``).
        rows: one :class:`SegmentRow` per kind in :data:`SEGMENT_KINDS`.
        ankle_height: ankle joint above the sole / height [-].
        heel: horizontal distance from the heel back to the ankle / height [-].
        toe: horizontal distance from the ankle to the toe tip / height [-].
        hip_half_width: lateral offset of each hip joint from the mid-line / height [-]
            (drawing only: lateral offsets do not enter sagittal dynamics).
        shoulder_half_width: lateral offset of each shoulder joint / height [-] (drawing only).
        head_top: top of the head above the hip / height [-] (drawing only).
    """

    name: str
    citation: str
    rows: Mapping[str, SegmentRow]
    ankle_height: float
    heel: float
    toe: float
    hip_half_width: float
    shoulder_half_width: float
    head_top: float
    notes: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        missing = [k for k in SEGMENT_KINDS if k not in self.rows]
        if missing:
            raise AnthropometryError(f"segment table {self.name!r} lacks rows: {', '.join(missing)}")
        object.__setattr__(self, "rows", MappingProxyType(dict(self.rows)))
        total = self.total_mass_fraction
        if abs(total - 1.0) > 2e-3:
            raise AnthropometryError(
                f"segment table {self.name!r}: mass fractions sum to {total:.4f}, expected 1"
            )

    @property
    def total_mass_fraction(self) -> float:
        """Sum of all 11 segments' mass fractions (1 up to table rounding)."""
        r = self.rows
        return r["trunk"].mass + 2 * sum(r[k].mass for k in SEGMENT_KINDS[1:])

    @property
    def foot_length(self) -> float:
        """Heel to toe tip / height [-]."""
        return self.heel + self.toe
