"""wbc.tasks.CartesianImpedance: potential gradient, a numpy/pinocchio reference, passivity, targets, errors."""

from functools import partial

import numpy as np
import pinocchio as pin
import pytest
from fd import gradient
from wbc.tasks import CartesianImpedance

FRAME = "left_tcp"
K6 = np.array([300.0, 500.0, 800.0, 20.0, 5.0, 40.0])


def frame_pose(robot, q, frame=FRAME):
    d = robot.model.createData()
    pin.framesForwardKinematics(robot.model, d, robot.full(q))
    return d.oMf[robot.frame_id(frame)].copy()


def offset_target(robot, q, rng, angle=0.5):
    """The frame's pose at q moved by a few cm and turned by `angle` about a random axis."""
    M = frame_pose(robot, q)
    a = rng.normal(size=3)
    a /= np.linalg.norm(a)
    return pin.SE3(M.rotation @ pin.exp3(angle * a), M.translation + rng.uniform(-0.08, 0.08, 3))


def reference_torque(robot, q, v, target, Kp, Kr, zeta, frame=FRAME):
    """tau = J^T (wrench - D (J v)) with pinocchio kinematics, CRBA and log3/Jlog3."""
    m, d, S = robot.model, robot.model.createData(), robot.coupling
    fid = robot.frame_id(frame)
    qm = S @ q
    pin.computeJointJacobians(m, d, qm)
    pin.updateFramePlacements(m, d)
    J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED) @ S
    M = pin.crba(m, d, qm)
    M = S.T @ (np.triu(M) + np.triu(M, 1).T) @ S
    R, p = d.oMf[fid].rotation, d.oMf[fid].translation
    Re = target.rotation.T @ R
    e = pin.log3(Re)
    f = -Kp * (p - target.translation)
    m_world = R @ (-(pin.Jlog3(Re).T @ (Kr * e)))
    K = np.concatenate([Kp, Kr])
    D = 2 * zeta * np.sqrt(K / np.diag(J @ np.linalg.solve(M, J.T)))
    tau = J.T @ (np.concatenate([f, m_world]) - D * (J @ v))
    U = 0.5 * (p - target.translation) @ (Kp * (p - target.translation)) + 0.5 * e @ (Kr * e)
    return tau, U


def potential(task, state, q):
    state.update(q, np.zeros(q.size), 0.0)
    return task.compute(state, np.zeros(q.size))


@pytest.mark.parametrize("kw", [dict(stiffness=K6), dict(stiffness=K6[:3], rotational_stiffness=K6[3:]),
                                dict(stiffness=400.0)], ids=["six", "three+three", "scalar"])
def test_torque_at_rest_is_minus_the_potential_gradient(justin, state, kw):
    rng = np.random.default_rng(20)
    for _ in range(3):
        q = justin.random_configuration(rng)
        task = CartesianImpedance(justin, FRAME, target=offset_target(justin, q, rng), damping_ratio=0.8, **kw)
        state.update(q, np.zeros(justin.nv), 0.0)
        tau = task.torque(state)
        fd = -gradient(partial(potential, task, state), justin, q)
        assert np.abs(tau).max() > 1.0  # the target is away: a real torque
        np.testing.assert_allclose(tau, fd, rtol=0, atol=1e-5 * np.abs(tau).max())


def test_matches_numpy_reference(justin, state):
    rng = np.random.default_rng(21)
    for _ in range(20):
        q, v = justin.random_configuration(rng), rng.normal(0.0, 1.0, justin.nv)
        target = offset_target(justin, justin.random_configuration(rng), rng)  # anywhere, any orientation error
        zeta = rng.uniform(0.2, 1.5)
        task = CartesianImpedance(justin, FRAME, target=target, stiffness=K6, damping_ratio=zeta)
        state.update(q, v, 0.0)
        out = np.full(justin.nv, np.nan)
        U = task.compute(state, out)
        tau_ref, U_ref = reference_torque(justin, q, v, target, K6[:3], K6[3:], zeta)
        np.testing.assert_allclose(out, tau_ref, rtol=0, atol=1e-9 * max(1.0, np.abs(tau_ref).max()))
        assert U == pytest.approx(U_ref, rel=1e-9, abs=1e-12)
        np.testing.assert_allclose(task.torque(state), tau_ref, rtol=0, atol=1e-9 * max(1.0, np.abs(tau_ref).max()))


