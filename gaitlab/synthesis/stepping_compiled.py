"""Compiled RK4 inner loop for gait synthesis (synthesis → **stepping_compiled** → stepping_compiled.cpp).

:func:`integrate_phase` runs :func:`gaitlab.synthesis.stepping.integrate_phase` compiled (None when it can't):
same arguments, same returned ``(qs, vs, taus, stop)`` (the heel-strike step included), same
:class:`~gaitlab.dynamics.forward.SimulationDiverged` at the same time with the same message, but the
RK4 stages and Pinocchio's ABA run in C++ (``stepping_compiled.cpp``) instead of one Python call per
stage. The C++ model is the Python model's chain with every joint turned into a revolute-y
joint (see :func:`_handle`), so Pinocchio's model is instantiated over one joint type.
:func:`built` says whether the library is ready without building it (``engine="auto"``);
:func:`time_aba` times one ABA call in the core, the benchmark's baseline.

The C++ source is header-only on Pinocchio. ``pip install`` compiles it against the Pinocchio,
Boost and Eigen headers of the ``pin`` and ``cmeel-eigen`` wheels as the extension
``gaitlab.synthesis._stepping_compiled``, which records the Pinocchio version it was compiled
against; it is used only when that is the loaded Pinocchio's version (and its source the one
shipped). Otherwise :func:`available` compiles it once into the cache against the loaded
Pinocchio's headers (:mod:`gaitlab.compiled`: the one build and cache rule for both compiled
cores). When neither works (no compiler, no headers, a failed build) :func:`available` is
False, callers keep the Python loop, and a :class:`~gaitlab.compiled.CompiledCodeWarning`
says why (``GAITLAB_NO_FASTLOOP=1`` turns the compiled loop off without one).
"""

from __future__ import annotations

import ctypes
import os
import threading
import weakref
from typing import Any

import numpy as np
import pinocchio as pin

from gaitlab import compiled

__all__ = ["available", "build_error", "built", "integrate_phase", "time_aba"]

_MARGIN = 1e-9  # pre-screen slack; gaitlab.synthesis.stepping.check_fall has the last word
_SLOWER = "synthesis steps RK4 in Python, about 3x slower"

_lib: Any = None
_error: str | None = None
_tried = False
_warned = False  # the auto engine's "not built" warning, once a process
_handles: dict[int, Any] = {}  # id(pinocchio.Model) -> C model handle
# ctypes lets go of the GIL during a call and a handle holds one Pinocchio Data: one call at a time
_busy: dict[int, threading.Lock] = {}  # id(pinocchio.Model) -> its handle's lock
_reordered: dict[tuple[int, ...], Any] = {}  # ids of (model, read-only inputs) -> model-order copies
_layouts: dict[
    int, tuple[np.ndarray, np.ndarray, int, list[np.ndarray]]
] = {}  # id(pinocchio.Model) -> _layout

_P = ctypes.c_void_p  # arrays go over as raw addresses (``ndarray.ctypes.data``)
_FLIP = np.diag([1.0, -1.0, -1.0])  # half a turn about x: turns a -y joint axis into +y


def built() -> bool:
    """True when the compiled core is loaded, installed for this Pinocchio, or in the cache:
    usable with no build wait. False warns once (unless ``GAITLAB_NO_FASTLOOP`` is set)."""
    global _warned
    if _lib is not None:
        return True
    if _tried or os.environ.get("GAITLAB_NO_FASTLOOP"):
        return False
    lib, why = compiled.ready(compiled.STEPPING_LOOP, pin.__version__)
    if lib is None and not _warned:
        _warned = True
        compiled.warn(
            f"gaitlab: the compiled stepping loop is not built ({why}); {_SLOWER}. Reinstalling "
            "gaitlab builds it, or once into the cache: gaitlab.synthesis.stepping_compiled.available()"
        )
    return lib is not None


