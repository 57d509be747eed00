"""Regenerate the default body's URDFs in ``urdf/`` (or check them with ``--check``).

python scripts/generate_urdf.py           # rewrite urdf/*.urdf
python scripts/generate_urdf.py --check   # exit 1 if a committed file is stale
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from gaitlab.body.urdf import default_urdf_paths, write_default_urdfs

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare instead of writing")
    args = parser.parse_args()
    if not args.check:
        for stance, path in write_default_urdfs(URDF_DIR).items():
            print(f"wrote {path} ({stance} stance)")
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        fresh = write_default_urdfs(tmp)
        stale = [
            str(committed)
            for stance, committed in default_urdf_paths(URDF_DIR).items()
            if not committed.exists() or committed.read_text() != fresh[stance].read_text()
        ]
    if stale:
        print("stale URDF, rerun scripts/generate_urdf.py: " + ", ".join(stale), file=sys.stderr)
        return 1
    print("URDFs up to date")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
