"""The compiled RK4 phase loop equals the Python one, states, torques and failures alike; it
is used only when built from the shipped source against the loaded Pinocchio, and says so when
it is not there."""

from __future__ import annotations

import ctypes
import re
import warnings

import numpy as np
import pinocchio as pin
import pytest

import gaitlab
from gaitlab import compiled
from gaitlab.dynamics.forward import SimulationDiverged
from gaitlab.synthesis import stepping_compiled as fastloop
from gaitlab.synthesis.stepping import HIP_HEIGHT_FRACTION
from gaitlab.synthesis.stepping import integrate_phase as python_phase
from gaitlab.synthesis.tracking import DEFAULT_TRACKING, Tracking
from gaitlab.synthesis.walk import NORMAL, _schedule
from gaitlab.trajectory import from_trunk_pitch


@pytest.fixture(scope="module", autouse=True)
def compiled_loop() -> None:
    """Every test here needs the compiled loop: loaded when the tests run, not when they are
    collected (a run-time build is reported in the warnings summary, not failed)."""
    with warnings.catch_warnings():
        warnings.simplefilter("always", compiled.CompiledCodeWarning)
        if not fastloop.available():
            pytest.skip(f"compiled stepping loop unavailable: {fastloop.build_error()}")


STEP_S = 1e-3


@pytest.fixture(scope="module")
def model(body: gaitlab.Body) -> gaitlab.GaitModel:
    return gaitlab.GaitModel.from_body(body)


def _phase_args(body, model, reference, stance: str, tracking: Tracking) -> tuple:
    """The arguments ``synthesize`` hands ``python_phase`` for the first ``stance`` phase."""
    r0, r1, _ = next(p for p in _schedule(reference, 2) if p[2] == stance)
    sm = model[stance]
    n = max(1, int(np.ceil((r1 - r0) / STEP_S - 1e-9)))
    h = (r1 - r0) / n
    times = r0 + h * np.arange(2 * n + 1) / 2
    st = np.full(times.size, stance)
    tau_ff = NORMAL.edit_torque(times, st, reference.torques_at(times, stance))
    q_ref, v_ref = reference.states_at(times, stance)
    q_ref, v_ref = NORMAL.edit_reference(body, times, q_ref, v_ref)
    q_ref, v_ref = from_trunk_pitch(q_ref, st), from_trunk_pitch(v_ref, st)
    kp, kd = tracking.gains(sm, q_ref[0])
    q, v = reference.state_at(r0, stance)
    hip_floor = HIP_HEIGHT_FRACTION * body.leg_length_m
    return sm, q, v, times, tau_ff, q_ref, v_ref, kp, kd, np.zeros(2), hip_floor


def _failure(fn, args: tuple) -> str:
    with pytest.raises(SimulationDiverged) as info:
        fn(*args)
    return str(info.value)


@pytest.mark.parametrize("stance", ["right", "left"])
@pytest.mark.parametrize("tracking", [Tracking.zero(), DEFAULT_TRACKING], ids=["zero", "modal"])
def test_compiled_phase_equals_python(body, model, reference, stance: str, tracking: Tracking) -> None:
    args = _phase_args(body, model, reference, stance, tracking)
    expected = python_phase(*args)
    got = fastloop.integrate_phase(*args)
    assert got is not None
    for name, e, g in zip(("qs", "vs", "taus"), expected, got):
        assert g.shape == e.shape, name
        # the C++ model is the same chain in flipped joint frames, with ABA in the world convention:
        # rounding differs, and open-loop replay amplifies it by ~e^(20 1/s · 0.55 s)
        np.testing.assert_allclose(g, e, rtol=0, atol=1e-9, err_msg=name)


def test_non_finite_state_raises_at_the_same_check(body, model, reference) -> None:
    args = list(_phase_args(body, model, reference, "left", DEFAULT_TRACKING))
    tau_ff = args[4].copy()
    tau_ff[45:, 3] = np.inf  # from step 22 on: the state is non-finite from step 23
    args[4] = tau_ff
    expected = _failure(python_phase, tuple(args))
    assert "state is no longer finite" in expected
    assert _failure(fastloop.integrate_phase, tuple(args)) == expected


