"""wbc.State against pinocchio on the model coordinates q_model = S q (S = robot.coupling)."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.collision.config import PairConfig

FRAMES = ("left_tcp", "right_tcp", "torso_4_link")  # torso_4_link hangs on the coupled joint


@pytest.fixture(scope="module")
def states(justin):
    return wbc.State(justin), wbc.State(justin, backend="coal")


def samples(robot, seed, n):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield robot.random_configuration(rng), rng.normal(0.0, 1.0, robot.nv), float(rng.uniform(0, 10))


def reference(robot, q, v):
    """M, g, h in independent coordinates from pinocchio."""
    m, d, S = robot.model, robot.model.createData(), robot.coupling
    qm, vm = S @ q, S @ v
    Mm = pin.crba(m, d, qm)  # upper triangle only
    Mm = np.triu(Mm) + np.triu(Mm, 1).T
    g = S.T @ pin.computeGeneralizedGravity(m, d, qm)
    h = S.T @ pin.nonLinearEffects(m, d, qm, vm)
    return S.T @ Mm @ S, g, h


def test_dynamics_match_pinocchio(justin, states):
    st = states[0]
    S = justin.coupling
    rng = np.random.default_rng(100)
    for q, v, t in samples(justin, 1, 40):
        st.update(q, v, t)
        M, g, h = reference(justin, q, v)
        assert st.t == t
        np.testing.assert_allclose(st.q_model, S @ q, rtol=0, atol=1e-15)
        np.testing.assert_allclose(st.M, M, rtol=0, atol=1e-10)
        np.testing.assert_allclose(st.g, g, rtol=0, atol=1e-9)
        np.testing.assert_allclose(st.L @ st.L.T, M, rtol=0, atol=1e-10)
        Minv = np.linalg.inv(M)
        np.testing.assert_allclose(st.Minv, Minv, rtol=1e-8, atol=1e-10 * np.abs(Minv).max())
        b = rng.normal(0.0, 10.0, justin.nv)
        x = np.linalg.solve(M, b)
        np.testing.assert_allclose(st.solve(b), x, rtol=1e-8, atol=1e-10 * np.abs(x).max())
        np.testing.assert_allclose(st.nle, h, rtol=0, atol=1e-9)
        assert st.T == pytest.approx(0.5 * v @ M @ v, rel=1e-12, abs=1e-12)


def test_cholesky_factor_is_lower_triangular(justin, states):
    st = states[0]
    for q, v, t in samples(justin, 2, 5):
        st.update(q, v, t)
        assert np.all(np.triu(st.L, 1) == 0)
        assert np.all(np.diag(st.L) > 0)


def test_h_reduces_to_gravity_at_rest(justin, states):
    st = states[0]
    for q, _, t in samples(justin, 3, 5):
        st.update(q, np.zeros(justin.nv), t)
        _, g, _ = reference(justin, q, np.zeros(justin.nv))
        np.testing.assert_allclose(st.nle, g, rtol=0, atol=1e-9)
        assert st.T == 0.0


@pytest.mark.parametrize("backend", ["analytic", "coal"])
@pytest.mark.parametrize("tracked", [False, True])
def test_frames_match_pinocchio(justin, backend, tracked):
    """Frames computed on first use and frames tracked by the State's tick, in both backends."""
    st = wbc.State(justin, backend=backend)
    if tracked:
        for name in FRAMES:
            st.track(name)
    m, d, S = justin.model, justin.model.createData(), justin.coupling
    for q, v, t in samples(justin, 4, 30):
        st.update(q, v, t)
        pin.framesForwardKinematics(m, d, S @ q)
        pin.computeJointJacobians(m, d, S @ q)
        for name in FRAMES:
            fid = justin.frame_id(name)
            f = st.frame(name)
            np.testing.assert_allclose(f.R, d.oMf[fid].rotation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(f.p, d.oMf[fid].translation, rtol=0, atol=1e-12)
            J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED) @ S
            np.testing.assert_allclose(f.J, J, rtol=0, atol=1e-12)
            g = st.frame(fid)  # by pinocchio frame id
            np.testing.assert_allclose(g.p, d.oMf[fid].translation, rtol=0, atol=1e-12)
            np.testing.assert_allclose(g.J, J, rtol=0, atol=1e-12)


def test_frame_jacobian_matches_finite_differences(justin, states):
    """The coupling through the passive torso joint: J S v is the frame's velocity in q."""
    st = states[0]
    m, d, S = justin.model, justin.model.createData(), justin.coupling
    eps = 1e-7
    for q, _, t in samples(justin, 5, 3):
        st.update(q, np.zeros(justin.nv), t)
        J = st.frame("left_tcp").J.copy()
        fid = justin.frame_id("left_tcp")
        fd = np.zeros_like(J)
        for k in range(justin.nv):
            dq = np.zeros(justin.nv)
            dq[k] = eps
            pin.framesForwardKinematics(m, d, S @ (q + dq))
            plus = d.oMf[fid].copy()
            pin.framesForwardKinematics(m, d, S @ (q - dq))
            minus = d.oMf[fid].copy()
            fd[:3, k] = (plus.translation - minus.translation) / (2 * eps)
            fd[3:, k] = pin.log3(plus.rotation @ minus.rotation.T) / (2 * eps)  # world angular velocity
        np.testing.assert_allclose(J, fd, rtol=0, atol=1e-7)


