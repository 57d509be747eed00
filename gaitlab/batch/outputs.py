"""A trial's output folder: atomic writes, and the ``done.json`` by which a rerun skips it (batch).

Only the calling process writes into ``out_dir``; workers return bytes (:mod:`~gaitlab.batch.trial`).
Every file goes to a temporary name first and then :func:`os.replace` onto its own, and
``done.json`` comes last, holding the SHA-256 of the inputs, the parameters' fingerprint and the
SHA-256 of each output: a trial folder without a matching one is redone from scratch, so a run
killed at any moment ends, after a rerun, byte-identical to an uninterrupted run.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gaitlab
from gaitlab.batch.discovery import file_sha256
from gaitlab.batch.trial import TrialOutcome
from gaitlab.files import is_temporary, write_atomic

#: The files of a finished trial folder; ``done.json`` is written after them.
OUTPUT_FILES = ("angles.csv", "torques.csv", "cycles.json")
_DONE = "done.json"


def write_json(path: Path, value: Any) -> None:
    """``value`` as indented, key-sorted JSON at ``path``, written atomically."""
    write_atomic(path, json.dumps(value, indent=1, sort_keys=True) + "\n")


def _clear(folder: Path) -> None:
    """Remove a trial's outputs and the temporary files a killed run left (not sub-folders)."""
    if folder.is_dir():
        for entry in folder.iterdir():
            stale = entry.name in (*OUTPUT_FILES, _DONE) or is_temporary(entry.name)
            if stale and entry.is_file():
                entry.unlink()


def done_record(folder: Path, inputs_sha: Mapping[str, str], fingerprint: str) -> dict[str, Any] | None:
    """The trial's ``cycles.json`` record when ``done.json`` matches inputs, parameters and outputs."""
    try:
        done = json.loads((folder / _DONE).read_text(encoding="utf-8"))
        valid = (
            done["inputs"] == dict(inputs_sha)
            and done["parameters_sha256"] == fingerprint
            and sorted(done["outputs"]) == sorted(OUTPUT_FILES)
            and all(file_sha256(folder / name) == digest for name, digest in done["outputs"].items())
        )
        return json.loads((folder / "cycles.json").read_text(encoding="utf-8")) if valid else None
    except (OSError, ValueError, KeyError, TypeError):
        return None


def commit(folder: Path, outcome: TrialOutcome, inputs_sha: Mapping[str, str], fingerprint: str) -> None:
    """A trial's files, then its ``done.json`` (no times, no absolute paths: reruns write the same)."""
    _clear(folder)
    if not outcome.ok:
        try:
            folder.rmdir()  # no folder for a failed trial (kept when it holds other trials' folders)
        except OSError:
            pass
        return
    folder.mkdir(parents=True, exist_ok=True)
    for name in OUTPUT_FILES:
        write_atomic(folder / name, outcome.files[name])
    outputs = {name: hashlib.sha256(outcome.files[name]).hexdigest() for name in OUTPUT_FILES}
    write_json(
        folder / _DONE,
        {
            "trial": outcome.name,
            "inputs": dict(inputs_sha),
            "parameters_sha256": fingerprint,
            "outputs": outputs,
            "gaitlab": gaitlab.__version__,
        },
    )
