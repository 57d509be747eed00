"""One trial to the bytes of its output files, as a worker runs it (discovery → **trial** → executors).

:func:`compute_trial` runs one :class:`~gaitlab.batch.discovery.TrialInputs` through
:mod:`gaitlab.dynamics.trial` (markers → angles → cycles → torques) with the run's
:class:`TrialParameters` and returns the bytes of ``angles.csv``, ``torques.csv`` and
``cycles.json``. :func:`process_trial` turns that into a :class:`TrialOutcome` that never raises:
it is what local workers (:mod:`~gaitlab.batch.workers`) and Dask tasks (:mod:`~gaitlab.batch.cluster`)
run, sent to them by reference, so it stays a module-level function here. Nothing here writes
into the output folder; the calling process does (:mod:`~gaitlab.batch.outputs`).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

import gaitlab
from gaitlab.batch.discovery import SUBJECT, TrialInputs
from gaitlab.body.anthropometry import Body, build_body
from gaitlab.body.model import GaitModel
from gaitlab.dynamics.inverse import inverse_dynamics
from gaitlab.dynamics.trial import MEASURED_SMOOTHING, Trial, load_trial, subject_body, trial_inverse_dynamics
from gaitlab.errors import AnthropometryError, FormatError, GaitlabError
from gaitlab.io import read_angles_csv, write_table_csv
from gaitlab.io.recording import Event
from gaitlab.kinematics import cut_cycles

_LAYOUT = 1  # version of the output layout, part of every trial's fingerprint


@dataclass(frozen=True)
class TrialParameters:
    """What a trial's outputs depend on besides its input files (part of ``done.json``).

    Attributes:
        mode: ``"auto"`` (``grf`` when the trial has force plates, else ``study``), ``"grf"``
            or ``"study"``.
        mass_kg, height_m: used where neither ``subject.json`` nor the file gives them [kg, m];
            without any height, a marker trial's stature comes from its leg length.
        table: segment table.
        max_gap, trim: marker gap filling (:func:`gaitlab.dynamics.trial.load_trial`).
        reader_kwargs: passed to the reader (e.g. ``fps``, ``metres_per_pixel`` for video CSVs).
    """

    mode: Literal["auto", "grf", "study"] = "auto"
    mass_kg: float | None = None
    height_m: float | None = None
    table: str = "winter"
    max_gap: int = 10
    trim: bool = False
    reader_kwargs: Mapping[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {
            **{k: getattr(self, k) for k in ("mode", "mass_kg", "height_m", "table", "max_gap", "trim")},
            "reader_kwargs": dict(sorted(self.reader_kwargs.items())),
        }

    def fingerprint(self) -> str:
        """SHA-256 of the parameters, the output layout and the gaitlab version."""
        text = json.dumps(
            {**self.as_dict(), "layout": _LAYOUT, "gaitlab": gaitlab.__version__}, sort_keys=True
        )
        return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class TrialOutcome:
    """What a worker sends back: its files' bytes, or the error (nothing is written yet)."""

    name: str
    ok: bool
    files: Mapping[str, bytes] = field(default_factory=dict)
    error: str = ""
    message: str = ""
    info: Mapping[str, Any] = field(default_factory=dict)
    seconds: float = 0.0


def _subject_file(path: Path) -> dict[str, float]:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise FormatError(
            path, f'expected a JSON object like {{"mass_kg": 72.6, "height_m": 1.8}}: {exc}'
        ) from exc
    if not isinstance(data, dict) or not set(data) <= {"mass_kg", "height_m"}:
        raise FormatError(path, f"expected the keys mass_kg and/or height_m, got {data!r:.80}")
    for key, value in data.items():
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise AnthropometryError(f"{path}: {key} must be a number, got {value!r}")
    return {k: float(v) for k, v in data.items()}


def _body(
    base: Path, inputs: TrialInputs, params: TrialParameters, trial: Trial | None
) -> tuple[Body, dict[str, str]]:
    """The body, and where its mass and height came from: ``subject.json``, the file, the parameters.

    The message of an out-of-range number names its source.
    """
    subject = _subject_file(base / inputs.subject) if inputs.subject else {}
    meta = trial.recording.metadata if trial is not None else {}
    found: dict[str, tuple[float, str]] = {}
    for key, default in (("mass_kg", params.mass_kg), ("height_m", params.height_m)):
        if key in subject:
            found[key] = (subject[key], str(inputs.subject))
        elif meta.get(f"subject_{key}") is not None:
            found[key] = (float(meta[f"subject_{key}"]), f"{inputs.path} (subject_{key})")
        elif default is not None:
            found[key] = (float(default), f"the batch's {key} parameter")
    if "mass_kg" not in found:
        raise AnthropometryError(
            f"{inputs.path}: no body mass: the file has none, there is no {SUBJECT} beside it "
            "and no mass_kg was given (--mass KG)"
        )
    if trial is None and "height_m" not in found:
        raise AnthropometryError(
            f"{inputs.path}: an angles table carries no stature; give height_m or a {SUBJECT}"
        )
    mass, height = found["mass_kg"][0], found["height_m"][0] if "height_m" in found else None
    try:
        if trial is None:
            body = build_body(mass, found["height_m"][0], params.table)
        else:
            body = subject_body(trial, mass, height, params.table)
    except AnthropometryError as exc:
        where = "; ".join(f"{k} {v:g} from {src}" for k, (v, src) in found.items())
        raise AnthropometryError(f"{inputs.path}: {exc} ({where})") from exc
    return body, {f"{k}_from": src for k, (_, src) in found.items()}


