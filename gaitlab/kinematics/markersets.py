"""Marker sets: which marker plays which anatomical role (recording → **marker set** → joint centres).

A :class:`MarkerSet` is a small frozen mapping from a *role* (``"RASI"``, ``"R_heel"``,
``"R_thigh_cluster"``, ...) to the marker name(s) a file uses for it. A point role with
several names means their centroid (``R_wrist`` = midpoint of the two styloid markers); a
``*_cluster`` role lists the markers of one rigid cluster. Roles a set does not list are
simply absent, and the joint-centre code falls back as ``docs/kinematics.md`` describes.

Roles (``S`` is ``R`` or ``L``): pelvis ``RASI``, ``LASI``, ``RPSI``, ``LPSI``, ``SACR``,
``pelvis_cluster``; ``trunk_top`` (a trunk marker above the hips, such as Winter's rib cage);
per side ``S_knee_lat``, ``S_knee_med``, ``S_ankle_lat``, ``S_ankle_med``, ``S_heel``,
``S_toe``, ``S_thigh_cluster``, ``S_shank_cluster``, ``S_foot_cluster``, ``S_shoulder``,
``S_elbow``, ``S_wrist``; joint centres already in the file ``S_HJC``, ``S_KJC``, ``S_AJC``.
A set that defines the heel of one side only is one-sided (2D data of one leg,
:mod:`~gaitlab.kinematics.symmetry`); a set with ``functional_centres`` finds the joint
centres its landmarks cannot give from its clusters (:mod:`~gaitlab.kinematics.functional`).

>>> from gaitlab.kinematics.markersets import MARKER_SETS
>>> MARKER_SETS["opensim-gait2354"].names("R_wrist")
('R.Wrist.Med', 'R.Wrist.Lat')
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import cast

import numpy as np

from gaitlab.errors import GaitlabError, MarkerNotFound
from gaitlab.io.recording import Recording

__all__ = ["MARKER_SETS", "ROLES", "MarkerSet", "detect_marker_set", "present_names"]

_SIDE_ROLES = (
    "HJC",
    "KJC",
    "AJC",
    "knee_lat",
    "knee_med",
    "ankle_lat",
    "ankle_med",
    "heel",
    "toe",
    "thigh_cluster",
    "shank_cluster",
    "foot_cluster",
    "shoulder",
    "elbow",
    "wrist",
)
#: Every role a marker set may define.
ROLES: tuple[str, ...] = ("RASI", "LASI", "RPSI", "LPSI", "SACR", "pelvis_cluster", "trunk_top") + tuple(
    f"{s}_{r}" for s in "RL" for r in _SIDE_ROLES
)


@dataclass(frozen=True)
class MarkerSet:
    """Role → marker names of one laboratory protocol.

    Attributes:
        name: short identifier (``"opensim-gait2354"``).
        roles: role → tuple of marker names (centroid for a point role, members for a
            ``*_cluster`` role); a lone name may be given as a string, and is stored as a
            1-tuple.
        description: where the set comes from, for reports.
        functional_centres: find the hip, knee and ankle centres that the landmarks cannot
            give from the adjacent clusters (SCoRE), the trunk pitch from the pelvis cluster
            and the foot from its cluster (``docs/kinematics.md``).
        substitutes: role → what stands in for an absent landmark
            (:mod:`~gaitlab.kinematics.landmarks`), reported in the kinematics' metadata.
    """

    name: str
    roles: Mapping[str, str | tuple[str, ...]]
    description: str = ""
    functional_centres: bool = False
    substitutes: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = sorted(set(self.roles) - set(ROLES))
        if unknown:
            raise GaitlabError(
                f"marker set {self.name!r} has unknown roles {', '.join(unknown)}; "
                f"valid roles are: {', '.join(ROLES)}"
            )
        roles = {r: (n,) if isinstance(n, str) else tuple(n) for r, n in self.roles.items()}
        object.__setattr__(self, "roles", MappingProxyType(roles))
        object.__setattr__(self, "substitutes", MappingProxyType(dict(self.substitutes)))

    @property
    def sides(self) -> tuple[str, ...]:
        """``("R", "L")``, or the one side (``("R",)``) of a one-sided set: those with a heel."""
        return tuple(S for S in "RL" if self.names(f"{S}_heel"))

    def names(self, role: str) -> tuple[str, ...]:
        """Marker names of ``role`` (empty when the set does not define it)."""
        return cast(tuple[str, ...], self.roles.get(role, ()))  # __post_init__ stored tuples

    def all_names(self) -> tuple[str, ...]:
        """Every marker name the set refers to, in role order, without repeats."""
        return tuple(dict.fromkeys(n for names in self.roles.values() for n in names))

    def has(self, recording: Recording, role: str) -> bool:
        """True when the set defines ``role`` and the recording has all of its markers, each
        seen in at least one frame (a label without samples counts as absent)."""
        names = self.names(role)
        return bool(names) and recording.has(*names) and all(_seen(recording, n) for n in names)

    def point(self, recording: Recording, role: str) -> np.ndarray:
        """(T, 3) position of a point role [m]: the centroid of its markers."""
        names = self.names(role)
        if not names:
            raise MarkerNotFound([f"<role {role}>"], recording.point_names, recording.source)
        recording.require(*names)
        return np.mean([recording.point(n) for n in names], axis=0)

    def cluster(self, recording: Recording, role: str) -> np.ndarray:
        """(T, k, 3) positions of the markers of a cluster role [m]."""
        names = self.names(role)
        recording.require(*names)
        return np.stack([recording.point(n) for n in names], axis=1)

    def require(self, recording: Recording, *roles: str, purpose: str = "") -> None:
        """Raise :class:`MarkerNotFound` naming the markers ``roles`` need that are absent."""
        missing = [n for r in roles for n in self.names(r) if n not in recording.point_names]
        undefined = [f"<role {r} not in set {self.name}>" for r in roles if not self.names(r)]
        if missing or undefined:
            where = f"{recording.source}" + (f" ({purpose})" if purpose else "")
            raise MarkerNotFound([*undefined, *missing], recording.point_names, where)

    def first_present(
        self, recording: Recording, options: Iterable[tuple[str, ...]], purpose: str
    ) -> tuple[str, ...]:
        """The first group of roles whose markers the recording all has.

        Raises:
            MarkerNotFound: none is complete (see :meth:`missing`).
        """
        options = list(options)
        for roles in options:
            if all(self.has(recording, r) for r in roles):
                return roles
        raise self.missing(recording, options, purpose)

    def missing(
        self, recording: Recording, options: Iterable[tuple[str, ...]], purpose: str
    ) -> MarkerNotFound:
        """The error for ``purpose`` needing one of ``options``: each listed by marker name
        (``R.PSIS + L.PSIS, or V.Sacral``), followed by the markers the file has."""
        options = list(options)
        # Options the set cannot express are left out, unless none can be.
        options = [o for o in options if all(self.names(r) for r in o)] or options
        described = [
            " + ".join(" + ".join(self.names(r)) or f"<{r} not in set {self.name}>" for r in roles)
            for roles in options
        ]
        described[1:] = [f"or {d}" for d in described[1:]]
        return MarkerNotFound(described, recording.point_names, f"{recording.source} ({purpose})")


def _seen(recording: Recording, name: str) -> bool:
    return bool(np.isfinite(recording.point(name)).any())


def present_names(recording: Recording) -> tuple[str, ...]:
    """The recording's labels that hold at least one finite sample, in file order."""
    seen = np.isfinite(recording.points_m).any(axis=(0, 2))
    return tuple(n for n, ok in zip(recording.point_names, seen) if ok)


