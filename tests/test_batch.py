"""Batch runs: discovery, outputs, resumption after SIGKILL, crash isolation, Dask, block matrices."""

from __future__ import annotations

import hashlib
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from gaitlab.batch import BatchError, Progress, TrialParameters, TrialTimeout, discover_trials, run_batch
from gaitlab.batch import matrix as batch_matrix
from gaitlab.batch.matrix import MatrixError, blockwise_matrix
from gaitlab.distances import cdist_dtw, cdist_subspace
from gaitlab.dynamics.trial import load_trial, subject_body, trial_inverse_dynamics
from gaitlab.io import read_angles_csv, read_table_csv, write_table_csv
from gaitlab.kinematics import cut_cycles
from gaitlab.synthesis.normal_gait import normal_gait
from tests._bad_files import flipped_copy

ROOT = Path(__file__).resolve().parent.parent
RECORDS = ("manifest.json", "summary.csv")  # run records: differ between runs by design

#: Real trials (file, its partners) linked into test folders.
REAL = {
    "bmc/walk1.trc": ("bmc/walk1.forces",),
    "bmc/walk2.trc": ("bmc/walk2.forces",),
    "opensim-gait2354/subject01_walk1.trc": (
        "opensim-gait2354/subject01_walk1_grf.mot",
        "opensim-gait2354/subject01_static.trc",
    ),
    "kineticstoolkit/walk.c3d": (),
    "kineticstoolkit/Qualisys.c3d": (),
}


def angles_trial(folder: Path, name: str = "walk", strides: int = 2, rate_hz: float = 100.0) -> Path:
    """A synthetic angles table (built-in normal gait) with a ``subject.json`` beside it."""
    folder.mkdir(parents=True, exist_ok=True)
    gait = normal_gait(strides=strides, rate_hz=rate_hz)
    (folder / "subject.json").write_text('{"mass_kg": 68.0, "height_m": 1.72}')
    return write_table_csv(folder / f"{name}.csv", gait.time_s, gait.stance, gait.angles_rad)