def _table_bytes(
    time_s: np.ndarray, stance: np.ndarray, values: np.ndarray, comments: Mapping[str, object]
) -> bytes:
    """A gaitlab CSV's bytes, as :func:`gaitlab.io.write_table_csv` writes it (one format)."""
    with tempfile.TemporaryDirectory(prefix="gaitlab-batch-") as tmp:
        return write_table_csv(
            Path(tmp) / "table.csv", time_s, stance, values, comments=comments
        ).read_bytes()


def _events_from_stance(time_s: np.ndarray, stance: np.ndarray) -> list[Event]:
    """Heel strikes where the stance label switches (the inverse of ``stance_from_events``)."""
    switches = np.flatnonzero(stance[1:] != stance[:-1]) + 1
    return [Event("heel_strike", str(stance[k]), float(time_s[k]), "stance") for k in switches]  # type: ignore[arg-type]


def compute_trial(
    data_dir: str | os.PathLike[str], inputs: TrialInputs, params: TrialParameters
) -> tuple[dict[str, bytes], dict[str, Any]]:
    """The bytes of a trial's output files, and its frames, mode and cycle counts.

    Raises:
        GaitlabError: a subclass naming the file and the problem (reader, units, markers, gaps,
            events, anthropometry, dynamics).
    """
    base = Path(data_dir)
    if inputs.kind == "angles":
        trajectory = read_angles_csv(base / inputs.path)
        body, origin = _body(base, inputs, params, None)
        result: Any = inverse_dynamics(GaitModel.from_body(body), trajectory, MEASURED_SMOOTHING)
        time_s, stance, angles = trajectory.time_s, trajectory.stance, trajectory.angles_rad
        events, mode, extra = _events_from_stance(time_s, stance), "table", {}
    else:
        trial = load_trial(
            base / inputs.path,
            forces=inputs.forces and base / inputs.forces,
            static=inputs.static and base / inputs.static,
            max_gap=params.max_gap,
            trim=params.trim,
            **params.reader_kwargs,
        )
        body, origin = _body(base, inputs, params, trial)
        mode = params.mode if params.mode != "auto" else ("grf" if trial.recording.force_plates else "study")
        result = trial_inverse_dynamics(trial, body, mode, MEASURED_SMOOTHING)
        kin = trial.kinematics
        time_s, stance, angles, events = kin.time_s, kin.stance, kin.angles_rad, list(kin.events)
        extra = {
            "marker_set": kin.metadata.get("marker_set"),
            "flags": list(kin.flags),
            "gaps": trial.gaps.summary(),
        }
    cycles = {side: cut_cycles(time_s, events, side) for side in ("right", "left")}
    record = {
        "source": inputs.path,
        **extra,
        "frames": int(time_s.shape[0]),
        "mode": mode,
        "body": {"mass_kg": body.mass_kg, "height_m": body.height_m, "table": params.table, **origin},
        "events": [
            {
                "kind": e.kind,
                "side": e.side,
                "time_s": e.time_s,
                "source": e.source,
                "frame": int(np.argmin(np.abs(time_s - e.time_s))),
            }
            for e in sorted(events, key=lambda e: (e.time_s, e.side, e.kind))
        ],
        "cycles": {
            side: [
                {"start_frame": a, "end_frame": b, "start_s": float(time_s[a]), "end_s": float(time_s[b])}
                for a, b in pairs
            ]
            for side, pairs in cycles.items()
        },
    }
    torque_notes = {"source": inputs.path, "units": "N·m", "mode": mode, "body_mass_kg": f"{body.mass_kg:g}"}
    files = {
        "angles.csv": _table_bytes(time_s, stance, angles, {"source": inputs.path, "units": "rad"}),
        "torques.csv": _table_bytes(result.time_s, result.stance, result.torques_nm, torque_notes),
        "cycles.json": (json.dumps(record, indent=1, sort_keys=True) + "\n").encode(),
    }
    return files, facts(record)


def facts(record: Mapping[str, Any]) -> dict[str, Any]:
    """The summary columns of a ``cycles.json`` record."""
    cycles = record["cycles"]
    return {
        "frames": record["frames"],
        "mode": record["mode"],
        "cycles_right": len(cycles["right"]),
        "cycles_left": len(cycles["left"]),
    }


def process_trial(data_dir: str, inputs: TrialInputs, params: TrialParameters) -> TrialOutcome:
    """:func:`compute_trial` as an outcome: never raises for a trial's sake.

    An exception that is not a gaitlab error (a bug rather than a bad file) is returned too,
    its type prefixed ``internal``, so that one trial cannot stop a batch.
    """
    t0 = time.perf_counter()
    try:
        files, info = compute_trial(data_dir, inputs, params)
    except Exception as exc:  # noqa: BLE001 - reported per trial, see the docstring
        kind = type(exc).__name__ if isinstance(exc, GaitlabError) else f"internal {type(exc).__name__}"
        return TrialOutcome(
            inputs.name, False, error=kind, message=str(exc), seconds=time.perf_counter() - t0
        )
    return TrialOutcome(inputs.name, True, files=files, info=info, seconds=time.perf_counter() - t0)


#: What an executor is handed per trial, and what it calls with each outcome.
Job = tuple[TrialInputs, TrialParameters]
Report = Callable[[TrialOutcome], None]
