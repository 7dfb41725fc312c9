"""wbc.tasks.JointPosture: torques, joint subsets, critical damping, potential, errors."""

import numpy as np
import pinocchio as pin
import pytest
from fd import gradient
from wbc.tasks import JointPosture


def mass_matrix(robot, q):
    m, d, S = robot.model, robot.model.createData(), robot.coupling
    M = pin.crba(m, d, S @ q)
    return S.T @ (np.triu(M) + np.triu(M, 1).T) @ S


def test_torque_with_given_gains(justin, state):
    rng = np.random.default_rng(30)
    for _ in range(10):
        q, v, q_ref = justin.random_configuration(rng), rng.normal(size=justin.nv), justin.random_configuration(rng)
        K, D = rng.uniform(0, 50, justin.nv), rng.uniform(0, 5, justin.nv)
        task = JointPosture(justin, q_ref, stiffness=K, damping=D)
        state.update(q, v, 0.0)
        out = np.full(justin.nv, np.nan)
        U = task.compute(state, out)
        np.testing.assert_allclose(out, K * (q_ref - q) - D * v, rtol=1e-14, atol=1e-12)
        assert U == pytest.approx(0.5 * np.sum(K * (q - q_ref) ** 2), rel=1e-14)


def test_scalar_gains_apply_to_every_joint(justin, state):
    rng = np.random.default_rng(31)
    q, v, q_ref = justin.random_configuration(rng), rng.normal(size=justin.nv), justin.random_configuration(rng)
    task = JointPosture(justin, q_ref, stiffness=7.0, damping=0.5)
    state.update(q, v, 0.0)
    np.testing.assert_allclose(task.torque(state), 7.0 * (q_ref - q) - 0.5 * v, rtol=1e-14, atol=1e-12)


