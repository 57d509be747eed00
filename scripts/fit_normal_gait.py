"""Fit gaitlab's built-in normal gait from real walking trials by gaitlab's own pipeline.

Runs :func:`gaitlab.dynamics.trial.load_trial` (read → align → fill gaps → sagittal kinematics and
gait events) on each real normal trial of :data:`TRIALS`, cuts its right strides (right heel
strike to right heel strike, :func:`gaitlab.kinematics.cut_cycles`), expresses each stride in
trunk-pitch coordinates (:func:`gaitlab.trajectory.to_trunk_pitch`), time-normalises it to
:data:`N_POINTS` samples, averages the strides (the arms over the trials that have arm
markers only) and fits each coordinate with a Fourier series. The result is
``gaitlab/data/normal_gait.json``; ``docs/normal_gait.md`` gives the method and the figures
this script prints.

Usage::

    python scripts/fit_normal_gait.py --data DATA_DIR -o gaitlab/data/normal_gait.json
    python scripts/fit_normal_gait.py --data DATA_DIR --check   # exit 1 if the JSON is stale

``DATA_DIR`` may also come from the ``GAITLAB_DATA`` environment variable. The output is
deterministic.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from gaitlab.dynamics.trial import load_trial
from gaitlab.joints import JOINTS
from gaitlab.kinematics import cut_cycles, time_normalise
from gaitlab.trajectory import to_trunk_pitch


class TrialSpec(NamedTuple):
    """One real trial: files relative to the data folder, and who walked."""

    walk: str
    subject: str
    forces: str | None = None
    static: str | None = None


#: The real normal trials whose kinematics give all 11 angles. The two BMC trials are counted
#: as two subjects: their files do not say who walked, and their segment lengths differ by
#: more than marker placement explains (shank 0.45 vs 0.41 m, foot 0.215 vs 0.201 m).
#: ``kineticstoolkit/Eb015pr.c3d`` is left out: a 2.66 s stride at 0.25 m/s is not normal speed.
TRIALS = (
    TrialSpec(
        "opensim-gait2354/subject01_walk1.trc",
        "opensim-subject01",
        forces="opensim-gait2354/subject01_walk1_grf.mot",
        static="opensim-gait2354/subject01_static.trc",
    ),
    TrialSpec("bmc/walk1.trc", "bmc-walk1", forces="bmc/walk1.forces"),
    TrialSpec("bmc/walk2.trc", "bmc-walk2", forces="bmc/walk2.forces"),
    TrialSpec("kineticstoolkit/walk.c3d", "kineticstoolkit-walk"),
    TrialSpec("kineticstoolkit/Qualisys.c3d", "qualisys-sample"),
)
#: trunk_pitch + the 10 body joints: column 0 of the trunk-pitch coordinates is the trunk.
COORDS = ("trunk_pitch", *JOINTS[1:])
ARMS = ("shoulder_r", "elbow_r", "shoulder_l", "elbow_l")
N_POINTS = 101
N_HARMONICS = 8
NAME = "gaitlab-normal-v2"


def fourier_basis(phase: np.ndarray, n: int) -> np.ndarray:
    """Design matrix ``[1, cos 2πkφ (k=1..n), sin 2πkφ (k=1..n)]``, shape (len(φ), 2n+1)."""
    arg = 2.0 * np.pi * np.outer(phase, np.arange(1, n + 1))
    return np.hstack([np.ones((len(phase), 1)), np.cos(arg), np.sin(arg)])


def fit_series(phase: np.ndarray, y: np.ndarray, n: int) -> tuple[np.ndarray, float]:
    """Least-squares Fourier coefficients ``[mean, cos..., sin...]`` and the fit RMS."""
    basis = fourier_basis(phase, n)
    c = np.linalg.lstsq(basis, y, rcond=None)[0]
    return c, float(np.sqrt(np.mean((basis @ c - y) ** 2)))


def series_values(coordinates: dict[str, Any], phase: np.ndarray) -> dict[str, np.ndarray]:
    """Evaluate the JSON ``coordinates`` block (``mean``, ``cos``, ``sin``) at ``phase``."""
    out = {}
    for name, c in coordinates.items():
        coef = np.concatenate([[c["mean"]], c["cos"], c["sin"]])
        out[name] = fourier_basis(phase, len(c["cos"])) @ coef
    return out


def ground_angle(get: Any, side: str) -> Any:
    """Derived stance-foot pitch: trunk_pitch − hip_s + knee_s − ankle_s (``get(name)``)."""
    return get("trunk_pitch") - get(f"hip_{side}") + get(f"knee_{side}") - get(f"ankle_{side}")


def trial_strides(data_dir: Path, spec: TrialSpec) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The right strides of one trial, time-normalised, and a summary of the trial.

    Each stride: ``values`` (N_POINTS, 11) in :data:`COORDS` order [rad], ``stride_s`` [s],
    and the phases of left heel strike and of both toe-offs inside it (None when absent).
    """
    forces, static = (None if rel is None else data_dir / rel for rel in (spec.forces, spec.static))
    trial = load_trial(data_dir / spec.walk, forces=forces, static=static)
    kin = trial.kinematics
    t = kin.time_s
    coords = to_trunk_pitch(kin.angles_rad, kin.stance)
    strides = []
    for a, b in cut_cycles(t, kin.events, "right"):

        def phase_of(kind: str, side: str, a: int = a, b: int = b) -> float | None:
            inside = [
                e.time_s for e in kin.events if (e.kind, e.side) == (kind, side) and t[a] < e.time_s < t[b]
            ]
            return (inside[0] - t[a]) / (t[b] - t[a]) if inside else None

        lhs = phase_of("heel_strike", "left")
        if lhs is None:
            continue  # not a whole stride of alternating steps
        strides.append(
            {
                "values": time_normalise(coords[a : b + 1], N_POINTS),
                "stride_s": float(t[b] - t[a]),
                "left_heel_strike": lhs,
                "right_toe_off": phase_of("toe_off", "right"),
                "left_toe_off": phase_of("toe_off", "left"),
            }
        )
    summary = {
        "file": spec.walk,
        "subject": spec.subject,
        "rate_hz": round(trial.recording.rate_hz, 3),
        "marker_set": kin.metadata["marker_set"],
        "arms": "arms_neutral" not in kin.flags,
        "flags": list(kin.flags),
        "strides": len(strides),
        "stride_time_s": [round(x["stride_s"], 4) for x in strides],
        "left_heel_strike_phase": [round(x["left_heel_strike"], 4) for x in strides],
    }
    return strides, summary


