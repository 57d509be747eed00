"""A double pendulum sent down the body's chain → URDF → Pinocchio path, against its Lagrangian.

Two rigid links hang from a fixed pivot on revolute joints about +y, gravity along −z. Every
link frame is aligned with the world at q = 0 (as in every gaitlab chain), so a link's
direction is fixed by where its child joint and CoM sit in its own frame. Write a unit vector
in the x-z plane as e(φ) = (sin φ, 0, cos φ): φ is measured from +z towards +x, and a
rotation by θ about +y maps e(φ) to e(φ + θ) (it turns +z towards +x). With link k pointing
along e(α_k) at q = 0, the absolute link angles are

    φ1 = α1 + q1,    φ2 = α2 + q1 + q2,    δ = φ2 − φ1 = α2 − α1 + q2,

and the CoMs sit at p1 = c1 e(φ1) and p2 = l1 e(φ1) + c2 e(φ2) from the pivot. Then

    T = ½ (I1 + m1 c1²) φ̇1² + ½ m2 (l1² φ̇1² + c2² φ̇2² + 2 l1 c2 cos δ φ̇1 φ̇2) + ½ I2 φ̇2²
    V = g [m1 c1 cos φ1 + m2 (l1 cos φ1 + c2 cos φ2)]

and Lagrange's equations give M q̈ + C q̇ + G = τ with (h = m2 l1 c2 sin δ)

    M11 = I1 + m1 c1² + I2 + m2 (l1² + c2² + 2 l1 c2 cos δ)
    M12 = M21 = I2 + m2 (c2² + l1 c2 cos δ),    M22 = I2 + m2 c2²
    C q̇ = (−h (2 q̇1 q̇2 + q̇2²),  h q̇1²)
    G = (−g [(m1 c1 + m2 l1) sin φ1 + m2 c2 sin φ2],  −g m2 c2 sin φ2)

Only I_yy about the CoM enters: for ω ∥ y the gyroscopic torque ω × Iω is perpendicular to y.
The links carry full inertia tensors (with products) to check that nothing else leaks in.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from gaitlab.body.chain import ChainSpec, JointSpec, LinkSpec
from gaitlab.body.model import GRAVITY_MPS2, load_chain

# Link 1 hangs straight down; link 2 points down and forward at q = 0 (a bent zero pose, so
# the sign of the rotation matters). Directions are unit vectors with short decimal entries.
U1 = np.array([0.0, 0.0, -1.0])
U2 = np.array([0.6, 0.0, -0.8])
ALPHA1 = float(np.arctan2(U1[0], U1[2]))  # = π
ALPHA2 = float(np.arctan2(U2[0], U2[2]))
M1, M2 = 2.5, 1.5  # [kg]
L1 = 0.9  # pivot to joint 2 [m]
C1, C2 = 0.4, 0.35  # pivot (joint) to CoM along the link [m]
IYY1, IYY2 = 0.17, 0.06  # about the CoM [kg m²]
PIVOT = (0.1, 0.0, 2.0)  # where the pivot sits above the floor: irrelevant to the dynamics
N_STATES = 64


def _tensor(i_yy: float, i_xx: float, i_zz: float, i_xz: float, i_xy: float) -> tuple[tuple[float, ...], ...]:
    t = np.array([[i_xx, i_xy, i_xz], [i_xy, i_yy, 0.0], [i_xz, 0.0, i_zz]])
    assert np.all(np.linalg.eigvalsh(t) > 0)
    return tuple(tuple(float(x) for x in row) for row in t)


def pendulum_chain() -> ChainSpec:
    links = (
        LinkSpec("upper", M1, tuple(float(x) for x in C1 * U1), _tensor(IYY1, 0.15, 0.02, 0.01, 0.003)),
        LinkSpec("lower", M2, tuple(float(x) for x in C2 * U2), _tensor(IYY2, 0.05, 0.03, -0.01, 0.002)),
    )
    joints = (
        JointSpec("j1", "floor", "upper", PIVOT, (0.0, 1.0, 0.0)),
        # a lateral offset of the second joint changes nothing in the sagittal dynamics
        JointSpec("j2", "upper", "lower", (float(L1 * U1[0]), 0.07, float(L1 * U1[2])), (0.0, 1.0, 0.0)),
    )
    return ChainSpec(name="double_pendulum", root="floor", links=links, joints=joints)


def analytic_terms(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M (2×2), C q̇ (2,), G (2,) from the hand-derived Lagrangian (module docstring)."""
    g = GRAVITY_MPS2
    phi1 = ALPHA1 + q[0]
    phi2 = ALPHA2 + q[0] + q[1]
    delta = phi2 - phi1
    m11 = IYY1 + M1 * C1**2 + IYY2 + M2 * (L1**2 + C2**2 + 2 * L1 * C2 * np.cos(delta))
    m12 = IYY2 + M2 * (C2**2 + L1 * C2 * np.cos(delta))
    m22 = IYY2 + M2 * C2**2
    mass = np.array([[m11, m12], [m12, m22]])
    h = M2 * L1 * C2 * np.sin(delta)
    coriolis = np.array([-h * (2 * v[0] * v[1] + v[1] ** 2), h * v[0] ** 2])
    gravity = np.array(
        [
            -g * ((M1 * C1 + M2 * L1) * np.sin(phi1) + M2 * C2 * np.sin(phi2)),
            -g * M2 * C2 * np.sin(phi2),
        ]
    )
    return mass, coriolis, gravity