def test_default_reference_is_neutral(justin, state):
    rng = np.random.default_rng(32)
    q = justin.random_configuration(rng)
    task = JointPosture(justin, stiffness=3.0, damping=0.0)
    state.update(q, np.zeros(justin.nv), 0.0)
    np.testing.assert_allclose(task.torque(state), 3.0 * (justin.neutral() - q), rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("joints", [["left_arm_2", "right_arm_4", "torso_3"], [4, 13, 2],
                                    ["left_arm_2", 13, "torso_3"]], ids=["names", "indices", "mixed"])
def test_subset_of_joints(justin, state, joints):
    idx = [4, 13, 2]
    assert [justin.joint_names[i] for i in idx] == ["left_arm_2", "right_arm_4", "torso_3"]
    rng = np.random.default_rng(33)
    q, v, q_ref = justin.random_configuration(rng), rng.normal(size=justin.nv), justin.random_configuration(rng)
    K, D = np.array([10.0, 20.0, 30.0]), np.array([1.0, 2.0, 3.0])
    task = JointPosture(justin, q_ref, stiffness=K, damping=D, joints=joints)
    state.update(q, v, 0.0)
    out = np.full(justin.nv, np.nan)
    U = task.compute(state, out)
    expected = np.zeros(justin.nv)
    expected[idx] = K * (q_ref[idx] - q[idx]) - D * v[idx]
    np.testing.assert_allclose(out, expected, rtol=1e-14, atol=1e-12)
    assert np.count_nonzero(out) == 3
    assert U == pytest.approx(0.5 * np.sum(K * (q[idx] - q_ref[idx]) ** 2), rel=1e-14)


def test_default_damping_is_critical_on_the_mass_diagonal(justin, state):
    rng = np.random.default_rng(34)
    for _ in range(5):
        q, v, q_ref = justin.random_configuration(rng), rng.normal(size=justin.nv), justin.random_configuration(rng)
        K = rng.uniform(1, 50, justin.nv)
        task = JointPosture(justin, q_ref, stiffness=K)
        state.update(q, v, 0.0)
        D = 2.0 * np.sqrt(K * np.diag(mass_matrix(justin, q)))
        np.testing.assert_allclose(task.torque(state), K * (q_ref - q) - D * v, rtol=1e-12, atol=1e-12)


def test_default_damping_on_a_subset(justin, state):
    rng = np.random.default_rng(35)
    q, v = justin.random_configuration(rng), rng.normal(size=justin.nv)
    idx = [0, 9, 16]
    task = JointPosture(justin, np.zeros(justin.nv), stiffness=[5.0, 6.0, 7.0], joints=idx)
    state.update(q, v, 0.0)
    Mii = np.diag(mass_matrix(justin, q))[idx]
    K = np.array([5.0, 6.0, 7.0])
    expected = np.zeros(justin.nv)
    expected[idx] = -K * q[idx] - 2.0 * np.sqrt(K * Mii) * v[idx]
    np.testing.assert_allclose(task.torque(state), expected, rtol=1e-12, atol=1e-12)


def test_torque_at_rest_is_minus_the_potential_gradient(justin, state):
    rng = np.random.default_rng(36)
    q, q_ref = justin.random_configuration(rng), justin.random_configuration(rng)
    task = JointPosture(justin, q_ref, stiffness=rng.uniform(1, 50, 5), joints=[0, 3, 6, 10, 14])
    zero = np.zeros(justin.nv)

    def U(x):
        state.update(x, zero, 0.0)
        return task.compute(state, np.zeros(justin.nv))

    state.update(q, zero, 0.0)
    tau = task.torque(state)
    fd = -gradient(U, justin, q)
    np.testing.assert_allclose(tau, fd, rtol=0, atol=1e-5 * np.abs(tau).max())


def test_q_ref_is_copied(justin, state):
    q_ref = np.zeros(justin.nv)
    task = JointPosture(justin, q_ref, stiffness=2.0, damping=0.0)
    q_ref[:] = 1.0
    q = np.full(justin.nv, 0.1)
    state.update(q, np.zeros(justin.nv), 0.0)
    np.testing.assert_allclose(task.torque(state), -0.2 * np.ones(justin.nv), rtol=1e-14)


# ---------------------------------------------------------------- errors


def test_unknown_joint_is_named(justin):
    with pytest.raises(ValueError, match="unknown or coupled joint 'left_knee'"):
        JointPosture(justin, joints=["left_arm_1", "left_knee"])
    with pytest.raises(ValueError, match="unknown or coupled joint 'torso_4'"):  # the passive joint
        JointPosture(justin, joints=["torso_4"])


@pytest.mark.parametrize("joints", [[1, 1], ["left_arm_1", "left_arm_1"], ["left_arm_1", 3], [], [17], [-1]])
def test_joints_must_be_distinct_and_in_range(justin, joints):
    with pytest.raises(ValueError, match=r"joints must be distinct joint names or indices in \[0, 17\)"):
        JointPosture(justin, joints=joints)


@pytest.mark.parametrize("q_ref", [np.zeros(16), np.zeros(18), np.zeros((17, 1))])
def test_q_ref_shape(justin, q_ref):
    with pytest.raises(ValueError, match=r"q_ref must have shape \(17,\)"):
        JointPosture(justin, q_ref)


def test_q_ref_must_be_finite(justin):
    with pytest.raises(ValueError, match="q_ref must be finite"):
        JointPosture(justin, np.full(17, np.inf))


@pytest.mark.parametrize("kw, name", [(dict(stiffness=-1.0), "stiffness"),
                                      (dict(stiffness=[1.0, -1.0], joints=[0, 1]), "stiffness"),
                                      (dict(damping=-0.1), "damping"),
                                      (dict(stiffness=float("nan")), "stiffness")])
def test_negative_gains_are_named(justin, kw, name):
    with pytest.raises(ValueError, match=rf"^{name} must be finite and >= 0"):
        JointPosture(justin, **kw)


def test_gain_shape_must_match_the_joints(justin):
    with pytest.raises(ValueError, match=r"stiffness must be a number or have shape \(2,\)"):
        JointPosture(justin, stiffness=[1.0, 2.0, 3.0], joints=[0, 1])
    with pytest.raises(ValueError, match=r"damping must be a number or have shape \(17,\)"):
        JointPosture(justin, damping=[1.0, 2.0])
