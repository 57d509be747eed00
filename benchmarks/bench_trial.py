"""End-to-end throughput of ``gaitlab id`` on a long marker-only C3D, stage by stage.

Builds a ``--frames``-frame C3D (default 10 000) in a temporary folder by tiling one real
stride of ``kineticstoolkit/walk.c3d`` (right heel strike to right heel strike, from the
file's own events): each copy is shifted forward by the stride's mean displacement, so the
walker keeps walking, and each marker gets a linear ramp of its stride-to-stride mismatch
(at most a few cm) so copies join without a jump. Markers only: the lab's force plates are
fixed in space and a walker 100 m down the file would never step on them again, so the file
has no plates and no events, and the dynamics run in study mode with kinematic events.

Then times, in one run, the pieces the command chains (``gaitlab.dynamics.trial``,
``gaitlab.dynamics.measured``):

  read          ``gaitlab.io.read_recording``
  align+gaps    marker-set detection, ``align``, ``fill_gaps``
  kinematics    ``sagittal_kinematics`` (joint centres, kinematic events, angles)
  filtering     ``gaitlab.dynamics.differentiate.derivatives`` on the arrays study mode differentiates
                (10 body angles, and per foot its 2-D point and pitch)
  dynamics      ``trial_inverse_dynamics(..., "study")`` minus the filtering share
  write         ``write_table_csv`` of the torques

and the whole ``gaitlab.cli.main(["id", FILE, "--mass", "70", "--mode", "study", "-o", OUT])``
wall time, each the best of ``--repeats`` calls. Results are in ``docs/benchmarks.md``.

    python benchmarks/bench_trial.py --data DATA_DIR [--frames 10000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import gaitlab
from gaitlab.cli import main as cli_main
from gaitlab.dynamics import trial as pipeline
from gaitlab.dynamics.differentiate import derivatives
from gaitlab.io.read import read_recording
from gaitlab.kinematics import cut_cycles, detect_marker_set, sagittal_kinematics
from gaitlab.kinematics.axes import align
from gaitlab.kinematics.gaps import fill_gaps

SOURCE = Path("kineticstoolkit") / "walk.c3d"
MASS_KG = 70.0


def tiled_points(frames: int, source: gaitlab.Recording) -> tuple[np.ndarray, float, tuple[int, int]]:
    """(frames, n, 3) lab-axis marker positions [m]: one right stride of ``source`` repeated.

    Returns:
        The points, the forward displacement per stride [m] and the stride's frame range.
    """
    cycles = cut_cycles(source.time_s, source.events, "right")
    if not cycles:
        raise SystemExit(f"{source.source}: no complete right stride in its events")
    start, end = cycles[0]
    points = np.asarray(source.points_m, dtype=float)
    if np.isnan(points[start : end + 1]).any():
        raise SystemExit(f"{source.source}: markers are missing in frames {start}-{end}")
    n = end - start
    stride = points[start:end]  # end excluded: it is the next copy's first frame
    offset = points[end] - points[start]  # per marker
    shift = offset.mean(axis=0)  # the whole body's progression over the stride
    ramp = np.arange(n)[:, None, None] / n
    stride = stride - ramp * (offset - shift)[None]  # copy k ends where copy k+1 starts
    copies = -(-frames // n)
    tiled = np.concatenate([stride + k * shift for k in range(copies)])[:frames]
    return tiled, float(np.linalg.norm(shift)), (start, end)


def write_c3d(path: Path, labels: tuple[str, ...], points_m: np.ndarray, rate_hz: float) -> None:
    """Write markers only (POINT group: LABELS, RATE, UNITS mm) with ezc3d."""
    import ezc3d

    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [rate_hz]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = tuple(labels)
    c3d["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    data = np.ones((4, len(labels), points_m.shape[0]))
    data[:3] = (points_m * 1000.0).transpose(2, 1, 0)
    c3d["data"]["points"] = data
    c3d.write(str(path))


def timed(fn: Callable[[], Any], repeats: int = 1) -> tuple[Any, float]:
    """``fn()``'s result and its best wall time over ``repeats`` calls [s]."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--data", default=os.environ.get("GAITLAB_DATA"), help="data folder (default: $GAITLAB_DATA)"
    )
    parser.add_argument("--frames", type=int, default=10_000, help="frames in the file (default 10000)")
    parser.add_argument("--repeats", type=int, default=5, help="best of this many runs (default 5)")
    args = parser.parse_args()
    if not args.data:
        parser.error("no data folder: pass --data DIR or set GAITLAB_DATA")
    source_path = Path(args.data) / SOURCE
    if not source_path.is_file():
        parser.error(f"{source_path} not found (the kineticstoolkit dataset)")

    with tempfile.TemporaryDirectory(prefix="gaitlab-bench-") as tmp:
        src = read_recording(source_path, force_plates=False, analogs=False)
        points, shift_m, (a, b) = tiled_points(args.frames, src)
        path = Path(tmp) / f"walk_tiled_{args.frames}.c3d"
        _, build_s = timed(lambda: write_c3d(path, src.point_names, points, src.rate_hz))
        print(
            f"file: {args.frames} frames at {src.rate_hz:.0f} Hz ({args.frames / src.rate_hz:.0f} s), "
            f"{len(src.point_names)} markers, {path.stat().st_size / 1e6:.1f} MB; stride frames {a}-{b} of "
            f"{SOURCE} repeated, {shift_m:.3f} m forward per stride; markers only (study mode); "
            f"built in {build_s:.2f} s"
        )

        stages: dict[str, float] = {}
        raw, stages["read"] = timed(lambda: read_recording(path), args.repeats)

        def align_and_fill() -> tuple[gaitlab.Recording, Any, Any]:
            marker_set = detect_marker_set(raw)
            required = [n for n in marker_set.all_names() if n in raw.point_names]
            recording, report = fill_gaps(align(raw), 10, required=required)
            return recording, report, marker_set

        (recording, gaps, marker_set), stages["align+gaps"] = timed(align_and_fill, args.repeats)
        kin, stages["kinematics"] = timed(
            lambda: sagittal_kinematics(recording, marker_set, None), args.repeats
        )
        trial = pipeline.Trial(recording, None, kin, gaps)
        body = pipeline.subject_body(trial, MASS_KG)
        smoothing = pipeline.MEASURED_SMOOTHING

        def filtering() -> None:
            # what inverse_dynamics_study differentiates: the body angles and, per foot, a
            # (T, 3) pivot + pitch signal (the ankle point stands in for the pivot: same cost)
            derivatives(kin.time_s, kin.angles_rad[:, 1:], smoothing)
            for s in "rl":
                cols = np.column_stack([kin.points_m[f"ankle_{s}"], kin.segment_pitch_rad[f"foot_{s}"]])
                derivatives(kin.time_s, cols, smoothing)

        _, stages["filtering"] = timed(filtering, args.repeats)
        result, dynamics_s = timed(
            lambda: pipeline.trial_inverse_dynamics(trial, body, "study", smoothing), args.repeats
        )
        stages["dynamics"] = dynamics_s - stages["filtering"]
        out_csv = Path(tmp) / "torques_stages.csv"
        _, stages["write"] = timed(
            lambda: gaitlab.write_table_csv(out_csv, result.time_s, result.stance, result.torques_nm),
            args.repeats,
        )

        out = Path(tmp) / "torques.csv"
        argv = ["id", str(path), "--mass", f"{MASS_KG:g}", "--mode", "study", "-o", str(out)]
        with contextlib.redirect_stdout(io.StringIO()) as cli_out:
            code, cli_s = timed(lambda: cli_main(argv), args.repeats)
        if code != 0:
            print(cli_out.getvalue())
            raise SystemExit(f"gaitlab id failed with exit code {code}")
        cli_torques = np.loadtxt(out, delimiter=",", skiprows=1, usecols=range(2, 13), comments="#")
        np.testing.assert_allclose(cli_torques, result.torques_nm, rtol=1e-6, atol=1e-6)

    frames = kin.n_frames
    total = sum(stages.values())
    print(f"kinematics: {len(kin.events)} gait events ({', '.join(kin.metadata['event_sources'])})")
    print(f"{'stage':<12} {'seconds':>8} {'frames/s':>11} {'share':>7}")
    for name, sec in stages.items():
        print(f"{name:<12} {sec:8.3f} {frames / sec:11,.0f} {sec / total:7.1%}")
    print(f"{'sum':<12} {total:8.3f} {frames / total:11,.0f} {1:7.0%}")
    print(
        f"gaitlab id (cli.main, study mode): {cli_s:.3f} s wall, {frames / cli_s:,.0f} frames/s "
        f"({cli_s / total:.2f}x the sum of the stages)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
