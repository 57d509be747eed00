"""Trials on a local process pool, where one bad trial never stops the others (trial → **workers** → run).

Workers come from a forkserver that has preloaded :mod:`gaitlab.batch` (spawn where there is
none) and run :func:`_guarded`, whose watchdog ends a worker that overruns ``trial_timeout_s``.
A worker that dies in native code, or that its watchdog ends, breaks its pool: the trials it
may have held are retried one at a time, and the one that breaks its pool again fails with
:class:`~gaitlab.batch.WorkerCrashed` or :class:`~gaitlab.batch.TrialTimeout`. :func:`_guarded`
is sent to the workers by reference, so it stays a module-level function here.
"""

from __future__ import annotations

import faulthandler
import multiprocessing
import os
import time
from collections import deque
from collections.abc import Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from gaitlab.batch.discovery import TrialInputs
from gaitlab.batch.trial import Job, Report, TrialOutcome, TrialParameters, process_trial
from gaitlab.errors import BatchError, TrialTimeout, WorkerCrashed


def _guarded(
    data_dir: str, inputs: TrialInputs, params: TrialParameters, timeout_s: float | None
) -> TrialOutcome:
    """:func:`process_trial` in a worker process, which ends itself if it overruns ``timeout_s``.

    faulthandler's watchdog is a C thread: it fires even while a reader is stuck in native
    code, where a Python-level alarm would wait for the call to return.
    """
    if timeout_s is None:
        return process_trial(data_dir, inputs, params)
    with open(os.devnull, "w") as sink:
        faulthandler.dump_traceback_later(timeout_s, exit=True, file=sink)
        try:
            return process_trial(data_dir, inputs, params)
        finally:
            faulthandler.cancel_dump_traceback_later()


def _mp_context() -> Any:
    """forkserver where there is one: cheap workers that inherit no threads from the caller."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["gaitlab.batch"])
    return ctx


def _died(inputs: TrialInputs, seconds: float, timeout_s: float | None) -> TrialOutcome:
    if timeout_s is not None and seconds >= timeout_s:
        exc: BatchError = TrialTimeout(
            f"{inputs.path}: still running after {timeout_s:g} s (trial_timeout_s); its worker was stopped"
        )
    else:
        exc = WorkerCrashed(
            f"{inputs.path}: the worker process died after {seconds:.2f} s (a crash in native code, "
            "e.g. the C3D reader on a corrupted file); the other trials were not affected"
        )
    return TrialOutcome(inputs.name, False, error=type(exc).__name__, message=str(exc), seconds=seconds)


def _run_alone(ctx: Any, data_dir: str, job: Job, timeout_s: float | None) -> TrialOutcome:
    """One trial in a fresh one-worker pool: if this pool breaks, this trial broke it."""
    t0 = time.monotonic()
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:
        try:
            return pool.submit(_guarded, data_dir, *job, timeout_s).result()
        except BrokenProcessPool:
            return _died(job[0], time.monotonic() - t0, timeout_s)


def run_local(
    data_dir: str, jobs: Iterable[Job], report: Report, workers: int, timeout_s: float | None
) -> None:
    """Trials on ``workers`` processes, at most one in flight per worker.

    A worker that dies breaks the pool, and every trial in flight fails with BrokenProcessPool:
    those (at most ``workers``) are retried one at a time, the rest go on in a new pool.
    """
    ctx = _mp_context()
    pending: deque[Job] = deque(jobs)
    suspects: deque[Job] = deque()
    while pending or suspects:
        while suspects:
            report(_run_alone(ctx, data_dir, suspects.popleft(), timeout_s))
        if not pending:
            return
        with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            running: dict[Any, Job] = {}
            while (pending or running) and not suspects:
                while pending and len(running) < workers:
                    job = pending.popleft()
                    running[pool.submit(_guarded, data_dir, *job, timeout_s)] = job
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    job = running.pop(future)
                    try:
                        report(future.result())
                    except BrokenProcessPool:
                        suspects.append(job)
                if suspects:
                    suspects.extend(running.values())
                    running.clear()