def _load() -> Any:
    global _lib, _error, _tried
    if _tried:
        return _lib
    _tried = True
    if os.environ.get("GAITLAB_NO_FASTLOOP"):
        _error = "disabled by GAITLAB_NO_FASTLOOP"
        return None
    try:
        lib, _ = compiled.load(compiled.STEPPING_LOOP, pin.__version__)
    except compiled.CoreUnavailable as exc:  # no compiler, no headers, failed build: the Python loop
        _error = str(exc)
        compiled.warn(f"gaitlab: the compiled stepping loop is unavailable ({exc}); {_SLOWER}")
        return None
    lib.fl_model_new.restype = ctypes.c_void_p
    lib.fl_model_new.argtypes = [ctypes.c_int, *([_P] * 5)]
    lib.fl_model_free.restype = None
    lib.fl_model_free.argtypes = [ctypes.c_void_p]
    lib.fl_rk4.restype = ctypes.c_int64
    lib.fl_rk4.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int64,
        ctypes.c_double,
        *([_P] * 7),
        ctypes.c_int,
        ctypes.c_int64,
        _P,
        _P,
        ctypes.c_double,
        ctypes.c_double,
        *([_P] * 5),
    ]
    lib.fl_time_aba.restype = ctypes.c_double
    lib.fl_time_aba.argtypes = [ctypes.c_void_p, _P, _P, _P, ctypes.c_int64]
    _lib = lib
    return lib


def available() -> bool:
    """True when the compiled core is loaded, compiling it into the cache first if no install
    or cache build fits (a :class:`~gaitlab.compiled.CompiledCodeWarning` says so)."""
    return _load() is not None


def build_error() -> str | None:
    """Why :func:`available` is False (None when it is True or was not tried yet)."""
    return _error


def _ptr(a: np.ndarray, dtype: type = np.float64) -> int:
    """Address of the data of an array that the C side reads row by row as ``dtype``.

    Raises:
        TypeError: ``a`` is not C-contiguous or not of ``dtype`` (the C side would misread it).
    """
    if not a.flags.c_contiguous or a.dtype != dtype:
        layout = "C-contiguous" if a.flags.c_contiguous else "strided"
        raise TypeError(
            f"the compiled stepping loop expects C-contiguous {np.dtype(dtype).name} arrays, "
            f"got a {layout} {a.dtype.name} array of shape {a.shape}"
        )
    return a.ctypes.data


def _is_minus_y(axis: np.ndarray) -> bool:
    x, y, z = (float(c) for c in axis)
    return abs(x) < 1e-12 and abs(y + 1.0) < 1e-12 and abs(z) < 1e-12


def _sagittal_flips(model: Any) -> list[np.ndarray] | None:
    """Per joint, the rotation that makes its axis +y (identity or :data:`_FLIP`); None if a
    joint is neither revolute about y nor about -y."""
    flips = [np.eye(3)]
    for i in range(1, model.njoints):
        joint = model.joints[i]
        name = joint.shortname()
        if name == "JointModelRY":
            flips.append(np.eye(3))
        elif name == "JointModelRevoluteUnaligned" and _is_minus_y(joint.extract().axis):
            flips.append(_FLIP)
        else:
            return None
    return flips


def _handle(model: Any) -> Any:
    """The C copy of ``model``, made once per ``pinocchio.Model`` object (None: not a sagittal chain).

    A joint about -y becomes a joint about +y in its frame turned half a turn about x (F):
    its placement gets F on the right, everything expressed in its body frame (inertia,
    children's placements) F^T on the left. The joint coordinate, its torque and every joint
    origin stay the same.
    """
    key = id(model)
    if key in _handles:
        return _handles[key]
    flips = _sagittal_flips(model)
    if flips is None:
        return None
    lib = _load()
    nj = model.njoints
    parents = np.array(model.parents, dtype=np.intc)
    placements = np.zeros((nj, 12))
    inertias = np.zeros((nj, 13))
    for i in range(1, nj):
        f, fp = flips[i], flips[parents[i]]
        m = model.jointPlacements[i]
        placements[i] = np.r_[(fp.T @ m.rotation @ f).ravel(), fp.T @ m.translation]
        y = model.inertias[i]
        inertias[i] = np.r_[y.mass, f.T @ y.lever, (f.T @ y.inertia @ f).ravel()]
    armature = np.ascontiguousarray(model.armature, dtype=float)
    gravity = np.r_[model.gravity.linear, model.gravity.angular]
    ptr = lib.fl_model_new(
        nj, _ptr(parents, np.intc), _ptr(placements), _ptr(inertias), _ptr(armature), _ptr(gravity)
    )
    if not ptr:
        return None
    _handles[key] = ptr
    _busy[key] = threading.Lock()
    weakref.finalize(model, _release, key)
    return ptr


