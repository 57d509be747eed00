"""Trials as tasks on a Dask cluster: the ``scheduler=`` path of :func:`~gaitlab.batch.run_batch`.

``distributed`` is imported only here, and only when a scheduler is given (``pip install
'gaitlab[dask]'``). The tasks run :func:`~gaitlab.batch.trial.process_trial` on workers that see
the data folder at the same path; a task that fails for the cluster's sake (a killed worker, a
lost connection) becomes a :class:`~gaitlab.batch.WorkerCrashed` row. ``trial_timeout_s``
applies from inside the task: the trial runs in a thread of the worker, and when it is still
running at the limit the task returns a :class:`~gaitlab.batch.TrialTimeout` row. A thread
cannot be stopped, so that trial's thread runs on in the worker until it returns (its result
is dropped); the batch goes on.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Iterable
from typing import Any

from gaitlab.batch.discovery import TrialInputs
from gaitlab.batch.trial import Job, Report, TrialOutcome, TrialParameters, process_trial
from gaitlab.errors import BatchError, TrialTimeout, WorkerCrashed


def import_distributed(scheduler: str) -> Any:
    """The ``distributed`` module, or a BatchError saying how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise BatchError(
            f"scheduler={scheduler!r} needs Dask distributed: pip install 'gaitlab[dask]' "
            "(or pip install 'dask[distributed]')"
        ) from exc
    return distributed


def connect(scheduler: str) -> Any:
    """A Dask client of the scheduler at ``scheduler``, or a BatchError."""
    distributed = import_distributed(scheduler)
    try:
        return distributed.Client(scheduler, set_as_default=False, timeout=30)
    except (OSError, TimeoutError) as exc:
        raise BatchError(f"cannot reach the Dask scheduler at {scheduler!r}: {exc}") from exc


def _process_within(
    data_dir: str, inputs: TrialInputs, params: TrialParameters, timeout_s: float | None
) -> TrialOutcome:
    """:func:`process_trial`, or a TrialTimeout outcome when it runs past ``timeout_s`` [s]."""
    if timeout_s is None:
        return process_trial(data_dir, inputs, params)
    done: list[TrialOutcome] = []
    worker = threading.Thread(
        target=lambda: done.append(process_trial(data_dir, inputs, params)),
        name=f"gaitlab-trial-{inputs.name}",
        daemon=True,
    )
    worker.start()
    worker.join(timeout_s)
    if done:
        return done[0]
    exc = TrialTimeout(
        f"{inputs.path}: still running after {timeout_s:g} s (trial_timeout_s); its Dask task "
        "was given up (the trial's thread runs on in the worker)"
    )
    return TrialOutcome(inputs.name, False, error=type(exc).__name__, message=str(exc), seconds=timeout_s)


def run_dask(
    client: Any, data_dir: str, jobs: Iterable[Job], report: Report, timeout_s: float | None = None
) -> None:
    from distributed import as_completed

    futures = {
        client.submit(
            _process_within,
            data_dir,
            inputs,
            params,
            timeout_s,
            key=f"gaitlab-trial-{k}-{time.time_ns()}",
            pure=False,
        ): inputs
        for k, (inputs, params) in enumerate(jobs)
    }
    for future in as_completed(futures, loop=client.loop):
        inputs = futures[future]
        try:
            report(future.result())
        except Exception as exc:  # noqa: BLE001 - KilledWorker, lost connections, ...
            crash = WorkerCrashed(f"{inputs.path}: the Dask task failed ({type(exc).__name__}: {exc})")
            report(TrialOutcome(inputs.name, False, error=type(crash).__name__, message=str(crash)))