def _sided(
    pattern: Mapping[str, str | tuple[str, ...]], sides: Mapping[str, str]
) -> dict[str, tuple[str, ...]]:
    """Expand ``{"heel": "{S}.Heel"}`` to ``{"R_heel": "R.Heel", "L_heel": "L.Heel"}``."""
    out: dict[str, tuple[str, ...]] = {}
    for side, letter in sides.items():
        for role, names in pattern.items():
            seq = (names,) if isinstance(names, str) else names
            out[f"{side}_{role}"] = tuple(n.format(S=letter) for n in seq)
    return out


_GAIT2354 = MarkerSet(
    "opensim-gait2354",
    {
        "RASI": "R.ASIS",
        "LASI": "L.ASIS",
        "SACR": "V.Sacral",
        **_sided(
            {
                "knee_lat": "{S}.Knee.Lat",
                "knee_med": "{S}.Knee.Med",
                "ankle_lat": "{S}.Ankle.Lat",
                "ankle_med": "{S}.Ankle.Med",
                "heel": "{S}.Heel",
                "toe": "{S}.Toe.Tip",
                "thigh_cluster": ("{S}.Thigh.Upper", "{S}.Thigh.Front", "{S}.Thigh.Rear"),
                "shank_cluster": ("{S}.Shank.Upper", "{S}.Shank.Front", "{S}.Shank.Rear"),
                "foot_cluster": ("{S}.Heel", "{S}.Midfoot.Sup", "{S}.Midfoot.Lat", "{S}.Toe.Tip"),
                "shoulder": "{S}.Acromium",
                "elbow": "{S}.Elbow",
                "wrist": ("{S}.Wrist.Med", "{S}.Wrist.Lat"),
            },
            {"R": "R", "L": "L"},
        ),
    },
    "OpenSim Gait2354 example (opensim-models Pipelines/Gait2354_Simbody); knee and ankle "
    "epicondyle/malleolus markers only in the static trial",
)

