"""de Leva (1996) segment tables, male and female.

P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters", *Journal of
Biomechanics* 29(9):1223-1230, 1996, Table 4: mass [% body mass], longitudinal centre-of-mass
position [% segment length from the cranial/proximal endpoint], radius of gyration about the
transverse (mediolateral) axis [% segment length], and segment lengths [mm] of the reference
subjects (stature 1741 mm male, 1735 mm female), used here as fractions of stature.
Head and trunk are merged into the model's trunk, forearm and hand into forearm_hand.
"""

from __future__ import annotations

from gaitlab.body.segments.base import SegmentRow, SegmentTable, combine_rows

__all__ = ["DELEVA_FEMALE", "DELEVA_MALE"]

# Stature of the reference subjects [mm].
_STATURE = {"male": 1741.0, "female": 1735.0}
# name: (mass %, length mm, CoM % from cranial/proximal end, r_transverse %)
_TABLE4: dict[str, dict[str, tuple[float, float, float, float]]] = {
    "male": {
        "head": (6.94, 242.9, 59.76, 37.6),  # vertex to cervicale (C7)
        "trunk": (43.46, 603.3, 44.86, 30.6),  # cervicale to mid-hip joint centres
        "upper_arm": (2.71, 281.7, 57.72, 26.9),
        "forearm": (1.62, 268.9, 45.74, 26.5),
        "hand": (0.61, 86.2, 79.00, 51.3),  # wrist joint centre to 3rd metacarpale
        "thigh": (14.16, 422.2, 40.95, 32.9),
        "shank": (4.33, 434.0, 44.59, 24.9),
        "foot": (1.37, 258.1, 44.15, 24.5),  # heel to toe tip, CoM from the heel
    },
    "female": {
        "head": (6.68, 243.7, 58.94, 35.9),
        "trunk": (42.57, 614.8, 41.51, 33.9),
        "upper_arm": (2.55, 275.1, 57.54, 26.0),
        "forearm": (1.38, 264.3, 45.59, 25.7),
        "hand": (0.56, 78.0, 74.74, 45.4),
        "thigh": (14.78, 368.5, 36.12, 36.4),
        "shank": (4.81, 432.3, 44.16, 26.7),
        "foot": (1.29, 228.3, 40.14, 27.9),
    },
}
# de Leva gives no ankle height nor shoulder joint height: gaitlab takes them from Winter's
# Fig. 4.1 (0.039 H and 0.818 H) and places the ankle 20 % of the foot length ahead of the heel.
_ANKLE = 0.039
_SHOULDER_HEIGHT = 0.818
_HEEL_SHARE = 0.20


def _table(sex: str) -> SegmentTable:
    t = _TABLE4[sex]
    h = _STATURE[sex]

    def hanging(name: str) -> SegmentRow:
        mass, length, com, gyr = t[name]
        return SegmentRow(mass / 100, length / h, 0.0, -com / 100 * length / h, gyr / 100 * length / h)

    head_m, head_len, head_com, head_r = t["head"]
    trunk_m, trunk_len, trunk_com, trunk_r = t["trunk"]
    hip_height = _ANKLE + (t["shank"][1] + t["thigh"][1]) / h
    shoulder = _SHOULDER_HEIGHT - hip_height
    # Rows in the trunk frame (origin mid-hip, z up): the trunk's CoM lies trunk_com % of its
    # length below cervicale, the head's head_com % below the vertex.
    trunk = SegmentRow(
        trunk_m / 100, shoulder, 0.0, (1 - trunk_com / 100) * trunk_len / h, trunk_r / 100 * trunk_len / h
    )
    head = SegmentRow(
        head_m / 100, head_len / h, 0.0, (1 - head_com / 100) * head_len / h, head_r / 100 * head_len / h
    )
    trunk_head = combine_rows([(trunk, 0.0, 0.0), (head, 0.0, trunk_len / h)])

    forearm, hand = hanging("forearm"), hanging("hand")
    forearm_hand = combine_rows([(forearm, 0.0, 0.0), (hand, 0.0, -forearm.length)])

    foot_m, foot_len, foot_com, foot_r = t["foot"]
    heel = _HEEL_SHARE * foot_len / h
    foot = SegmentRow(
        foot_m / 100,
        foot_len / h,
        foot_com / 100 * foot_len / h - heel,  # on the heel-toe line, taken at the sole
        -_ANKLE,
        foot_r / 100 * foot_len / h,
    )
    return SegmentTable(
        name=f"deleva-{sex}",
        citation=f"de Leva 1996, J Biomech 29:1223, Table 4 ({sex})",
        rows={
            "trunk": trunk_head,
            "upper_arm": hanging("upper_arm"),
            "forearm_hand": forearm_hand,
            "thigh": hanging("thigh"),
            "shank": hanging("shank"),
            "foot": foot,
        },
        ankle_height=_ANKLE,
        heel=heel,
        toe=foot_len / h - heel,
        hip_half_width=0.191 / 4,
        shoulder_half_width=0.259 / 2,
        head_top=(trunk_len + head_len) / h,
    )


DELEVA_MALE = _table("male")
DELEVA_FEMALE = _table("female")
