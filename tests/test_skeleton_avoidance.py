"""SkeletonAvoidance (eq. 12-20): torque is the negative gradient of U_c, damping dissipates,
one collision point per segment, numbers against a numpy reference, parameter checks."""

import numpy as np
import pytest
from fd import gradient
from wbc.tasks import SkeletonAvoidance

import wbc


def close_configuration(justin):
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.55
    q[justin.joint_index("right_arm_1")] -= 0.55
    return q


@pytest.mark.parametrize("shape", ["linear", "hyperbolic", "exponential"])
def test_torque_at_rest_is_minus_gradient_of_potential(justin, state, shape):
    sca = SkeletonAvoidance(justin, 0.30, shape, stiffness=2.0 if shape == "hyperbolic" else 200.0)
    q = close_configuration(justin)
    state.update(q, np.zeros(justin.nv))
    tau = sca.torque(state)
    assert sca.active.sum() >= 4 and np.linalg.norm(tau) > 1.0
    fd = -gradient(sca.potential, justin, q)
    np.testing.assert_allclose(tau, fd, atol=1e-5 * np.abs(fd).max())


def test_reference_numpy_implementation(justin, state):
    """eq. 12-13 and 18-20 with D_a = c_a n n^T written out in numpy, one pair at a time."""
    sca = SkeletonAvoidance(justin, 0.30, "linear", stiffness=200.0, damping_ratio=0.8, extra_damping=2.5)
    rng = np.random.default_rng(4)
    q = close_configuration(justin)
    v = rng.normal(size=justin.nv) * 0.5
    state.update(q, v)
    tau = sca.torque(state)
    P = state.pairs
    Minv = np.linalg.inv(state.M)
    active = P.clearance < 0.30
    seg_min = {}
    for k in np.flatnonzero(active):
        for s in justin.skeleton.pair_index[k]:
            seg_min[s] = min(seg_min.get(s, np.inf), P.clearance[k])
    ref = np.zeros(justin.nv)
    for k in np.flatnonzero(active):
        n, c = P.normal[k], P.clearance[k]
        h = 200.0 * (0.30 - c)
        x = min(1.0, (0.30 - c) / (0.2 * 0.30))
        w = x * x * (3 - 2 * x)
        forces = []
        for J, side, sign in ((P.Ja[k], 0, 1.0), (P.Jb[k], 1, -1.0)):
            jn = n @ J
            m = 1.0 / (jn @ Minv @ jn)
            ca = 2 * 0.8 * np.sqrt(200.0 * m) * w
            y = min(1.0, (c - seg_min[justin.skeleton.pair_index[k][side]]) / 0.02)
            ca *= 1 + 1.5 * y * y * (3 - 2 * y)
            f = (sign * h - ca * (jn @ v)) * n
            forces.append(f)
            ref += J.T @ f
        np.testing.assert_allclose(sca.fa[k], forces[0], atol=1e-9)
        np.testing.assert_allclose(sca.fb[k], forces[1], atol=1e-9)
    np.testing.assert_allclose(tau, ref, atol=1e-9)
    np.testing.assert_array_equal(sca.active, active)


def test_damping_dissipates(justin, state):
    sca = SkeletonAvoidance(justin, 0.30, "linear", stiffness=200.0)
    q = close_configuration(justin)
    rng = np.random.default_rng(5)
    for _ in range(10):
        v = rng.normal(size=justin.nv)
        state.update(q, v)
        tau_v = sca.torque(state)
        state.update(q, np.zeros(justin.nv))
        tau_0 = sca.torque(state)
        assert (tau_v - tau_0) @ v <= 1e-12


def test_far_pairs_give_no_torque(justin, state):
    sca = SkeletonAvoidance(justin, 0.05, "linear", stiffness=200.0)
    state.update(justin.neutral(), np.ones(justin.nv))
    np.testing.assert_array_equal(sca.torque(state), 0.0)
    assert not sca.active.any()


def test_evaluate_and_potential_by_configuration(justin):
    sca = SkeletonAvoidance(justin, 0.30)
    q = close_configuration(justin)
    res = sca.evaluate(q)
    assert res.names == [(p.a, p.b) for p in justin.skeleton.pairs]
    c = res.clearance[res.clearance < 0.30]
    assert sca.potential(q) == pytest.approx(np.sum(0.5 * 200.0 * (0.30 - c) ** 2))