_BMC = MarkerSet(
    "bmc",
    {
        "RASI": "R.ASIS",
        "LASI": "L.ASIS",
        "RPSI": "R.PSIS",
        "LPSI": "L.PSIS",
        **_sided(
            {
                "knee_lat": "{S}.Knee",
                "knee_med": "{S}.Knee.Medial",
                "ankle_lat": "{S}.Ankle",
                "ankle_med": "{S}.Ankle.Medial",
                "heel": "{S}.Heel",
                "toe": "{S}.MT2",
                "shank_cluster": ("{S}.HF", "{S}.TT", "{S}.Ankle"),
            },
            {"R": "R", "L": "L"},
        ),
    },
    "BMClab (github.com/BMClab/BMC) lower-body set; the toe landmark is the 2nd metatarsal head",
)

_CGM = MarkerSet(
    "cgm-helen-hayes",
    {
        "RASI": "RASI",
        "LASI": "LASI",
        "RPSI": "RPSI",
        "LPSI": "LPSI",
        **_sided(
            {
                "KJC": "{S}KJC",
                "AJC": "{S}AJC",
                "knee_lat": "{S}KNE",
                "ankle_lat": "{S}ANK",
                "heel": "{S}HEE",
                "toe": "{S}TOE",
            },
            {"R": "R", "L": "L"},
        ),
    },
    "conventional gait model / Helen Hayes (Plug-in Gait style labels); KJC/AJC when the "
    "file carries the model's joint-centre points (kineticstoolkit walk.c3d does)",
)

_QUALISYS = MarkerSet(
    "qualisys-full-body",
    {
        "RASI": "R_IAS",
        "LASI": "L_IAS",
        "RPSI": "R_IPS",
        "LPSI": "L_IPS",
        **_sided(
            {
                "knee_lat": "{S}_FLE",
                "knee_med": "{S}_FME",
                "ankle_lat": "{S}_FAL",
                "ankle_med": "{S}_TAM",
                "heel": "{S}_FCC",
                "toe": ("{S}_FM1", "{S}_FM5"),
                "thigh_cluster": ("{S}_FTC", "{S}_WAND1", "{S}_FLE"),
                "shank_cluster": ("{S}_FAX", "{S}_TTC", "{S}_WAND2"),
                "shoulder": "{S}_SAJ",
                "elbow": ("{S}_HLE", "{S}_HME"),
                "wrist": ("{S}_RSP", "{S}_UHE"),
            },
            {"R": "R", "L": "L"},
        ),
    },
    "Qualisys full-body set of the C3D test suite (Qualisys.c3d); toe = midpoint of the 1st "
    "and 5th metatarsal heads",
)