def time_aba(sm: Any, q: np.ndarray, v: np.ndarray, tau: np.ndarray, reps: int = 100_000) -> float | None:
    """Mean time [s] of one Pinocchio ABA call inside the compiled core on ``sm``'s model at a
    public-order state (the floor of the stepping loop: four per RK4 step); None when the core
    can't run. For benchmarks."""
    if _load() is None or (handle := _handle(sm.model)) is None:
        return None
    perm = _layout(sm)[0]
    q, v, tau = (np.ascontiguousarray(np.asarray(x, dtype=float)[perm]) for x in (q, v, tau))
    with _busy[id(sm.model)]:
        return float(_lib.fl_time_aba(handle, _ptr(q), _ptr(v), _ptr(tau), int(reps))) * 1e-9


def _layout(sm: Any) -> tuple[np.ndarray, np.ndarray, int, list[np.ndarray]]:
    """``(perm, trunk_w, hip_id, flips)`` of a stance model: model index → public index, the
    trunk pitch as a weighted sum of model-order angles, the stance hip's joint id, and per
    joint the rotation from its Pinocchio frame to its frame in the C++ copy."""
    key = id(sm.model)
    if key not in _layouts:
        from gaitlab.trajectory import to_trunk_pitch

        idx = sm.index
        perm = np.empty(idx.size, dtype=np.intp)
        perm[idx] = np.arange(idx.size)
        # to_trunk_pitch is linear: its ground column applied to the unit vectors
        trunk_public = to_trunk_pitch(np.eye(idx.size), np.full(idx.size, sm.stance))[:, 0]
        trunk_w = np.empty(idx.size)
        trunk_w[idx] = trunk_public
        flips = _sagittal_flips(sm.model) or []
        _layouts[key] = (perm, trunk_w, sm.model.getJointId(f"hip_{sm.stance[0]}"), flips)
        weakref.finalize(sm.model, _layouts.pop, key, None)
    return _layouts[key]


def _model_order(sm: Any, perm: np.ndarray, arrays: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...]:
    """(tau_ff, q_ref, v_ref, kp, kd) in model order, C-contiguous. Read-only inputs (a phase
    that synthesis prepared once and replays) are reordered once and the copies kept while
    the inputs live; writable ones are reordered on every call."""
    key = (id(sm.model), *map(id, arrays))
    hit = _reordered.get(key)
    if hit is not None and all(ref() is a for ref, a in zip(hit[0], arrays)):
        return hit[1]
    ff, qr, vr = (np.ascontiguousarray(x[:, perm], dtype=float) for x in arrays[:3])
    kpm, kdm = (np.ascontiguousarray(x[perm][:, perm], dtype=float) for x in arrays[3:])
    out = (ff, qr, vr, kpm, kdm)
    if not any(a.flags.writeable for a in arrays):
        _reordered[key] = ([weakref.ref(a) for a in arrays], out)
        weakref.finalize(arrays[0], _reordered.pop, key, None)
    return out


def _release(key: int) -> None:
    ptr = _handles.pop(key, None)
    lock = _busy.pop(key, threading.Lock())
    if ptr and _lib is not None:
        with lock:  # a call in flight ends first (the model is gone, so none can start)
            _lib.fl_model_free(ptr)


