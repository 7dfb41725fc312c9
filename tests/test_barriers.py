"""The torque QP's ingredients, checked independently: the world twists and bias accelerations read
from pinocchio's Jacobians and their time variation (``State.J_model``, ``State.dJ_model``), the
point velocities and bias accelerations built from them
(:func:`wbc.qp.constraints.pairs.point_velocity_bias`), and the nonlinear effects (``State.nle``)
against pinocchio, and the pair barrier's prediction of the clearance's first and second time
derivatives (:func:`wbc.qp.constraints.pairs.pair_rows`, :class:`PairBarriers`, rows over the
joint accelerations) against central differences of the clearance along a trajectory."""

import numba
import numpy as np
import pinocchio as pin
import pytest
from fd import in_time

import wbc
from wbc.collision import repulsion
from wbc.collision.config import PairConfig
from wbc.collision.pairs import PairEvaluator
from wbc.qp.constraints import pairs as pair_constraint
from wbc.qp.constraints.base import QPContext
from wbc.qp.constraints.pairs import PairBarriers, pair_rows

smoothstep = repulsion.smoothstep.py_func  # the kernel's code, run by Python

# the kernel is compiled for compiled callers only (no CPython wrapper): the same code, callable here
point_velocity_bias = numba.njit(pair_constraint.point_velocity_bias.py_func)

D_START = 0.30
H = 1e-4  # central-difference step (s)
LWA = pin.LOCAL_WORLD_ALIGNED


def random_states(robot, n, seed):
    """n random (q, v) in the robot's coordinates, joint speeds of about 1 rad/s."""
    rng = np.random.default_rng(seed)
    return [(robot.random_configuration(rng), rng.normal(size=robot.nv)) for _ in range(n)]


def test_world_twists_and_bias_accelerations_match_pinocchio(justin):
    """V_i = J[:, support_i] v and A_i = dJ[:, support_i] v (WORLD frame, at the origin) from the
    State's views of data.J and data.dJ, against pin.getVelocity / getAcceleration (WORLD) after
    forwardKinematics with qdd = 0: the convention point_velocity_bias relies on."""
    m, d, S = justin.model, justin.model.createData(), justin.coupling
    st = wbc.State(justin)
    for q, v in random_states(justin, 5, 0):
        qm, vm = justin.full(q), S @ v
        st.update(q, v)
        J, dJ = st.J_model, st.dJ_model
        pin.forwardKinematics(m, d, qm, vm, 0 * vm)
        A = []
        for i in range(1, m.njoints):
            s = justin.support[i]
            np.testing.assert_allclose(J[:, s] @ vm[s], pin.getVelocity(m, d, i, pin.WORLD).vector,
                                       rtol=0, atol=1e-11)
            np.testing.assert_allclose(dJ[:, s] @ vm[s], pin.getAcceleration(m, d, i, pin.WORLD).vector,
                                       rtol=0, atol=1e-11)
            A.append(dJ[:, s] @ vm[s])
        assert np.abs(A).max() > 0.1  # the bias accelerations are not trivially zero


