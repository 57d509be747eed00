"""What several ``gaitlab`` subcommands share: argument groups, the body and smoothing they
describe, and the torque table they print and write (top layer: calls the public API only).

The argument groups (:func:`add_body_args`, :func:`add_trial_args`, :func:`add_smoothing_args`,
:func:`add_output_args`) give every subcommand that takes them the same options, defaults and
help; :func:`body_from` and :func:`smoothing_from` turn the parsed options back into
:class:`gaitlab.Body` and :class:`gaitlab.Smoothing`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import gaitlab

TABLES = ("winter", "deleva-male", "deleva-female", "paper")


def add_body_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mass", type=float, default=75.0, metavar="KG", help="body mass [kg] (default 75)")
    p.add_argument("--height", type=float, default=1.75, metavar="M", help="stature [m] (default 1.75)")
    p.add_argument("--table", choices=TABLES, default="winter", help="segment table (default winter)")
    p.add_argument(
        "--pivot",
        type=float,
        default=None,
        metavar="FRACTION",
        help="ground pivot on the sole, fraction of foot length from heel (0) to toe (1); default below the ankle",
    )


def add_trial_args(p: argparse.ArgumentParser) -> None:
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


def add_smoothing_args(p: argparse.ArgumentParser) -> None:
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


def add_output_args(p: argparse.ArgumentParser, metavar: str) -> None:
    """The table a subcommand writes (``-o``, required) and the optional figure of it (``--plot``)."""
    p.add_argument("-o", "--output", type=Path, required=True, metavar=metavar)
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png")


def body_from(a: argparse.Namespace) -> gaitlab.Body:
    return gaitlab.build_body(a.mass, a.height, a.table, ground_pivot=a.pivot)


def smoothing_from(a: argparse.Namespace) -> gaitlab.Smoothing:
    return gaitlab.Smoothing(method=a.filter, cutoff_hz=a.cutoff, window=a.window)


def torque_summary(result: gaitlab.InverseDynamics, mass_kg: float) -> str:
    lines = [f"{'joint':<11} {'min N·m':>9} {'max N·m':>9} {'peak N·m/kg':>12}"]
    for k, name in enumerate(gaitlab.JOINTS):
        tau = result.torques_nm[:, k]
        lines.append(f"{name:<11} {tau.min():9.1f} {tau.max():9.1f} {np.abs(tau).max() / mass_kg:12.2f}")
    return "\n".join(lines)


def write_torques(result: gaitlab.InverseDynamics, out: Path, plot: Path | None, title: str) -> None:
    gaitlab.write_table_csv(out, result.time_s, result.stance, result.torques_nm)
    if plot is not None:
        from gaitlab.plots import plot_series

        plot_series(result.time_s, result.stance, result.torques_nm, plot, ylabel="N·m", title=title)