def test_default_rotational_stiffness_and_right_arm(justin, state):
    """rotational_stiffness=None means 0.01 m^2 times the translational stiffness."""
    rng = np.random.default_rng(22)
    q, v = justin.random_configuration(rng), rng.normal(0.0, 1.0, justin.nv)
    Kp = np.array([200.0, 300.0, 400.0])
    d = justin.model.createData()
    pin.framesForwardKinematics(justin.model, d, justin.full(justin.random_configuration(rng)))
    target = d.oMf[justin.frame_id("right_tcp")].copy()
    task = CartesianImpedance(justin, "right_tcp", target=target, stiffness=Kp, damping_ratio=0.7)
    state.update(q, v, 0.0)
    tau_ref, _ = reference_torque(justin, q, v, target, Kp, 0.01 * Kp, 0.7, frame="right_tcp")
    np.testing.assert_allclose(task.torque(state), tau_ref, rtol=0, atol=1e-9 * np.abs(tau_ref).max())


def test_damping_is_dissipative(justin, state):
    rng = np.random.default_rng(23)
    for _ in range(50):
        q, v = justin.random_configuration(rng), rng.normal(0.0, 1.0, justin.nv)
        task = CartesianImpedance(justin, FRAME, target=offset_target(justin, q, rng), stiffness=K6,
                                  damping_ratio=rng.uniform(0.1, 2.0))
        state.update(q, v, 0.0)
        moving = task.torque(state)
        state.update(q, np.zeros(justin.nv), 0.0)
        at_rest = task.torque(state)
        power = (moving - at_rest) @ v
        assert power < 0.0  # J v is not zero for a random v, so strictly dissipative


def test_zero_damping_ratio_gives_no_velocity_term(justin, state):
    rng = np.random.default_rng(24)
    q, v = justin.random_configuration(rng), rng.normal(0.0, 1.0, justin.nv)
    task = CartesianImpedance(justin, FRAME, target=offset_target(justin, q, rng), stiffness=K6, damping_ratio=0.0)
    state.update(q, v, 0.0)
    moving = task.torque(state)
    state.update(q, np.zeros(justin.nv), 0.0)
    np.testing.assert_allclose(moving, task.torque(state), rtol=0, atol=1e-12)


def test_default_target_holds_the_neutral_pose(justin, state):
    task = CartesianImpedance(justin, FRAME, stiffness=K6)
    state.update(justin.neutral(), np.zeros(justin.nv), 0.0)
    out = np.full(justin.nv, np.nan)
    assert task.compute(state, out) == pytest.approx(0.0, abs=1e-20)
    np.testing.assert_allclose(out, 0.0, atol=1e-12)
    q = justin.neutral()
    q[4] += 0.1
    state.update(q, np.zeros(justin.nv), 0.0)
    assert np.abs(task.torque(state)).max() > 1.0


def test_callable_target_is_read_at_the_state_time(justin, state):
    rng = np.random.default_rng(25)
    q, v = justin.random_configuration(rng), rng.normal(0.0, 1.0, justin.nv)
    base = offset_target(justin, q, rng)
    calls = []

    def moving_target(t):
        calls.append(t)
        return pin.SE3(base.rotation @ pin.exp3(np.array([0.0, 0.0, 0.3 * t])),
                       base.translation + np.array([0.05 * t, 0.0, -0.02 * t]))

    task = CartesianImpedance(justin, FRAME, target=moving_target, stiffness=K6, damping_ratio=0.9)
    for t in (0.0, 0.7, 2.5):
        state.update(q, v, t)
        tau = task.torque(state)
        assert calls[-1] == t
        tau_ref, _ = reference_torque(justin, q, v, moving_target(t), K6[:3], K6[3:], 0.9)
        np.testing.assert_allclose(tau, tau_ref, rtol=0, atol=1e-9 * np.abs(tau_ref).max())
    _, p = task.target_at(1.5)
    np.testing.assert_allclose(p, base.translation + np.array([0.075, 0.0, -0.03]), atol=1e-15)


