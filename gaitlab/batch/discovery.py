"""Which files make up each trial under a data folder: the first step of :mod:`gaitlab.batch`.

:func:`discover_trials` walks the data folder and pairs each trial file with its force file,
static trial and ``subject.json`` (:class:`TrialInputs`); nothing here reads a trial beyond a
CSV's first lines. :func:`file_sha256` is the checksum by which a rerun recognises unchanged
inputs and outputs (:mod:`~gaitlab.batch.outputs`).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from gaitlab.errors import BatchError

EXTENSIONS = (".c3d", ".trc", ".csv")
_FORCE_SUFFIXES = ("_grf.mot", ".forces", "_grf.forces")
SUBJECT = "subject.json"


@dataclass(frozen=True)
class TrialInputs:
    """The files of one trial, relative to the data folder (POSIX separators).

    Attributes:
        name: output folder under ``out_dir`` (the path without extension, e.g. ``bmc/walk1``).
        kind: ``"markers"`` (.c3d, .trc, positions .csv) or ``"angles"`` (a gaitlab angles table).
        path: the trial file.
        forces: same-stem force file (``X_grf.mot``, ``X.forces``), or None.
        static: the folder's standing trial (``*static*``), or None.
        subject: the nearest ``subject.json`` (``mass_kg``, ``height_m``) up to the data folder.
    """

    name: str
    kind: Literal["markers", "angles"]
    path: str
    forces: str | None = None
    static: str | None = None
    subject: str | None = None

    def files(self) -> dict[str, str]:
        """Role (``trial``, ``forces``, ``static``, ``subject``) → relative path, for those present."""
        roles = {"trial": self.path, "forces": self.forces, "static": self.static, "subject": self.subject}
        return {k: v for k, v in roles.items() if v is not None}


def _csv_kind(path: Path) -> Literal["markers", "angles", "torques"]:
    """A table with a ``stance`` column holds angles, or torques (``*torques.csv``, ``# units: N·m``)."""
    comments: dict[str, str] = {}
    try:
        with path.open(encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.startswith("#"):
                    key, _, value = line[1:].partition(":")
                    comments[key.strip()] = value.strip().replace(" ", "")
                elif line.strip():
                    if "stance" not in [c.strip() for c in line.split(",")]:
                        return "markers"
                    torques = path.stem.endswith("torques") or comments.get("units") in ("N·m", "Nm")
                    return "torques" if torques else "angles"
    except OSError:
        pass  # unreadable: the reader will say so, as a failed trial
    return "markers"


def _partners(path: Path, base: Path, statics: list[Path]) -> tuple[Path | None, Path | None, Path | None]:
    """Force file, static trial and ``subject.json`` of a marker file (see discover_trials)."""
    forces = next((f for s in _FORCE_SUFFIXES if (f := path.with_name(path.stem + s)).is_file()), None)
    same = [s for s in statics if s.suffix.lower() == path.suffix.lower()]
    shared = [len(os.path.commonprefix([s.stem.lower(), path.stem.lower()])) for s in same]
    static = same[shared.index(max(shared))] if same else None
    folders = [path.parent, *path.parent.parents]
    subject = next((d / SUBJECT for d in folders if d.is_relative_to(base) and (d / SUBJECT).is_file()), None)
    return forces, static, subject


def discover_trials(
    data_dir: str | os.PathLike[str],
    *,
    out_dir: str | os.PathLike[str] | None = None,
    extensions: Sequence[str] = EXTENSIONS,
) -> list[TrialInputs]:
    """The trials under ``data_dir``, sorted by path.

    A trial is a file with one of ``extensions`` whose name does not contain ``static``;
    hidden files and folders and ``out_dir`` are skipped. A ``.csv`` is a marker file unless it
    has a ``stance`` column: then it is an angles table (torque tables, ``*torques.csv`` or
    commented ``# units: N·m``, are skipped). Beside a trial ``X.ext`` the force file is the
    first of ``X_grf.mot``, ``X.forces``, ``X_grf.forces`` that exists; the static trial is the
    folder's ``*static*`` file of the same extension sharing the longest name prefix with
    ``X``; ``subject.json`` is the nearest one up to ``data_dir``. Two trials of one stem
    (``walk.trc``, ``walk.c3d``) get the folders ``walk_trc`` and ``walk_c3d``.

    Raises:
        BatchError: ``data_dir`` is not a folder.
    """
    base = Path(data_dir).resolve()
    if not base.is_dir():
        raise BatchError(f"{data_dir}: not a folder; expected the folder holding the trials")
    skip = Path(out_dir).resolve() if out_dir is not None else None
    exts = tuple(e.lower() for e in extensions)
    found: list[tuple[Path, Literal["markers", "angles"], list[Path]]] = []
    for root, dirs, names in os.walk(base):
        here = Path(root)
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and here / d != skip)
        paths = [here / n for n in sorted(names) if not n.startswith(".") and Path(n).suffix.lower() in exts]
        statics = [p for p in paths if "static" in p.stem.lower()]
        for path in paths:
            kind = _csv_kind(path) if path.suffix.lower() == ".csv" else "markers"
            if path not in statics and kind != "torques":
                found.append((path, kind, statics))
    stems = [p.relative_to(base).with_suffix("").as_posix() for p, _, _ in found]
    trials = []
    for (path, kind, statics), stem in zip(found, stems):
        name = f"{stem}_{path.suffix.lower()[1:]}" if stems.count(stem) > 1 else stem
        forces, static, subject = _partners(path, base, statics)
        if kind == "angles":
            forces = static = None
        rel = [p.relative_to(base).as_posix() if p else None for p in (path, forces, static, subject)]
        trials.append(TrialInputs(name, kind, *rel))  # type: ignore[arg-type]
    return sorted(trials, key=lambda t: t.path)


def file_sha256(path: str | os.PathLike[str]) -> str:
    """SHA-256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()