def test_point_velocity_and_classical_acceleration_match_pinocchio(justin):
    """point_velocity_bias at each joint origin (pin.getVelocity / getClassicalAcceleration) and at a
    random point fixed on each body (an operational frame added to a copy of the model), with the
    body's angular velocity; from the State's placements and body motions (pinocchio's data.oMi,
    data.v and data.a_gf after nonLinearEffects)."""
    model = pin.Model(justin.model)
    rng = np.random.default_rng(1)
    frames = []
    for i in range(1, model.njoints):
        offset = pin.SE3(np.eye(3), rng.uniform(-0.3, 0.3, 3))
        frames.append(model.addFrame(pin.Frame(f"probe_{i}", i, offset, pin.FrameType.OP_FRAME)))
    d = model.createData()
    st = wbc.State(justin)
    gravity = justin.model.gravity.linear.copy()
    for q, v in random_states(justin, 5, 2):
        qm, vm = justin.full(q), justin.coupling @ v
        st.update(q, v)
        pin.forwardKinematics(model, d, qm, vm, 0 * vm)
        pin.updateFramePlacements(model, d)
        acc_max = 0.0
        for i, fid in zip(range(1, model.njoints), frames, strict=True):
            o = d.oMi[i].translation.copy()
            vel, acc, w = point_velocity_bias(st.placements, *st.body_motions, gravity, i, o, np.empty((3, 3)))
            np.testing.assert_allclose(vel, pin.getVelocity(model, d, i, LWA).linear, rtol=0, atol=1e-11)
            np.testing.assert_allclose(w, pin.getVelocity(model, d, i, LWA).angular, rtol=0, atol=1e-11)
            np.testing.assert_allclose(acc, pin.getClassicalAcceleration(model, d, i, LWA).linear, rtol=0, atol=1e-11)
            x = d.oMf[fid].translation.copy()
            assert np.linalg.norm(x - o) > 0.01
            vel, acc, w = point_velocity_bias(st.placements, *st.body_motions, gravity, i, x, np.empty((3, 3)))
            np.testing.assert_allclose(vel, pin.getFrameVelocity(model, d, fid, LWA).linear, rtol=0, atol=1e-11)
            np.testing.assert_allclose(w, pin.getFrameVelocity(model, d, fid, LWA).angular, rtol=0, atol=1e-11)
            np.testing.assert_allclose(acc, pin.getFrameClassicalAcceleration(model, d, fid, LWA).linear,
                                       rtol=0, atol=1e-11)
            acc_max = max(acc_max, np.abs(acc).max())
        assert acc_max > 0.1


def test_point_bias_acceleration_matches_finite_differences(justin):
    """The same quantities without pinocchio's velocity functions: a point fixed on each body,
    moved along q(t) = q + v t (qdd = 0), differentiated twice by central differences of its world
    position (H = 1e-4 s: truncation H^2/6 |x'''| ~ 1e-8 m/s, H^2/12 |x''''| and round-off
    4 eps |x| / H^2 ~ 1e-7 m/s^2)."""
    m, d = justin.model, justin.model.createData()
    st = wbc.State(justin)
    rng = np.random.default_rng(3)
    gravity = justin.model.gravity.linear.copy()
    for q, v in random_states(justin, 3, 4):
        st.update(q, v)
        pin.forwardKinematics(m, d, justin.full(q))
        local = rng.uniform(-0.3, 0.3, (m.njoints, 3))
        x0 = np.array([d.oMi[i].act(local[i]) for i in range(m.njoints)])
        xs = {}
        for t in (-H, 0.0, H):
            pin.forwardKinematics(m, d, justin.full(q + v * t))
            xs[t] = np.array([d.oMi[i].act(local[i]) for i in range(m.njoints)])
        np.testing.assert_array_equal(xs[0.0], x0)
        for i in range(1, m.njoints):
            vel, acc, _ = point_velocity_bias(st.placements, *st.body_motions, gravity, i, x0[i], np.empty((3, 3)))
            np.testing.assert_allclose(vel, (xs[H][i] - xs[-H][i]) / (2 * H), rtol=0, atol=1e-6)
            np.testing.assert_allclose(acc, (xs[H][i] - 2 * xs[0.0][i] + xs[-H][i]) / H**2, rtol=0, atol=1e-5)


def test_nonlinear_effects_match_pinocchio(justin):
    """State.nle = S^T pin.nonLinearEffects in model coordinates; at v = 0 it is the gravity torque
    State.g = S^T pin.computeGeneralizedGravity."""
    m, d, S = justin.model, justin.model.createData(), justin.coupling
    st = wbc.State(justin)
    for q, v in random_states(justin, 5, 3) + [(justin.neutral(), np.zeros(justin.nv))]:
        qm, vm = justin.full(q), S @ v
        ref = pin.nonLinearEffects(m, d, qm, vm).copy()
        st.update(q, v)
        np.testing.assert_allclose(st.nle, S.T @ ref, rtol=0, atol=1e-9)
        gravity = pin.computeGeneralizedGravity(m, d, qm).copy()
        np.testing.assert_allclose(st.g, S.T @ gravity, rtol=0, atol=1e-9)
        if np.any(v):  # the velocity terms are exercised, not only gravity
            assert np.abs(ref - gravity).max() > 1.0
        st.update(q, np.zeros(justin.nv))
        np.testing.assert_allclose(st.nle, st.g, rtol=0, atol=1e-9)
        np.testing.assert_allclose(st.nle, S.T @ gravity, rtol=0, atol=1e-9)