_EB015 = MarkerSet(
    "c3d-eb015pr",
    {
        "pelvis_cluster": ("PV1", "PV2", "PV3", "pv4"),
        **_sided(
            {
                "heel": "{S}FT3",
                "toe": "{S}FT1",
                "thigh_cluster": ("{S}TH1", "{S}TH2", "{S}TH3", "{S}TH4"),
                "shank_cluster": ("{S}SK1", "{S}SK2", "{S}SK3", "{S}SK4"),
                "foot_cluster": ("{S}FT1", "{S}FT2", "{S}FT3"),
            },
            {"R": "R", "L": "L"},
        ),
    },
    "c3d.org walking sample Eb015pr.c3d: marker clusters only (4 pelvis, 4 thigh, 4 shank, 3 "
    "foot); hip, knee and ankle centres are functional (SCoRE), the trunk pitch is the pelvis "
    "cluster's, and the rear and front foot-cluster markers stand in for heel and toe for "
    "the gait events only",
    functional_centres=True,
)

_WINTER = MarkerSet(
    "winter-table-a1",
    {
        "trunk_top": "RIB CAGE",
        "R_HJC": "RIGHT HIP",
        "R_KJC": "RIGHT KNEE",
        "R_AJC": "RIGHT ANKLE",
        "R_heel": "RIGHT HEEL",
        "R_toe": "RIGHT TOE",
    },
    "Winter's sagittal marker table (Biomechanics and Motor Control of Human Movement, Table "
    "A.1): right side only (the left comes from bilateral symmetry); the hip marker (greater "
    "trochanter), knee and ankle markers stand in for the joint centres, the hip → rib cage "
    "line for the trunk",
)

#: The shipped marker sets by name.
MARKER_SETS: Mapping[str, MarkerSet] = MappingProxyType(
    {m.name: m for m in (_GAIT2354, _BMC, _CGM, _QUALISYS, _EB015, _WINTER)}
)

#: A set qualifies when the recording has the heel and toe markers of every side it defines.
_CORE = ("heel", "toe")


def _core_names(mset: MarkerSet) -> list[str]:
    return [n for S in "RL" if mset.names(f"{S}_heel") for r in _CORE for n in mset.names(f"{S}_{r}")]


def _score(mset: MarkerSet, names: Iterable[str]) -> float:
    present = set(names)
    wanted = mset.all_names()
    core = _core_names(mset)
    if not core or not all(n in present for n in core):
        return 0.0
    return sum(n in present for n in wanted) / len(wanted)


def detect_marker_set(recording: Recording, candidates: Mapping[str, MarkerSet] | None = None) -> MarkerSet:
    """The marker set of a recording: its roles found from the labels.

    With ``candidates`` given, only those sets are tried and the one whose markers the
    recording has most of wins. A set qualifies only when the recording has its heel and
    toe markers, with samples (of both sides, or of the one side a set such as Winter's
    defines); among those, the one with the largest fraction of its markers present wins.

    Without ``candidates``, a shipped set that qualifies gives its roles, and
    :func:`~gaitlab.kinematics.landmarks.resolve_landmarks` finds the others (and every role
    when no shipped set qualifies) from the synonym table, with its substitutes.

    Raises:
        MarkerNotFound: no set qualifies (``candidates`` given); lists the heel/toe markers
            of the closest set. :class:`~gaitlab.errors.LandmarksNotFound` (a subclass) when
            the labels give no usable foot.
    """
    if candidates is None:
        from gaitlab.kinematics.landmarks import resolve_marker_set

        return resolve_marker_set(recording)
    best = _best_of(recording, candidates)
    if best is not None:
        return best
    # Name the closest set by raw overlap so the message is useful.
    overlap = {name: sum(n in recording.point_names for n in m.all_names()) for name, m in candidates.items()}
    closest = candidates[max(overlap, key=lambda k: overlap[k])]
    missing = [n for n in _core_names(closest) if n not in recording.point_names]
    raise MarkerNotFound(
        missing,
        recording.point_names,
        f"{recording.source}: no known marker set matches (closest: {closest.name})",
    )


def _best_of(recording: Recording, candidates: Mapping[str, MarkerSet]) -> MarkerSet | None:
    present = present_names(recording)
    scores = {name: _score(m, present) for name, m in candidates.items()}
    best = max(scores, key=lambda k: scores[k])
    return candidates[best] if scores[best] > 0 else None


def best_shipped_set(recording: Recording) -> MarkerSet | None:
    """The shipped set that qualifies best, or None."""
    return _best_of(recording, MARKER_SETS)
