"""Force-plate inverse dynamics against the lab's own values stored in kineticstoolkit/walk.c3d.

The file carries a conventional-gait-model analysis: joint angles [deg] and moments, declared
'Nmm' but sized as N·mm/kg (so / 1000 gives N·m/kg), extensor (hip, knee) and plantarflexor
(ankle) positive in the X (sagittal) component — the opposite sign of gaitlab's flexion /
dorsiflexion-positive torques. Compared over each single-support phase.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.dynamics.trial import Trial, load_trial, subject_body, trial_inverse_dynamics


@pytest.fixture(scope="module")
def trial(data_dir: Path) -> Trial:
    return load_trial(data_dir / "kineticstoolkit" / "walk.c3d")


def _single_support(trial: Trial, side: str) -> np.ndarray:
    other = "left" if side == "r" else "right"
    ev = trial.kinematics.events
    t = trial.recording.time_s
    toe_off = sorted(e.time_s for e in ev if e.kind == "toe_off" and e.side == other)
    strikes = sorted(e.time_s for e in ev if e.kind == "heel_strike" and e.side == other)
    a = toe_off[0]
    b = min(h for h in strikes if h > a)
    return (t >= a) & (t <= b)


@pytest.mark.parametrize("side", ["r", "l"])
def test_moments_match_the_lab(trial: Trial, side: str) -> None:
    outputs = trial.recording.metadata["model_outputs"]
    body = subject_body(trial)  # 73.4 kg, 1.639 m from the file
    assert body.mass_kg == pytest.approx(73.4, abs=0.1)
    result = trial_inverse_dynamics(trial, body, "grf")
    sel = _single_support(trial, side)
    limits = {"hip": (0.95, 0.25), "knee": (0.98, 0.15), "ankle": (0.99, 0.05)}
    for joint, name in (("hip", "HipMoment"), ("knee", "KneeMoment"), ("ankle", "AnkleMoment")):
        lab = -outputs[f"{side.upper()}{name}"][:, 0] / 1000.0
        ours = result.torque(f"{joint}_{side}") / body.mass_kg
        ok = sel & np.isfinite(lab)
        r = np.corrcoef(ours[ok], lab[ok])[0, 1]
        rms = np.sqrt(np.mean((ours[ok] - lab[ok]) ** 2))
        assert r >= limits[joint][0] and rms <= limits[joint][1], f"{joint}_{side}: r={r:.3f} rms={rms:.3f}"
