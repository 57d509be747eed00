"""The errors of a batch run, under one root :class:`BatchError` (a :class:`~gaitlab.errors.GaitlabError`).

A trial's own gaitlab error (an unreadable file, a missing body mass) becomes a failed row of
``summary.csv`` and is never raised by :func:`~gaitlab.batch.run_batch`. These name what is the
batch's own doing: a run that cannot start, and a worker that died or overran its time limit
(the error names of such rows, from :mod:`~gaitlab.batch.workers` and :mod:`~gaitlab.batch.cluster`).
"""

from __future__ import annotations

from gaitlab.errors import GaitlabError


class BatchError(GaitlabError, RuntimeError):
    """A batch cannot start (folder, parameters, Dask missing or unreachable), or a worker died."""


class WorkerCrashed(BatchError):
    """The worker process running a trial died (a crash in native code, e.g. a C3D reader)."""


class TrialTimeout(BatchError):
    """A trial ran longer than ``trial_timeout_s``; its worker was stopped."""