# --- the pair barrier's prediction ---------------------------------------------------------


@pytest.fixture(scope="module")
def close_arms(justin):
    """The neutral posture with both shoulders rotated inwards: several pairs inside d_start."""
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.45
    q[justin.joint_index("right_arm_1")] -= 0.45
    return q


def barrier_prediction(robot, q, v):
    """(pairs at q, drift, active, G, u) from pair_rows with k1 = k2 = 0, margin = 0, a_relax = 0
    and a tiny band: the row over (qdd, s) asks cddot = grad . qdd + drift >= -k1 cdot - k2 (c -
    margin) - relax, written as G[p, :nv] qdd + s >= l[p] with G[p, :nv] = grad and l[p] = -drift
    - k1 cdot - ..., so here l[p] = -drift."""
    st = wbc.State(robot)
    st.update(q, v)
    pr = st.pairs.copy()
    sk, nv, P = robot.skeleton, robot.nv, len(robot.skeleton.pairs)
    ja = sk.joint[sk.pair_index[:, 0]].copy()
    jb = sk.joint[sk.pair_index[:, 1]].copy()
    G, l, u = np.full((P, nv + 1), np.nan), np.full(P, np.nan), np.full(P, np.nan)
    active = np.zeros(P, dtype=np.bool_)
    ev = st.evaluator
    pair_rows(ev.ends, ev.points, ev.scalars, pr.grad, ev.pair_index, ja, jb, st.placements, *st.body_motions,
              robot.model.gravity.linear.copy(), st.v, sk.velocity, np.zeros(P), 0.0, 0.0, np.zeros(P),
              np.full(P, D_START), np.full(P, 1e-9), 0.0, G, l, u, nv, np.arange(P), active,
              np.zeros((4, 3, 3)))
    return pr, -l, active, G, u


def clearance_derivatives(robot, q, v, qdd):
    """First and second central differences (step H) of every clearance along q + v t + qdd t^2/2."""
    pe = PairEvaluator(robot)
    return in_time(lambda t: pe.evaluate(q + v * t + 0.5 * qdd * t * t).clearance, H)


def joint_placements(robot, q):
    """(R (njoints, 3, 3), p (njoints, 3)) of pinocchio's data.oMi at the independent q."""
    m, d = robot.model, robot.model.createData()
    pin.forwardKinematics(m, d, robot.full(q))
    return (np.array([X.rotation for X in d.oMi]), np.array([X.translation for X in d.oMi]))


def body_fixed_distance_second_derivative(robot, q, v, qdd, pr):
    """Second central difference of |x_a(t) - x_b(t)| for the material points x_a, x_b of the two
    bodies that coincide with the witness points at t = 0 (the points pair_rows differentiates)."""
    sk = robot.skeleton
    ja, jb = sk.joint[sk.pair_index[:, 0]], sk.joint[sk.pair_index[:, 1]]
    oR, op = joint_placements(robot, q)
    la = np.einsum("pji,pj->pi", oR[ja], pr.pa - op[ja])  # body-frame coordinates
    lb = np.einsum("pji,pj->pi", oR[jb], pr.pb - op[jb])
    f = {}
    for t in (-H, 0.0, H):
        oR, op = joint_placements(robot, q + v * t + 0.5 * qdd * t * t)
        xa = op[ja] + np.einsum("pij,pj->pi", oR[ja], la)
        xb = op[jb] + np.einsum("pij,pj->pi", oR[jb], lb)
        f[t] = np.linalg.norm(xa - xb, axis=1)
    np.testing.assert_allclose(f[0.0], pr.d, rtol=0, atol=1e-12)
    return (f[H] - 2 * f[0.0] + f[-H]) / H**2


def motion(robot, seed, speed=0.5, accel=2.0):
    rng = np.random.default_rng(seed)
    return speed * rng.normal(size=robot.nv), accel * rng.normal(size=robot.nv)


