"""Every real trial from file to plotted torques: load → events → cycles → angles → torques → PNG.

One row per trial of the shared data (``GAITLAB_DATA``; skipped without it), through
:mod:`gaitlab.dynamics.trial` and through the ``gaitlab id`` command. The physics is checked loosely
against normal walking: peak knee flexion in swing and the ankle plantarflexor peak in
force-plate mode (per kg). ``Eb015pr.c3d`` is a very slow (0.24 m/s), asymmetric walker whose
left knee flexes only about 30° in swing; its rows say so. The figures are in
``docs/kinematics.md`` ("End to end").
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from gaitlab.cli import main
from gaitlab.dynamics import trial as pipeline
from gaitlab.figures import plot_series
from gaitlab.kinematics import cut_cycles

#: Body mass for files that carry none [kg].
DEFAULT_MASS_KG = 70.0


@dataclass(frozen=True)
class Case:
    path: str
    forces: str | None = None
    static: str | None = None
    trim: bool = False
    #: (low, high) peak knee flexion in swing [deg], per side ("r", "l"); None: not checked.
    knee_deg: tuple[tuple[float, float] | None, tuple[float, float] | None] = ((50, 75), (50, 75))
    #: (low, high) most negative ankle torque in force-plate mode [N·m/kg], per side.
    ankle_nm_kg: tuple[tuple[float, float] | None, tuple[float, float] | None] = ((-1.9, -1.0), (-1.9, -1.0))


CASES = {
    "gait2354": Case(
        "opensim-gait2354/subject01_walk1.trc",
        "opensim-gait2354/subject01_walk1_grf.mot",
        "opensim-gait2354/subject01_static.trc",
    ),
    "bmc_walk1": Case("bmc/walk1.trc", "bmc/walk1.forces"),
    "bmc_walk2": Case("bmc/walk2.trc", "bmc/walk2.forces"),
    # One stride of the right side; the left is the right half a stride later. No plates.
    "winter": Case("bmc/WinterTableA1.txt", knee_deg=((50, 75), None), ankle_nm_kg=(None, None)),
    "ktk_walk": Case("kineticstoolkit/walk.c3d"),
    "qualisys": Case("kineticstoolkit/Qualisys.c3d"),
    # Slow walker: the plates see the right foot only, and the left knee stays stiff in swing.
    "eb015pr": Case(
        "kineticstoolkit/Eb015pr.c3d",
        trim=True,
        knee_deg=((55, 75), (20, 40)),
        ankle_nm_kg=((-1.3, -0.6), None),
    ),
}


@pytest.fixture(scope="module")
def trials(data_dir: Path) -> dict[str, pipeline.Trial]:
    out = {}
    for name, case in CASES.items():
        out[name] = pipeline.load_trial(
            data_dir / case.path,
            forces=data_dir / case.forces if case.forces else None,
            static=data_dir / case.static if case.static else None,
            trim=case.trim,
        )
    return out


def _mass(trial: pipeline.Trial) -> float:
    return float(trial.recording.metadata.get("subject_mass_kg") or DEFAULT_MASS_KG)


@pytest.mark.parametrize("name", sorted(CASES))
def test_trial_runs_end_to_end(trials: dict[str, pipeline.Trial], name: str, tmp_path: Path) -> None:
    trial, case = trials[name], CASES[name]
    kin = trial.kinematics
    strikes = [e for e in kin.events if e.kind == "heel_strike"]
    assert len(strikes) >= 2, f"{name}: heel strikes {strikes}"
    cycles = {side: cut_cycles(kin.time_s, kin.events, side) for side in ("right", "left")}
    assert cycles["right"] or cycles["left"], f"{name}: no cycle in {kin.events}"
    body = pipeline.subject_body(trial, _mass(trial))
    modes = ("grf", "study") if trial.recording.force_plates else ("study",)
    results = {mode: pipeline.trial_inverse_dynamics(trial, body, mode) for mode in modes}
    for side, found in cycles.items():
        s = side[0]
        k = 0 if s == "r" else 1
        for start, end in found[:1]:
            assert np.isfinite(kin.angles_rad[start : end + 1]).all(), f"{name} {side}: angles not finite"
            for mode, result in results.items():
                torque = result.torques_nm[start : end + 1]
                if "plate_covered" in result.metadata:  # stances on no plate are NaN on purpose
                    torque = torque[np.asarray(result.metadata["plate_covered"])[start : end + 1]]
                assert np.isfinite(torque).all(), f"{name} {side}: {mode} torques not finite"
            knee = float(np.degrees(kin.angle(f"knee_{s}")[start : end + 1].max()))
            if case.knee_deg[k] is not None:
                low, high = case.knee_deg[k]
                assert low <= knee <= high, f"{name} {side}: peak knee flexion {knee:.1f}°"
            if "grf" in results and case.ankle_nm_kg[k] is not None:
                ankle = float(np.nanmin(results["grf"].per_kg()[start : end + 1, 3 if s == "r" else 6]))
                low, high = case.ankle_nm_kg[k]
                assert low <= ankle <= high, f"{name} {side}: ankle plantarflexor peak {ankle:.2f} N·m/kg"
    last = results[modes[0]]
    png = plot_series(
        last.time_s, last.stance, last.per_kg(), tmp_path / f"{name}.png", ylabel="N·m/kg", title=name
    )
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("name", sorted(CASES))
def test_cli_id_runs(data_dir: Path, name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    case = CASES[name]
    argv = ["id", str(data_dir / case.path), "-o", str(tmp_path / "torques.csv")]
    if case.forces:
        argv += ["--grf", str(data_dir / case.forces)]
    if case.static:
        argv += ["--static", str(data_dir / case.static)]
    if case.trim:
        argv += ["--trim"]
    if name in ("gait2354", "bmc_walk1", "bmc_walk2", "winter", "qualisys"):  # no mass in the file
        argv += ["--mass", str(DEFAULT_MASS_KG)]
    assert main(argv) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "wrote" in out and (tmp_path / "torques.csv").stat().st_size > 0


# -- the two new paths against known truth (no data needed) -----------------------------------


def _rot(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations by ``angle`` about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    a = np.asarray(angle)[:, None, None]
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * (k @ k)


def test_score_recovers_a_ball_joint_centre_exactly() -> None:
    from gaitlab.kinematics import cluster_motion, score_centre

    rng = np.random.default_rng(11)
    n = 80
    t = np.linspace(0, 2 * np.pi, n)
    centre = rng.normal(scale=0.05, size=(n, 3)) + [0.3, -0.1, 0.9]  # the joint moves too
    prox_rot = _rot(np.array([0.0, 0.0, 1.0]), 0.2 * np.sin(t))
    rel = _rot(np.array([0.0, 1.0, 0.0]), 0.6 * np.sin(t)) @ _rot(np.array([1.0, 0.0, 0.0]), 0.2 * np.cos(t))
    upper_local = rng.normal(scale=0.04, size=(4, 3)) + [0.0, -0.08, 0.15]
    lower_local = rng.normal(scale=0.04, size=(3, 3)) + [0.0, -0.06, -0.2]
    upper = centre[:, None] + np.einsum("tij,kj->tki", prox_rot, upper_local)
    lower = centre[:, None] + np.einsum("tij,kj->tki", prox_rot @ rel, lower_local)
    fit = score_centre(cluster_motion(upper), cluster_motion(lower))
    np.testing.assert_allclose(fit.position_m, centre, atol=1e-9)
    assert fit.rms_m < 1e-9 and fit.frames == n


def test_score_needs_frames_seen_by_both_clusters() -> None:
    from gaitlab.kinematics import FunctionalError, cluster_motion, score_centre

    rng = np.random.default_rng(12)
    upper = rng.normal(size=(20, 3, 3))
    lower = upper.copy()
    lower[5:, 0] = np.nan  # two markers left from frame 5 on: no pose
    with pytest.raises(
        FunctionalError, match="knee_r functional centre: expected at least 10 frames .* got 5"
    ):
        score_centre(cluster_motion(upper), cluster_motion(lower), name="knee_r")


def _one_sided_walker(n_strides: float = 1.4, rate: float = 100.0):
    """A planar right leg with periodic pitches, 1 s strides, markers at the joints [m]."""
    from gaitlab.io.recording import Recording

    t = np.arange(int(n_strides * rate) + 1) / rate
    w = 2 * np.pi * t
    thigh = 0.35 * np.sin(w)
    shank = thigh - 0.5 * (1 - np.cos(w)) ** 2 / 2  # knee flexes most in the second half
    foot = 0.3 * np.sin(w - 0.5)
    hip = np.stack([1.2 * t, 0 * t, 0.9 + 0.02 * np.cos(2 * w)], axis=1)
    down = lambda p, length: length * np.stack([-np.sin(p), 0 * p, -np.cos(p)], axis=1)  # noqa: E731
    knee = hip + down(thigh, 0.42)
    ankle = knee + down(shank, 0.41)
    fwd = np.stack([np.cos(foot), 0 * foot, -np.sin(foot)], axis=1)
    up = np.stack([np.sin(foot), 0 * foot, np.cos(foot)], axis=1)
    heel, toe = ankle - 0.05 * fwd - 0.07 * up, ankle + 0.19 * fwd - 0.07 * up
    rib = hip + [0.02, 0.0, 0.3]
    names = ("RIB CAGE", "RIGHT HIP", "RIGHT KNEE", "RIGHT ANKLE", "RIGHT HEEL", "RIGHT TOE")
    return Recording("walker.txt", t, names, np.stack([rib, hip, knee, ankle, heel, toe], axis=1))


def test_one_sided_left_is_the_right_half_a_stride_later() -> None:
    from gaitlab.io.recording import Event
    from gaitlab.joints import joint_index
    from gaitlab.kinematics import MARKER_SETS, sagittal_kinematics

    rec = _one_sided_walker()
    strikes = [Event("heel_strike", "right", x, "file") for x in (0.2, 1.2)]
    kin = sagittal_kinematics(rec, MARKER_SETS["winter-table-a1"], stance=strikes)
    assert kin.metadata["stride_frames"] == (20, 120) and kin.n_frames == 101
    assert "left_from_symmetry" in kin.flags and "arms_neutral" in kin.flags
    for joint in ("knee", "ankle"):
        right, left = kin.angle(f"{joint}_r"), kin.angle(f"{joint}_l")
        np.testing.assert_allclose(left[50:], right[:51], atol=1e-12)  # exactly periodic here
    # The left leg is rebuilt from the mid-hip with the right's lengths.
    p = kin.points_m
    np.testing.assert_allclose(np.linalg.norm(p["knee_l"] - p["mid_hip"], axis=1), 0.42, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(p["ankle_l"] - p["knee_l"], axis=1), 0.41, atol=1e-9)
    heel_r, heel_l = p["heel_r"] - p["hip_r"], p["heel_l"] - p["mid_hip"]
    np.testing.assert_allclose(heel_l[50:], heel_r[:51], atol=1e-9)
    kinds = [(e.kind, e.side, round(e.time_s, 3)) for e in kin.events]
    assert ("heel_strike", "left", 0.7) in kinds
    assert list(kin.stance[:50]) == ["right"] * 50 and list(kin.stance[50:100]) == ["left"] * 50
    assert np.allclose(kin.angles_rad[:, joint_index("shoulder_r")], 0.0)


def test_one_sided_data_need_two_heel_strikes() -> None:
    from gaitlab.io.recording import Event
    from gaitlab.kinematics import MARKER_SETS, EventError, sagittal_kinematics

    rec = _one_sided_walker()
    with pytest.raises(EventError, match="walker.txt: one-sided data need two right heel strikes .* found 1"):
        sagittal_kinematics(rec, MARKER_SETS["winter-table-a1"], stance=[Event("heel_strike", "right", 0.2)])
