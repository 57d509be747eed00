"""The study's simplified table: Winter's masses, lengths and inertias, centres of mass at mid-length.

"Simulation and analysis of human walking motion" places each link's centre of mass at the
middle of the link. The foot's centre of mass goes to the middle of the heel-to-toe line at half
the ankle height.
"""

from __future__ import annotations

from dataclasses import replace

from gaitlab.body.segments.base import SegmentRow
from gaitlab.body.segments.winter import WINTER

__all__ = ["PAPER"]


def _mid(row: SegmentRow, up: bool = False) -> SegmentRow:
    return replace(row, com_x=0.0, com_z=(0.5 if up else -0.5) * row.length)


_w = WINTER.rows
PAPER = replace(
    WINTER,
    name="paper",
    citation="Winter 2009 Table 4.1 masses and inertias, centres of mass at mid-length (the study)",
    rows={
        "trunk": _mid(_w["trunk"], up=True),
        "upper_arm": _mid(_w["upper_arm"]),
        "forearm_hand": _mid(_w["forearm_hand"]),
        "thigh": _mid(_w["thigh"]),
        "shank": _mid(_w["shank"]),
        "foot": replace(_w["foot"], com_x=0.5 * (WINTER.toe - WINTER.heel), com_z=-0.5 * WINTER.ankle_height),
    },
)
