"""The ``gaitlab`` command line (top layer: calls the public API only).

:func:`main` is the console script (``gaitlab = "gaitlab.cli:main"``) and ``python -m gaitlab``;
:func:`build_parser` assembles the subcommands, each registered, with its handler, by the module
of its family:

* :mod:`~gaitlab.cli.model`: ``model`` (the body as URDF) and ``demo`` (the built-in normal gait).
* :mod:`~gaitlab.cli.trials`: ``angles`` and ``id``, one recorded trial to angles or torques.
* :mod:`~gaitlab.cli.markers`: ``markers``, the role → marker table of a file before any computation.
* :mod:`~gaitlab.cli.synth`: ``synth`` (a walk under a load or a limp) and ``play`` (watch it).
* :mod:`~gaitlab.cli.study`: ``reproduce`` (the study end to end) and ``compare`` (a distance matrix).
* :mod:`~gaitlab.cli.data`: ``batch`` (a folder of trials) and ``data`` (the public datasets).
* :mod:`~gaitlab.cli.common`: the argument groups and outputs several subcommands share.

Heavy or optional parts (the pipeline, plots, the viewer, Dask) are imported inside the handlers,
so ``gaitlab --help`` stays fast and works without the extras.
"""

from __future__ import annotations

import argparse
import sys

import gaitlab
from gaitlab import GaitlabError
from gaitlab.cli import data, markers, model, study, synth, trials

__all__ = ["build_parser", "main"]

# the order of ``gaitlab --help``
_SUBCOMMANDS = (
    model.add_model,
    trials.add_angles,
    trials.add_id,
    markers.add_markers,
    synth.add_synth,
    synth.add_play,
    study.add_reproduce,
    study.add_compare,
    data.add_batch,
    data.add_data,
    model.add_demo,
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gaitlab", description="Simulate and analyse human walking with a sagittal rigid-body model."
    )
    parser.add_argument("--version", action="version", version=f"gaitlab {gaitlab.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for add_subcommand in _SUBCOMMANDS:
        add_subcommand(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except GaitlabError as exc:
        print(f"gaitlab: error: {exc}", file=sys.stderr)
        return 2
