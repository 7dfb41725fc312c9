"""The torque QP's ingredients, checked independently: body twists and bias accelerations
(:func:`wbc.kinematics.velocity_bias`, :func:`wbc.kinematics.point_velocity_bias`) and the nonlinear
effects (:func:`wbc.dynamics.nonlinear_effects`, ``State.h``) against pinocchio, and the pair
barrier's prediction of the clearance's first and second time derivatives
(:func:`wbc.barriers.pair_rows`) against central differences of the clearance along a trajectory."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.barriers import pair_rows
from wbc.dynamics import Inertias, nonlinear_effects
from wbc.kinematics import point_velocity_bias, velocity_bias
from wbc.pairs import PairEvaluator

D_START = 0.30
H = 1e-4  # central-difference step (s)


def random_states(robot, n, seed):
    """n random (q, v) in the robot's coordinates, joint speeds of about 1 rad/s."""
    rng = np.random.default_rng(seed)
    return [(robot.random_configuration(rng), rng.normal(size=robot.nv)) for _ in range(n)]


def bias(robot, q, v):
    """(oR, op, J, V, A) of the model at the independent (q, v), from wbc's kernels."""
    kin = robot.kinematics
    oR, op, J = kin.buffers()
    kin.compute(robot.full(q), oR, op, J)
    V, A = np.zeros((kin.njoints, 6)), np.zeros((kin.njoints, 6))
    velocity_bias(J, kin.parents, kin.iq, robot.coupling @ v, V, A)
    return oR, op, J, V, A


def test_body_twists_and_bias_accelerations_match_pinocchio(justin):
    """V_i = J[:, support_i] v and A_i = dJ[:, support_i] v (WORLD frame, at the origin), for
    velocity_bias and for State (whose h fills V and A)."""
    m, d, kin = justin.model, justin.model.createData(), justin.kinematics
    st = wbc.State(justin)
    for q, v in random_states(justin, 5, 0):
        qm, vm = justin.full(q), justin.coupling @ v
        _, _, J, V, A = bias(justin, q, v)
        st.update(q, v)
        assert st.h.shape == (justin.nv,)  # computing h fills V and A
        pin.computeJointJacobiansTimeVariation(m, d, qm, vm)
        assert np.abs(d.J - J).max() < 1e-12
        for i in range(1, m.njoints):
            s = kin.support[i]
            for VV, AA in ((V, A), (st.V, st.A)):
                np.testing.assert_allclose(VV[i], d.J[:, s] @ vm[s], rtol=0, atol=1e-11)
                np.testing.assert_allclose(AA[i], d.dJ[:, s] @ vm[s], rtol=0, atol=1e-11)
        assert np.abs(A[1:]).max() > 0.1  # the bias accelerations are not trivially zero


def test_point_velocity_and_classical_acceleration_match_pinocchio(justin):
    """point_velocity_bias at each joint origin (pin.getVelocity / getClassicalAcceleration) and at a
    random point fixed on each body (an operational frame added to a copy of the model)."""
    model = pin.Model(justin.model)
    rng = np.random.default_rng(1)
    frames = []
    for i in range(1, model.njoints):
        offset = pin.SE3(np.eye(3), rng.uniform(-0.3, 0.3, 3))
        frames.append(model.addFrame(pin.Frame(f"probe_{i}", i, offset, pin.FrameType.OP_FRAME)))
    d = model.createData()
    lwa = pin.LOCAL_WORLD_ALIGNED
    for q, v in random_states(justin, 5, 2):
        qm, vm = justin.full(q), justin.coupling @ v
        _, op, _, V, A = bias(justin, q, v)
        pin.forwardKinematics(model, d, qm, vm, 0 * vm)
        pin.updateFramePlacements(model, d)
        for i, fid in zip(range(1, model.njoints), frames, strict=True):
            vel, acc = point_velocity_bias(V, A, i, op[i].copy())
            np.testing.assert_allclose(vel, pin.getVelocity(model, d, i, lwa).linear, rtol=0, atol=1e-11)
            np.testing.assert_allclose(acc, pin.getClassicalAcceleration(model, d, i, lwa).linear, rtol=0, atol=1e-11)
            x = d.oMf[fid].translation.copy()
            assert np.linalg.norm(x - op[i]) > 0.01
            vel, acc = point_velocity_bias(V, A, i, x)
            np.testing.assert_allclose(vel, pin.getFrameVelocity(model, d, fid, lwa).linear, rtol=0, atol=1e-11)
            np.testing.assert_allclose(acc, pin.getFrameClassicalAcceleration(model, d, fid, lwa).linear,
                                       rtol=0, atol=1e-11)