def test_caches_follow_the_tick(justin, states):
    """Minv, h and frames are cached within a tick and recomputed after the next update."""
    st = states[0]
    m, d, S = justin.model, justin.model.createData(), justin.coupling
    fid = justin.frame_id("left_tcp")
    (q1, v1, _), (q2, v2, _) = samples(justin, 6, 2)
    st.update(q1, v1)
    st.Minv, st.nle, st.frame("left_tcp")  # fill the caches
    st.update(q2, v2)
    M, _, h = reference(justin, q2, v2)
    Minv = np.linalg.inv(M)
    np.testing.assert_allclose(st.Minv, Minv, rtol=1e-8, atol=1e-10 * np.abs(Minv).max())
    np.testing.assert_allclose(st.nle, h, rtol=0, atol=1e-9)
    pin.framesForwardKinematics(m, d, S @ q2)
    np.testing.assert_allclose(st.frame("left_tcp").p, d.oMf[fid].translation, rtol=0, atol=1e-12)


def test_tracked_frame_keeps_its_state_object(justin):
    st = wbc.State(justin)
    fs = st.frame("left_tcp")
    st.track("left_tcp")
    st.track("right_tcp")
    q = justin.random_configuration(np.random.default_rng(8))
    st.update(q, np.zeros(justin.nv))
    assert st.frame("left_tcp") is fs and st.frame(justin.frame_id("left_tcp")) is fs
    d = justin.model.createData()
    pin.framesForwardKinematics(justin.model, d, justin.full(q))
    np.testing.assert_allclose(fs.p, d.oMf[justin.frame_id("left_tcp")].translation, rtol=0, atol=1e-12)


@pytest.mark.parametrize("backend", ["analytic", "coal"])
@pytest.mark.parametrize("bad", ["q_nan", "v_inf", "q_short", "v_long"])
def test_update_refuses_bad_input_before_any_work(justin, backend, bad):
    st = wbc.State(justin, backend=backend)
    q0, v0 = justin.random_configuration(np.random.default_rng(9)), np.ones(justin.nv)
    st.update(q0, v0, 1.0)
    before = (st.q.copy(), st.v.copy(), st.M.copy(), st.pairs.clearance.copy(), st.t)
    q, v = q0.copy(), v0.copy()
    if bad == "q_nan":
        q[3] = np.nan
    elif bad == "v_inf":
        v[5] = np.inf
    elif bad == "q_short":
        q = q[:-1]
    else:
        v = np.append(v, 0.0)
    name = bad[0]
    with pytest.raises(ValueError, match=f"^{name} "):
        st.update(q, v, 2.0)
    for x, y in zip(before[:4], (st.q, st.v, st.M, st.pairs.clearance), strict=True):
        np.testing.assert_array_equal(x, y)
    assert st.t == before[4]