def integrate_phase(
    sm: Any,
    q: np.ndarray,
    v: np.ndarray,
    times: np.ndarray,
    tau_ff: np.ndarray,
    q_ref: np.ndarray,
    v_ref: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
    pivot: np.ndarray,
    hip_floor: float,
    heel_strike: Any = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int | None] | None:
    """:func:`gaitlab.synthesis.stepping.integrate_phase` in C++; None when the compiled core can't run it.

    Args and returns as there: ``times`` (2n + 1,) every RK4 stage time [s]; ``tau_ff``,
    ``q_ref``, ``v_ref`` (2n + 1, 11) public order [N·m, rad, rad/s]; ``kp``, ``kd`` (11, 11)
    [N·m/rad, N·m·s/rad]; ``heel_strike`` a :class:`gaitlab.synthesis.stepping.HeelStrike` or None;
    returns ``qs``, ``vs``, ``taus`` (up to n + 1, 11) public order and the heel-strike step.

    Raises:
        SimulationDiverged: as the Python loop, at the same check time with the same message.
    """
    from gaitlab.dynamics.forward import SimulationDiverged
    from gaitlab.synthesis.stepping import CHECK_EVERY, TRUNK_LIMIT_RAD, check_fall

    if _load() is None:
        return None
    handle = _handle(sm.model)
    if handle is None:
        return None
    perm, trunk_w, hip_id, flips = _layout(sm)
    idx = sm.index
    n = (times.size - 1) // 2
    h = float(times[2] - times[0])
    ff, qr, vr, kpm, kdm = _model_order(sm, perm, (tau_ff, q_ref, v_ref, kp, kd))
    q0, v0 = np.ascontiguousarray(q[perm], dtype=float), np.ascontiguousarray(v[perm], dtype=float)
    qs, vs, taus = np.empty((n + 1, idx.size)), np.empty((n + 1, idx.size)), np.empty((n + 1, idx.size))
    hip_z = np.full(n + 1, np.nan)
    joints, points = np.zeros(2, dtype=np.intc), np.zeros(6)
    first, pivot_z, floor_z = -1, 0.0, 0.0
    if heel_strike is not None:
        first, pivot_z, floor_z = heel_strike.first_step, heel_strike.pivot_z_m, heel_strike.floor_z_m
        for k, (frame, point) in enumerate(
            ((heel_strike.heel_frame, heel_strike.heel_m), (heel_strike.toe_frame, heel_strike.toe_m))
        ):
            placed = sm.model.frames[sm.model.getFrameId(frame)]
            joints[k] = placed.parentJoint
            points[3 * k : 3 * k + 3] = flips[placed.parentJoint].T @ placed.placement.act(np.asarray(point))
    stop = np.full(1, -1, dtype=np.int64)
    with _busy[id(sm.model)]:
        bad = _lib.fl_rk4(
            handle, n, h, _ptr(q0), _ptr(v0), _ptr(ff), _ptr(qr), _ptr(vr), _ptr(kpm), _ptr(kdm),
            hip_id, first, _ptr(joints, np.intc), _ptr(points), pivot_z, floor_z,
            _ptr(qs), _ptr(vs), _ptr(taus), _ptr(hip_z), _ptr(stop, np.int64),
        )  # fmt: skip
    if bad == -2:
        return None
    first_bad = n + 1 if bad < 0 else int(bad)
    landed = int(stop[0]) if stop[0] >= 0 else None
    last = n if landed is None else landed  # the last state reached
    # the Python loop checks steps 0, 10, 20, ... < n up to the landing: the fall checks on
    # finite states first
    checks = np.arange(0, min(first_bad, n, last + 1), CHECK_EVERY)
    if checks.size:
        trunk = qs[checks] @ trunk_w
        flagged = (np.abs(trunk) > TRUNK_LIMIT_RAD - _MARGIN) | (hip_z[checks] < hip_floor + _MARGIN)
        for k in checks[flagged]:
            check_fall(sm, hip_id, qs[k][idx], pivot, hip_floor, times[2 * k])
    if bad >= 0:
        # the state went non-finite at step `bad`: the next check (or the final one) sees it
        nxt = -(-first_bad // CHECK_EVERY) * CHECK_EVERY
        raise SimulationDiverged(times[2 * nxt] if nxt < n else times[-1], "state is no longer finite")
    return qs[: last + 1, idx], vs[: last + 1, idx], taus[: last + 1, idx], landed
