"""What several ``gaitlab`` subcommands share: argument groups, the body and smoothing they
describe, and the torque table they print and write (top layer: calls the public API only).

The argument groups (:func:`add_body_args`, :func:`add_trial_args`, :func:`add_smoothing_args`,
:func:`add_output_args`) give every subcommand that takes them the same options, defaults and
help; :func:`body_from` and :func:`smoothing_from` turn the parsed options back into
:class:`gaitlab.Body` and :class:`gaitlab.Smoothing`.

Options whose absence means something (``id`` of a marker file takes mass and height from the
file, and its own smoothing) parse to ``None`` when not given, and these two functions fill in the
documented defaults: argparse then tells given from not given, abbreviations included.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import gaitlab

TABLES = ("winter", "deleva-male", "deleva-female", "paper")
DEFAULT_MASS_KG = 75.0
DEFAULT_HEIGHT_M = 1.75
DEFAULT_CUTOFF_HZ = 6.0


def add_body_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mass", type=float, metavar="KG", help=f"body mass [kg] (default {DEFAULT_MASS_KG:g})")
    p.add_argument("--height", type=float, metavar="M", help=f"stature [m] (default {DEFAULT_HEIGHT_M:g})")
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
    add_markers_arg(p)


def add_markers_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--markers",
        type=Path,
        default=None,
        metavar="MAP.toml",
        help='roles to marker names (role = "marker" or ["m1", "m2"]), over the ones found from the labels',
    )


def add_smoothing_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--filter",
        choices=("butterworth", "savgol", "none"),
        default="butterworth",
        help="smoothing before differentiation (default butterworth)",
    )
    p.add_argument(
        "--cutoff", type=float, metavar="HZ", help=f"Butterworth cut-off [Hz] (default {DEFAULT_CUTOFF_HZ:g})"
    )
    p.add_argument(
        "--window", type=int, default=11, metavar="FRAMES", help="Savitzky-Golay window (default 11)"
    )


def add_output_args(p: argparse.ArgumentParser, metavar: str) -> None:
    """The table a subcommand writes (``-o``, required) and the optional figure of it (``--plot``)."""
    p.add_argument("-o", "--output", type=Path, required=True, metavar=metavar)
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png")


def body_from(a: argparse.Namespace) -> gaitlab.Body:
    """The body of :func:`add_body_args`, mass and height defaulted where not given."""
    mass_kg = DEFAULT_MASS_KG if a.mass is None else a.mass
    height_m = DEFAULT_HEIGHT_M if a.height is None else a.height
    return gaitlab.build_body(mass_kg, height_m, a.table, ground_pivot=a.pivot)


def smoothing_from(a: argparse.Namespace, default_cutoff_hz: float = DEFAULT_CUTOFF_HZ) -> gaitlab.Smoothing:
    """The smoothing of :func:`add_smoothing_args`, at ``default_cutoff_hz`` unless ``--cutoff`` is given."""
    cutoff_hz = default_cutoff_hz if a.cutoff is None else a.cutoff
    return gaitlab.Smoothing(method=a.filter, cutoff_hz=cutoff_hz, window=a.window)


def torque_summary(result: gaitlab.InverseDynamics, mass_kg: float) -> str:
    lines = [f"{'joint':<11} {'min N·m':>9} {'max N·m':>9} {'peak N·m/kg':>12}"]
    for k, name in enumerate(gaitlab.JOINTS):
        tau = result.torques_nm[:, k]
        lines.append(f"{name:<11} {tau.min():9.1f} {tau.max():9.1f} {np.abs(tau).max() / mass_kg:12.2f}")
    return "\n".join(lines)


def write_torques(result: gaitlab.InverseDynamics, out: Path, plot: Path | None, title: str) -> None:
    gaitlab.write_table_csv(out, result.time_s, result.stance, result.torques_nm)
    if plot is not None:
        from gaitlab.figures import plot_series

        plot_series(result.time_s, result.stance, result.torques_nm, plot, ylabel="N·m", title=title)