def test_non_finite_start_raises_at_the_start(body, model, reference) -> None:
    args = list(_phase_args(body, model, reference, "right", Tracking.zero()))
    args[1] = np.full(11, np.nan)
    expected = _failure(python_phase, tuple(args))
    assert _failure(fastloop.integrate_phase, tuple(args)) == expected
    assert f"t = {args[3][0]:.4f} s" in expected


@pytest.mark.parametrize(
    ("joint", "reason"), [("hip_r", "past ±60 deg"), ("knee_r", "below half the leg length")]
)
def test_fall_raises_the_same_message(body, model, reference, joint: str, reason: str) -> None:
    args = list(_phase_args(body, model, reference, "right", Tracking.zero()))
    push = np.zeros(11)
    push[gaitlab.joint_index(joint)] = 200.0  # N·m: the trunk topples or the knee folds
    args[4] = args[4] + push
    expected = _failure(python_phase, tuple(args))
    assert reason in expected
    assert _failure(fastloop.integrate_phase, tuple(args)) == expected


def test_model_copy_is_made_once_per_model(body, model, reference) -> None:
    args = _phase_args(body, model, reference, "right", Tracking.zero())
    fastloop.integrate_phase(*args)
    handle = fastloop._handles[id(model["right"].model)]
    fastloop.integrate_phase(*args)
    assert fastloop._handles[id(model["right"].model)] == handle


def test_chain_with_a_sliding_root_is_left_to_python(body, reference) -> None:
    # prismatic root joints are not in the compiled core's one-joint collection
    sliding = gaitlab.StanceModel.from_body(body, "right", root="sliding")
    assert fastloop._handle(sliding.model) is None


def test_aba_baseline_runs_on_a_sagittal_chain_only(body, model, reference) -> None:
    # bench_fd's floor: it runs in the core (a number, whatever the machine's speed) and
    # declines a chain the core cannot copy; speed itself is measured by benchmarks/ only
    q, v = reference.state_at(0.1, "right")
    seconds = fastloop.time_aba(model["right"], q, v, np.zeros(11), reps=10)
    assert seconds is not None and np.isfinite(seconds) and seconds > 0
    sliding = gaitlab.StanceModel.from_body(body, "right", root="sliding")
    assert fastloop.time_aba(sliding, q, v, np.zeros(11), reps=10) is None


def test_default_engine_runs_the_compiled_loop(body, reference) -> None:
    from gaitlab.synthesis.walk import synthesize

    assert fastloop.built()
    auto = synthesize(body, reference, steps=2, step_s=5e-3)
    python = synthesize(body, reference, steps=2, step_s=5e-3, engine="python")
    assert (auto.metadata["engine"], python.metadata["engine"]) == ("compiled", "python")
    np.testing.assert_allclose(auto.angles_rad, python.angles_rad, rtol=0, atol=1e-9)


@pytest.mark.parametrize(
    ("array", "dtype", "message"),
    [
        (np.zeros((4, 11))[:, ::2], np.float64, "C-contiguous float64 arrays, got a strided float64 array of shape (4, 6)"),
        (np.zeros(3, dtype=np.int64), np.intc, "C-contiguous int32 arrays, got a C-contiguous int64 array of shape (3,)"),
    ],
    ids=["strided", "dtype"],
)  # fmt: skip
def test_arrays_the_core_would_misread_are_refused(array, dtype, message: str) -> None:
    with pytest.raises(TypeError, match=re.escape(f"the compiled stepping loop expects {message}")):
        fastloop._ptr(array, dtype)


def test_a_build_for_another_pinocchio_is_not_used() -> None:
    lib, where = compiled.ready(compiled.STEPPING_LOOP, pin.__version__)
    assert lib is not None, where
    # the installed extension (or cache build) records the Pinocchio its headers came from
    lib.gaitlab_pinocchio_version.restype = ctypes.c_char_p
    assert lib.gaitlab_pinocchio_version().decode() == pin.__version__
    lib, why = compiled.ready(compiled.STEPPING_LOOP, "0.0.1")
    assert lib is None
    assert f"was built against Pinocchio {pin.__version__}, but Pinocchio 0.0.1 is loaded" in why


