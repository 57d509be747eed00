"""A second engine: the body's chains rebuilt in MuJoCo agree with gaitlab's Pinocchio models.

The MJCF is written here straight from the :class:`~gaitlab.body.chain.ChainSpec` (no URDF, no
Pinocchio), so the comparison checks the whole chain → URDF → Pinocchio path and the public
↔ model reordering: MuJoCo's ``mj_inverse`` torques and ``mj_fullM`` mass matrix, mapped by
joint name, must equal :func:`gaitlab.rnea_frames` and :func:`gaitlab.dynamics_terms`.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

import gaitlab
from gaitlab.body.chain import ChainSpec, stance_chain
from gaitlab.joints import JOINTS
from tests._mjcf import chain_to_mjcf
from tests.conftest import make_body

mujoco = pytest.importorskip(
    "mujoco", reason="MuJoCo is the second engine; pip install mujoco (gaitlab[test])"
)

N_STATES = 60
TAU_ATOL = 1e-8  # [N m]
MASS_ATOL = 1e-9  # [kg m²]


class MujocoChain:
    """A compiled MJCF of one chain with public-order index maps."""

    def __init__(self, spec: ChainSpec) -> None:
        self.model = mujoco.MjModel.from_xml_string(chain_to_mjcf(spec))
        self.data = mujoco.MjData(self.model)
        assert self.model.nq == self.model.nv == len(JOINTS)
        self.qpos = np.array([self.model.joint(n).qposadr[0] for n in JOINTS])
        self.dof = np.array([self.model.joint(n).dofadr[0] for n in JOINTS])

    def inverse(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Generalized forces (11,) in public order."""
        d = self.data
        d.qpos[self.qpos], d.qvel[self.dof], d.qacc[self.dof] = q, v, a
        mujoco.mj_inverse(self.model, d)
        return d.qfrc_inverse[self.dof].copy()

    def forward(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Accelerations (11,) in public order under joint torques ``tau``."""
        d = self.data
        d.qpos[self.qpos], d.qvel[self.dof] = q, v
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[self.dof] = tau
        mujoco.mj_forward(self.model, d)
        return d.qacc[self.dof].copy()

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M (11×11) in public order."""
        d = self.data
        d.qpos[self.qpos] = q
        mujoco.mj_forward(self.model, d)
        full = np.zeros((self.model.nv, self.model.nv))
        if hasattr(d, "qM"):  # MuJoCo 3: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(self.model, full, d.qM)
        else:  # MuJoCo 4: mj_fullM(m, d, dst)
            mujoco.mj_fullM(self.model, d, full)
        return full[np.ix_(self.dof, self.dof)]


def _loaded_body() -> gaitlab.Body:
    loads = (
        gaitlab.PointMass("trunk", 12.0, (-0.18, 0.35), "backpack"),
        gaitlab.PointMass("thigh_l", 2.0, (0.06, -0.15), "thigh load"),
        gaitlab.PointMass("foot_r", 0.8, (0.05, -0.02), "shoe"),
    )
    return dataclasses.replace(make_body("default"), point_masses=loads)


BODY_CASES = {
    "default": lambda: gaitlab.build_body(75.0, 1.75),
    "deleva_female": lambda: make_body("deleva_female"),
    "point_masses": _loaded_body,
}
CASES = [(b, s) for b in BODY_CASES for s in gaitlab.STANCES]


@pytest.fixture(scope="module", params=CASES, ids=[f"{b}-{s}" for b, s in CASES])
def engines(request: pytest.FixtureRequest) -> tuple[gaitlab.StanceModel, MujocoChain]:
    name, stance = request.param
    body = BODY_CASES[name]()
    sm = gaitlab.StanceModel.from_body(body, stance)
    mj = MujocoChain(stance_chain(body, stance))
    assert np.isclose(mj.model.body_mass.sum(), body.total_mass_kg, rtol=0, atol=1e-9)
    return sm, mj


def _states(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return (
        rng.uniform(-np.pi, np.pi, (N_STATES, 11)),
        rng.uniform(-5.0, 5.0, (N_STATES, 11)),
        rng.uniform(-20.0, 20.0, (N_STATES, 11)),
    )


def test_joint_names_match(engines: tuple[gaitlab.StanceModel, MujocoChain]) -> None:
    sm, mj = engines
    mj_names = {mj.model.joint(k).name for k in range(mj.model.njnt)}
    assert mj_names == set(JOINTS) == {sm.model.names[j] for j in range(1, sm.model.njoints)}


@pytest.mark.parametrize("method", ["batch", "loop"])
def test_inverse_dynamics_agree(engines: tuple[gaitlab.StanceModel, MujocoChain], method: str) -> None:
    sm, mj = engines
    q, v, a = _states(7)
    tau = gaitlab.rnea_frames(sm, q, v, a, method=method)
    expected = np.array([mj.inverse(*s) for s in zip(q, v, a, strict=True)])
    err = np.abs(tau - expected)
    k, j = np.unravel_index(err.argmax(), err.shape)
    assert err.max() < TAU_ATOL, (
        f"{sm.stance} stance: |gaitlab - MuJoCo| = {err.max():.3g} N m at state {k}, joint {JOINTS[j]!r} "
        f"(gaitlab {tau[k, j]:.12g}, MuJoCo {expected[k, j]:.12g})"
    )
    # the raw Pinocchio call agrees too, through the model-order map
    direct = sm.to_public(
        pin.rnea(sm.model, sm.data, sm.to_model(q[0]), sm.to_model(v[0]), sm.to_model(a[0]))
    )
    np.testing.assert_allclose(direct, expected[0], rtol=0, atol=TAU_ATOL)


def test_mass_matrices_agree(engines: tuple[gaitlab.StanceModel, MujocoChain]) -> None:
    sm, mj = engines
    q, v, _ = _states(11)
    for qk, vk in zip(q, v, strict=True):
        mass, _, _ = gaitlab.dynamics_terms(sm, qk, vk)
        expected = mj.mass_matrix(qk)
        err = np.abs(mass - expected).max()
        assert err < MASS_ATOL, f"{sm.stance} stance: |M_gaitlab - M_MuJoCo| = {err:.3g} at q = {qk}"


def test_forward_accelerations_agree(engines: tuple[gaitlab.StanceModel, MujocoChain]) -> None:
    # Pinocchio's ABA (the fast path of synthesis) against MuJoCo's forward dynamics
    sm, mj = engines
    q, v, tau = _states(13)
    tau = tau * 10.0  # up to 200 N m
    for qk, vk, tk in zip(q, v, tau, strict=True):
        ours = gaitlab.forward_accelerations(sm, qk, vk, tk)
        theirs = mj.forward(qk, vk, tk)
        scale = max(1.0, float(np.abs(theirs).max()))
        assert np.abs(ours - theirs).max() < 1e-8 * scale, f"{sm.stance}: qdd differ at q = {qk}"
