"""Dependencies point one way: the heavy libraries are imported only by the layers that own them."""

from __future__ import annotations

import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "gaitlab"

#: library -> the modules (paths under gaitlab/) allowed to import it
OWNERS = {
    "pinocchio": {
        "model.py", "dynamics.py", "forward.py", "contact.py", "measured.py",
        "tracking.py", "stepping.py", "fastloop.py",
    },
    "yourdfpy": {"urdf.py"},
    "meshcat": {"viewer/_base.py", "viewer/live.py"},
}  # fmt: skip


def _importers(library: str) -> set[str]:
    pattern = re.compile(rf"^\s*(import {library}\b|from {library}[\s.])", re.MULTILINE)
    return {p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py") if pattern.search(p.read_text())}


def test_heavy_libraries_stay_in_their_layers() -> None:
    for library, owners in OWNERS.items():
        outside = _importers(library) - owners
        assert not outside, f"{library} imported outside its layer by {sorted(outside)}"
        assert _importers(library), f"nothing imports {library}: the pattern is stale"