def test_an_unbuilt_loop_warns_once_and_auto_keeps_python(monkeypatch) -> None:
    for name, value in (("_lib", None), ("_tried", False), ("_warned", False)):
        monkeypatch.setattr(fastloop, name, value)
    monkeypatch.setattr(compiled, "ready", lambda *a: (None, "the extension is not installed"))
    with pytest.warns(
        compiled.CompiledCodeWarning,
        match=r"stepping loop is not built \(the extension is not installed\); synthesis steps RK4 in Python",
    ):
        assert not fastloop.built()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not fastloop.built()  # once a process


def test_an_unavailable_loop_says_why(monkeypatch) -> None:
    def fail(*args):
        raise compiled.CoreUnavailable("no compiler to build it ('g++' not found)")

    for name, value in (("_lib", None), ("_tried", False), ("_error", None)):
        monkeypatch.setattr(fastloop, name, value)
    monkeypatch.setattr(compiled, "load", fail)
    with pytest.warns(compiled.CompiledCodeWarning, match=r"stepping loop is unavailable \(no compiler"):
        assert not fastloop.available()
    assert fastloop.build_error() == "no compiler to build it ('g++' not found)"


def test_disabling_the_loop_is_silent(monkeypatch) -> None:
    for name, value in (("_lib", None), ("_tried", False), ("_warned", False)):
        monkeypatch.setattr(fastloop, name, value)
    monkeypatch.setenv("GAITLAB_NO_FASTLOOP", "1")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert not fastloop.built() and not fastloop.available()
    assert fastloop.build_error() == "disabled by GAITLAB_NO_FASTLOOP"


@pytest.mark.parametrize("stance", ["right", "left"])
def test_compiled_loop_stops_at_the_same_heel_strike(body, model, reference, stance: str) -> None:
    from gaitlab.synthesis.walk import _heel_strike, _sole_height

    args = list(_phase_args(body, model, reference, stance, DEFAULT_TRACKING))
    n = (args[3].size - 1) // 2
    floor_z = _sole_height(model, stance, args[1], args[9])
    args.append(_heel_strike(model, stance, args[9], floor_z, int(0.6 * n)))
    *expected, stop = python_phase(*args)
    got = fastloop.integrate_phase(*args)
    assert got is not None
    assert stop is not None and int(0.6 * n) <= stop < n  # the swing heel lands before the phase ends
    assert got[3] == stop
    for name, e, g in zip(("qs", "vs", "taus"), expected, got):
        assert g.shape == e.shape == (stop + 1, 11), name
        np.testing.assert_allclose(g, e, rtol=0, atol=1e-9, err_msg=name)


def test_threads_sharing_a_model_get_the_sequential_result(body, model, reference) -> None:
    import threading

    args = _phase_args(body, model, reference, "right", DEFAULT_TRACKING)
    expected = fastloop.integrate_phase(*args)
    results: list = []
    threads = [
        threading.Thread(target=lambda: results.extend(fastloop.integrate_phase(*args) for _ in range(4)))
        for _ in range(3)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 12
    for got in results:
        for e, g in zip(expected[:3], got[:3]):
            np.testing.assert_array_equal(g, e)  # one Pinocchio Data per model: calls take turns


def test_read_only_phase_inputs_are_reordered_once(body, model, reference) -> None:
    sm = model["right"]
    perm = fastloop._layout(sm)[0]
    inputs = tuple(np.array(a) for a in _phase_args(body, model, reference, "right", DEFAULT_TRACKING)[4:9])
    fresh = fastloop._model_order(sm, perm, inputs)
    assert fastloop._model_order(sm, perm, inputs)[0] is not fresh[0]  # writable: reordered every call
    for a in inputs:
        a.setflags(write=False)
    kept = fastloop._model_order(sm, perm, inputs)
    assert all(x is y for x, y in zip(kept, fastloop._model_order(sm, perm, inputs)))
    for x, y in zip(kept, fresh):
        np.testing.assert_array_equal(x, y)