def test_update_converts_other_array_likes(justin):
    """Lists, integer arrays and strided views are converted; the result equals the float64 one."""
    st = wbc.State(justin)
    q = justin.random_configuration(np.random.default_rng(10))
    v = np.arange(justin.nv, dtype=float) / 10
    st.update(q, v)
    M = st.M.copy()
    wide = np.zeros((justin.nv, 2))
    wide[:, 0] = q
    for qq, vv in ((list(q), list(v)), (wide[:, 0], v), (q, np.arange(justin.nv) // 10)):
        st.update(qq, vv)
        np.testing.assert_array_equal(st.q, q)
        if isinstance(vv, list):
            np.testing.assert_array_equal(st.M, M)
    with pytest.raises(ValueError, match="^q must have shape"):
        st.update(q[None, :], v)
    with pytest.raises(ValueError, match="^v must"):
        st.update(q, ["a"] * justin.nv)


def test_pairs_and_closest_pair(justin, states):
    st = states[0]
    P = len(justin.skeleton.pairs)
    for q, v, t in samples(justin, 7, 30):
        st.update(q, v, t)
        assert st.pairs.clearance.shape == (P,) and len(st.pairs.names) == P
        assert st.min_pair == int(np.argmin(st.pairs.clearance))
    st.update(justin.neutral(), np.zeros(justin.nv))
    assert st.pairs.names[st.min_pair][0] == "abdomen"  # the upper arms sit closest to the abdomen at neutral


def test_coal_backend_gives_the_same_state(justin, states):
    sa, sc = states
    for q, v, t in samples(justin, 8, 30):
        sa.update(q, v, t)
        sc.update(q, v, t)
        M, g, _ = reference(justin, q, v)
        np.testing.assert_allclose(sc.M, M, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sc.g, g, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sc.pairs.d, sa.pairs.d, rtol=0, atol=1e-9)
        np.testing.assert_allclose(sc.pairs.clearance, sa.pairs.clearance, rtol=0, atol=1e-9)
        assert sc.min_pair == int(np.argmin(sc.pairs.clearance))
        assert sc.T == pytest.approx(0.5 * v @ M @ v, rel=1e-12, abs=1e-12)


def test_body_motions_are_pinocchios(justin):
    """State.body_motions: views of data.v and data.a_gf after nonLinearEffects, equal to the
    body velocities of forwardKinematics(q, v, 0) and its bias accelerations minus gravity."""
    st = wbc.State(justin)
    assert not st.motions_copied and not st.placements_copied
    m, d = justin.model, justin.model.createData()
    rng = np.random.default_rng(5)
    g = np.concatenate([m.gravity.linear, np.zeros(3)])
    for _ in range(3):
        q, v = justin.random_configuration(rng), rng.normal(size=justin.nv)
        st.update(q, v)
        V, Agf = st.body_motions
        pin.forwardKinematics(m, d, justin.full(q), justin.coupling @ v, np.zeros(m.nv))
        for j in range(1, m.njoints):
            np.testing.assert_allclose(V[j], d.v[j].vector, rtol=0, atol=1e-12)
            ag = d.oMi[j].actInv(pin.Motion(g)).vector  # gravity as a motion in joint j's frame
            np.testing.assert_allclose(Agf[j], d.a[j].vector - ag, rtol=0, atol=1e-11)


def test_update_takes_any_array_like_input(justin):
    """Read-only, strided, float32 and list inputs give the same tick as plain float64 arrays."""
    rng = np.random.default_rng(7)
    q, v = justin.random_configuration(rng), rng.normal(size=justin.nv)
    ref = wbc.State(justin)
    ref.update(q, v)
    st = wbc.State(justin)
    ro_q, ro_v = q.copy(), v.copy()
    ro_q.flags.writeable = ro_v.flags.writeable = False
    strided = np.zeros((justin.nq, 2))
    strided[:, 0] = q
    for qq, vv in ((ro_q, ro_v), (strided[:, 0], v), (list(q), list(v))):
        st.update(qq, vv)
        np.testing.assert_array_equal(st.M, ref.M)
        np.testing.assert_array_equal(st.pairs.clearance, ref.pairs.clearance)
    st.update(q.astype(np.float32), v.astype(np.float32))
    np.testing.assert_allclose(st.q, q, rtol=1e-6)


def test_the_inverse_mass_diagonal_is_numpys(justin):
    """State.Minv_diag = diag(inv(M)) at random configurations (the effective inertias 1/(M^-1)_ii
    the tasks' damping bounds use)."""
    st = wbc.State(justin)
    rng = np.random.default_rng(11)
    for _ in range(5):
        st.update(justin.random_configuration(rng), np.zeros(justin.nv))
        np.testing.assert_allclose(st.Minv_diag, np.diag(np.linalg.inv(st.M)), rtol=1e-10)


def test_loop_rates_are_the_bounds_as_the_kernels_read_them(justin):
    """state.loop_rates: one (2,) array, bound once by the task kernels, that holds max_damping_rate
    and max_stiffness_rate; each setter refuses a bound <= 0 naming it."""
    st = wbc.State(justin)
    rates = st.loop_rates
    assert rates.shape == (2,) and np.all(rates == np.inf)
    st.max_damping_rate, st.max_stiffness_rate = 500.0, 9e4
    assert st.loop_rates is rates and rates[0] == 500.0 == st.max_damping_rate
    assert rates[1] == 9e4 == st.max_stiffness_rate
    for name in ("max_damping_rate", "max_stiffness_rate"):
        for bad in (0.0, -1.0, float("nan"), "x"):
            with pytest.raises(ValueError, match=name):
                setattr(st, name, bad)


def test_the_state_takes_the_pair_configuration(justin):
    """State(robot, backend, pairs=PairConfig): the evaluator holds that object; no Jacobians beyond the cut-off."""
    P = len(justin.skeleton.pairs)
    config = PairConfig.from_distances(P, [np.full(P, 1e-6)])
    for backend in ("analytic", "coal"):
        st = wbc.State(justin, backend, pairs=config)
        assert st.evaluator.config is config
        st.update(justin.neutral(), np.zeros(justin.nv))
        assert not np.any(st.pairs.grad) and np.all(st.pairs.clearance > 1e-6)
    with pytest.raises(ValueError, match=r"pairs must be a wbc\.collision\.config\.PairConfig"):
        wbc.State(justin, pairs=0.3)