def test_nonlinear_effects_match_pinocchio(justin):
    """nonlinear_effects = pin.nonLinearEffects in model coordinates; State.h = S^T of it."""
    m, d, kin, S = justin.model, justin.model.createData(), justin.kinematics, justin.coupling
    inr = Inertias(m)
    st = wbc.State(justin)
    out = np.zeros(m.nv)
    for q, v in random_states(justin, 5, 3) + [(justin.neutral(), np.zeros(justin.nv))]:
        qm, vm = justin.full(q), S @ v
        oR, op, J, V, A = bias(justin, q, v)
        nonlinear_effects(oR, op, J, kin.parents, kin.iq, inr.mass, inr.lever, inr.inertia, inr.gravity, V, A, out)
        ref = pin.nonLinearEffects(m, d, qm, vm).copy()
        np.testing.assert_allclose(out, ref, rtol=0, atol=1e-9)
        st.update(q, v)
        np.testing.assert_allclose(st.h, S.T @ ref, rtol=0, atol=1e-9)
        if np.any(v):  # the velocity terms are exercised, not only gravity
            assert np.abs(ref - pin.computeGeneralizedGravity(m, d, qm)).max() > 1.0


# --- the pair barrier's prediction ---------------------------------------------------------


@pytest.fixture(scope="module")
def close_arms(justin):
    """The neutral posture with both shoulders rotated inwards: several pairs inside d_start."""
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.45
    q[justin.joint_index("right_arm_1")] -= 0.45
    return q


def barrier_prediction(robot, q, v):
    """(pairs at q, drift, active, C) from pair_rows with Minv = I, Minv_h = 0, k1 = k2 = 0, margin =
    0, a_relax = 0 and a tiny band: then the row is grad . qdd + s >= -drift, i.e. C[p, :nv] = grad
    and l[p] = -drift (the row asks cddot = grad . qdd + drift >= -k1 cdot - k2 (c - margin) - relax,
    written as C tau + s >= l with l = -drift - ... + grad M^-1 h, see the pair_rows docstring)."""
    st = wbc.State(robot)
    st.update(q, v)
    assert np.all(np.isfinite(st.h))  # computing h fills V and A
    pr = st.pairs.copy()
    sk, nv, P = robot.skeleton, robot.nv, len(robot.skeleton.pairs)
    ja = sk.joint[sk.pair_index[:, 0]].copy()
    jb = sk.joint[sk.pair_index[:, 1]].copy()
    C, l, u = np.full((P, nv + 1), np.nan), np.full(P, np.nan), np.full(P, np.nan)
    active = np.zeros(P, dtype=np.bool_)
    ev = st._pairs
    pair_rows(pr.clearance, pr.d, pr.normal, pr.pa, pr.pb, pr.sa, pr.sb, pr.grad, ev.A, ev.B, ev.pair_a, ev.pair_b,
              ja, jb, st.V, st.A, v, np.eye(nv), np.zeros(nv), 0.0, 0.0, 0.0, D_START, 1e-9, 0.0, C, l, u, nv, active)
    return pr, -l, active, C, u


def clearance_derivatives(robot, q, v, qdd):
    """First and second central differences (step H) of every clearance along q + v t + qdd t^2/2."""
    pe = PairEvaluator(robot)
    c = {t: pe.evaluate(q + v * t + 0.5 * qdd * t * t).clearance for t in (-H, 0.0, H)}
    return (c[H] - c[-H]) / (2 * H), (c[H] - 2 * c[0.0] + c[-H]) / H**2


def body_fixed_distance_second_derivative(robot, q, v, qdd, pr):
    """Second central difference of |x_a(t) - x_b(t)| for the material points x_a, x_b of the two
    bodies that coincide with the witness points at t = 0 (the points pair_rows differentiates)."""
    sk, kin = robot.skeleton, robot.kinematics
    ja, jb = sk.joint[sk.pair_index[:, 0]], sk.joint[sk.pair_index[:, 1]]
    oR, op, J = kin.buffers()
    kin.compute(robot.full(q), oR, op, J)
    la = np.einsum("pji,pj->pi", oR[ja], pr.pa - op[ja])  # body-frame coordinates
    lb = np.einsum("pji,pj->pi", oR[jb], pr.pb - op[jb])
    f = {}
    for t in (-H, 0.0, H):
        kin.compute(robot.full(q + v * t + 0.5 * qdd * t * t), oR, op, J)
        xa = op[ja] + np.einsum("pij,pj->pi", oR[ja], la)
        xb = op[jb] + np.einsum("pij,pj->pi", oR[jb], lb)
        f[t] = np.linalg.norm(xa - xb, axis=1)
    np.testing.assert_allclose(f[0.0], pr.d, rtol=0, atol=1e-12)
    return (f[H] - 2 * f[0.0] + f[-H]) / H**2


def motion(robot, seed, speed=0.5, accel=2.0):
    rng = np.random.default_rng(seed)
    return speed * rng.normal(size=robot.nv), accel * rng.normal(size=robot.nv)