def _mean(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return float(np.mean(known)) if known else None


def build(data_dir: Path, previous: dict[str, Any] | None = None) -> tuple[dict, dict]:
    """Run the whole fit on the trials under ``data_dir``.

    Args:
        data_dir: the data folder (``opensim-gait2354/``, ``bmc/``, ``kineticstoolkit/``).
        previous: the JSON being replaced, for the range comparison in the report.

    Returns:
        The JSON document (floats rounded to 8 significant digits) and diagnostics in degrees.
    """
    files = [data_dir / f for s in TRIALS for f in (s.walk, s.forces, s.static) if f]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise FileNotFoundError(f"missing {', '.join(missing)}")
    strides, trials, owner = [], [], []
    for k, spec in enumerate(TRIALS):
        found, summary = trial_strides(data_dir, spec)
        if not found:
            raise RuntimeError(f"{spec.walk}: no complete right stride with a left heel strike inside")
        strides += found
        owner += [k] * len(found)
        trials.append(summary)
    with_arms = [i for i, k in enumerate(owner) if trials[k]["arms"]]
    if not with_arms:
        raise RuntimeError("no trial has arm markers; the arms would be the neutral zero")
    stack = np.stack([s["values"] for s in strides])  # (n_strides, N_POINTS, 11)
    arm_cols = [COORDS.index(a) for a in ARMS]
    mean = stack.mean(axis=0)
    mean[:, arm_cols] = stack[with_arms][:, :, arm_cols].mean(axis=0)
    per_trial = np.stack([stack[np.array(owner) == k].mean(axis=0) for k in range(len(TRIALS))])
    sd = per_trial.std(axis=0, ddof=1)
    arm_trials = sorted({owner[i] for i in with_arms})
    sd[:, arm_cols] = per_trial[arm_trials][:, :, arm_cols].std(axis=0, ddof=1)

    phase = np.linspace(0.0, 1.0, N_POINTS)
    fits = {k: fit_series(phase, mean[:, j], N_HARMONICS) for j, k in enumerate(COORDS)}
    coef = {k: c for k, (c, _) in fits.items()}
    stride_s = float(np.mean([s["stride_s"] for s in strides]))
    lhs = float(np.mean([s["left_heel_strike"] for s in strides]))
    rto = _mean([s["right_toe_off"] for s in strides])
    lto = _mean([s["left_toe_off"] for s in strides])

    def value(k: str, p: Any) -> np.ndarray:
        return fourier_basis(np.atleast_1d(p), N_HARMONICS) @ coef[k]

    d = math.degrees
    grid = np.linspace(0.0, 1.0, 1000, endpoint=False)
    on_grid = {k: value(k, grid) for k in COORDS}
    old = series_values(previous["coordinates"], grid) if previous else {}
    mid = {"r": (lto + lhs) / 2.0, "l": (rto + 1.0) / 2.0}  # middle of single support
    ground = {s: ground_angle(on_grid.get, s) for s in "rl"}
    right_stance = grid < lhs
    subjects = sorted({t["subject"] for t in trials})
    report = {
        "trials": {t["file"]: {k: v for k, v in t.items() if k != "file"} for t in trials},
        "strides_used": {"legs_trunk": len(strides), "arms": len(with_arms)},
        "subjects": len(subjects),
        "stride_time_s": stride_s,
        "left_heel_strike_phase": lhs,
        "toe_off_phase": {"right": rto, "left": lto},
        "fit_rms_deg": {k: d(r) for k, (_, r) in fits.items()},
        "worst_rms_deg_vs_n": {
            n: d(max(fit_series(phase, mean[:, j], n)[1] for j in range(len(COORDS)))) for n in range(4, 11)
        },
        "seam_end_minus_start_deg": {k: d(mean[-1, j] - mean[0, j]) for j, k in enumerate(COORDS)},
        "range_deg": {k: (d(v.min()), d(v.max())) for k, v in on_grid.items()},
        "previous_range_deg": {k: (d(v.min()), d(v.max())) for k, v in old.items()},
        "trial_range_deg": {
            TRIALS[k].walk: {
                c: (d(per_trial[k, :, j].min()), d(per_trial[k, :, j].max()))
                for j, c in enumerate(COORDS)
                if trials[k]["arms"] or c not in ARMS
            }
            for k in range(len(TRIALS))
        },
        "between_trial_sd_deg_mean_max": {
            k: (d(sd[:, j].mean()), d(sd[:, j].max())) for j, k in enumerate(COORDS)
        },
        "mid_single_support_phase": mid,
        "mid_stance_ground_deg": {s: d(ground_angle(lambda k, p=mid[s]: value(k, p)[0], s)) for s in "rl"},
        "stance_ground_range_deg": {
            "r": (d(ground["r"][right_stance].min()), d(ground["r"][right_stance].max())),
            "l": (d(ground["l"][~right_stance].min()), d(ground["l"][~right_stance].max())),
        },
    }

    def r8(x: float | None) -> float | None:
        return None if x is None else float(f"{x:.8g}")

    n_arm_trials = len(arm_trials)
    result = {
        "name": NAME,
        "label": (
            f"built-in normal gait: fitted normative curve (Fourier series) from {len(TRIALS)} real"
            f" trials of {len(subjects)} subjects through gaitlab's marker pipeline"
            " \u2014 not itself a measured trial"
        ),
        "method": (
            "gaitlab.dynamics.trial.load_trial (read, align, gap fill, sagittal kinematics, gait events from"
            " plates, file or markers) on each trial; right strides (right heel strike to right heel"
            " strike, cut_cycles) in trunk-pitch coordinates (to_trunk_pitch), time-normalised to"
            f" {N_POINTS} samples (time_normalise) and averaged with equal weight per stride; arms"
            f" averaged over the {n_arm_trials} trials with arm markers only. stride_time_s and the"
            " event phases are the stride means. Least-squares Fourier fit of each coordinate on the"
            " averaged samples; ground is derived, not fitted."
        ),
        "sources": [
            {"file": f.relative_to(data_dir).as_posix(), "sha256": hashlib.sha256(f.read_bytes()).hexdigest()}
            for f in files
        ],
        "stride_time_s": r8(stride_s),
        "left_heel_strike_phase": r8(lhs),
        "right_toe_off_phase": r8(rto),
        "left_toe_off_phase": r8(lto),
        "n_harmonics": N_HARMONICS,
        "units": "rad",
        "coordinates": {
            k: {
                "mean": r8(c[0]),
                "cos": [r8(x) for x in c[1 : N_HARMONICS + 1]],
                "sin": [r8(x) for x in c[N_HARMONICS + 1 :]],
            }
            for k, c in coef.items()
        },
        "fit_rms_rad": {k: r8(r) for k, (_, r) in fits.items()},
        "between_trial_sd_rad": {k: r8(float(sd[:, j].mean())) for j, k in enumerate(COORDS)},
        # an average of several walkers has no single body; synthesis scales it to its own
        "subject": {"mass_kg": None, "height_m": None},
        "trials": trials,
    }
    return result, report


def _fmt(v: Any) -> str:
    """Compact text for the diagnostics printout."""
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_fmt(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v)


def same(a: Any, b: Any) -> bool:
    """Structural equality with floats compared to the 8-significant-digit rounding."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-7, abs_tol=1e-12)
    return type(a) is type(b) and a == b


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the process exit code."""
    default_out = Path(__file__).resolve().parents[1] / "gaitlab" / "data" / "normal_gait.json"
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--data", default=os.environ.get("GAITLAB_DATA"), help="data folder (default: $GAITLAB_DATA)"
    )
    ap.add_argument("-o", "--output", type=Path, default=default_out, help="JSON file to write")
    ap.add_argument(
        "--check",
        action="store_true",
        help="do not write; exit 1 if the existing JSON differs from a fresh fit",
    )
    ap.add_argument("-q", "--quiet", action="store_true", help="do not print diagnostics")
    args = ap.parse_args(argv)
    if not args.data:
        ap.error("no data directory: pass --data DIR or set GAITLAB_DATA")
    try:
        previous = json.loads(args.output.read_text())
    except (OSError, ValueError):
        previous = None
    try:
        result, report = build(Path(args.data), previous)
    except FileNotFoundError as exc:
        ap.error(str(exc))
    if not args.quiet:
        for key, val in report.items():
            print(f"{key}: {_fmt(val)}")
    text = json.dumps(result, indent=2, ensure_ascii=False) + "\n"
    # one line per list of scalars, for a readable file
    text = re.sub(r"\[\s+([^\[\]{}]*?)\s+\]", lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
    if args.check:
        ok = previous is not None and same(previous, json.loads(text))
        print(f"{args.output}: {'up to date' if ok else 'DIFFERS from a fresh fit'}")
        return 0 if ok else 1
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(text)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
