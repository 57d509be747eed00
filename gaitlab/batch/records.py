"""The run's records: the rows of ``summary.csv``, :class:`BatchSummary` and ``manifest.json`` (batch).

:func:`~gaitlab.batch.run_batch` keeps one :class:`TrialResult` per trial and returns them in a
:class:`BatchSummary`; they are written as ``summary.csv`` and, with the inputs' checksums and
sizes, the parameters, the versions and the times, as ``manifest.json`` at the top of the output
folder (both atomically, :mod:`~gaitlab.batch.outputs`).
"""

from __future__ import annotations

import csv
import io
import platform
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

import gaitlab
from gaitlab.batch.discovery import TrialInputs
from gaitlab.files import write_atomic


@dataclass(frozen=True)
class TrialResult:
    """One row of ``summary.csv``.

    Attributes:
        trial: output folder name; ``source`` the trial file (both relative).
        status: ``ok`` (done now), ``skipped`` (done by an earlier run) or ``failed``.
        error, message: the error class and message of a failed trial.
        frames, cycles_right, cycles_left, mode: of a finished trial.
        seconds: worker time of a trial run now [s].
    """

    trial: str
    source: str
    status: Literal["ok", "failed", "skipped"]
    error: str = ""
    message: str = ""
    frames: int | None = None
    cycles_right: int | None = None
    cycles_left: int | None = None
    mode: str = ""
    seconds: float = 0.0


_COLUMNS = (
    "trial",
    "source",
    "status",
    "error",
    "message",
    "frames",
    "cycles_right",
    "cycles_left",
    "mode",
    "seconds",
)


@dataclass(frozen=True)
class BatchSummary:
    """The outcome of :func:`run_batch`.

    Attributes:
        out_dir: the output folder.
        results: one :class:`TrialResult` per trial, sorted by trial file.
        matrices: name (``angles_dtw``) → path of each distance matrix (``.npy``).
        started, finished: UTC times (ISO 8601).
    """

    out_dir: Path
    results: tuple[TrialResult, ...]
    matrices: Mapping[str, Path] = field(default_factory=dict)
    started: str = ""
    finished: str = ""

    def count(self, status: str) -> int:
        return sum(r.status == status for r in self.results)

    @property
    def failed(self) -> tuple[TrialResult, ...]:
        return tuple(r for r in self.results if r.status == "failed")

    @property
    def exit_code(self) -> int:
        """0 when no trial failed, else 1 (for a command line)."""
        return 1 if self.failed else 0

    def table(self) -> str:
        """The summary as aligned text: one line per trial, then the counts."""
        width = max([5, *(len(r.trial) for r in self.results)])
        lines = [f"{'trial':<{width}}  {'status':<7}  {'frames':>6}  {'cycles R/L':>10}  error"]
        for r in self.results:
            cycles = f"{r.cycles_right}/{r.cycles_left}" if r.cycles_right is not None else ""
            error = f"{r.error}: {r.message}" if r.error else ""
            lines.append(f"{r.trial:<{width}}  {r.status:<7}  {r.frames or '':>6}  {cycles:>10}  {error}")
        lines.append(
            f"{len(self.results)} trials: {self.count('ok')} ok, {self.count('skipped')} skipped "
            f"(done before), {self.count('failed')} failed; outputs in {self.out_dir}"
        )
        return "\n".join(lines)


def write_summary(path: Path, results: Sequence[TrialResult]) -> None:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(_COLUMNS)
    for r in results:
        values = [getattr(r, c) for c in _COLUMNS]
        writer.writerow(["" if v is None else f"{v:.3f}" if isinstance(v, float) else v for v in values])
    write_atomic(path, buffer.getvalue().encode())


def _versions() -> dict[str, str]:
    out = {"gaitlab": gaitlab.__version__, "numpy": np.__version__, "python": platform.python_version()}
    for module in ("pinocchio", "ezc3d", "scipy"):
        try:
            out[module] = str(__import__(module).__version__)
        except (ImportError, AttributeError):
            out[module] = "not installed"
    return out


def _size(path: Path) -> int | None:
    try:
        return path.stat().st_size
    except OSError:
        return None


def manifest_of(
    base: Path,
    trials: Sequence[TrialInputs],
    checksums: Mapping[str, Mapping[str, str]],
    parameters: Mapping[str, Any],
    fingerprint: str,
    started: str,
) -> dict[str, Any]:
    """The run record: inputs with checksums and sizes, parameters, versions, times."""

    def entry(t: TrialInputs) -> dict[str, Any]:
        digests = checksums.get(t.name, {})
        files = {
            role: {"path": rel, "sha256": digests.get(role), "bytes": _size(base / rel)}
            for role, rel in t.files().items()
        }
        return {"trial": t.name, "kind": t.kind, "files": files}

    return {
        "data_dir": str(base),
        "parameters": dict(parameters),
        "parameters_sha256": fingerprint,
        "versions": _versions(),
        "started": started,
        "finished": None,
        "inputs": [entry(t) for t in trials],
    }
