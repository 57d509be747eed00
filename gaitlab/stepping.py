"""The Python RK4 loop of one single-support phase and the fall check (tracking → **stepping** → synthesis).

:func:`integrate_phase` steps classic RK4 on one stance model under the PD-tracking torque
law, calling Pinocchio's ABA once per stage; :mod:`gaitlab.fastloop` runs the same loop in
C++ and must agree with it. :func:`check_fall` raises
:class:`~gaitlab.forward.SimulationDiverged` when the walker has fallen.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from gaitlab.forward import SimulationDiverged
from gaitlab.joints import N_JOINTS
from gaitlab.trajectory import to_trunk_pitch

__all__ = ["CHECK_EVERY", "HIP_HEIGHT_FRACTION", "TRUNK_LIMIT_RAD", "check_fall", "integrate_phase"]

#: Limits beyond which a walk is called diverged: the trunk's pitch, and the stance hip's
#: height above the pivot as a fraction of the leg length.
TRUNK_LIMIT_RAD = np.radians(60.0)
HIP_HEIGHT_FRACTION = 0.5
#: Steps between two fall checks.
CHECK_EVERY = 10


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
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Classic RK4 over one stance phase; ``times`` holds every stage time (2n + 1 of them)."""
    n = (times.size - 1) // 2
    h = times[2] - times[0]
    model, data, idx = sm.model, sm.data, sm.index
    hip_id = model.getJointId(f"hip_{sm.stance[0]}")
    # work in the model's own coordinate order: no reordering inside the loop
    perm = np.empty(N_JOINTS, dtype=np.intp)
    perm[idx] = np.arange(N_JOINTS)  # model index -> public index
    ff, qr, vr = tau_ff[:, perm], q_ref[:, perm], v_ref[:, perm]
    kpm, kdm = kp[np.ix_(perm, perm)], kd[np.ix_(perm, perm)]
    q, v = q[perm], v[perm]
    aba = pin.aba

    def acc(j: int, qq: np.ndarray, vv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tau = ff[j] + kpm @ (qr[j] - qq) + kdm @ (vr[j] - vv)
        return aba(model, data, qq, vv, tau), tau

    qs, vs, taus = np.empty((n + 1, N_JOINTS)), np.empty((n + 1, N_JOINTS)), np.empty((n + 1, N_JOINTS))
    for k in range(n):
        j = 2 * k
        a1, taus[k] = acc(j, q, v)
        qs[k], vs[k] = q, v
        if k % CHECK_EVERY == 0:
            if not (np.isfinite(q).all() and np.isfinite(v).all()):
                raise SimulationDiverged(times[j], "state is no longer finite")
            check_fall(sm, hip_id, q[idx], pivot, hip_floor, times[j])
        q2, v2 = q + h / 2 * v, v + h / 2 * a1
        a2, _ = acc(j + 1, q2, v2)
        q3, v3 = q + h / 2 * v2, v + h / 2 * a2
        a3, _ = acc(j + 1, q3, v3)
        q4, v4 = q + h * v3, v + h * a3
        a4, _ = acc(j + 2, q4, v4)
        q = q + h / 6 * (v + 2 * v2 + 2 * v3 + v4)
        v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    if not (np.isfinite(q).all() and np.isfinite(v).all()):
        raise SimulationDiverged(times[-1], "state is no longer finite")
    _, taus[n] = acc(2 * n, q, v)
    qs[n], vs[n] = q, v
    return qs[:, idx], vs[:, idx], taus[:, idx]


def check_fall(sm: Any, hip_id: int, q: np.ndarray, pivot: np.ndarray, hip_floor: float, t: float) -> None:
    """Raise :class:`SimulationDiverged` when the walker has fallen."""
    trunk = to_trunk_pitch(q[None], np.array([sm.stance]))[0, 0]
    if abs(trunk) > TRUNK_LIMIT_RAD:
        raise SimulationDiverged(t, f"trunk pitch {np.degrees(trunk):.0f} deg is past ±60 deg")
    pin.forwardKinematics(sm.model, sm.data, sm.to_model(q))
    hip_z = sm.data.oMi[hip_id].translation[2]  # above the stance pivot (the world floor may drift)
    if hip_z < hip_floor:
        raise SimulationDiverged(
            t, f"hips {hip_z:.2f} m above the stance pivot, below half the leg length ({2 * hip_floor:.2f} m)"
        )
