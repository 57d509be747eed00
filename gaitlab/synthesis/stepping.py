"""The Python RK4 loop of one single-support phase and the fall check (tracking → **stepping** → walk).

:func:`integrate_phase` steps classic RK4 on one stance model under the PD-tracking torque
law, calling Pinocchio's ABA once per stage; :mod:`gaitlab.synthesis.stepping_compiled` runs the same loop in
C++ and must agree with it. :func:`check_fall` raises
:class:`~gaitlab.dynamics.forward.SimulationDiverged` when the walker has fallen.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from gaitlab.dynamics.forward import SimulationDiverged
from gaitlab.joints import N_JOINTS
from gaitlab.trajectory import to_trunk_pitch

__all__ = [
    "CHECK_EVERY",
    "HIP_HEIGHT_FRACTION",
    "TRUNK_LIMIT_RAD",
    "HeelStrike",
    "check_fall",
    "integrate_phase",
]

#: Limits beyond which a walk is called diverged: the trunk's pitch, and the stance hip's
#: height above the pivot as a fraction of the leg length.
TRUNK_LIMIT_RAD = np.radians(60.0)
HIP_HEIGHT_FRACTION = 0.5
#: Steps between two fall checks.
CHECK_EVERY = 10


@dataclass(frozen=True)
class HeelStrike:
    """Where a phase ends when the swing foot lands (event switching).

    The phase ends at the first step ``k >= first_step`` at which the swing heel, ahead of the
    stance foot's toe, is at or below the floor and lower than one step before (a toe scuffing
    the floor in mid-swing is not a heel strike). Points are given in link frames of the stance
    model (``heel_m`` in frame ``heel_frame``, ``toe_m`` in ``toe_frame``) [m]; heights are world
    heights: the pivot's ``pivot_z_m`` and the floor's ``floor_z_m`` [m].
    """

    first_step: int
    heel_frame: str
    heel_m: tuple[float, float, float]
    toe_frame: str
    toe_m: tuple[float, float, float]
    pivot_z_m: float
    floor_z_m: float

    def watcher(self, sm: Any) -> Callable[[int, np.ndarray], bool]:
        """``landed(k, q)`` for the states of one phase in order (public coordinates)."""
        heel, toe = np.array(self.heel_m), np.array(self.toe_m)
        previous: list[float] = []

        def landed(k: int, q: np.ndarray) -> bool:
            if k < self.first_step:
                return False
            h, t = sm.frame_placements(q, (self.heel_frame, self.toe_frame))
            heel_w, toe_w = h[:3, :3] @ heel + h[:3, 3], t[:3, :3] @ toe + t[:3, 3]
            z = self.pivot_z_m + heel_w[2]
            hit = heel_w[0] > toe_w[0] and z <= self.floor_z_m and (not previous or z < previous[0])
            previous[:] = [z]
            return bool(hit)

        return landed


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
    heel_strike: HeelStrike | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int | None]:
    """Classic RK4 over one stance phase; ``times`` holds every stage time (2n + 1 of them).

    Returns ``(qs, vs, taus, stop)``: states and driving torques at every step, public order,
    up to the step ``stop`` at which ``heel_strike`` happened (None: it did not, or none was
    asked, and the phase ran to its end).
    """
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

    landed = heel_strike.watcher(sm) if heel_strike is not None else None
    qs, vs, taus = np.empty((n + 1, N_JOINTS)), np.empty((n + 1, N_JOINTS)), np.empty((n + 1, N_JOINTS))
    for k in range(n):
        j = 2 * k
        a1, taus[k] = acc(j, q, v)
        qs[k], vs[k] = q, v
        if k % CHECK_EVERY == 0:
            if not (np.isfinite(q).all() and np.isfinite(v).all()):
                raise SimulationDiverged(times[j], "state is no longer finite")
            check_fall(sm, hip_id, q[idx], pivot, hip_floor, times[j])
        if landed is not None and landed(k, q[idx]):
            return qs[: k + 1, idx], vs[: k + 1, idx], taus[: k + 1, idx], k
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
    stop = n if landed is not None and landed(n, q[idx]) else None
    return qs[:, idx], vs[:, idx], taus[:, idx], stop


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
