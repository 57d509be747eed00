"""A folder of trials to angles, cycles and torques, resumably, locally or on Dask (dynamics.trial → **batch**).

:func:`run_batch` finds the trials under a data folder (:func:`discover_trials`), runs each
through :mod:`gaitlab.dynamics.trial` (markers → angles → cycles → torques) in worker processes or on
a Dask cluster, and writes per trial ``<out>/<trial>/angles.csv``, ``torques.csv`` and
``cycles.json``, then ``done.json`` last. The run also writes ``manifest.json`` (inputs with
checksums, versions, parameters, times) and ``summary.csv`` (one row per trial: ok, failed or
skipped, and the error). Distance matrices of the gait cycles are optional
(:mod:`gaitlab.batch.matrix`). Layout, resumption and limits: ``docs/batch.md``.

Only the calling process writes into ``out_dir``: workers return the bytes of their files, and
every file goes to a temporary name first and then :func:`os.replace` onto its own. A rerun
skips a trial whose ``done.json`` matches its inputs' SHA-256, the parameters and the SHA-256
of each output file, and redoes every other trial from scratch, so a run killed at any moment
ends, after a rerun, byte-identical to an uninterrupted run.

One bad trial never stops the others: gaitlab errors become a failed row; a worker that dies in
native code (ezc3d crashes on some corrupted C3D files read without the layout check) or overruns ``trial_timeout_s`` is
replaced, the trials it may have held are retried one at a time, and the one that kills its
worker again is failed with :class:`WorkerCrashed` or :class:`TrialTimeout`.

The modules, in the order the data flows through them:

* :mod:`~gaitlab.batch.discovery`: the files of each trial (:func:`discover_trials`).
* :mod:`~gaitlab.batch.trial`: one trial to its files' bytes (:func:`compute_trial`,
  :func:`process_trial`, :class:`TrialParameters`), what a worker runs.
* :mod:`~gaitlab.batch.workers` and :mod:`~gaitlab.batch.cluster`: the executors, a local process
  pool with crash isolation and time limits, or a Dask cluster.
* :mod:`~gaitlab.batch.outputs`: a trial's folder, atomic writes and ``done.json``.
* :mod:`~gaitlab.batch.records`: ``summary.csv`` (:class:`TrialResult`, :class:`BatchSummary`)
  and ``manifest.json``; :mod:`~gaitlab.batch.progress`: the progress bar.
* :mod:`~gaitlab.batch.run`: :func:`run_batch`, which drives them all; the errors are in
  :mod:`gaitlab.errors` (BatchError, WorkerCrashed, TrialTimeout).
"""

from gaitlab.batch.discovery import TrialInputs, discover_trials, file_sha256
from gaitlab.batch.outputs import OUTPUT_FILES
from gaitlab.batch.progress import Progress as Progress  # private; the tests use it
from gaitlab.batch.records import BatchSummary, TrialResult
from gaitlab.batch.run import run_batch
from gaitlab.batch.trial import TrialOutcome, TrialParameters, compute_trial, process_trial
from gaitlab.errors import BatchError, TrialTimeout, WorkerCrashed

__all__ = [
    "OUTPUT_FILES",
    "BatchError",
    "BatchSummary",
    "TrialInputs",
    "TrialOutcome",
    "TrialParameters",
    "TrialResult",
    "TrialTimeout",
    "WorkerCrashed",
    "compute_trial",
    "discover_trials",
    "file_sha256",
    "process_trial",
    "run_batch",
]