@pytest.mark.parametrize("kwargs, message", [
    ({"d_start": 0.0}, "d_start must be finite and > 0"),
    ({"shape": "cubic"}, r"shape must be one of \['linear', 'hyperbolic', 'exponential'.*\] \(wbc.collision.shapes"),
    ({"stiffness": -1.0}, "stiffness must be finite and > 0"),
    ({"damping": -2.0}, "damping must be finite and >= 0"),
    ({"max_force": float("inf")}, "max_force must be finite and > 0"),
    ({"extra_damping": 0.5}, "extra_damping must be >= 1"),
    ({"shape": "exponential", "d1": 0.4}, "d1 must be < d_start"),
    ({"shape": 3}, "shape must be one of"),
])
def test_parameters_are_checked(justin, kwargs, message):
    with pytest.raises(ValueError, match=message):
        SkeletonAvoidance(justin, **({"d_start": 0.3} | kwargs))


def test_gains_are_attributes_the_next_tick_uses(justin):
    """Set a gain on the task: the next tick's torque is the one a task built with that gain gives;
    bad values are refused, naming the gain; d_start is fixed."""
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.45
    q[justin.joint_index("right_arm_1")] -= 0.45
    v = np.random.default_rng(3).normal(size=justin.nv) * 0.2
    a = wbc.tasks.SkeletonAvoidance(justin, stiffness=200.0)
    b = wbc.tasks.SkeletonAvoidance(justin, stiffness=450.0, damping=3.0, extra_damping=2.0)
    ca, cb = wbc.Controller(justin, [a]), wbc.Controller(justin, [b])
    ca.compute(q, v)
    a.stiffness, a.damping, a.extra_damping = 450.0, 3.0, 2.0
    np.testing.assert_allclose(ca.compute(q, v), cb.compute(q, v), rtol=1e-12, atol=1e-12)
    assert a.damping == 3.0 and wbc.tasks.SkeletonAvoidance(justin).damping is None
    for name, bad in (("stiffness", -1.0), ("max_force", 0.0), ("damping_ratio", float("nan")),
                      ("extra_damping", 0.5), ("damping_ramp", "x")):
        with pytest.raises(ValueError, match=name):
            setattr(a, name, bad)
    with pytest.raises(AttributeError):
        a.d_start = 0.4


@pytest.mark.parametrize("shape", ["linear", "hyperbolic", "exponential"])
def test_resting_pairs_start_at_their_neutral_clearance(shape):
    """resting=True: a robot pair closer than d_start at the neutral posture repels from its neutral
    clearance c_n, with the task's shape compressed into [0, c_n] (h'(rho c) = h(c)); the others keep d_start;
    no pair pushes at the neutral posture, and the torque is still minus the potential's gradient."""
    robot = wbc.robots.load("g1_full")
    k = 2.0 if shape == "hyperbolic" else 600.0
    plain = SkeletonAvoidance(robot, 0.10, shape, stiffness=k)
    rest = SkeletonAvoidance(robot, 0.10, shape, stiffness=k, resting=True)
    c0 = robot.neutral_clearance()
    inside = c0 < 0.10
    assert inside.sum() >= 10 and not plain.resting_pairs.any()
    np.testing.assert_array_equal(rest.resting_pairs, inside)
    np.testing.assert_allclose(rest.pair_d_start, np.where(inside, c0, 0.10))
    h0 = rest.pair_values(c0)[0]
    assert np.all(h0[inside] == 0.0) and plain.pair_values(c0)[0][inside].min() > 0.0
    for p in np.flatnonzero(inside)[:5]:  # the compressed shape: h'(rho c) = h(c)
        rho = c0[p] / 0.10
        c = np.full(len(c0), 1.0)
        c[p] = 0.5 * c0[p]
        h_rest = rest.pair_values(c)[0][p]
        c[p] = 0.5 * 0.10
        h_plain = plain.pair_values(c)[0][p]
        np.testing.assert_allclose(h_rest, min(h_plain, plain.max_force), rtol=1e-9)
        assert rho < 1
    state = wbc.State(robot, pairs=wbc.collision.config.PairConfig.from_distances(len(c0), [rest.pair_d_start]))
    q = robot.neutral().copy()
    q[robot.joint_index("left_shoulder_roll_joint") + 1] -= 0.2  # the shoulder towards the torso
    state.update(q, np.zeros(robot.nv))
    tau = rest.torque(state)
    assert rest.active[rest.resting_pairs].any()
    fd = -gradient(rest.potential, robot, q)
    np.testing.assert_allclose(tau, fd, atol=1e-5 * np.abs(fd).max())


def test_resting_needs_a_registered_shape(justin):
    with pytest.raises(ValueError, match="resting=True needs a registered shape"):
        SkeletonAvoidance(justin, 0.30, (lambda c: 0.30 - c, lambda c: 0.5 * (0.30 - c) ** 2), resting=True)