def test_pair_rows_layout(justin, close_arms):
    """Active rows: C = [grad, 1], u = inf; inactive rows: empty with l = -inf."""
    v, _ = motion(justin, 0)
    pr, drift, active, C, u = barrier_prediction(justin, close_arms, v)
    np.testing.assert_array_equal(active, pr.clearance < D_START)
    assert active.sum() >= 5 and (~active).sum() >= 5
    np.testing.assert_allclose(C[active, :-1], pr.grad[active], rtol=0, atol=1e-12)
    assert np.all(C[active, -1] == 1.0) and np.all(C[~active] == 0.0)
    assert np.all(u == np.inf) and np.all(drift[~active] == np.inf)
    assert np.all(np.isfinite(drift[active]))


@pytest.mark.parametrize("seed", range(3))
def test_clearance_rate_is_grad_v(justin, close_arms, seed):
    """cdot = grad . v for every active pair: the witness points' sliding does not enter the first
    derivative (the clearance is a minimum over the segment parameters). Central-difference error:
    H^2/6 |c'''| ~ 1e-7 m/s; tolerance 1e-6 m/s against rates of order 0.1-1 m/s."""
    v, qdd = motion(justin, seed)
    pr, _, active, _, _ = barrier_prediction(justin, close_arms, v)
    c1, _ = clearance_derivatives(justin, close_arms, v, qdd)
    rate = pr.grad @ v
    assert np.abs(rate[active]).max() > 0.1
    np.testing.assert_allclose(c1[active], rate[active], rtol=0, atol=1e-6)


def at_segment_ends(pr):
    ends = lambda s: (s == 0.0) | (s == 1.0)  # noqa: E731
    return ends(pr.sa) & ends(pr.sb)


@pytest.mark.parametrize("seed", range(3))
def test_drift_is_the_second_derivative_for_body_fixed_points(justin, close_arms, seed):
    """Where both witness points sit at segment ends they stay there, and the prediction is the
    second derivative of |x_a - x_b| for the material points x_a, x_b: grad . qdd + n.(a_a - a_b)
    + |v_t|^2/d. Central differences with H = 1e-4 s: round-off ~4 eps |d| / H^2 ~ 4e-8 and
    truncation H^2/12 |f''''| ~ 1e-7 m/s^2; tolerance 1e-5 m/s^2, far below the size of each term
    (checked, so dropping one of them fails the test)."""
    v, qdd = motion(justin, seed)
    pr, drift, active, _, _ = barrier_prediction(justin, close_arms, v)
    f2 = body_fixed_distance_second_derivative(justin, close_arms, v, qdd, pr)
    pred = pr.grad @ qdd + drift
    ends = active & at_segment_ends(pr)
    assert ends.sum() >= 2
    np.testing.assert_allclose(f2[ends], pred[ends], rtol=0, atol=1e-5)
    # the turning-normal term |v_t|^2 / d alone, from the witness points' relative velocity
    rel = np.einsum("pkj,j->pk", pr.Ja - pr.Jb, v)
    vt = rel - np.einsum("pk,pk->p", rel, pr.normal)[:, None] * pr.normal
    turning = np.einsum("pk,pk->p", vt, vt) / pr.d
    assert turning[ends].max() > 1e-2
    assert np.abs(drift - turning)[ends].max() > 1e-2


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("speed", [0.5, 0.25])
def test_clearance_second_derivative(justin, close_arms, seed, speed):
    """The prediction grad . qdd + drift against the clearance's own second derivative, for every
    active pair, to the central-difference tolerance 1e-5 m/s^2.

    The clearance minimises over the sliding witness points, so its second derivative is the
    body-fixed one plus the sliding term -g^T H^-1 g of :func:`wbc.barriers.sliding_correction`.
    That term is measured here independently, as the clearance's second difference minus the
    body-fixed points' one: at 0.5 rad/s per joint it reaches ~1 m/s^2, the size of the prediction
    itself, so a prediction without it fails by far; it is quadratic in v and never positive.
    """
    q = close_arms
    v, qdd = motion(justin, seed, speed=speed)
    pr, drift, active, _, _ = barrier_prediction(justin, q, v)
    _, c2 = clearance_derivatives(justin, q, v, qdd)
    pred = pr.grad @ qdd + drift
    sliding = active & ~at_segment_ends(pr)
    assert sliding.sum() >= 4
    np.testing.assert_allclose(c2[active], pred[active], rtol=0, atol=1e-5)
    f2 = body_fixed_distance_second_derivative(justin, q, v, qdd, pr)
    assert (c2 - f2)[sliding].min() < -1e-3 * (speed / 0.5) ** 2  # the sliding term is there
    assert np.all((c2 - f2)[active] <= 1e-5)  # and never positive: the clearance is a minimum