def link_real(data_dir: Path, target: Path, copies: int = 1) -> None:
    """Symlinks to the real trials (and their force and static files), ``copies`` times."""
    for k in range(copies):
        for trial, partners in REAL.items():
            for rel in (trial, *partners):
                link = target / f"copy{k}" / rel
                link.parent.mkdir(parents=True, exist_ok=True)
                link.symlink_to(data_dir / rel)


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative path → bytes), run records excluded."""
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name not in RECORDS
    }


def files(folder: Path) -> list[str]:
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


# --- discovery -----------------------------------------------------------------------------------


def test_discovery_pairs_forces_static_and_subject(tmp_path):
    data = tmp_path / "data"
    for rel in (
        "s01/s01_walk1.trc", "s01/s01_walk1_grf.mot", "s01/s01_walk1_ik.mot", "s01/s01_static.trc",
        "s01/s01_walk2.trc", "s01/s01_walk2.forces", "s02/run.trc", "s02/run.c3d", "s02/.hidden.trc",
        ".cache/x.trc", "s02/notes.txt", "s01/s01_walk1_torques.csv",
    ):  # fmt: skip
        (data / rel).parent.mkdir(parents=True, exist_ok=True)
        (data / rel).write_text("")
    (data / "s01" / "subject.json").write_text('{"mass_kg": 60}')
    (data / "s01" / "s01_walk1_torques.csv").write_text("time,stance,hip_r\n")
    angles_trial(data / "s03", "synth")
    (data / "out" / "old").mkdir(parents=True)
    (data / "out" / "old" / "walk.trc").write_text("")
    trials = {t.name: t for t in discover_trials(data, out_dir=data / "out")}
    assert sorted(trials) == ["s01/s01_walk1", "s01/s01_walk2", "s02/run_c3d", "s02/run_trc", "s03/synth"]
    walk1 = trials["s01/s01_walk1"]
    assert (walk1.forces, walk1.static, walk1.subject) == (
        "s01/s01_walk1_grf.mot",
        "s01/s01_static.trc",
        "s01/subject.json",
    )
    assert trials["s01/s01_walk2"].forces == "s01/s01_walk2.forces"
    assert trials["s02/run_c3d"].static is None and trials["s02/run_trc"].forces is None
    assert trials["s03/synth"].kind == "angles" and trials["s03/synth"].static is None
    with pytest.raises(BatchError, match=r"nowhere: not a folder; expected the folder holding the trials"):
        discover_trials(tmp_path / "nowhere")


# --- outputs, resumption ------------------------------------------------------------------------


def test_outputs_equal_the_pipeline_on_real_trials(data_dir, tmp_path):
    summary = run_batch(
        data_dir / "opensim-gait2354", tmp_path / "out", workers=0, mass_kg=72.6, progress=False
    )
    assert [(r.trial, r.status) for r in summary.results] == [("subject01_walk1", "ok")]
    trial = load_trial(
        data_dir / "opensim-gait2354/subject01_walk1.trc",
        forces=data_dir / "opensim-gait2354/subject01_walk1_grf.mot",
        static=data_dir / "opensim-gait2354/subject01_static.trc",
    )
    result = trial_inverse_dynamics(trial, subject_body(trial, 72.6), "grf")
    folder = tmp_path / "out" / "subject01_walk1"
    time_s, stance, torques = read_table_csv(folder / "torques.csv")
    np.testing.assert_allclose(torques, result.torques_nm, rtol=1e-8, atol=1e-6)
    np.testing.assert_array_equal(stance, result.stance)
    angles = read_angles_csv(folder / "angles.csv")
    np.testing.assert_allclose(angles.angles_rad, trial.kinematics.angles_rad, rtol=1e-8, atol=1e-9)
    cycles = json.loads((folder / "cycles.json").read_text())
    for side in ("right", "left"):
        expected = cut_cycles(trial.kinematics.time_s, trial.kinematics.events, side)
        assert [(c["start_frame"], c["end_frame"]) for c in cycles["cycles"][side]] == expected
    assert len(cycles["events"]) == len(trial.kinematics.events) and cycles["mode"] == "grf"
    assert cycles["body"]["mass_kg_from"] == "the batch's mass_kg parameter"
    done = json.loads((folder / "done.json").read_text())
    digest = hashlib.sha256((data_dir / "opensim-gait2354/subject01_walk1.trc").read_bytes()).hexdigest()
    assert done["inputs"]["trial"] == digest and set(done["inputs"]) == {"trial", "forces", "static"}
    manifest = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert manifest["inputs"][0]["files"]["trial"]["sha256"] == digest
    assert {"gaitlab", "numpy", "pinocchio"} <= set(manifest["versions"]) and manifest["finished"]
    assert manifest["parameters"]["mass_kg"] == 72.6 and manifest["counts"] == {
        "ok": 1,
        "skipped": 0,
        "failed": 0,
    }


def test_rerun_skips_what_is_done_and_redoes_what_is_not(tmp_path):
    data, out, fresh = tmp_path / "data", tmp_path / "out", tmp_path / "fresh"
    for k, name in enumerate("abcd"):
        angles_trial(data / name, strides=2 + k % 2)
    first = run_batch(data, out, workers=0, progress=False)
    assert [r.status for r in first.results] == ["ok"] * 4
    again = run_batch(data, out, workers=0, progress=False)
    assert [r.status for r in again.results] == ["skipped"] * 4
    (out / "a/walk/done.json").unlink()  # killed before its marker
    (out / "b/walk/.angles.csv.123.tmp").write_text("partial")  # killed while writing
    (out / "b/walk/done.json").unlink()
    with (out / "c/walk/torques.csv").open("a") as f:  # an output edited after the run
        f.write("0,right" + ",0" * 11 + "\n")
    angles_trial(data / "d", strides=4)  # its input changed
    redo = run_batch(data, out, workers=0, progress=False)
    assert [r.status for r in redo.results] == ["ok", "ok", "ok", "ok"]
    run_batch(data, fresh, workers=0, progress=False)
    assert tree(out) == tree(fresh) and files(out) == files(fresh)
    changed = run_batch(data, out, workers=0, progress=False, mass_kg=80.0)  # parameters are part of done
    assert [r.status for r in changed.results] == ["ok"] * 4


def _wait_for(pattern: str, folder: Path, process: subprocess.Popen, limit_s: float) -> list[Path]:
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit_s:
        found = list(folder.glob(pattern))
        if found or process.poll() is not None:
            return found
        time.sleep(0.005)
    return []


def test_sigkill_mid_run_then_rerun_equals_an_uninterrupted_run(data_dir, tmp_path):
    data = tmp_path / "data"
    link_real(data_dir, data, copies=2)
    for k in range(3):
        angles_trial(data / "synthetic" / f"s{k}", strides=2 + k)
    (data / "synthetic" / "broken.trc").write_bytes(b"PathFileType\t4\n\x00\x01garbage")
    n_trials = len(discover_trials(data))
    killed, reference = tmp_path / "killed", tmp_path / "reference"
    command = [sys.executable, str(ROOT / "scripts" / "batch.py"), str(data), "-o", str(killed), "--mass", "70", "--quiet"]  # fmt: skip
    process = subprocess.Popen(
        command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        first = _wait_for("**/done.json", killed, process, limit_s=60.0)
        os.killpg(process.pid, signal.SIGKILL)  # the driver and its worker processes
    finally:
        process.wait(timeout=30)
    done_at_kill = len(list(killed.glob("**/done.json")))
    assert first and process.returncode == -signal.SIGKILL
    assert 0 < done_at_kill < n_trials - 1, "the kill should land mid-run"
    resumed = run_batch(data, killed, workers=2, mass_kg=70.0, progress=False)
    uninterrupted = run_batch(data, reference, workers=2, mass_kg=70.0, progress=False)
    assert files(killed) == files(reference)
    assert tree(killed) == tree(reference)
    assert not [p for p in killed.rglob("*") if p.name.endswith(".tmp")]
    statuses = {r.trial: r.status for r in resumed.results}
    assert sum(s == "skipped" for s in statuses.values()) >= done_at_kill - 1
    assert {r.trial: r.status for r in uninterrupted.results} == {
        t: ("ok" if s == "skipped" else s) for t, s in statuses.items()
    }
    assert statuses["synthetic/broken"] == "failed" and resumed.count("failed") == 1
    assert not (killed / "synthetic" / "broken").exists()


# --- one bad trial never stops the others ---------------------------------------------------------


def dies_in_trial_crash(data_dir, inputs, params, timeout_s):
    """The workers' trial function, except that the worker given trial ``crash`` kills itself.

    Module level, so that the pool sends it to its workers by reference: they import it from
    here and call the real function of :mod:`gaitlab.batch.workers`, which is not patched there.
    """
    from gaitlab.batch import workers

    if inputs.name == "crash":
        os.kill(os.getpid(), signal.SIGKILL)  # dies without a word, as a crash in native code does
    return workers._guarded(data_dir, inputs, params, timeout_s)


def test_a_trial_that_crashes_its_worker_is_isolated(tmp_path, monkeypatch):
    from gaitlab.batch import workers

    for name in ("before", "crash", "after"):
        angles_trial(tmp_path / "data", name)
    monkeypatch.setattr(workers, "_guarded", dies_in_trial_crash)
    summary = run_batch(tmp_path / "data", tmp_path / "out", workers=2, progress=False)
    rows = {r.trial: r for r in summary.results}
    assert {t: r.status for t, r in rows.items()} == {"after": "ok", "before": "ok", "crash": "failed"}
    assert rows["crash"].error == "WorkerCrashed"
    assert rows["crash"].message.startswith("crash.csv: the worker process died after ")
    assert "the other trials were not affected" in rows["crash"].message
    assert not (tmp_path / "out" / "crash").exists()


def test_a_c3d_that_crashes_ezc3d_fails_in_the_layout_check(data_dir, tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    # ezc3d 1.7 segfaults on this file (tests/test_readers.py); gaitlab's layout check stops it first
    flipped_copy(data_dir / "kineticstoolkit/Eb015pr.c3d", data / "crash.c3d", 512, 32, seed=28)
    (data / "walk.c3d").symlink_to(data_dir / "kineticstoolkit" / "walk.c3d")
    summary = run_batch(data, tmp_path / "out", workers=2, mass_kg=70.0, progress=False)
    rows = {r.trial: r for r in summary.results}
    assert rows["walk"].status == "ok"
    assert (rows["crash"].status, rows["crash"].error) == ("failed", "FormatError")
    assert "crash.c3d: parameter record at byte 3350" in rows["crash"].message


def test_a_trial_over_its_time_limit_is_stopped(tmp_path):
    angles_trial(tmp_path / "data", strides=30)
    summary = run_batch(tmp_path / "data", tmp_path / "out", workers=1, trial_timeout_s=0.001, progress=False)
    (row,) = summary.results
    assert (row.status, row.error) == ("failed", "TrialTimeout")
    assert "walk.csv: still running after 0.001 s (trial_timeout_s); its worker was stopped" in row.message
    assert issubclass(TrialTimeout, BatchError) and not (tmp_path / "out" / "walk").exists()


# --- Dask -------------------------------------------------------------------------------------------


@pytest.mark.filterwarnings("ignore::DeprecationWarning", "ignore::ResourceWarning", "ignore::UserWarning")
def test_dask_local_cluster_writes_what_local_workers_write(tmp_path):
    distributed = pytest.importorskip("distributed", reason="Dask distributed is not installed (pip install 'dask[distributed]')")  # fmt: skip
    data = tmp_path / "data"
    for k in range(4):
        angles_trial(data / f"p{k}", strides=2 + k % 2)
    (data / "bad.csv").write_text("time,stance,hip_right\n0,right,0\n")
    local = run_batch(data, tmp_path / "local", workers=0, progress=False)
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        remote = run_batch(data, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
        angles_trial(tmp_path / "slow", strides=30)
        late = run_batch(
            tmp_path / "slow", tmp_path / "late", scheduler=cluster.scheduler_address, trial_timeout_s=0.001, progress=False
        )  # fmt: skip
    (row,) = late.results
    assert (row.status, row.error) == ("failed", "TrialTimeout")
    assert (
        "walk.csv: still running after 0.001 s (trial_timeout_s); its Dask task was given up" in row.message
    )
    assert not (tmp_path / "late" / "walk").exists()
    assert [(r.trial, r.status, r.error) for r in remote.results] == [
        (r.trial, r.status, r.error) for r in local.results
    ]
    assert remote.count("failed") == 1 and tree(tmp_path / "dask") == tree(tmp_path / "local")
    manifest = json.loads((tmp_path / "dask" / "manifest.json").read_text())
    assert manifest["parameters"]["scheduler"].startswith("tcp://127.0.0.1:")


# --- parameters, progress, summary --------------------------------------------------------------------


def test_bad_parameters_and_empty_folders_stop_before_any_work(tmp_path):
    angles_trial(tmp_path / "data")
    with pytest.raises(BatchError, match=r"mode must be 'auto', 'grf' or 'study', got 'fast'"):
        run_batch(tmp_path / "data", tmp_path / "out", mode="fast", progress=False)  # type: ignore[arg-type]
    with pytest.raises(BatchError, match=r"workers must be an integer >= 0 \(0: in this process\), got -1"):
        run_batch(tmp_path / "data", tmp_path / "out", workers=-1, progress=False)
    with pytest.raises(MatrixError, match=r"matrix 'angles:euclid': expected 'signal:method'"):
        run_batch(tmp_path / "data", tmp_path / "out", matrices=["angles:euclid"], progress=False)
    (tmp_path / "empty").mkdir()
    with pytest.raises(BatchError, match=r"empty: no trials found \(looked for \.c3d, \.trc, \.csv files"):
        run_batch(tmp_path / "empty", tmp_path / "out", progress=False)
    assert not (tmp_path / "out").exists()


def test_scheduler_without_dask_says_what_to_install(tmp_path, monkeypatch):
    angles_trial(tmp_path / "data")
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(
        BatchError,
        match=r"scheduler='tcp://127\.0\.0\.1:1' needs Dask distributed: pip install 'gaitlab\[dask\]'",
    ):
        run_batch(tmp_path / "data", tmp_path / "out", scheduler="tcp://127.0.0.1:1", progress=False)


def test_progress_bar_and_summary_table(tmp_path, capsys):
    stream = io.StringIO()
    bar = Progress(20, True, stream)
    for k in range(20):
        bar.update("ok" if k % 5 else "skipped")
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 10 and lines[-1].startswith("gaitlab batch [########################] 20/20  ok 16")
    angles_trial(tmp_path / "data")
    (tmp_path / "data" / "bad.trc").write_text("")
    summary = run_batch(tmp_path / "data", tmp_path / "out", workers=0)
    captured = capsys.readouterr()
    assert "gaitlab batch [" in captured.err and "2/2" in captured.err
    assert (
        "bad.trc: empty file" in captured.out
        and "2 trials: 1 ok, 0 skipped (done before), 1 failed" in captured.out
    )
    assert summary.exit_code == 1
    rows = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert rows[0] == "trial,source,status,error,message,frames,cycles_right,cycles_left,mode,seconds"
    assert rows[1].startswith("bad,bad.trc,failed,FormatError,") and rows[2].startswith(
        "walk,walk.csv,ok,,,218,"
    )


def test_trial_parameters_fingerprint_changes_with_parameters():
    assert TrialParameters().fingerprint() == TrialParameters().fingerprint()
    assert TrialParameters(mass_kg=70.0).fingerprint() != TrialParameters().fingerprint()


# --- blockwise distance matrices ------------------------------------------------------------------------


def sequences(n: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.standard_normal((30 + int(rng.integers(0, 10)), 3)).cumsum(axis=0) for _ in range(n)]


@pytest.mark.parametrize("block", [1, 3, 7, 50])
def test_blockwise_dtw_equals_the_full_matrix(tmp_path, block):
    seqs = sequences(11)
    path = blockwise_matrix(seqs, tmp_path / "d.npy", method="dtw", block_size=block, radius=4.0)
    np.testing.assert_allclose(np.load(path), cdist_dtw(seqs, radius=4.0), rtol=1e-12, atol=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json", "d.npy"]


def test_blockwise_subspace_equals_the_full_matrix(tmp_path):
    seqs = sequences(9, seed=1)
    path = blockwise_matrix(seqs, tmp_path / "g.npy", method="gap", block_size=4, order=2)
    np.testing.assert_allclose(
        np.load(path), cdist_subspace(seqs, metric="gap", order=2), rtol=1e-10, atol=1e-12
    )


def test_blockwise_matrix_resumes_block_by_block(tmp_path, monkeypatch):
    seqs, calls = sequences(10, seed=2), []
    real_block = batch_matrix._block

    def dies_after_three(*args, **kwargs):
        if len(calls) == 3:
            raise KeyboardInterrupt  # as if the run were stopped here
        calls.append(args[1:3])
        return real_block(*args, **kwargs)

    monkeypatch.setattr(batch_matrix, "_block", dies_after_three)
    with pytest.raises(KeyboardInterrupt):
        blockwise_matrix(seqs, tmp_path / "d.npy", method="dtw", block_size=3)
    assert len(list((tmp_path / "d.blocks").glob("*.done"))) == 3 and not (tmp_path / "d.npy").exists()
    resumed = []
    monkeypatch.setattr(batch_matrix, "_block", lambda *a, **k: resumed.append(a[1:3]) or real_block(*a, **k))
    path = blockwise_matrix(seqs, tmp_path / "d.npy", method="dtw", block_size=3)
    assert len(resumed) == 10 - 3 and not set(resumed) & set(calls)  # 4 blocks a side: 10 pairs i <= j
    np.testing.assert_allclose(np.load(path), cdist_dtw(seqs), rtol=1e-12)
    monkeypatch.setattr(
        batch_matrix, "_block", lambda *a, **k: pytest.fail("a complete matrix is recomputed")
    )
    assert blockwise_matrix(seqs, tmp_path / "d.npy", method="dtw", block_size=3) == path


def test_batch_builds_cycle_matrices(tmp_path):
    for k in range(3):
        angles_trial(tmp_path / "data" / f"p{k}", strides=3, rate_hz=80.0 + 10 * k)
    summary = run_batch(
        tmp_path / "data", tmp_path / "out", workers=0, progress=False, matrices=["angles:dtw", "torques:gap"], matrix_block=2
    )  # fmt: skip
    members = (tmp_path / "out" / "matrices" / "angles_dtw.members.csv").read_text().splitlines()
    n = len(members) - 1
    assert n >= 6 and members[0] == "index,trial,side,start_frame,end_frame,frames"
    for name in ("angles_dtw", "torques_gap"):
        matrix = np.load(summary.matrices[name])
        assert matrix.shape == (n, n) and np.allclose(matrix, matrix.T) and not np.diag(matrix).any()
    _, seqs = batch_matrix.cycle_sequences(tmp_path / "out", [r.trial for r in summary.results], "angles")
    assert {s.shape for s in seqs} == {(101, 11)}
    expected = cdist_dtw(seqs, band="sakoe_chiba", radius=10.0)
    np.testing.assert_allclose(np.load(summary.matrices["angles_dtw"]), expected, rtol=1e-12)


def test_blockwise_matrix_checks_its_arguments(tmp_path):
    seqs = sequences(3)
    with pytest.raises(MatrixError, match=r"method must be one of dtw, gap, frobenius, martin, got 'l2'"):
        blockwise_matrix(seqs, tmp_path / "d.npy", method="l2")
    with pytest.raises(MatrixError, match=r"unknown options \['window'\] for method 'dtw'"):
        blockwise_matrix(seqs, tmp_path / "d.npy", window=3)
    with pytest.raises(MatrixError, match=r"block_size must be >= 1, got 0"):
        blockwise_matrix(seqs, tmp_path / "d.npy", block_size=0)
    with pytest.raises(MatrixError, match=r"d\.npy: a distance matrix needs at least one sequence, got none"):
        blockwise_matrix([], tmp_path / "d.npy")
    assert not list(tmp_path.iterdir())
