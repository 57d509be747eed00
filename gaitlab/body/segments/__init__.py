"""Anthropometric segment tables, one module per published source."""

from __future__ import annotations

from gaitlab.body.segments.base import SEGMENT_KINDS, SegmentRow, SegmentTable, combine_rows
from gaitlab.body.segments.deleva import DELEVA_FEMALE, DELEVA_MALE
from gaitlab.body.segments.paper import PAPER
from gaitlab.body.segments.winter import WINTER
from gaitlab.errors import AnthropometryError

__all__ = ["SEGMENT_KINDS", "TABLES", "SegmentRow", "SegmentTable", "combine_rows", "get_table"]

TABLES: dict[str, SegmentTable] = {t.name: t for t in (WINTER, DELEVA_MALE, DELEVA_FEMALE, PAPER)}


def get_table(table: str | SegmentTable) -> SegmentTable:
    """The table called ``table`` (``winter``, ``deleva-male``, ``deleva-female``, ``paper``)."""
    if isinstance(table, SegmentTable):
        return table
    try:
        return TABLES[table]
    except KeyError:
        raise AnthropometryError(
            f"unknown segment table {table!r}; valid tables are: {', '.join(TABLES)}"
        ) from None
