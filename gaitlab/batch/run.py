"""The batch driver, :func:`run_batch`: the top of :mod:`gaitlab.batch`, which drives the other modules.

It checks the parameters before any work, finds the trials (:mod:`~gaitlab.batch.discovery`),
skips those whose ``done.json`` matches (:mod:`~gaitlab.batch.outputs`), hands the rest to an
executor (this process, :mod:`~gaitlab.batch.workers` or :mod:`~gaitlab.batch.cluster`), commits
each outcome as it arrives, then writes ``summary.csv`` and ``manifest.json``
(:mod:`~gaitlab.batch.records`) and any distance matrices (:mod:`gaitlab.batch.matrix`).
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Literal

from gaitlab.batch import matrix
from gaitlab.batch.cluster import connect, import_distributed, run_dask
from gaitlab.batch.discovery import EXTENSIONS, discover_trials, file_sha256
from gaitlab.batch.outputs import commit, done_record, write_json
from gaitlab.batch.progress import Progress
from gaitlab.batch.records import BatchSummary, TrialResult, manifest_of, write_summary
from gaitlab.batch.trial import Job, TrialOutcome, TrialParameters, facts, process_trial
from gaitlab.batch.workers import run_local
from gaitlab.body.anthropometry import build_body
from gaitlab.errors import AnthropometryError, BatchError


def _printable(text: str) -> str:
    """``text`` without lone surrogates (labels of corrupted C3D files decode to them)."""
    return text.encode("utf-8", "backslashreplace").decode("utf-8")


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def _check_parameters(
    params: TrialParameters, workers: int, timeout_s: float | None, scheduler: str | None
) -> None:
    if params.mode not in ("auto", "grf", "study"):
        raise BatchError(f"mode must be 'auto', 'grf' or 'study', got {params.mode!r}")
    if not isinstance(workers, int) or workers < 0:
        raise BatchError(f"workers must be an integer >= 0 (0: in this process), got {workers!r}")
    if timeout_s is not None and not timeout_s > 0:
        raise BatchError(f"trial_timeout_s must be positive [s] or None, got {timeout_s!r}")
    if scheduler is not None:
        import_distributed(scheduler)
    try:
        build_body(
            params.mass_kg if params.mass_kg is not None else 70.0, params.height_m or 1.7, params.table
        )
    except AnthropometryError as exc:
        raise AnthropometryError(f"run_batch parameters: {exc}") from exc
    try:
        json.dumps(dict(params.reader_kwargs))
    except TypeError as exc:
        raise BatchError(f"reader_kwargs must be JSON values (they go into the manifest): {exc}") from exc


def run_batch(
    data_dir: str | os.PathLike[str],
    out_dir: str | os.PathLike[str],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    mode: Literal["auto", "grf", "study"] = "auto",
    progress: bool = True,
    mass_kg: float | None = None,
    height_m: float | None = None,
    table: str = "winter",
    max_gap: int = 10,
    trim: bool = False,
    reader_kwargs: Mapping[str, Any] | None = None,
    trial_timeout_s: float | None = 600.0,
    extensions: Sequence[str] = EXTENSIONS,
    matrices: Sequence[str] = (),
    matrix_block: int = 256,
) -> BatchSummary:
    """Angles, cycles and torques of every trial under ``data_dir``, written under ``out_dir``.

    Args:
        data_dir: folder of trials (searched recursively; :func:`discover_trials`).
        out_dir: output folder: ``<out_dir>/<trial>/`` per trial, ``manifest.json`` and
            ``summary.csv`` at the top. Rerunning into the same folder skips finished trials.
        workers: worker processes (0: in this process, without crash isolation or time limit).
        scheduler: address of a Dask scheduler (``tcp://host:8786``) to run the trials on
            instead; its workers must see ``data_dir`` at the same path.
        mode: ``auto`` (force-plate inverse dynamics when the trial has plates, else the
            study's top-down mode), ``grf`` or ``study``.
        progress: print a progress bar (stderr) and the summary table (stdout).
        mass_kg, height_m, table, max_gap, trim, reader_kwargs: see :class:`TrialParameters`.
        trial_timeout_s: fail a trial still running after this long [s]: its local worker is
            stopped; on Dask the task gives it up (its thread runs on in the worker).
        extensions: trial file extensions.
        matrices: distance matrices of the gait cycles, as ``"signal:method"``: signal
            ``angles`` or ``torques``, method ``dtw``, ``gap``, ``frobenius`` or ``martin``
            (:func:`gaitlab.batch.matrix.cycle_matrix`), written to ``<out_dir>/matrices/``.
        matrix_block: sequences per block of a matrix.

    Returns:
        A :class:`BatchSummary`; failed trials are in it, not raised.

    Raises:
        BatchError: bad parameters, no trials found, or Dask missing or unreachable.
        AnthropometryError: ``mass_kg``/``height_m``/``table`` out of range.
        MatrixError: a malformed ``matrices`` entry.
    """
    params = TrialParameters(mode, mass_kg, height_m, table, max_gap, trim, dict(reader_kwargs or {}))
    _check_parameters(params, workers, trial_timeout_s, scheduler)
    specs = [matrix.parse_spec(s) for s in matrices]
    base, out = Path(data_dir).resolve(), Path(out_dir).resolve()
    trials = discover_trials(base, out_dir=out, extensions=extensions)
    if not trials:
        raise BatchError(
            f"{data_dir}: no trials found (looked for {', '.join(extensions)} files, static trials excluded)"
        )
    started, fingerprint, bar = _now(), params.fingerprint(), Progress(len(trials), progress)
    results: dict[str, TrialResult] = {}
    checksums: dict[str, dict[str, str]] = {}
    todo: list[Job] = []
    for t in trials:
        try:
            checksums[t.name] = {role: file_sha256(base / rel) for role, rel in t.files().items()}
        except OSError as exc:
            results[t.name] = TrialResult(
                t.name, t.path, "failed", "FormatError", f"{t.path}: cannot read: {exc}"
            )
        else:
            record = done_record(out / t.name, checksums[t.name], fingerprint)
            if record is None:
                todo.append((t, params))
                continue
            results[t.name] = TrialResult(t.name, t.path, "skipped", **facts(record))
        bar.update(results[t.name].status)
    run_parameters: dict[str, Any] = {
        "workers": workers,
        "scheduler": scheduler,
        "trial_timeout_s": trial_timeout_s,
    }
    run_parameters.update(extensions=list(extensions), matrices=list(matrices), matrix_block=matrix_block)
    manifest = manifest_of(
        base, trials, checksums, {**params.as_dict(), **run_parameters}, fingerprint, started
    )
    by_name = {t.name: t for t in trials}

    def report(outcome: TrialOutcome) -> None:
        t = by_name[outcome.name]
        commit(out / t.name, outcome, checksums[t.name], fingerprint)
        status: Literal["ok", "failed"] = "ok" if outcome.ok else "failed"
        results[t.name] = TrialResult(
            t.name,
            t.path,
            status,
            outcome.error,
            _printable(outcome.message),
            seconds=outcome.seconds,
            **outcome.info,
        )
        bar.update(status)

    client = connect(scheduler) if scheduler is not None else None  # before the first file
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_json(out / "manifest.json", manifest)
        if client is not None:
            run_dask(client, str(base), todo, report, trial_timeout_s)
        elif workers == 0:
            for job in todo:
                report(process_trial(str(base), *job))
        else:
            run_local(str(base), todo, report, workers, trial_timeout_s)
    except BaseException:
        if out.is_dir():
            manifest["finished"], manifest["interrupted"] = _now(), True
            write_json(out / "manifest.json", manifest)
        raise
    finally:
        if client is not None:
            client.close()
        bar.close()
        ordered = tuple(results[t.name] for t in trials if t.name in results)
        if out.is_dir():
            write_summary(out / "summary.csv", ordered)
    finished = [r.trial for r in ordered if r.status != "failed"]
    built = {
        f"{signal}_{method}": matrix.cycle_matrix(
            out, finished, signal, method, block_size=matrix_block, n_jobs=None, progress=progress
        )
        for signal, method in specs
    }
    summary = BatchSummary(out, ordered, built, started, _now())
    manifest.update(
        finished=summary.finished,
        counts={s: summary.count(s) for s in ("ok", "skipped", "failed")},
        matrices={k: v.relative_to(out).as_posix() for k, v in built.items()},
    )
    write_json(out / "manifest.json", manifest)
    if progress:
        print(summary.table())
    return summary
