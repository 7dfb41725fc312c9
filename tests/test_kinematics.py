"""Compiled forward kinematics and world joint Jacobians against pinocchio."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.kinematics import TreeKinematics


def assert_matches_pinocchio(kin, m, d, q):
    """Every joint placement and the world joint Jacobian at the model configuration q, to 1e-12."""
    oR, op, J = kin.buffers()
    kin.compute(q, oR, op, J)
    pin.computeJointJacobians(m, d, q)
    for i in range(1, m.njoints):
        np.testing.assert_allclose(oR[i], d.oMi[i].rotation, atol=1e-12)
        np.testing.assert_allclose(op[i], d.oMi[i].translation, atol=1e-12)
    np.testing.assert_allclose(J, d.J, atol=1e-12)


def test_matches_pinocchio(justin):
    m, d = justin.model, justin.model.createData()
    kin = TreeKinematics(m)
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = justin.full(justin.random_configuration(rng))
        assert_matches_pinocchio(kin, m, d, q)


def test_support_is_the_ancestor_columns(justin):
    m, d = justin.model, justin.model.createData()
    kin = TreeKinematics(m)
    pin.computeJointJacobians(m, d, justin.full(justin.neutral()))
    for i in range(1, m.njoints):
        Ji = pin.getJointJacobian(m, d, i, pin.WORLD)
        np.testing.assert_array_equal(np.any(Ji != 0, axis=0), kin.support[i])


def test_prismatic_and_unaligned_joints():
    m = pin.Model()
    j1 = m.addJoint(0, pin.JointModelRevoluteUnaligned(np.array([1.0, 1.0, 0.0]) / np.sqrt(2)),
                    pin.SE3(np.eye(3), np.array([0.1, 0.0, 0.2])), "r")
    j2 = m.addJoint(j1, pin.JointModelPZ(), pin.SE3(pin.utils.rpyToMatrix(0.3, 0.2, 0.1), np.array([0, 0.3, 0])), "p")
    m.addJoint(j2, pin.JointModelRY(), pin.SE3.Identity(), "ry")
    d = m.createData()
    kin = TreeKinematics(m)
    q = np.array([0.7, 0.25, -1.1])
    assert_matches_pinocchio(kin, m, d, q)


def test_unsupported_joint_is_named():
    m = pin.Model()
    m.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    with pytest.raises(ValueError, match="only 1-DoF joints"):
        TreeKinematics(m)
    m = pin.Model()
    m.addJoint(0, pin.JointModelRUBX(), pin.SE3.Identity(), "wheel")
    with pytest.raises(ValueError, match="nq = 2 != nv = 1"):
        TreeKinematics(m)
