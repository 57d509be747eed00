"""The ``gaitlab`` command line (top layer: calls the public API only)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

import gaitlab
from gaitlab import GaitlabError

_TABLES = ("winter", "deleva-male", "deleva-female", "paper")


def _body_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mass", type=float, default=75.0, metavar="KG", help="body mass [kg] (default 75)")
    p.add_argument("--height", type=float, default=1.75, metavar="M", help="stature [m] (default 1.75)")
    p.add_argument("--table", choices=_TABLES, default="winter", help="segment table (default winter)")
    p.add_argument(
        "--pivot",
        type=float,
        default=None,
        metavar="FRACTION",
        help="ground pivot on the sole, fraction of foot length from heel (0) to toe (1); default below the ankle",
    )


def _trial_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--grf",
        type=Path,
        default=None,
        metavar="FORCES",
        help="force file (.mot, .forces) for a marker file",
    )
    p.add_argument(
        "--static", type=Path, default=None, metavar="STATIC", help="standing trial with the same markers"
    )
    p.add_argument(
        "--max-gap", type=int, default=10, metavar="FRAMES", help="longest marker gap filled (default 10)"
    )
    p.add_argument(
        "--trim", action="store_true", help="cut the trial to its longest stretch without long gaps"
    )


def _smoothing_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--filter",
        choices=("butterworth", "savgol", "none"),
        default="butterworth",
        help="smoothing before differentiation (default butterworth)",
    )
    p.add_argument(
        "--cutoff", type=float, default=6.0, metavar="HZ", help="Butterworth cut-off [Hz] (default 6)"
    )
    p.add_argument(
        "--window", type=int, default=11, metavar="FRAMES", help="Savitzky-Golay window (default 11)"
    )


def _body(a: argparse.Namespace) -> gaitlab.Body:
    return gaitlab.build_body(a.mass, a.height, a.table, ground_pivot=a.pivot)


def _smoothing(a: argparse.Namespace) -> gaitlab.Smoothing:
    return gaitlab.Smoothing(method=a.filter, cutoff_hz=a.cutoff, window=a.window)


def _summary(result: gaitlab.InverseDynamics, mass_kg: float) -> str:
    lines = [f"{'joint':<11} {'min N·m':>9} {'max N·m':>9} {'peak N·m/kg':>12}"]
    for k, name in enumerate(gaitlab.JOINTS):
        tau = result.torques_nm[:, k]
        lines.append(f"{name:<11} {tau.min():9.1f} {tau.max():9.1f} {np.abs(tau).max() / mass_kg:12.2f}")
    return "\n".join(lines)


def _write_outputs(result: gaitlab.InverseDynamics, out: Path, plot: Path | None, title: str) -> None:
    gaitlab.write_table_csv(out, result.time_s, result.stance, result.torques_nm)
    if plot is not None:
        from gaitlab.plots import plot_series

        plot_series(result.time_s, result.stance, result.torques_nm, plot, ylabel="N·m", title=title)


def cmd_model(a: argparse.Namespace) -> int:
    body = _body(a)
    path = gaitlab.write_urdf(body, a.stance, a.output)
    print(
        f"wrote {path}: {a.stance}-stance chain, {body.total_mass_kg:g} kg, {body.height_m:g} m, table {body.table}"
    )
    return 0


def _is_angles_csv(path: Path) -> bool:
    if path.suffix.lower() != ".csv":
        return False
    with path.open(encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                return "stance" in [c.strip() for c in line.split(",")]
    return False


def cmd_id(a: argparse.Namespace) -> int:
    if _is_angles_csv(a.angles):
        body = _body(a)
        trajectory = gaitlab.read_angles_csv(a.angles)
        result = gaitlab.inverse_dynamics(gaitlab.GaitModel.from_body(body), trajectory, _smoothing(a))
        _write_outputs(result, a.output, a.plot, f"Joint torques: {a.angles.name}")
        print(f"{trajectory.n_frames} frames, {trajectory.duration_s:.3f} s at {trajectory.rate_hz:.1f} Hz")
        print(_summary(result, body.mass_kg))
        print(f"wrote {a.output}" + (f" and {a.plot}" if a.plot else ""))
        return 0
    from gaitlab import pipeline

    trial = pipeline.load_trial(a.angles, forces=a.grf, static=a.static, max_gap=a.max_gap, trim=a.trim)
    mass = a.mass if a.mass_given else None
    height = a.height if a.height_given else None
    body = pipeline.subject_body(trial, mass, height, a.table)
    mode = a.mode or ("grf" if trial.recording.force_plates else "study")
    smoothing = _smoothing(a) if a.cutoff_given or a.filter != "butterworth" else pipeline.MEASURED_SMOOTHING
    result = pipeline.trial_inverse_dynamics(trial, body, mode, smoothing)
    gaitlab.write_table_csv(a.output, result.time_s, result.stance, result.torques_nm)
    if a.plot is not None:
        from gaitlab.plots import plot_series

        plot_series(
            result.time_s,
            result.stance,
            result.torques_nm / body.mass_kg,
            a.plot,
            ylabel="N·m/kg",
            title=f"Joint torques ({mode} mode): {a.angles.name}",
        )
    kin = trial.kinematics
    print(
        f"{a.angles.name}: {kin.n_frames} frames at {trial.recording.rate_hz:.0f} Hz, "
        f"{len(kin.events)} gait events, mode {mode}, body {body.mass_kg:g} kg / {body.height_m:.2f} m"
    )
    if trial.gaps.filled:
        print(f"  {trial.gaps.summary()}")
    if kin.flags:
        print(f"  flags: {', '.join(kin.flags)}")
    print(_summary_measured(result.torques_nm, body.mass_kg))
    if mode == "grf":
        rms = np.sqrt(np.mean(result.root_force_n**2, axis=0))
        print(
            f"  residual force RMS {rms[0]:.1f} N (x), {rms[1]:.1f} N (z); moment RMS "
            f"{np.sqrt(np.mean(result.root_moment_nm**2)):.1f} N·m"
        )
    print(f"wrote {a.output}" + (f" and {a.plot}" if a.plot else ""))
    return 0


def _summary_measured(torques: np.ndarray, mass_kg: float) -> str:
    lines = [f"{'joint':<11} {'min N·m/kg':>11} {'max N·m/kg':>11}"]
    for k, name in enumerate(gaitlab.JOINTS):
        lines.append(
            f"{name:<11} {torques[:, k].min() / mass_kg:11.2f} {torques[:, k].max() / mass_kg:11.2f}"
        )
    return "\n".join(lines)


def cmd_angles(a: argparse.Namespace) -> int:
    from gaitlab import pipeline

    trial = pipeline.load_trial(a.file, forces=a.grf, static=a.static, max_gap=a.max_gap, trim=a.trim)
    kin = trial.kinematics
    gaitlab.write_table_csv(a.output, kin.time_s, kin.stance, kin.angles_rad)
    if a.plot is not None:
        from gaitlab.plots import plot_series

        plot_series(
            kin.time_s,
            kin.stance,
            kin.angles_rad,
            a.plot,
            ylabel="deg",
            title=f"Sagittal angles: {a.file.name}",
            scale=180 / np.pi,
        )
    events = ", ".join(
        f"{e.side[0].upper()}{'HS' if e.kind == 'heel_strike' else 'TO'} {e.time_s:.2f}s" for e in kin.events
    )
    print(
        f"{a.file.name}: {kin.n_frames} frames, marker set {kin.metadata.get('marker_set')}; events: {events}"
    )
    if kin.flags:
        print(f"  flags: {', '.join(kin.flags)}")
    print(f"wrote {a.output}" + (f" and {a.plot}" if a.plot else ""))
    return 0


def cmd_data(a: argparse.Namespace) -> int:
    from gaitlab import datasets

    if a.action == "list":
        for ds in datasets.list_datasets():
            print(
                f"{ds.name:<18} {len(ds.files)} files, {ds.size_bytes / 1e6:.1f} MB, {ds.licence}\n    {ds.origin}"
            )
        print(f"data folder: {datasets.data_dir(a.dir)}")
        return 0
    if not a.name:
        raise GaitlabError(f"'gaitlab data {a.action}' needs a dataset name; see 'gaitlab data list'")
    checks = datasets.fetch(a.name, a.dir) if a.action == "fetch" else datasets.verify(a.name, a.dir)
    for c in checks:
        print(f"{c.status:<8} {c.local_path}")
    return 0 if all(c.status in ("ok", "fetched") for c in checks) else 1


def cmd_demo(a: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    body = gaitlab.build_body(a.mass, a.height, a.table)
    model = gaitlab.GaitModel.from_body(body)
    gait = gaitlab.normal_gait(strides=a.strides, rate_hz=a.rate)
    result = gaitlab.inverse_dynamics(model, gait, gaitlab.Smoothing(method="none"))
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    gaitlab.write_table_csv(out / "angles.csv", gait.time_s, gait.stance, gait.angles_rad)
    _write_outputs(
        result, out / "torques.csv", out / "torques.png", "Joint torques, built-in normal gait (fitted)"
    )
    from gaitlab.plots import plot_series

    plot_series(
        gait.time_s,
        gait.stance,
        gait.angles_rad,
        out / "angles.png",
        ylabel="deg",
        title="Joint angles, built-in normal gait (fitted)",
        scale=180 / np.pi,
    )
    print("gaitlab demo: inverse dynamics of the built-in normal gait")
    print(f"  gait: {gait.metadata['label']}")
    print(
        f"  body: {body.mass_kg:g} kg, {body.height_m:g} m, table {body.table}; "
        f"{gait.n_frames} frames, {a.strides} stride(s) of {gait.metadata['stride_time_s']:.3f} s at {a.rate:g} Hz"
    )
    print(_summary(result, body.mass_kg))
    print(
        f"  wrote {out / 'angles.csv'}, {out / 'torques.csv'}, {out / 'angles.png'}, {out / 'torques.png'} "
        f"in {time.perf_counter() - t0:.2f} s"
    )
    return 0


def _condition(a: argparse.Namespace) -> object:
    from gaitlab import loads

    load = a.load
    if a.condition == "normal":
        return loads.Normal()
    if a.condition == "backpack":
        if load is None:
            return loads.Backpack()
        if load.endswith("%"):
            return loads.Backpack(percent_body_weight=float(load[:-1]))
        return loads.Backpack(mass_kg=float(load))
    if a.condition == "thigh":
        return loads.ThighLoad() if load is None else loads.ThighLoad(mass_kg=float(load.rstrip("kg")))
    severity = 0.5 if a.severity is None else a.severity
    if a.condition == "limp":
        return loads.AntalgicLimp(severity=severity, side=a.side)
    return loads.StiffKnee(severity=severity, side=a.side)


def cmd_synth(a: argparse.Namespace) -> int:
    from gaitlab.reference import ReferenceGait
    from gaitlab.synthesis import synthesize
    from gaitlab.tracking import Tracking

    t0 = time.perf_counter()
    body = _body(a)
    model = gaitlab.GaitModel.from_body(body)
    if a.reference is None:
        reference = ReferenceGait.from_normal_gait(model)
        source = "built-in normal gait (fitted)"
    else:
        measured = gaitlab.read_angles_csv(a.reference)
        result = gaitlab.inverse_dynamics(model, measured, _smoothing(a))
        reference = ReferenceGait.from_inverse_dynamics(result, periodic=a.periodic)
        source = str(a.reference)
    condition = _condition(a)
    tracking = Tracking.zero() if a.frequency == 0 else Tracking.modal(a.frequency, a.damping)
    walk = synthesize(
        body,
        reference,
        condition,
        steps=a.steps,
        tracking=tracking,
        step_s=a.step,
        rate_hz=a.rate,
        switching=a.switching,
    )  # type: ignore[arg-type]
    spec = walk.metadata["spec"]
    comments = {"synthetic": "true", "spec": json.dumps(spec), "reference": source, "units": "rad"}
    out = Path(a.output)
    gaitlab.write_table_csv(out, walk.time_s, walk.stance, walk.angles_rad, comments=comments)
    torques_path = out.with_name(out.stem + "_torques" + out.suffix)
    gaitlab.write_table_csv(
        torques_path, walk.time_s, walk.stance, walk.torques_nm, comments={**comments, "units": "N·m"}
    )
    if a.plot is not None:
        from gaitlab.plots import plot_comparison

        ref_q = np.array([reference.state_at(t, s)[0] for t, s in zip(walk.time_s, walk.stance)])
        plot_comparison(
            walk.time_s,
            walk.stance,
            walk.angles_rad,
            ref_q,
            a.plot,
            labels=(f"synthesized ({spec['condition']})", "reference (normal)"),
            title=f"Synthesized {spec['condition']} walk vs its reference",
            scale=180 / np.pi,
            ylabel="deg",
        )
    switches = np.flatnonzero(walk.stance[1:] != walk.stance[:-1]) + 1
    print(
        f"gaitlab synth: {spec['condition']} walk, {a.steps} steps, {walk.time_s[-1]:.2f} s simulated "
        f"in {time.perf_counter() - t0:.2f} s; reference: {source}"
    )
    print(f"  spec: {json.dumps(spec)}")
    print(
        f"  progressed {walk.pivot_m[-1, 0]:.2f} m; stance switches at "
        + ", ".join(f"{walk.time_s[k]:.2f}" for k in switches)
        + " s"
    )
    print(f"  wrote {out}, {torques_path}" + (f", {a.plot}" if a.plot else ""))
    return 0


def cmd_reproduce(a: argparse.Namespace) -> int:
    from gaitlab import datasets
    from gaitlab.experiments import run_study

    data = None
    if not a.offline:
        try:
            candidate = datasets.data_dir(a.data)
            data = candidate if (candidate / "opensim-gait2354").is_dir() or a.data else None
        except GaitlabError:
            data = None
    t0 = time.perf_counter()

    def progress(message: str) -> None:
        print(f"[{time.perf_counter() - t0:5.1f} s] {message}", flush=True)

    progress(
        f"gaitlab reproduce: data {'from ' + str(data) if data else 'none (built-in normal gait, offline)'}, output {a.out}"
    )
    result = run_study(a.out, data, seed=a.seed, per_class=a.per_class, progress=progress)
    print(f"{'signal':<8} {'distance':<10} {'1-NN':>6} {'1-NN leave ref out':>19} {'within/between':>15}")
    for row in result.numbers:
        print(
            f"{row['signal']:<8} {row['method']:<10} {row['loo_1nn']:6.2f} {row['leave_one_reference_out']:19.2f} "
            f"{row['within_between']:15.2f}"
        )
    print(
        f"wrote {result.files['report']} and {len(result.files) - 1} figures/matrices in {result.seconds:.1f} s"
    )
    return 0


def cmd_compare(a: argparse.Namespace) -> int:
    from gaitlab.experiments import distance_matrix
    from gaitlab.io.tables import read_table_csv, write_matrix_csv

    sequences, names = [], []
    for path in a.sequences:
        _, _, values = read_table_csv(path)
        sequences.append(values)
        names.append(Path(path).stem)
    if len(sequences) < 2:
        raise GaitlabError("compare needs at least two sequences")
    matrix = distance_matrix(sequences, None, a.method, order=a.order)
    write_matrix_csv(a.output, matrix, names, names)
    width = max(len(n) for n in names)
    print(f"{a.method} distances between {len(names)} {a.signal} sequences:")
    for name, row in zip(names, matrix):
        print(f"  {name:<{width}} " + " ".join(f"{x:8.4f}" for x in row))
    print(f"wrote {a.output}")
    return 0


def cmd_play(a: argparse.Namespace) -> int:
    from gaitlab import viewer

    body = _body(a)
    walk = gaitlab.read_angles_csv(a.file)
    other = gaitlab.read_angles_csv(a.compare) if a.compare else None
    label = (
        walk.metadata.get("spec", {}).get("condition", "measured")
        if isinstance(walk.metadata.get("spec"), dict)
        else "walk"
    )
    if a.html is not None:
        path = viewer.export_html(walk, a.html, body, compare=other, ghost=not a.side_by_side)
        size = path.stat().st_size / 1e6
        print(
            f"wrote {path}: {walk.n_frames} frames at {walk.rate_hz:.0f} Hz ({label}), {size:.1f} MB, plays offline"
        )
        return 0
    with viewer.play(
        walk, body, compare=other, ghost=not a.side_by_side, zmq_url=a.zmq_url, open_browser=a.open
    ) as view:
        print(f"playing {a.file.name} ({label}, {walk.n_frames} frames) at {view.url} — Ctrl-C to stop")
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0


def cmd_batch(a: argparse.Namespace) -> int:
    from gaitlab.batch import run_batch

    summary = run_batch(
        a.data_dir,
        a.out,
        workers=a.workers,
        scheduler=a.scheduler,
        mode=a.mode,
        progress=not a.quiet,
        mass_kg=a.batch_mass,
        height_m=a.batch_height,
        table=a.table,
        max_gap=a.max_gap,
        trim=a.trim,
        trial_timeout_s=a.timeout,
        matrices=a.matrix,
        matrix_block=a.block,
    )
    return summary.exit_code


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gaitlab", description="Simulate and analyse human walking with a sagittal rigid-body model."
    )
    parser.add_argument("--version", action="version", version=f"gaitlab {gaitlab.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("model", help="write the body model as URDF")
    _body_args(p)
    p.add_argument("--stance", choices=gaitlab.STANCES, default="right", help="root foot (default right)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.urdf")
    p.set_defaults(func=cmd_model)

    p = sub.add_parser("angles", help="sagittal joint angles of a marker file")
    p.add_argument("file", type=Path, metavar="FILE", help=".c3d, .trc or positions .csv")
    _trial_args(p)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="ANGLES.csv")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png")
    p.set_defaults(func=cmd_angles)

    p = sub.add_parser("id", help="inverse dynamics of an angles CSV or a marker file")
    p.add_argument("angles", type=Path, metavar="FILE", help="angles .csv, or .c3d / .trc / positions .csv")
    _body_args(p)
    _smoothing_args(p)
    _trial_args(p)
    p.add_argument(
        "--mode",
        choices=("grf", "study"),
        default=None,
        help="grf: bottom-up with force plates (default when the trial has them); study: no plates",
    )
    p.add_argument("-o", "--output", type=Path, required=True, metavar="TORQUES.csv")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png")
    p.set_defaults(func=cmd_id)

    p = sub.add_parser("synth", help="synthesize walking under a load or limp from normal torques")
    p.add_argument(
        "reference",
        type=Path,
        nargs="?",
        default=None,
        metavar="REFERENCE.csv",
        help="normal walking angles CSV (default: the built-in normal gait)",
    )
    p.add_argument(
        "--condition", choices=("normal", "backpack", "thigh", "limp", "stiff-knee"), default="normal"
    )
    p.add_argument(
        "--load",
        default=None,
        metavar="KG|%BW",
        help="backpack or thigh load: kg, or e.g. '20%%' of body weight",
    )
    p.add_argument(
        "--severity", type=float, default=None, metavar="S", help="limp severity 0-1 (default 0.5)"
    )
    p.add_argument(
        "--side", choices=("right", "left"), default="right", help="painful / stiff side (default right)"
    )
    p.add_argument("--steps", type=int, default=10, metavar="N", help="single-support steps (default 10)")
    p.add_argument(
        "--frequency",
        type=float,
        default=2.0,
        metavar="HZ",
        help="tracking natural frequency, 0 = open loop (default 2)",
    )
    p.add_argument(
        "--damping", type=float, default=1.0, metavar="ZETA", help="tracking damping ratio (default 1)"
    )
    p.add_argument("--step", type=float, default=1e-3, metavar="S", help="RK4 step [s] (default 0.001)")
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ", help="output rate (default 100)")
    p.add_argument("--periodic", action="store_true", help="the reference CSV is one periodic stride")
    p.add_argument(
        "--switching",
        choices=("event", "schedule"),
        default="event",
        help="heel strike when the swing heel reaches the floor (default), or at the reference's times",
    )
    _body_args(p)
    _smoothing_args(p)
    p.add_argument("-o", "--output", type=Path, required=True, metavar="OUT.csv")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png")
    p.set_defaults(func=cmd_synth)

    p = sub.add_parser("play", help="animate a walk in the browser (meshcat), or export it as one HTML file")
    p.add_argument(
        "file", type=Path, metavar="FILE.csv", help="angles CSV (measured, or written by gaitlab synth)"
    )
    p.add_argument(
        "--compare", type=Path, default=None, metavar="OTHER.csv", help="a second walk, as a ghost"
    )
    p.add_argument("--side-by-side", action="store_true", help="draw the second walk beside the first")
    p.add_argument(
        "--html", type=Path, default=None, metavar="OUT.html", help="write a self-contained HTML file instead"
    )
    p.add_argument("--zmq-url", default=None, help="draw into a running meshcat server")
    p.add_argument("--open", action="store_true", help="open the browser")
    _body_args(p)
    p.set_defaults(func=cmd_play)

    p = sub.add_parser(
        "reproduce", help="the study end to end: angles, dynamics, synthesis, matrices, report"
    )
    p.add_argument(
        "--data", default=None, metavar="DIR", help="real recordings (default $GAITLAB_DATA; none: offline)"
    )
    p.add_argument("--offline", action="store_true", help="ignore any data folder: built-in normal gait only")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--per-class", type=int, default=20, metavar="N", help="walks per class (default 20)")
    p.add_argument(
        "-o", "--out", default="gaitlab-study", metavar="OUTDIR", help="output folder (default gaitlab-study)"
    )
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser("compare", help="distance matrix between angle or torque sequences (CSV files)")
    p.add_argument("sequences", nargs="+", type=Path, metavar="SEQ.csv")
    p.add_argument(
        "--signal", choices=("angles", "torques"), default="angles", help="what the files hold (labels only)"
    )
    p.add_argument("--method", choices=("gap", "frobenius", "martin", "dtw"), default="gap")
    p.add_argument("--order", type=int, default=8, help="ARMA model order for subspace distances (default 8)")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="MATRIX.csv")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("batch", help="every trial of a folder: angles, cycles, torques; resumable, parallel")
    p.add_argument("data_dir", type=Path, metavar="DATA_DIR", help="folder of trials (searched recursively)")
    p.add_argument("-o", "--out", type=Path, required=True, metavar="OUT_DIR")
    p.add_argument("--workers", type=int, default=1, metavar="N", help="worker processes (default 1)")
    p.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786"
    )
    p.add_argument("--mode", choices=("auto", "grf", "study"), default="auto")
    p.add_argument(
        "--mass",
        dest="batch_mass",
        type=float,
        default=None,
        metavar="KG",
        help="body mass where a trial has none",
    )
    p.add_argument(
        "--height",
        dest="batch_height",
        type=float,
        default=None,
        metavar="M",
        help="stature where a trial has none",
    )
    p.add_argument("--table", choices=_TABLES, default="winter")
    p.add_argument("--max-gap", type=int, default=10, metavar="FRAMES")
    p.add_argument(
        "--trim", action="store_true", help="cut trials to their longest stretch without long gaps"
    )
    p.add_argument(
        "--timeout", type=float, default=600.0, metavar="S", help="per-trial time limit (default 600)"
    )
    p.add_argument("--matrix", action="append", default=[], metavar="SIGNAL:METHOD", help="e.g. angles:dtw")
    p.add_argument("--block", type=int, default=256, metavar="N", help="sequences per matrix block")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary table")
    p.set_defaults(func=cmd_batch)

    p = sub.add_parser("data", help="the registry of public walking datasets")
    p.add_argument("action", choices=("list", "fetch", "verify"))
    p.add_argument("name", nargs="?", default=None, help="dataset name (see 'gaitlab data list')")
    p.add_argument(
        "--dir",
        "--data",
        dest="dir",
        default=None,
        metavar="DIR",
        help="data folder (default: $GAITLAB_DATA, else the user cache)",
    )
    p.set_defaults(func=cmd_data)

    p = sub.add_parser("demo", help="inverse dynamics of the built-in normal gait (no download)")
    p.add_argument("--mass", type=float, default=75.0, metavar="KG")
    p.add_argument("--height", type=float, default=1.75, metavar="M")
    p.add_argument("--table", choices=_TABLES, default="winter")
    p.add_argument("--strides", type=int, default=2)
    p.add_argument("--rate", type=float, default=100.0, metavar="HZ")
    p.add_argument(
        "-o", "--out", default="gaitlab-demo", metavar="DIR", help="output folder (default gaitlab-demo)"
    )
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    # which defaults the user overrode (mass/height from a file unless given)
    args.mass_given = any(x == "--mass" or x.startswith("--mass=") for x in argv)
    args.height_given = any(x == "--height" or x.startswith("--height=") for x in argv)
    args.cutoff_given = any(x == "--cutoff" or x.startswith("--cutoff=") for x in argv)
    try:
        return int(args.func(args))
    except GaitlabError as exc:
        print(f"gaitlab: error: {exc}", file=sys.stderr)
        return 2