def test_set_target_switches(justin, state):
    rng = np.random.default_rng(26)
    q, v = justin.random_configuration(rng), rng.normal(0.0, 1.0, justin.nv)
    first, second = offset_target(justin, q, rng), offset_target(justin, q, rng)
    task = CartesianImpedance(justin, FRAME, target=first, stiffness=K6)
    state.update(q, v, 1.0)
    ref1, _ = reference_torque(justin, q, v, first, K6[:3], K6[3:], 0.7)
    ref2, _ = reference_torque(justin, q, v, second, K6[:3], K6[3:], 0.7)
    assert np.abs(ref1 - ref2).max() > 1.0
    tol = 1e-9 * max(np.abs(ref1).max(), np.abs(ref2).max())
    np.testing.assert_allclose(task.torque(state), ref1, rtol=0, atol=tol)
    task.set_target(second)
    np.testing.assert_allclose(task.torque(state), ref2, rtol=0, atol=tol)
    task.set_target(lambda t: first)  # fixed -> callable
    np.testing.assert_allclose(task.torque(state), ref1, rtol=0, atol=tol)
    task.set_target(second)  # callable -> fixed
    np.testing.assert_allclose(task.torque(state), ref2, rtol=0, atol=tol)


def test_fixed_target_is_copied(justin, state):
    rng = np.random.default_rng(27)
    q, v = justin.random_configuration(rng), np.zeros(justin.nv)
    target = offset_target(justin, q, rng)
    ref, _ = reference_torque(justin, q, v, target.copy(), K6[:3], K6[3:], 0.7)
    task = CartesianImpedance(justin, FRAME, target=target, stiffness=K6)
    target.translation = target.translation + 1.0  # the caller changes its object afterwards
    state.update(q, v, 0.0)
    np.testing.assert_allclose(task.torque(state), ref, rtol=0, atol=1e-9 * np.abs(ref).max())


# ---------------------------------------------------------------- errors


def test_unknown_frame_is_named(justin):
    with pytest.raises(ValueError, match="unknown frame 'left_toe'"):
        CartesianImpedance(justin, "left_toe")


@pytest.mark.parametrize("kw, name", [
    (dict(stiffness=-1.0), "stiffness"),
    (dict(stiffness=[100.0, -1.0, 100.0]), "stiffness"),
    (dict(stiffness=float("nan")), "stiffness"),
    (dict(stiffness=[-1.0, 1.0, 1.0, 1.0, 1.0, 1.0]), "stiffness"),
    (dict(rotational_stiffness=-2.0), "rotational_stiffness"),
    (dict(damping_ratio=-0.5), "damping_ratio"),
])
def test_negative_values_are_named(justin, kw, name):
    with pytest.raises(ValueError, match=rf"^{name} must be finite and >= 0"):
        CartesianImpedance(justin, FRAME, **kw)


def test_negative_rotational_part_of_six_stiffness_names_stiffness(justin):
    with pytest.raises(ValueError, match=r"^stiffness"):
        CartesianImpedance(justin, FRAME, stiffness=[100.0, 100.0, 100.0, 1.0, -1.0, 1.0])


@pytest.mark.parametrize("kw, name", [
    (dict(stiffness=[1.0, 2.0]), "stiffness"),
    (dict(stiffness=np.ones(5)), "stiffness"),
    (dict(stiffness=np.ones((2, 3))), "stiffness"),
    (dict(rotational_stiffness=[1.0, 2.0]), "rotational_stiffness"),
])
def test_wrong_shapes_are_named(justin, kw, name):
    with pytest.raises(ValueError, match=rf"^{name} must be a number or have shape \(3,\)"):
        CartesianImpedance(justin, FRAME, **kw)


def test_six_stiffness_values_exclude_rotational_stiffness(justin):
    with pytest.raises(ValueError, match="stiffness has 6 values: rotational_stiffness must then be None"):
        CartesianImpedance(justin, FRAME, stiffness=K6, rotational_stiffness=10.0)


@pytest.mark.parametrize("bad", [3, "left_tcp", np.eye(4), (np.eye(3), np.zeros(3))])
def test_target_must_be_se3_or_callable(justin, bad):
    with pytest.raises(ValueError, match="target must be a pinocchio.SE3 or a callable"):
        CartesianImpedance(justin, FRAME, target=bad)
    task = CartesianImpedance(justin, FRAME)
    with pytest.raises(ValueError, match="target must be a pinocchio.SE3 or a callable"):
        task.set_target(bad)