def test_pair_rows_layout(justin, close_arms):
    """Active rows: G = [grad, 1], u = inf; inactive rows: empty with l = -inf."""
    v, _ = motion(justin, 0)
    pr, drift, active, G, u = barrier_prediction(justin, close_arms, v)
    np.testing.assert_array_equal(active, pr.clearance < D_START)
    assert active.sum() >= 5 and (~active).sum() >= 5
    np.testing.assert_allclose(G[active, :-1], pr.grad[active], rtol=0, atol=1e-12)
    assert np.all(G[active, -1] == 1.0) and np.all(G[~active] == 0.0)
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
    body-fixed one plus the sliding term -g^T H^-1 g of
    :func:`wbc.qp.constraints.pairs.sliding_correction`. That term is measured here independently,
    as the clearance's second difference minus the body-fixed points' one: at 0.5 rad/s per joint
    it reaches ~1 m/s^2, the size of the prediction itself, so a prediction without it fails by
    far; it is quadratic in v and never positive.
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


@pytest.mark.parametrize("seed,d_start", [(0, D_START), (1, D_START), (0, 0.24)])
def test_pair_barriers_fill_is_the_barrier_function(justin, close_arms, seed, d_start):
    """PairBarriers.fill with its own gains: for an acceleration qdd, the active row's G (qdd, 0, 0)
    - l is the barrier function cddot + k1 cdot + k2 (c - margin) + (1 - w(c)) a_relax, with
    w = smoothstep((d_start - c) / band), band = min(0.10, d_start / 3) (0.08 m at d_start 0.24), cddot
    and cdot the central differences of the clearance along q + v t + qdd t^2/2; the slack column
    is +1, the next column (the joint rows' slack) 0; inactive rows are empty with l = -inf. Tolerance 1e-5 m/s^2 (the
    central differences' error, cdot's times k1 = 12)."""
    robot, q, nv = justin, close_arms, justin.nv
    k1, k2, margin, band, a_relax = 12.0, 36.0, 0.02, 0.10, 20.0
    v, qdd = motion(robot, seed)
    st = wbc.State(robot)
    st.update(q, v)
    pairs = PairConfig.from_distances(len(robot.skeleton.pairs), [d_start])
    pb = PairBarriers(robot, pairs, k1=k1, k2=k2, margin=margin, band=band, a_relax=a_relax)
    P = pb.rows
    G, l, u = np.full((P, nv + 2), np.nan), np.full(P, np.nan), np.full(P, np.nan)
    pb.fill(st, QPContext(nv, nv, 1), G, l, u)
    c = st.pairs.clearance.copy()
    active = c < d_start
    np.testing.assert_array_equal(pb.active, active)
    assert active.sum() >= 3 and (~active).sum() >= 1
    assert np.all(G[~active] == 0.0) and np.all(l[~active] == -np.inf) and np.all(u == np.inf)
    assert np.all(G[active, nv] == 1.0) and np.all(G[active, nv + 1] == 0.0)
    c1, c2 = clearance_derivatives(robot, q, v, qdd)
    w = np.array([smoothstep((d_start - ck) / min(band, d_start / 3)) for ck in c])
    barrier = c2 + k1 * c1 + k2 * (c - margin) + (1.0 - w) * a_relax
    np.testing.assert_allclose((G[:, :nv] @ qdd - l)[active], barrier[active], rtol=0, atol=1e-5)
    assert np.any((w > 0) & (w < 1) & active)  # the relaxation band is exercised


def test_a_pair_resting_inside_the_margin_keeps_half_its_neutral_clearance():
    """dual Panda's wrist links rest 12 mm apart, inside the 20 mm margin: their rows keep half the
    neutral clearance (from a State of its own at the neutral posture), every other pair the margin,
    so that at rest no row asks a pair to separate (k2 (c - margin_p) > 0 at neutral)."""
    robot = wbc.robots.load("dual_panda")
    P = len(robot.skeleton.pairs)
    pb = PairBarriers(robot, PairConfig.from_distances(P, [robot.d_start]), margin=0.02)
    st = wbc.State(robot)
    st.update(robot.neutral(), np.zeros(robot.nv))
    c = st.pairs.clearance
    np.testing.assert_allclose(pb.margins, np.minimum(0.02, 0.5 * c), rtol=1e-12)
    assert np.sum(pb.margins < 0.02) >= 2 and np.all(c - pb.margins > 0.0)
