"""Forward dynamics of one stance model: q̈ from τ and numerical integration (inverse → **forward** → synthesis).

τ = M(q) q̈ + V(q, q̇) + G(q) is solved for q̈ two ways, tested equal:

* ``aba`` (default, fast): Pinocchio's articulated-body algorithm.
* ``study``: the study's way, M, V, G built from inverse dynamics alone
  (:func:`gaitlab.dynamics.inverse.dynamics_terms` with ``method="id"``), then a linear solve.

Two integrators: ``solve_ivp`` (adaptive, DOP853 with rtol 1e-10 / atol 1e-10 by default) and
``rk4`` (classic fixed step, for speed; 4th order, its error is measured in the tests and in
``docs/forward_dynamics.md``). Everything is in public joint order.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin
from scipy.integrate import solve_ivp

from gaitlab.body.model import StanceModel
from gaitlab.dynamics.inverse import dynamics_terms
from gaitlab.errors import GaitlabError, SimulationDiverged
from gaitlab.joints import N_JOINTS

__all__ = [
    "IntegrationResult",
    "SimulationDiverged",
    "accelerations",
    "integrate",
    "mechanical_energy",
]

TorqueFn = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


def accelerations(
    sm: StanceModel, q: np.ndarray, v: np.ndarray, tau: np.ndarray, method: Literal["aba", "study"] = "aba"
) -> np.ndarray:
    """q̈ (11,) [rad/s²] of the stance model at (q, v) under joint torques τ, public order."""
    if method == "aba":
        qm, vm, tm = sm.to_model(q), sm.to_model(v), sm.to_model(tau)
        return sm.to_public(pin.aba(sm.model, sm.data, qm, vm, tm))
    if method == "study":
        mass, coriolis, gravity = dynamics_terms(sm, q, v, "id")
        return np.linalg.solve(mass, np.asarray(tau) - coriolis - gravity)
    raise GaitlabError(f"method must be 'aba' or 'study', got {method!r}")


def mechanical_energy(sm: StanceModel, q: np.ndarray, v: np.ndarray) -> float:
    """Kinetic plus gravitational potential energy [J] (potential zero at the floor)."""
    qm, vm = sm.to_model(q), sm.to_model(v)
    kinetic = pin.computeKineticEnergy(sm.model, sm.data, qm, vm)
    potential = pin.computePotentialEnergy(sm.model, sm.data, qm)
    return float(kinetic + potential)


@dataclass(frozen=True)
class IntegrationResult:
    """States of one integration: ``time_s`` (T,), ``q`` and ``v`` (T, 11) public order."""

    time_s: np.ndarray
    q: np.ndarray
    v: np.ndarray
    n_evaluations: int


def _rhs(
    sm: StanceModel, torque: TorqueFn, method: str
) -> tuple[Callable[[float, np.ndarray], np.ndarray], list[int]]:
    count = [0]
    model, data, idx = sm.model, sm.data, sm.index
    qm = np.empty(N_JOINTS)
    vm = np.empty(N_JOINTS)
    tm = np.empty(N_JOINTS)

    def f(t: float, x: np.ndarray) -> np.ndarray:
        count[0] += 1
        q, v = x[:N_JOINTS], x[N_JOINTS:]
        tau = torque(t, q, v)
        if method == "aba":
            qm[idx], vm[idx], tm[idx] = q, v, tau
            acc = pin.aba(model, data, qm, vm, tm)[idx]
        else:
            acc = accelerations(sm, q, v, tau, "study")
        return np.concatenate([v, acc])

    return f, count


def integrate(
    sm: StanceModel,
    q0: np.ndarray,
    v0: np.ndarray,
    torque: TorqueFn,
    t_span: tuple[float, float],
    *,
    integrator: Literal["solve_ivp", "rk4"] = "solve_ivp",
    step_s: float = 1e-3,
    method: Literal["aba", "study"] = "aba",
    solver: str = "DOP853",
    rtol: float = 1e-10,
    atol: float = 1e-10,
    t_eval: np.ndarray | None = None,
    events: list | None = None,
) -> IntegrationResult:
    """Integrate one stance model from (q0, v0) over ``t_span`` under ``torque(t, q, v)``.

    ``rk4`` takes fixed steps of ``step_s`` (the last one shortened to land on ``t_span[1]``)
    and returns every step; ``solve_ivp`` returns ``t_eval`` (default: its own steps) and
    accepts scipy ``events``. Raises :class:`SimulationDiverged` if the solver fails or the
    state stops being finite.
    """
    f, count = _rhs(sm, torque, method)
    x0 = np.concatenate([np.asarray(q0, dtype=float), np.asarray(v0, dtype=float)])
    t0, t1 = float(t_span[0]), float(t_span[1])
    if integrator == "solve_ivp":
        sol = solve_ivp(f, (t0, t1), x0, method=solver, rtol=rtol, atol=atol, t_eval=t_eval, events=events)
        if sol.status == -1:
            raise SimulationDiverged(
                float(sol.t[-1]) if sol.t.size else t0, f"integrator failed: {sol.message}"
            )
        times, states = sol.t, sol.y.T
        result = IntegrationResult(times, states[:, :N_JOINTS], states[:, N_JOINTS:], count[0])
        object.__setattr__(result, "solution", sol)
    elif integrator == "rk4":
        n = max(1, int(np.ceil((t1 - t0) / step_s - 1e-9)))
        times = np.minimum(t0 + step_s * np.arange(n + 1), t1)
        states = np.empty((n + 1, 2 * N_JOINTS))
        states[0] = x = x0
        for k in range(n):
            t, h = times[k], times[k + 1] - times[k]
            k1 = f(t, x)
            k2 = f(t + h / 2, x + h / 2 * k1)
            k3 = f(t + h / 2, x + h / 2 * k2)
            k4 = f(t + h, x + h * k3)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            states[k + 1] = x
        result = IntegrationResult(times, states[:, :N_JOINTS], states[:, N_JOINTS:], count[0])
    else:
        raise GaitlabError(f"integrator must be 'solve_ivp' or 'rk4', got {integrator!r}")
    bad = ~np.all(np.isfinite(np.column_stack([result.q, result.v])), axis=1)
    if bad.any():
        raise SimulationDiverged(float(result.time_s[np.argmax(bad)]), "state is no longer finite")
    return result
