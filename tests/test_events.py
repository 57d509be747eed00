"""Gait events, stance labels and cycles (gaitlab.kinematics.events, gaitlab.kinematics.cycles)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gaitlab.errors import ShapeError
from gaitlab.io.read import read_recording
from gaitlab.io.recording import Event, ForcePlate, Recording
from gaitlab.kinematics import (
    MARKER_SETS,
    EventError,
    cut_cycles,
    detect_events,
    force_plate_events,
    kinematic_events,
    stance_from_events,
    time_normalise,
)
from gaitlab.kinematics.axes import align

STRIDE_S = 1.1
HS = {"right": 0.30, "left": 0.85}  # first heel strikes [s]
TO = {"right": 0.96, "left": 0.41}  # first toe offs [s]
CMS = MARKER_SETS["cgm-helen-hayes"]


def walker(duration_s: float = 3.0, rate_hz: float = 100.0, plates: tuple[ForcePlate, ...] = ()) -> Recording:
    """Heel and toe markers whose forward position relative to the pelvis peaks on schedule.

    heel − pelvis = 0.3 cos(2π (t − HS) / stride): maxima at the heel strikes (Zeni);
    toe − pelvis = −0.3 cos(2π (t − TO) / stride): minima at the toe offs.
    """
    t = np.arange(0.0, duration_s, 1.0 / rate_hz)
    pelvis = np.stack([1.2 * t, 0 * t, 0.95 + 0 * t], axis=1)
    pts = {"RASI": pelvis + [0.1, -0.12, 0], "LASI": pelvis + [0.1, 0.12, 0]}
    pts["RPSI"], pts["LPSI"] = pelvis + [-0.08, -0.05, 0], pelvis + [-0.08, 0.05, 0]
    for side, S in (("right", "R"), ("left", "L")):
        y = -0.1 if side == "right" else 0.1
        heel = 0.3 * np.cos(2 * np.pi * (t - HS[side]) / STRIDE_S)
        toe = -0.3 * np.cos(2 * np.pi * (t - TO[side]) / STRIDE_S)
        pts[f"{S}HEE"] = pelvis * [1, 0, 0] + np.stack([heel, y + 0 * t, 0.05 + 0 * t], axis=1)
        pts[f"{S}TOE"] = pelvis * [1, 0, 0] + np.stack([toe, y + 0 * t, 0.03 + 0 * t], axis=1)
    names = tuple(pts)
    return Recording("walker.c3d", t, names, np.stack([pts[n] for n in names], axis=1), force_plates=plates)


def trapezoid_plate(
    name: str, t: np.ndarray, on_s: float, off_s: float, where: tuple[float, float], offset_n: float = 0.0
) -> ForcePlate:
    """Vertical force rising linearly 0 → 800 N over 50 ms from ``on_s``, falling to 0 at ``off_s``.

    With linear ramps the 20 N crossings are exactly on_s + 50 ms · 20/800 and off_s − that.
    """
    ramp = 0.05
    fz = np.interp(t, [on_s, on_s + ramp, off_s - ramp, off_s], [0.0, 800.0, 800.0, 0.0], left=0.0, right=0.0)
    force = np.stack([0 * t, 0 * t, fz + offset_n], axis=1)
    cop = np.where(fz[:, None] > 0, [where[0], where[1], 0.0], np.nan)
    return ForcePlate(name, t, force, cop, np.zeros_like(force))


def test_force_plate_events_are_interpolated_and_assigned_by_nearest_heel() -> None:
    rec = walker()
    tf = np.arange(0.0, 3.0, 1.0 / 1000.0)
    x_r = rec.point("RHEE")[int(HS["right"] * 100), 0]
    x_l = rec.point("LHEE")[int(HS["left"] * 100), 0]
    plates = (
        trapezoid_plate("FP1", tf, HS["right"], TO["right"], (x_r, -0.1)),
        trapezoid_plate("FP2", tf, HS["left"], TO["left"] + STRIDE_S, (x_l, 0.1), offset_n=25.0),
    )
    rec = walker(plates=plates)
    events = force_plate_events(rec, CMS)
    shift = 0.05 * 20.0 / 800.0
    expected = [
        ("heel_strike", "right", HS["right"] + shift),
        ("heel_strike", "left", HS["left"] + shift),
        ("toe_off", "right", TO["right"] - shift),
        ("toe_off", "left", TO["left"] + STRIDE_S - shift),
    ]
    got = [(e.kind, e.side, e.time_s) for e in events]
    assert [g[:2] for g in got] == [e[:2] for e in expected]
    np.testing.assert_allclose([g[2] for g in got], [e[2] for e in expected], atol=1e-9)
    assert {e.source for e in events} == {"force_plate"}


def test_plate_foot_from_reader_wins_and_cut_contacts_have_one_event() -> None:
    tf = np.arange(0.0, 3.0, 1.0 / 1000.0)
    loaded_at_start = trapezoid_plate("FP1", tf, -0.5, 0.40, (9.0, 9.0))  # CoP far from any foot
    plate = ForcePlate(
        "FP1", tf, loaded_at_start.force_n, loaded_at_start.cop_m, loaded_at_start.free_moment_nm, foot="left"
    )
    events = force_plate_events(walker(plates=(plate,)), CMS)
    assert [(e.kind, e.side) for e in events] == [("toe_off", "left")]


def test_short_spikes_are_ignored_and_split_contacts_merged() -> None:
    tf = np.arange(0.0, 3.0, 1.0 / 1000.0)
    rec = walker()
    x = rec.point("RHEE")[30, 0]
    spike = trapezoid_plate("FP1", tf, 2.00, 2.06, (x, -0.1))  # 60 ms: noise
    first = trapezoid_plate("FP2", tf, HS["right"], 0.62, (x, -0.1))
    second = trapezoid_plate("FP3", tf, 0.60, TO["right"], (x + 0.2, -0.1))
    events = force_plate_events(walker(plates=(spike, first, second)), CMS)
    assert [(e.kind, e.side) for e in events] == [("heel_strike", "right"), ("toe_off", "right")]


def test_kinematic_events_follow_zeni() -> None:
    rec = walker()
    events = kinematic_events(rec, CMS)
    for side in ("right", "left"):
        strikes = [e.time_s for e in events if e.side == side and e.kind == "heel_strike"]
        offs = [e.time_s for e in events if e.side == side and e.kind == "toe_off"]
        expect_hs = [x for x in HS[side] + STRIDE_S * np.arange(3) if 0.02 < x < 2.98]
        expect_to = [x for x in TO[side] + STRIDE_S * np.arange(3) if 0.02 < x < 2.98]
        np.testing.assert_allclose(strikes, expect_hs, atol=2e-3)
        np.testing.assert_allclose(offs, expect_to, atol=2e-3)
    assert {e.source for e in events} == {"kinematic"}


def test_auto_prefers_plates_then_file_then_kinematics() -> None:
    tf = np.arange(0.0, 3.0, 1.0 / 1000.0)
    rec = walker()
    x = rec.point("RHEE")[30, 0]
    plate = trapezoid_plate("FP1", tf, HS["right"], TO["right"], (x, -0.1))
    file_event = Event("heel_strike", "left", HS["left"] + 0.01, "file")
    rec = Recording(rec.source, rec.time_s, rec.point_names, rec.points_m, (plate,), (file_event,))
    events = detect_events(rec, CMS)
    by_kind = {(e.kind, e.side, round(e.time_s, 1)): e.source for e in events}
    assert by_kind[("heel_strike", "right", 0.3)] == "force_plate"
    assert by_kind[("toe_off", "right", 1.0)] == "force_plate"
    assert by_kind[("heel_strike", "left", 0.9)] == "file"
    assert by_kind[("heel_strike", "right", 1.4)] == "kinematic"
    assert len([e for e in events if e.kind == "heel_strike" and e.side == "right"]) == 3
    with pytest.raises(EventError, match="unknown event method 'zeni'; expected one of: auto, force_plates"):
        detect_events(rec, CMS, method="zeni")
    with pytest.raises(EventError, match="walker.c3d: no gait events found by method 'force_plates'"):
        detect_events(walker(), CMS, method="force_plates")


def test_stance_switches_at_heel_strikes() -> None:
    t = np.arange(0.0, 2.0, 0.1)
    events = [
        Event("toe_off", "left", 0.15),
        Event("heel_strike", "left", 0.5),
        Event("toe_off", "right", 0.7),
        Event("heel_strike", "right", 1.05),
    ]
    stance = stance_from_events(t, events)
    assert list(stance[:5]) == ["right"] * 5  # before the first strike: the other foot stands
    assert list(stance[5:11]) == ["left"] * 6
    assert list(stance[11:]) == ["right"] * 9
    only_off = stance_from_events(t, [Event("toe_off", "left", 0.55)])
    assert list(only_off[:6]) == ["left"] * 6 and set(only_off[6:]) == {"right"}
    with pytest.raises(EventError, match="no heel strike or toe off"):
        stance_from_events(t, [])


def test_cut_cycles_and_time_normalise() -> None:
    t = np.arange(0.0, 3.0, 0.01)
    events = [Event("heel_strike", "right", x) for x in (0.304, 1.398, 2.5, 3.7)]
    events.append(Event("heel_strike", "left", 0.85))
    assert cut_cycles(t, events, "right") == [(30, 140), (140, 250)]
    assert cut_cycles(t, events, "left") == []
    values = np.stack([np.linspace(0, 1, 111), np.linspace(5, 3, 111)], axis=1)
    out = time_normalise(values)
    assert out.shape == (101, 2)
    np.testing.assert_allclose(out[:, 0], np.linspace(0, 1, 101), atol=1e-12)
    np.testing.assert_allclose(out[[0, 50, 100], 1], [5.0, 4.0, 3.0], atol=1e-12)
    with pytest.raises(
        ShapeError, match=r"expected cycle values of shape \(T, d\) with T >= 2, got \(1, 2\)"
    ):
        time_normalise(values[:1])
    with pytest.raises(EventError, match="side must be 'right' or 'left', got 'r'"):
        cut_cycles(t, events, "r")


# -- real data ---------------------------------------------------------------------------------

TRIALS = {
    "gait2354": (
        "opensim-gait2354/subject01_walk1.trc",
        "opensim-gait2354/subject01_walk1_grf.mot",
        "force_plate",
    ),
    "bmc_walk1": ("bmc/walk1.trc", "bmc/walk1.forces", "force_plate"),
    "bmc_walk2": ("bmc/walk2.trc", "bmc/walk2.forces", "force_plate"),
    "ktk_walk": ("kineticstoolkit/walk.c3d", None, "force_plate"),
    "qualisys": ("kineticstoolkit/Qualisys.c3d", None, "force_plate"),
    "eb015pr": ("kineticstoolkit/Eb015pr.c3d", None, "force_plate"),
    "winter": ("bmc/WinterTableA1.txt", None, "kinematic"),
}


def _load(data_dir: Path, trial: str, forces: str | None) -> Recording:
    rec = read_recording(data_dir / trial, forces=data_dir / forces if forces else None)
    # Winter's table is already sagittal world coordinates (x forward, z up, y = 0).
    return rec if trial.endswith(".txt") else align(rec)


@pytest.mark.parametrize("name", sorted(TRIALS))
def test_events_and_cycles_on_real_trials(data_dir: Path, name: str) -> None:
    trial, forces, best_source = TRIALS[name]
    rec = _load(data_dir, trial, forces)
    events = detect_events(rec)
    assert best_source in {e.source for e in events}
    for side in ("right", "left"):
        own = [e for e in events if e.side == side]
        kinds = [e.kind for e in own]
        assert all(a != b for a, b in zip(kinds, kinds[1:])), f"{name} {side}: events do not alternate: {own}"
    cycles = {side: cut_cycles(rec.time_s, events, side) for side in ("right", "left")}
    assert cycles["right"] or cycles["left"], f"{name}: no complete cycle in {events}"
    for start, end in cycles["right"] + cycles["left"]:
        stride = rec.time_s[end] - rec.time_s[start]
        assert 0.8 < stride < 3.0, f"{name}: stride of {stride:.2f} s"
        assert time_normalise(rec.points_m[start : end + 1, 0]).shape == (101, 3)
    stance = stance_from_events(rec.time_s, events)
    assert set(stance) <= {"right", "left"}


#: Zeni's extrema need the feet moving on both sides of an event: plate events closer than this
#: to either end of a trial are not checked (the unmatched ones here lie 0.04-0.17 s from an end).
EDGE_S = 0.2


@pytest.mark.parametrize("name", ["gait2354", "bmc_walk1", "bmc_walk2", "ktk_walk", "qualisys", "eb015pr"])
def test_kinematic_events_agree_with_force_plates(data_dir: Path, name: str) -> None:
    trial, forces, _ = TRIALS[name]
    rec = _load(data_dir, trial, forces)
    plates = force_plate_events(rec)
    zeni = kinematic_events(rec)
    inside = [e for e in plates if rec.time_s[0] + EDGE_S <= e.time_s <= rec.time_s[-1] - EDGE_S]
    assert len(inside) >= 3, (
        f"{name}: only {len(inside)} force-plate events away from the trial ends: {plates}"
    )
    for e in inside:
        near = [k for k in zeni if k.kind == e.kind and k.side == e.side]
        assert near, f"{name}: no kinematic {e.kind} {e.side} at all, force plate has {e}"
        closest = min(near, key=lambda k: abs(k.time_s - e.time_s))
        # measured on these six trials: at most 63 ms apart (bmc walk1, a right heel strike)
        assert abs(closest.time_s - e.time_s) < 0.08, f"{name}: {e} vs kinematic {closest}"


def test_file_events_match_force_plates_in_kineticstoolkit_walk(data_dir: Path) -> None:
    rec = _load(data_dir, "kineticstoolkit/walk.c3d", None)
    plates = force_plate_events(rec)
    # the four plates see five contacts: strikes and offs of both feet
    assert len(plates) == 5 and {(e.kind, e.side) for e in plates} == {
        ("heel_strike", "right"),
        ("heel_strike", "left"),
        ("toe_off", "right"),
        ("toe_off", "left"),
    }
    assert len(rec.events) == 8 and {e.source for e in rec.events} == {"file"}
    for e in plates:
        same = [f for f in rec.events if f.kind == e.kind and f.side == e.side]
        closest = min(same, key=lambda f: abs(f.time_s - e.time_s))
        # measured: at most 6.7 ms apart (the second right heel strike)
        assert abs(closest.time_s - e.time_s) < 0.02, f"force-plate {e} vs file event {closest}"
