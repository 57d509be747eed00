"""A body: a segment table scaled to one person's mass and height (segments → **anthropometry** → chain).

:func:`build_body` multiplies the dimensionless :class:`~gaitlab.body.segments.SegmentTable` by body
mass and height. The result is a frozen :class:`Body`; edits (loads, a different ground pivot)
return a new one through :func:`dataclasses.replace`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

from gaitlab.body.segments import SegmentTable, get_table
from gaitlab.errors import AnthropometryError

__all__ = ["LINKS", "Body", "PointMass", "Segment", "build_body", "segment_kind", "with_segment_lengths"]

#: The 11 links. Limb links end in ``_r``/``_l``.
LINKS: tuple[str, ...] = (
    "trunk",
    "upper_arm_r",
    "forearm_hand_r",
    "upper_arm_l",
    "forearm_hand_l",
    "thigh_r",
    "shank_r",
    "foot_r",
    "thigh_l",
    "shank_l",
    "foot_l",
)

MIN_HEIGHT_M, MAX_HEIGHT_M = 0.5, 2.5
MAX_MASS_KG = 500.0


def segment_kind(link: str) -> str:
    """``thigh_r`` → ``thigh``; the table row a link is scaled from."""
    return link[:-2] if link.endswith(("_r", "_l")) else link


@dataclass(frozen=True)
class Segment:
    """One link in SI units, in its own frame at the upright reference pose.

    Attributes:
        mass_kg: mass [kg].
        length_m: proximal-to-distal joint distance [m].
        com_m: centre of mass ``(x forward, z up)`` relative to the proximal joint [m].
        inertia_kgm2: moment of inertia about the centre of mass, mediolateral axis [kg·m²].
    """

    mass_kg: float
    length_m: float
    com_m: tuple[float, float]
    inertia_kgm2: float


@dataclass(frozen=True)
class PointMass:
    """An added mass (backpack, thigh load) rigidly attached to a link.

    Attributes:
        link: one of :data:`LINKS`.
        mass_kg: added mass [kg].
        position_m: ``(x, z)`` in the link's frame (origin at its proximal joint) [m].
        label: what it is, for plots and metadata.
    """

    link: str
    mass_kg: float
    position_m: tuple[float, float]
    label: str = "load"


@dataclass(frozen=True)
class Body:
    """A person's 11-link sagittal body.

    Attributes:
        mass_kg: body mass without added loads [kg].
        height_m: stature [m].
        table: name of the segment table it was scaled from.
        segments: one :class:`Segment` per name in :data:`LINKS`.
        ankle_height_m: ankle joint above the sole [m].
        heel_m: heel back edge behind the ankle [m].
        toe_m: toe tip ahead of the ankle [m].
        ground_pivot_m: the ground joint's pivot, forward of the ankle [m] (negative: towards
            the heel).
        ground_pivot_height_m: the pivot's height above the sole [m]: ``ankle_height_m`` (the
            default of :func:`build_body`) puts it at the ankle's height, 0 on the sole.
        hip_half_width_m, shoulder_half_width_m: lateral joint offsets [m], drawing only.
        head_top_m: top of the head above the hip [m], drawing only.
        point_masses: added masses (loads), empty for the plain body.
    """

    mass_kg: float
    height_m: float
    table: str
    segments: Mapping[str, Segment]
    ankle_height_m: float
    heel_m: float
    toe_m: float
    ground_pivot_m: float
    hip_half_width_m: float
    shoulder_half_width_m: float
    head_top_m: float
    point_masses: tuple[PointMass, ...] = field(default=())
    ground_pivot_height_m: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", MappingProxyType(dict(self.segments)))
        for pm in self.point_masses:
            if pm.link not in LINKS:
                raise AnthropometryError(
                    f"point mass {pm.label!r} on unknown link {pm.link!r}; links are: {', '.join(LINKS)}"
                )
            if not pm.mass_kg >= 0:
                raise AnthropometryError(f"point mass {pm.label!r} has mass {pm.mass_kg} kg, expected >= 0")

    @property
    def total_mass_kg(self) -> float:
        """Segments plus added masses [kg]."""
        return sum(s.mass_kg for s in self.segments.values()) + sum(p.mass_kg for p in self.point_masses)

    @property
    def shoulder_height_m(self) -> float:
        """Shoulder joints above the hip joints [m]."""
        return self.segments["trunk"].length_m

    @property
    def leg_length_m(self) -> float:
        """Hip joint to the sole [m]."""
        s = self.segments
        return s["thigh_r"].length_m + s["shank_r"].length_m + self.ankle_height_m


def build_body(
    mass_kg: float,
    height_m: float,
    table: str | SegmentTable = "winter",
    *,
    ground_pivot: float | None = None,
    ground_pivot_height: float = 1.0,
) -> Body:
    """Scale a segment table to a person.

    Args:
        mass_kg: body mass [kg], in (0, 500].
        height_m: stature [m], in [0.5, 2.5].
        table: ``winter`` (default), ``deleva-male``, ``deleva-female``, ``paper`` or a table.
        ground_pivot: where the ground joint sits on the sole, as a fraction of the foot's length
            from the heel (0 = heel, 1 = toe tip). Default: below the ankle.
        ground_pivot_height: the pivot's height as a fraction of the ankle height: 1 at the
            ankle joint's height (default), 0 on the sole. The default keeps the light foot
            from forming a fast unstable mode between two joints (docs/conventions.md).

    Mass fractions are normalised to sum to exactly 1, so the model's total mass equals
    ``mass_kg`` (published tables sum to 1 within 1e-4).

    >>> body = build_body(75.0, 1.75)
    >>> round(body.total_mass_kg, 9)
    75.0
    """
    if not (0.0 < mass_kg <= MAX_MASS_KG):
        raise AnthropometryError(f"body mass must be in (0, {MAX_MASS_KG:g}] kg, got {mass_kg!r}")
    if not (MIN_HEIGHT_M <= height_m <= MAX_HEIGHT_M):
        raise AnthropometryError(
            f"body height must be in [{MIN_HEIGHT_M}, {MAX_HEIGHT_M}] m, got {height_m!r}"
        )
    t = get_table(table)
    norm = 1.0 / t.total_mass_fraction
    segments = {}
    for link in LINKS:
        row = t.rows[segment_kind(link)]
        segments[link] = Segment(
            mass_kg=row.mass * norm * mass_kg,
            length_m=row.length * height_m,
            com_m=(row.com_x * height_m, row.com_z * height_m),
            inertia_kgm2=row.mass * norm * mass_kg * (row.gyration * height_m) ** 2,
        )
    if ground_pivot is None:
        pivot = 0.0
    elif 0.0 <= ground_pivot <= 1.0:
        pivot = ground_pivot * t.foot_length * height_m - t.heel * height_m
    else:
        raise AnthropometryError(
            f"ground_pivot is a fraction of the foot length from heel (0) to toe (1), got {ground_pivot!r}"
        )
    if not 0.0 <= ground_pivot_height <= 1.0:
        raise AnthropometryError(
            f"ground_pivot_height is a fraction of the ankle height from sole (0) to ankle (1), got {ground_pivot_height!r}"
        )
    return Body(
        ground_pivot_height_m=ground_pivot_height * t.ankle_height * height_m,
        mass_kg=float(mass_kg),
        height_m=float(height_m),
        table=t.name,
        segments=segments,
        ankle_height_m=t.ankle_height * height_m,
        heel_m=t.heel * height_m,
        toe_m=t.toe * height_m,
        ground_pivot_m=pivot,
        hip_half_width_m=t.hip_half_width * height_m,
        shoulder_half_width_m=t.shoulder_half_width * height_m,
        head_top_m=t.head_top * height_m,
    )


def with_segment_lengths(
    body: Body,
    lengths_m: Mapping[str, float],
    *,
    ankle_height_m: float | None = None,
    heel_m: float | None = None,
    toe_m: float | None = None,
) -> Body:
    """A body personalised to measured segment lengths (as motion-capture scaling does).

    Each named link keeps its mass; its length, centre of mass and radius of gyration scale
    by measured / table length (so its inertia scales by the square). The foot's geometry is
    replaced where given, its inertial parameters scale with the toe distance.

    Args:
        lengths_m: link name (:data:`LINKS`) → joint-to-joint length [m]; links not named keep
            the table's length. ``foot_*`` entries are ignored (use ``toe_m``).
        ankle_height_m, heel_m, toe_m: measured foot geometry [m] (both feet).
    """
    segments = dict(body.segments)
    for link, length in lengths_m.items():
        if link not in LINKS:
            raise AnthropometryError(f"unknown link {link!r}; links are: {', '.join(LINKS)}")
        if segment_kind(link) == "foot":
            continue
        if not (0.02 <= length <= 1.5):
            raise AnthropometryError(f"measured length of {link} is {length!r} m, expected 0.02-1.5 m")
        seg = segments[link]
        ratio = length / seg.length_m
        segments[link] = Segment(
            seg.mass_kg,
            float(length),
            (seg.com_m[0] * ratio, seg.com_m[1] * ratio),
            seg.inertia_kgm2 * ratio**2,
        )
    if toe_m is not None:
        ratio = toe_m / body.toe_m
        for link in ("foot_r", "foot_l"):
            seg = segments[link]
            segments[link] = Segment(
                seg.mass_kg,
                seg.length_m * ratio,
                (seg.com_m[0] * ratio, seg.com_m[1] * ratio),
                seg.inertia_kgm2 * ratio**2,
            )
    return replace(
        body,
        segments=segments,
        ankle_height_m=body.ankle_height_m if ankle_height_m is None else float(ankle_height_m),
        heel_m=body.heel_m if heel_m is None else float(heel_m),
        toe_m=body.toe_m if toe_m is None else float(toe_m),
    )
