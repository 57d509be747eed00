"""Throughput of batch runs and of blockwise distance matrices, with a projection to N = 10 000.

(a) Trials: the real trials of the data folder that the pipeline accepts (opensim-gait2354
    walk1 with its forces and static trial, bmc walk1 and walk2 with their forces,
    kineticstoolkit walk.c3d and Qualisys.c3d), linked ``--copies`` times into a temporary
    folder, run by :func:`gaitlab.batch.run_batch` into a fresh output folder with
    workers = 0 (in this process: the baseline), 1 and 2. Trials/s is over the whole call
    (discovery, checksums, worker start, writing, manifest).
(b) Matrices: ``N`` seeded random walks (91-111 frames, 11 channels) through
    :func:`gaitlab.batch.matrix.blockwise_matrix` (blocks of ``--block``), DTW (Sakoe-Chiba
    radius 10, the study's) and the gap metric (order-8 models, fitted once per sequence).
    The baseline is one :func:`~gaitlab.distances.cdist_dtw` / ``cdist_subspace`` call on the
    whole set. Pairs/s counts N (N - 1) / 2 pairs. Memory peaks are tracemalloc's (Python and
    NumPy allocations; the memmap's pages are the kernel's, not counted) in a second run.
(c) Projection to N = 10 000 from the largest N measured: pair time scales as N², model
    fitting as N. The blockwise peak is the sequences (N x 101 x 11 doubles, held by the
    caller) plus the traced working memory: one block pair for DTW (independent of N), and
    for the gap metric also the N fitted models (scaled with N). The matrix file is N² x 8
    bytes; a single full cdist call's peak scales as N².

    python benchmarks/bench_batch.py --data <data dir> [--copies 6] [--sizes 100 1000]
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

from gaitlab.batch import run_batch
from gaitlab.batch.matrix import blockwise_matrix
from gaitlab.distances import cdist_dtw, cdist_subspace
from gaitlab.distances.cdist import fit_bases

TRIALS = {
    "opensim-gait2354/subject01_walk1.trc": (
        "opensim-gait2354/subject01_walk1_grf.mot",
        "opensim-gait2354/subject01_static.trc",
    ),
    "bmc/walk1.trc": ("bmc/walk1.forces",),
    "bmc/walk2.trc": ("bmc/walk2.forces",),
    "kineticstoolkit/walk.c3d": (),
    "kineticstoolkit/Qualisys.c3d": (),
}
DTW = {"band": "sakoe_chiba", "radius": 10.0}
PROJECT_N = 10_000


def link_trials(data: Path, target: Path, copies: int) -> int:
    for k in range(copies):
        for trial, partners in TRIALS.items():
            for rel in (trial, *partners):
                link = target / f"copy{k}" / rel
                link.parent.mkdir(parents=True, exist_ok=True)
                link.symlink_to(data / rel)
    return copies * len(TRIALS)


def bench_trials(data: Path, copies: int) -> None:
    with tempfile.TemporaryDirectory(prefix="gaitlab-bench-") as tmp:
        n = link_trials(data, Path(tmp) / "data", copies)
        print(f"(a) {n} trials ({len(TRIALS)} real trials x {copies} copies)")
        print(f"    {'workers':>7} {'seconds':>8} {'trials/s':>9} {'vs 0':>6} {'vs 1':>6}  status")
        rates: dict[int, float] = {}
        for workers in (0, 1, 2):
            t0 = time.perf_counter()
            summary = run_batch(Path(tmp) / "data", Path(tmp) / f"out{workers}", workers=workers, mass_kg=70.0, progress=False)  # fmt: skip
            seconds = time.perf_counter() - t0
            rates[workers] = n / seconds
            vs1 = f"{rates[workers] / rates[1]:5.2f}x" if 1 in rates else "     -"
            print(
                f"    {workers:>7} {seconds:8.2f} {rates[workers]:9.2f} {rates[workers] / rates[0]:5.2f}x {vs1}  "
                f"{summary.count('ok')} ok, {summary.count('failed')} failed"
            )
        tracemalloc.start()
        run_batch(Path(tmp) / "data", Path(tmp) / "traced", workers=0, mass_kg=70.0, progress=False)
        peak = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    self_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"    memory: tracemalloc peak of the workers=0 run {peak:.0f} MB (one trial at a time, so about")
    print(
        f"    what one worker needs); peak RSS of this process so far {self_mb:.0f} MB (interpreter, Pinocchio, ...)"
    )


def walks(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.standard_normal((int(rng.integers(91, 112)), 11)).cumsum(axis=0) * 0.1 for _ in range(n)]


def timed(fn: Callable[[], object]) -> tuple[float, float]:
    """Wall time [s] of one call, then the tracemalloc peak [MB] of a second call."""
    t0 = time.perf_counter()
    fn()
    seconds = time.perf_counter() - t0
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    return seconds, peak


def bench_matrices(sizes: list[int], block: int) -> None:
    print(f"(b) distance matrices, blocks of {block}, all CPUs' threads for DTW")
    print(
        f"    {'method':<6} {'N':>6} {'pairs':>9} {'way':<9} {'seconds':>8} {'pairs/s':>9} {'vs full':>7} {'peak MB':>8}"
    )
    last: dict[str, tuple[int, float, float, float]] = {}
    with tempfile.TemporaryDirectory(prefix="gaitlab-bench-") as tmp:
        for n in sizes:
            seqs = walks(n)
            pairs = n * (n - 1) // 2
            seq_mb = sum(s.nbytes for s in seqs) / 1e6
            for method in ("dtw", "gap"):
                path = Path(tmp) / f"{method}{n}.npy"

                def blockwise(method: str = method, path: Path = path, seqs: list = seqs) -> None:
                    for old in path.parent.glob(f"{path.stem}.*"):  # time a fresh build
                        old.unlink()
                    extra = DTW if method == "dtw" else {}
                    blockwise_matrix(seqs, path, method=method, block_size=block, **extra)

                def full(method: str = method, seqs: list = seqs) -> None:
                    if method == "dtw":
                        cdist_dtw(seqs, **DTW)
                    else:
                        cdist_subspace(seqs, metric="gap", order=8)

                t_full, m_full = timed(full)
                t_block, m_block = timed(blockwise)
                for way, t, m in (("full", t_full, m_full), ("blockwise", t_block, m_block)):
                    print(
                        f"    {method:<6} {n:>6} {pairs:>9} {way:<9} {t:8.2f} {pairs / t:9.0f} "
                        f"{t_full / t:6.2f}x {m:8.1f}"
                    )
                fit_s = 0.0
                if method == "gap":
                    t0 = time.perf_counter()
                    fit_bases(seqs, 8)
                    fit_s = time.perf_counter() - t0
                last[method] = (n, t_block, fit_s, m_block, m_full)
            print(f"    (the {n} sequences themselves: {seq_mb:.1f} MB)")
    print(f"(c) projection to N = {PROJECT_N} (blockwise; pair time ~ N^2, fitting ~ N)")
    for method, (n, t_block, fit_s, block_mb, full_mb) in last.items():
        scale = (PROJECT_N / n) ** 2
        seconds = (t_block - fit_s) * scale + fit_s * PROJECT_N / n
        seq_mb = PROJECT_N * 101 * 11 * 8 / 1e6
        # DTW's working memory is one block pair; the gap metric also holds every fitted model (~ N)
        work_mb = block_mb if method == "dtw" else block_mb * PROJECT_N / n
        print(
            f"    {method:<4}: from N = {n}: {seconds / 60:6.1f} min on this machine, "
            f"{PROJECT_N * (PROJECT_N - 1) // 2 / seconds:8.0f} pairs/s; peak about {seq_mb + work_mb:.0f} MB "
            f"(sequences {seq_mb:.0f} MB + {'one block pair' if method == 'dtw' else 'models and blocks'} {work_mb:.0f} MB); matrix file {PROJECT_N**2 * 8 / 1e9:.1f} GB; "
            f"{-(-PROJECT_N // block) * (-(-PROJECT_N // block) + 1) // 2} blocks; one full cdist call "
            f"would peak near {full_mb * scale / 1e3:.1f} GB (its peak grows as N^2)"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--data", type=Path, default=None, help="real recordings (part (a) is skipped without)"
    )
    parser.add_argument("--copies", type=int, default=6, help="copies of the real trials (default 6)")
    parser.add_argument("--sizes", type=int, nargs="+", default=[100, 1000], help="N of the matrices")
    parser.add_argument("--block", type=int, default=256, help="sequences per block (default 256)")
    args = parser.parse_args()
    if args.data is not None:
        bench_trials(args.data, args.copies)
    bench_matrices(args.sizes, args.block)


if __name__ == "__main__":
    main()
