"""Distance matrices of many sequences, built block by block on disk (batch outputs → **matrix**).

For N sequences the (N, N) matrix is cut into blocks of ``block_size`` rows and columns. Each
block pair (i ≤ j) is one call of :func:`~gaitlab.distances.cdist_dtw` or
:func:`~gaitlab.distances.cdist_subspace` on the two blocks' members; its values go into a
NumPy memmap (``np.lib.format.open_memmap``, a ``.npy`` file) at (i, j) and, transposed, at
(j, i), so each symmetric pair is computed once. Memory is bounded by the sequences themselves
plus one block of values: no (N, N) array and no (N, N, T) array is ever held.

The build resumes: the matrix grows in ``<name>.partial.npy``, a block is marked done
(``<name>.blocks/<i>-<j>.done``) after its values are flushed to the file, and a rerun with
the same members and parameters computes only the blocks without a mark. When every block is
done the file is renamed to ``<name>.npy`` and ``<name>.json`` records how it was made.

>>> import numpy as np, tempfile, pathlib
>>> rng = np.random.default_rng(0)
>>> seqs = [rng.standard_normal((20 + k, 2)).cumsum(axis=0) for k in range(5)]
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = blockwise_matrix(seqs, pathlib.Path(tmp) / "d.npy", method="dtw", block_size=2, radius=5)
...     D = np.load(path)
>>> from gaitlab.distances import cdist_dtw
>>> bool(np.allclose(D, cdist_dtw(seqs, radius=5)))
True
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gaitlab.distances import as_sequence, cdist_dtw, cdist_subspace, fit_bases
from gaitlab.errors import MatrixError
from gaitlab.files import atomic_open, write_atomic
from gaitlab.kinematics.cycles import CYCLE_POINTS, normalised_cycles
from gaitlab.study.settings import ALL_METHODS, ARMA_ORDER, DTW_OPTIONS, SIGNALS

__all__ = [
    "CYCLE_DTW",
    "CYCLE_POINTS",
    "METHODS",
    "SIGNALS",
    "MatrixError",
    "block_ranges",
    "blockwise_matrix",
    "cycle_matrix",
    "cycle_sequences",
    "parse_spec",
]

#: Distances a matrix can hold: DTW, or a subspace-angle metric between fitted ARMA models.
METHODS = ALL_METHODS
#: DTW options of the cycle matrices: the study's (:data:`gaitlab.study.settings.DTW_OPTIONS`).
CYCLE_DTW: dict[str, Any] = DTW_OPTIONS
_DTW_OPTIONS = ("band", "radius", "max_slope", "local")


def parse_spec(spec: str) -> tuple[str, str]:
    """``"angles:dtw"`` → ``("angles", "dtw")``; the message lists the valid names."""
    signal, sep, method = str(spec).partition(":")
    if not sep or signal not in SIGNALS or method not in METHODS:
        raise MatrixError(
            f"matrix {spec!r}: expected 'signal:method' with signal in {', '.join(SIGNALS)} "
            f"and method in {', '.join(METHODS)}, e.g. 'angles:dtw'"
        )
    return signal, method


def block_ranges(n: int, block_size: int) -> list[tuple[int, int]]:
    """``(start, stop)`` of each block of ``range(n)``."""
    if block_size < 1:
        raise MatrixError(f"block_size must be >= 1, got {block_size}")
    return [(a, min(a + block_size, n)) for a in range(0, n, block_size)]


def _fingerprint(seqs: Sequence[np.ndarray], method: str, block_size: int, params: dict[str, Any]) -> str:
    digest = hashlib.sha256(json.dumps([method, block_size, sorted(params.items())], default=str).encode())
    for s in seqs:
        digest.update(np.asarray(s.shape, dtype=np.int64).tobytes())
        digest.update(s.tobytes())
    return digest.hexdigest()


def _block(
    items: Sequence[Any],
    rows: tuple[int, int],
    cols: tuple[int, int],
    method: str,
    params: dict[str, Any],
    n_jobs: int | None,
) -> np.ndarray:
    a = list(items[rows[0] : rows[1]])
    b = None if rows == cols else list(items[cols[0] : cols[1]])
    if method == "dtw":
        return cdist_dtw(a, b, n_jobs=n_jobs, **params)
    return cdist_subspace(a, b, metric=method)  # type: ignore[arg-type]


def blockwise_matrix(
    sequences: Sequence[Any],
    path: str | os.PathLike[str],
    *,
    method: str = "dtw",
    block_size: int = 256,
    n_jobs: int | None = None,
    progress: bool = False,
    order: int = ARMA_ORDER,
    **params: Any,
) -> Path:
    """The symmetric (N, N) distance matrix of ``sequences``, written to ``path`` (``.npy``).

    Args:
        sequences: N (T_i, d) arrays, time first.
        path: the ``.npy`` file; ``.partial.npy``, ``.blocks/`` and ``.json`` go beside it.
        method: ``dtw`` (``params``: ``band``, ``radius``, ``max_slope``, ``local``) or a
            subspace metric ``gap``, ``frobenius``, ``martin`` (each sequence fitted once by
            an ARMA model of ``order``).
        block_size: members per block; a block pair holds ``block_size**2`` values.
        n_jobs: DTW threads per block (default: all usable CPUs).
        progress: print one line per tenth of the blocks (stderr).

    Returns:
        ``path``, complete. An existing complete matrix of the same members and parameters is
        kept as it is.
    """
    if method not in METHODS:
        raise MatrixError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    allowed = _DTW_OPTIONS if method == "dtw" else ()
    unknown = sorted(set(params) - set(allowed))
    if unknown:
        raise MatrixError(
            f"unknown options {unknown} for method {method!r}; it takes {list(allowed) or 'order only'}"
        )
    path = Path(path)
    seqs = [as_sequence(s, f"sequence {k}") for k, s in enumerate(sequences)]
    n = len(seqs)
    if n == 0:
        raise MatrixError(f"{path.name}: a distance matrix needs at least one sequence, got none")
    ranges = block_ranges(n, block_size)
    params = dict(params) if method == "dtw" else {"order": order}
    key = _fingerprint(seqs, method, block_size, params)
    meta_path, partial, marks = (
        path.with_suffix(".json"),
        path.with_suffix(".partial.npy"),
        path.with_suffix(".blocks"),
    )
    if path.is_file() and meta_path.is_file():
        try:
            if json.loads(meta_path.read_text())["fingerprint"] == key:
                return path
        except (ValueError, KeyError):
            pass
    resume = (
        partial.is_file() and (marks / "fingerprint").is_file() and (marks / "fingerprint").read_text() == key
    )
    if not resume:
        shutil.rmtree(marks, ignore_errors=True)
        marks.mkdir(parents=True)
        np.lib.format.open_memmap(partial, mode="w+", dtype=np.float64, shape=(n, n)).flush()
        (marks / "fingerprint").write_text(key)
    items = seqs if method == "dtw" else fit_bases(seqs, order)
    matrix = np.lib.format.open_memmap(partial, mode="r+")
    pairs = [(bi, bj) for bi in range(len(ranges)) for bj in range(bi, len(ranges))]
    step = max(1, len(pairs) // 10)
    for count, (bi, bj) in enumerate(pairs, start=1):
        mark = marks / f"{bi}-{bj}.done"
        if not mark.exists():
            (r0, r1), (c0, c1) = ranges[bi], ranges[bj]
            values = _block(items, ranges[bi], ranges[bj], method, params, n_jobs)
            matrix[r0:r1, c0:c1] = values
            matrix[c0:c1, r0:r1] = values.T
            matrix.flush()  # the values are on disk before the mark says so
            mark.touch()
        if progress and (count % step == 0 or count == len(pairs)):
            print(f"matrix {path.name}: {count}/{len(pairs)} blocks", file=sys.stderr, flush=True)
    del matrix
    os.replace(partial, path)
    meta = {"fingerprint": key, "method": method, "parameters": params, "n": n, "block_size": block_size}
    write_atomic(meta_path, json.dumps(meta, indent=1, sort_keys=True, default=str) + "\n")
    shutil.rmtree(marks, ignore_errors=True)
    return path


def cycle_sequences(
    out_dir: str | os.PathLike[str], trials: Sequence[str], signal: str, points: int = CYCLE_POINTS
) -> tuple[list[dict[str, Any]], list[np.ndarray]]:
    """Every gait cycle of finished batch trials: members (trial, side, frames) and (points, 11) values.

    Each cycle is resampled to ``points`` samples from heel strike to heel strike
    (:func:`~gaitlab.kinematics.cycles.normalised_cycles`), so trials recorded at different
    rates compare. Angles are in radians, torques per body mass [N·m/kg].
    """
    from gaitlab.io.tables import read_table_csv

    out = Path(out_dir)
    members, seqs = [], []
    for trial in trials:
        record = json.loads((out / trial / "cycles.json").read_text(encoding="utf-8"))
        _, _, values = read_table_csv(out / trial / f"{signal}.csv")
        if signal == "torques":
            values = values / record["body"]["mass_kg"]
        cut = [
            (side, c["start_frame"], c["end_frame"])
            for side in ("right", "left")
            for c in record["cycles"][side]
        ]
        cycles = normalised_cycles(values, [(a, b) for _, a, b in cut], points)
        for (side, a, b), cycle in zip(cut, cycles):
            seqs.append(as_sequence(cycle, f"{signal} of {trial}, {side} cycle frames {a}-{b}"))
            members.append(
                {"trial": trial, "side": side, "start_frame": a, "end_frame": b, "frames": b - a + 1}
            )
    return members, seqs


def cycle_matrix(
    out_dir: str | os.PathLike[str],
    trials: Sequence[str],
    signal: str,
    method: str,
    *,
    block_size: int = 256,
    n_jobs: int | None = None,
    progress: bool = False,
) -> Path:
    """``<out>/matrices/<signal>_<method>.npy`` over the cycles of ``trials``, and its members CSV."""
    members, seqs = cycle_sequences(out_dir, trials, signal)
    if len(seqs) < 2:
        raise MatrixError(
            f"a {signal} distance matrix needs at least two gait cycles, the finished trials have {len(seqs)}"
        )
    folder = Path(out_dir) / "matrices"
    folder.mkdir(parents=True, exist_ok=True)
    stem = f"{signal}_{method}"
    with atomic_open(folder / f"{stem}.members.csv", newline="") as f:
        writer = csv.DictWriter(
            f, ["index", "trial", "side", "start_frame", "end_frame", "frames"], lineterminator="\n"
        )
        writer.writeheader()
        for k, m in enumerate(members):
            writer.writerow({"index": k, **m})
    options = CYCLE_DTW if method == "dtw" else {}
    return blockwise_matrix(
        seqs,
        folder / f"{stem}.npy",
        method=method,
        block_size=block_size,
        n_jobs=n_jobs,
        progress=progress,
        **options,
    )
