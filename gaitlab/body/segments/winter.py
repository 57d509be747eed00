"""Winter (2009) / Dempster (1955) segment table, gaitlab's default.

Mass fractions, centre-of-mass fractions and radii of gyration: D. A. Winter, *Biomechanics and
Motor Control of Human Movement*, 4th ed., Wiley 2009, Table 4.1 (after Dempster 1955). Segment
lengths as fractions of height: the same book, Fig. 4.1 (after Drillis & Contini 1966).
"""

from __future__ import annotations

from gaitlab.body.segments.base import SegmentRow, SegmentTable

__all__ = ["WINTER"]

# Drillis & Contini heights above the floor (Winter Fig. 4.1), fractions of height.
_SHOULDER = 0.818
_HIP = 0.530  # greater trochanter
_KNEE = 0.285
_ANKLE = 0.039
_UPPER_ARM = 0.186
_FOREARM = 0.146  # elbow to wrist
_FOOT_LENGTH = 0.152
# Not in the figure: gaitlab places the lateral malleolus above the point 20 % of the foot's
# length ahead of the heel, and metatarsal head II at 75 % (docs/anthropometry.md).
_HEEL = 0.20 * _FOOT_LENGTH
_MTH2 = 0.75 * _FOOT_LENGTH - _HEEL  # ahead of the ankle


def _limb(mass: float, length: float, com_prox: float, gyration: float) -> SegmentRow:
    """A segment hanging from its proximal joint (Table 4.1 fractions of segment length)."""
    return SegmentRow(mass, length, 0.0, -com_prox * length, gyration * length)


_trunk_length = _SHOULDER - _HIP
_foot_segment = (_MTH2**2 + _ANKLE**2) ** 0.5  # Dempster's foot: ankle to metatarsal head II

WINTER = SegmentTable(
    name="winter",
    citation="Winter 2009, Table 4.1 (Dempster 1955) and Fig. 4.1 (Drillis & Contini 1966)",
    rows={
        # Trunk-head-neck, greater trochanter to glenohumeral joint: 0.578 M, CoM 0.66 of the
        # length above the trochanter, radius of gyration 0.503 of the length.
        "trunk": SegmentRow(0.578, _trunk_length, 0.0, 0.66 * _trunk_length, 0.503 * _trunk_length),
        "upper_arm": _limb(0.028, _UPPER_ARM, 0.436, 0.322),
        # Forearm and hand, elbow axis to ulnar styloid: CoM 0.682, radius of gyration 0.468.
        "forearm_hand": _limb(0.022, _FOREARM, 0.682, 0.468),
        "thigh": _limb(0.100, _HIP - _KNEE, 0.433, 0.323),
        "shank": _limb(0.0465, _KNEE - _ANKLE, 0.433, 0.302),
        # Foot, lateral malleolus to metatarsal head II: CoM at 0.50, radius of gyration 0.475.
        "foot": SegmentRow(0.0145, _foot_segment, 0.5 * _MTH2, -0.5 * _ANKLE, 0.475 * _foot_segment),
    },
    ankle_height=_ANKLE,
    heel=_HEEL,
    toe=_FOOT_LENGTH - _HEEL,
    hip_half_width=0.191 / 4,  # hip joints sit about half the pelvis width (0.191 H) apart
    shoulder_half_width=0.259 / 2,
    head_top=1.0 - _HIP,
)