@pytest.fixture(scope="module")
def pendulum() -> tuple[pin.Model, pin.Data]:
    model = load_chain(pendulum_chain())
    assert model.nq == model.nv == 2
    assert [model.names[j] for j in range(1, 3)] == ["j1", "j2"]
    return model, model.createData()


@pytest.fixture(scope="module")
def states() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(20240611)
    return (
        rng.uniform(-np.pi, np.pi, (N_STATES, 2)),
        rng.uniform(-5.0, 5.0, (N_STATES, 2)),
        rng.uniform(-20.0, 20.0, (N_STATES, 2)),
    )


def test_zero_pose_geometry(pendulum: tuple[pin.Model, pin.Data]) -> None:
    """At q = 0 the CoMs sit where the derivation puts them, and +q1 swings link 1 towards +x."""
    model, data = pendulum
    pivot = np.array(PIVOT)
    pin.forwardKinematics(model, data, np.zeros(2))
    np.testing.assert_allclose(data.oMi[1].act(model.inertias[1].lever), pivot + C1 * U1, atol=1e-12)
    joint2 = pivot + L1 * U1 + [0.0, 0.07, 0.0]
    np.testing.assert_allclose(data.oMi[2].act(model.inertias[2].lever), joint2 + C2 * U2, atol=1e-12)
    pin.forwardKinematics(model, data, np.array([0.3, 0.0]))
    expected = pivot + C1 * np.array([np.sin(ALPHA1 + 0.3), 0.0, np.cos(ALPHA1 + 0.3)])
    np.testing.assert_allclose(data.oMi[1].act(model.inertias[1].lever), expected, atol=1e-12)
    assert expected[0] < pivot[0]  # hanging link: rotating +z towards +x swings the bob to −x


def test_rnea_matches_lagrangian(
    pendulum: tuple[pin.Model, pin.Data], states: tuple[np.ndarray, ...]
) -> None:
    model, data = pendulum
    worst = 0.0
    for q, v, a in zip(*states, strict=True):
        mass, coriolis, gravity = analytic_terms(q, v)
        expected = mass @ a + coriolis + gravity
        tau = pin.rnea(model, data, q, v, a)
        np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-9, err_msg=f"q={q}, v={v}, a={a}")
        worst = max(worst, float(np.abs(tau - expected).max()))
    assert worst < 1e-9


def test_gravity_and_coriolis_terms(
    pendulum: tuple[pin.Model, pin.Data], states: tuple[np.ndarray, ...]
) -> None:
    model, data = pendulum
    for q, v, _ in zip(*states, strict=True):
        _, coriolis, gravity = analytic_terms(q, v)
        np.testing.assert_allclose(pin.computeGeneralizedGravity(model, data, q), gravity, rtol=0, atol=1e-9)
        np.testing.assert_allclose(
            pin.rnea(model, data, q, v, np.zeros(2)) - gravity, coriolis, rtol=0, atol=1e-9
        )


def test_crba_matches_lagrangian(
    pendulum: tuple[pin.Model, pin.Data], states: tuple[np.ndarray, ...]
) -> None:
    model, data = pendulum
    for q in states[0]:
        mass = pin.crba(model, data, q).copy()
        mass = np.triu(mass) + np.triu(mass, 1).T  # Pinocchio fills the upper triangle
        np.testing.assert_allclose(
            mass, analytic_terms(q, np.zeros(2))[0], rtol=0, atol=1e-9, err_msg=f"q={q}"
        )
