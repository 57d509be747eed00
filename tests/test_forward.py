"""Forward dynamics: ABA equals the study's M, V, G solve; energy is conserved; RK4 is 4th order."""

from __future__ import annotations

import numpy as np
import pytest

import gaitlab
from gaitlab.dynamics.forward import SimulationDiverged, accelerations, integrate, mechanical_energy
from tests.conftest import random_states


def _zero(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.zeros(11)


def test_aba_equals_study_solve(any_model: gaitlab.GaitModel) -> None:
    q, v, _ = random_states(21, 15)
    tau = np.random.default_rng(22).normal(0, 40, (15, 11))
    for stance in ("right", "left"):
        sm = any_model[stance]
        for args in zip(q, v, tau):
            np.testing.assert_allclose(
                accelerations(sm, *args, "aba"), accelerations(sm, *args, "study"), atol=1e-8
            )


def test_passive_chain_conserves_energy(default_model: gaitlab.GaitModel) -> None:
    sm = default_model["left"]
    q0 = np.random.default_rng(5).uniform(-0.3, 0.3, 11)
    result = integrate(sm, q0, np.zeros(11), _zero, (0.0, 2.0))
    energy = np.array([mechanical_energy(sm, q, v) for q, v in zip(result.q, result.v)])
    assert result.time_s[-1] == pytest.approx(2.0)
    assert np.abs(result.q[-1] - q0).max() > 0.5  # it really moved
    assert np.abs(energy - energy[0]).max() / abs(energy[0]) < 1e-6


def test_rk4_converges_at_fourth_order(default_model: gaitlab.GaitModel) -> None:
    sm = default_model["right"]
    q0 = np.random.default_rng(6).uniform(-0.1, 0.1, 11)
    exact = integrate(sm, q0, np.zeros(11), _zero, (0.0, 0.2), rtol=1e-12, atol=1e-12)
    errors = [
        np.abs(
            integrate(sm, q0, np.zeros(11), _zero, (0.0, 0.2), integrator="rk4", step_s=h).q[-1] - exact.q[-1]
        ).max()
        for h in (4e-3, 2e-3)
    ]
    assert errors[0] / errors[1] == pytest.approx(16, rel=0.25)


def test_non_finite_state_raises(default_model: gaitlab.GaitModel) -> None:
    def blow_up(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.full(11, np.nan if t > 0.01 else 0.0)

    with pytest.raises(
        SimulationDiverged, match=r"simulation diverged at t = 0\.01\d+ s: state is no longer finite"
    ):
        integrate(default_model["right"], np.zeros(11), np.zeros(11), blow_up, (0.0, 0.05), integrator="rk4")
