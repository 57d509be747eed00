"""The two stance models: mapping, same body, invariants of the dynamics on random states."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import gaitlab
from gaitlab.body.model import GRAVITY_MPS2, public_to_model_index
from gaitlab.joints import JOINTS
from gaitlab.trajectory import from_trunk_pitch, to_trunk_pitch
from tests.conftest import make_body, random_states


@pytest.mark.parametrize("stance", ["right", "left"])
def test_public_to_model_mapping(default_model: gaitlab.GaitModel, stance: str) -> None:
    sm = default_model[stance]
    model = sm.model
    idx = public_to_model_index(model)
    for k, name in enumerate(JOINTS):
        assert model.idx_qs[model.getJointId(name)] == idx[k]
    public = np.arange(11.0)
    internal = sm.to_model(public)
    for k, name in enumerate(JOINTS):
        assert internal[model.idx_qs[model.getJointId(name)]] == public[k]
    np.testing.assert_array_equal(sm.to_public(internal), public)
    # the stance leg's chain runs ground -> ankle -> knee -> hip, distal to proximal
    s = stance[0]
    order = [model.names[j] for j in range(1, 5)]
    assert order == ["ground", f"ankle_{s}", f"knee_{s}", f"hip_{s}"]


def test_mapping_rejects_wrong_width(default_model: gaitlab.GaitModel) -> None:
    with pytest.raises(
        gaitlab.ShapeError, match=r"expected joint values of shape \(\.\.\., 11\), got \(9,\)"
    ):
        default_model["right"].to_model(np.zeros(9))


def _world_points(sm: gaitlab.StanceModel, q_public: np.ndarray) -> dict[str, np.ndarray]:
    model, data = sm.model, sm.data
    pin.forwardKinematics(model, data, sm.to_model(q_public))
    pin.updateFramePlacements(model, data)
    out = {}
    for link in gaitlab.LINKS:
        fid = model.getFrameId(link)
        body = model.frames[fid]
        com_local = model.inertias[body.parentJoint].lever
        out[link] = data.oMi[body.parentJoint].act(com_local)
    return out


@pytest.mark.parametrize("name", ["default", "deleva_female"])
def test_both_stance_models_describe_the_same_body(name: str) -> None:
    gm = gaitlab.GaitModel.from_body(make_body(name))
    assert gm.right.total_mass_kg == pytest.approx(gm.body.total_mass_kg, rel=1e-12)
    assert gm.left.total_mass_kg == pytest.approx(gm.body.total_mass_kg, rel=1e-12)
    q, _, _ = random_states(3, 20, q_max=0.8)
    stance_r = np.full(20, "right")
    for qk in q:
        # the same pose seen from the left foot: carry the trunk pitch across
        q_left = from_trunk_pitch(to_trunk_pitch(qk[None], stance_r[:1]), np.array(["left"]))[0]
        pr = _world_points(gm.right, qk)
        pl = _world_points(gm.left, q_left)
        # left model's origin is the left pivot; express both relative to the trunk CoM
        for link in gaitlab.LINKS:
            np.testing.assert_allclose(
                (pr[link] - pr["trunk"])[[0, 2]], (pl[link] - pl["trunk"])[[0, 2]], atol=1e-12
            )


def test_rnea_aba_round_trip(any_model: gaitlab.GaitModel) -> None:
    q, v, _ = random_states(7, 30)
    tau = np.random.default_rng(8).normal(0, 50, (30, 11))
    for stance in ("right", "left"):
        sm = any_model[stance]
        acc = np.array([gaitlab.forward_accelerations(sm, *x) for x in zip(q, v, tau)])
        np.testing.assert_allclose(gaitlab.rnea_frames(sm, q, v, acc), tau, atol=1e-8)


def test_crba_symmetric_positive_definite_and_equal_to_id_built(any_model: gaitlab.GaitModel) -> None:
    q, v, a = random_states(11, 20)
    sm = any_model["left"]
    for qk, vk, ak in zip(q, v, a):
        m_crba, v_crba, g_crba = gaitlab.dynamics_terms(sm, qk, vk, "crba")
        m_id, v_id, g_id = gaitlab.dynamics_terms(sm, qk, vk, "id")
        np.testing.assert_allclose(m_crba, m_crba.T, atol=0)
        assert np.linalg.eigvalsh(m_crba).min() > 0
        np.testing.assert_allclose(m_crba, m_id, atol=1e-10)
        np.testing.assert_allclose(v_crba, v_id, atol=1e-10)
        np.testing.assert_allclose(g_crba, g_id, atol=1e-10)
        # and the equation of motion they form is the inverse dynamics
        tau = gaitlab.rnea_frames(sm, qk[None], vk[None], ak[None])[0]
        np.testing.assert_allclose(m_crba @ ak + v_crba + g_crba, tau, atol=1e-9)


@pytest.mark.parametrize("pivot", [None, 0.0, 0.8])
def test_static_ground_torque_is_weight_times_com_offset(pivot: float | None) -> None:
    gm = gaitlab.GaitModel.from_body(make_body(ground_pivot=pivot))
    q, _, _ = random_states(5, 25, q_max=0.6)
    zero = np.zeros((25, 11))
    for stance in ("right", "left"):
        sm = gm[stance]
        tau = gaitlab.rnea_frames(sm, q, zero, zero)
        for qk, tk in zip(q, tau):
            com = pin.centerOfMass(sm.model, sm.data, sm.to_model(qk))
            pivot_x = 0.0  # every stance model's pivot is its world origin
            # tau = dV/dq; raising q (rolling forward) lowers a CoM that lies ahead of the pivot
            expected = gm.body.total_mass_kg * GRAVITY_MPS2 * (pivot_x - com[0])
            assert tk[0] == pytest.approx(expected, abs=1e-9)


def test_shared_model_is_built_once_per_body_and_thread() -> None:
    import threading

    a = gaitlab.GaitModel.shared(gaitlab.build_body(80.0, 1.8))
    assert gaitlab.GaitModel.shared(gaitlab.build_body(80.0, 1.8)) is a  # equal body, same model
    other = gaitlab.GaitModel.shared(gaitlab.build_body(81.0, 1.8))
    assert other is not a and other.right.total_mass_kg == pytest.approx(81.0)
    seen = []
    thread = threading.Thread(
        target=lambda: seen.append(gaitlab.GaitModel.shared(gaitlab.build_body(80.0, 1.8)))
    )
    thread.start()
    thread.join()
    assert seen[0] is not a  # each thread its own Pinocchio Data
    np.testing.assert_allclose(
        seen[0].right.model.inertias[3].toDynamicParameters(), a.right.model.inertias[3].toDynamicParameters()
    )
