"""Every quantity of wbc.State against pinocchio's own functions, to 1e-10, on two robots:

- Justin, whose passive torso joint is coupled (q4 = -(q2 + q3)): the references are pinocchio's
  on the model configuration robot.full(q), reduced with S = robot.coupling (S^T M S, S^T g, J S).
- ``tests/data/mobile_arm.urdf`` with a planar base (pinocchio's JointModelPlanar root joint, nq = 4,
  nv = 3), a prismatic lift, a continuous yaw (nq = 2), revolute pitch and elbow, and a mimic finger
  joint (q_finger = -0.5 q_elbow + 0.1) read with :func:`wbc.model.urdf.mimic_coupling`: q and v
  differ in size, and the model has one coordinate more than the robot.

Plus: integrate / difference against pinocchio's, State.update's refusal of bad input, and a short
simulation that keeps the continuous joints on their manifold.
"""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fd import jacobian

import wbc
from wbc.geometry import closest_points
from wbc.model.urdf import mimic_coupling

URDF = Path(__file__).parent / "data" / "mobile_arm.urdf"
TOL = 1e-10
LWA = pin.LOCAL_WORLD_ALIGNED
SEEDS = range(5)


def build_mobile_arm():
    """The mobile arm as a wbc.Robot: planar base, mimic finger, five capsules, one arm."""
    model = pin.buildModelFromUrdf(str(URDF), pin.JointModelPlanar())
    coupling, offset = mimic_coupling(URDF)
    segments = [
        wbc.Segment("base", "base", (-0.1, 0.0, 0.1), (0.3, 0.0, 0.1), 0.12),
        wbc.Segment("mast", "mast", (0.0, 0.0, 0.0), (0.0, 0.0, 0.6), 0.05),
        wbc.Segment("upper", "upper", (0.0, 0.0, 0.0), (0.3, 0.0, 0.0), 0.04),
        wbc.Segment("fore", "fore", (0.0, 0.0, 0.0), (0.25, 0.0, 0.0), 0.035),
        wbc.Segment("finger", "finger", (0.0, 0.0, 0.0), (0.05, 0.01, 0.0), 0.02),  # on the mimic joint
    ]
    return wbc.Robot(model, segments, coupling=coupling, coupling_offset=offset,
                     arms={"arm": {"joints": ["pitch", "elbow"], "tcp": "tcp"}}, urdf_path=URDF, name="mobile_arm")


@pytest.fixture(scope="module")
def mobile_arm():
    return build_mobile_arm()


@pytest.fixture(params=["justin", "mobile_arm"])
def robot(request):
    return request.getfixturevalue(request.param)


def samples(robot, seeds=SEEDS):
    """(q, v) per seed: robot.random_configuration(default_rng(k)) and a velocity of ~1 rad/s."""
    for k in seeds:
        rng = np.random.default_rng(k)
        yield robot.random_configuration(rng), np.random.default_rng(1000 + k).normal(size=robot.nv)


def close(actual, desired, tol=TOL):
    np.testing.assert_allclose(actual, desired, rtol=0, atol=tol)


def robot_q_columns(robot):
    """{model q index: robot q index} of the independent coordinates."""
    return {int(k): c for c, k in enumerate(robot.reduce(np.arange(robot.model.nq)))}


def test_mobile_arm_sizes(mobile_arm):
    r, m = mobile_arm, mobile_arm.model
    assert (m.nq, m.nv) == (10, 8)
    assert (r.nq, r.nv) == (9, 7)
    assert r.joint_names == ["root_joint", "lift", "yaw", "pitch", "elbow"]
    assert not r.euclidean and r.coupled
    assert len(r.skeleton.pairs) >= 5


def test_model_coordinates(robot):
    """q_model = S_q q + offset, v_model = S v, with the coupled joint written out: Justin's
    q_torso4 = -(q_torso2 + q_torso3), the mobile arm's q_finger = -0.5 q_elbow + 0.1."""
    m, st = robot.model, wbc.State(robot)
    idx_q = lambda j: m.idx_qs[m.getJointId(j)]  # noqa: E731
    idx_v = lambda j: m.idx_vs[m.getJointId(j)]  # noqa: E731
    if robot.name == "justin":
        coupled, terms, offset = "torso_4", {"torso_2": -1.0, "torso_3": -1.0}, 0.0
    else:
        coupled, terms, offset = "finger_joint", {"elbow": -0.5}, 0.1
    for q, v in samples(robot):
        st.update(q, v)
        close(st.q, q, 0.0)
        close(st.v, v, 0.0)
        close(st.q_model, robot.full(q), 0.0)
        close(st.v_model, robot.full_velocity(v), 0.0)
        close(st.v_model, robot.coupling @ v, 0.0)
        expect_q = offset + sum(c * q[robot_q_columns(robot)[idx_q(j)]] for j, c in terms.items())
        expect_v = sum(c * v[robot.joint_index(j)] for j, c in terms.items())
        assert st.q_model[idx_q(coupled)] == pytest.approx(expect_q, abs=1e-15)
        assert st.v_model[idx_v(coupled)] == pytest.approx(expect_v, abs=1e-15)
        close(robot.reduce(st.q_model), q, 0.0)
        close(robot.reduce_velocity(st.v_model), v, 0.0)
        for j in robot.joint_names:  # every independent joint is copied as it is
            jm = m.joints[m.getJointId(j)]
            dofs = robot.joint_dofs(j)
            close(st.v_model[jm.idx_v:jm.idx_v + jm.nv], v[dofs], 0.0)


def reference(robot, q, v):
    """pinocchio's quantities on a fresh Data at the model's (full(q), S v)."""
    m, d, S = robot.model, robot.model.createData(), robot.coupling
    qm, vm = robot.full(q), S @ v
    Mm = pin.crba(m, d, qm).copy()
    Mm = np.triu(Mm) + np.triu(Mm, 1).T  # crba fills the upper triangle
    ref = {"Mm": Mm, "M": S.T @ Mm @ S, "g": S.T @ pin.computeGeneralizedGravity(m, d, qm),
           "nle": S.T @ pin.nonLinearEffects(m, d, qm, vm), "T": pin.computeKineticEnergy(m, d, qm, vm)}
    pin.computeJointJacobiansTimeVariation(m, d, qm, vm)
    ref["J"], ref["dJ"] = d.J.copy(), d.dJ.copy()
    pin.computeJointJacobians(m, d, qm)
    pin.updateFramePlacements(m, d)
    ref["data"] = d
    return ref


def test_dynamics(robot):
    """M = S^T crba S, L L^T = M (L lower triangular, positive diagonal), M^-1, g = S^T gravity,
    nle = S^T nonLinearEffects, T = 1/2 v^T M v = pin.computeKineticEnergy."""
    st = wbc.State(robot)
    for q, v in samples(robot):
        st.update(q, v)
        ref = reference(robot, q, v)
        M = ref["M"]
        close(st.M, M)
        np.testing.assert_array_equal(st.M, st.M.T)
        close(st.L @ st.L.T, M)
        assert np.all(np.triu(st.L, 1) == 0) and np.all(np.diag(st.L) > 0)
        close(st.g, ref["g"])
        close(st.nle, ref["nle"])
        assert st.T == pytest.approx(ref["T"], rel=TOL, abs=TOL)
        assert st.T == pytest.approx(0.5 * v @ M @ v, rel=TOL, abs=TOL)
        Minv = np.linalg.inv(M)  # entries up to ~3e3 on Justin (cond(M) ~ 6e4): errors ~3e-12
        close(st.Minv, Minv)
        np.testing.assert_array_equal(st.Minv, st.Minv.T)
        b = np.random.default_rng(7).normal(0.0, 10.0, robot.nv)
        x = np.linalg.solve(M, b)
        close(st.solve(b), x, TOL * max(1.0, np.abs(x).max()))
        # with coupled joints the reduced inverse is not the reduction S^T M_model^-1 S of pinocchio's
        Minv_model = pin.computeMinverse(robot.model, robot.model.createData(), robot.full(q))
        Minv_model = np.triu(Minv_model) + np.triu(Minv_model, 1).T
        S = robot.coupling
        assert np.abs(st.Minv - S.T @ Minv_model @ S).max() > 1e-3 * np.abs(Minv).max()


def test_nle_at_rest_is_gravity(robot):
    st = wbc.State(robot)
    for q, _ in samples(robot):
        st.update(q, np.zeros(robot.nv))
        ref = reference(robot, q, np.zeros(robot.nv))
        close(st.nle, ref["g"])
        close(st.nle, st.g)
        assert st.T == 0.0


def test_joint_placements_jacobians_and_their_time_variation(robot):
    """placements (njoints, 12) = data.oMi (R column-major, then p); J_model = data.J of
    computeJointJacobians; dJ_model = data.dJ of computeJointJacobiansTimeVariation."""
    st, m = wbc.State(robot), robot.model
    for q, v in samples(robot):
        st.update(q, v)
        ref = reference(robot, q, v)
        d = ref["data"]
        for j in range(m.njoints):
            X = st.placements[j]
            close(X[:9].reshape(3, 3).T, d.oMi[j].rotation)
            close(X[9:], d.oMi[j].translation)
        assert st.J_model.shape == (6, m.nv)
        close(st.J_model, ref["J"])
        close(st.dJ_model, ref["dJ"])
        assert np.abs(ref["dJ"]).max() > 0.1  # not trivially zero
        close(st.J_model, ref["J"])  # still the Jacobians after the time variation


@pytest.mark.parametrize("tracked", [False, True])
def test_frames(robot, tracked):
    """Every frame of the model: R, p = data.oMf, J = getFrameJacobian(LOCAL_WORLD_ALIGNED) S; by
    id and by name, computed on first use or (tracked) in the State's compiled tick."""
    m, S = robot.model, robot.coupling
    st = wbc.State(robot)
    names = [robot.arms[a].tcp for a in robot.arms] + (["side_tcp"] if robot.name == "mobile_arm" else [])
    if tracked:
        for name in names:
            st.track(name)
    for q, v in samples(robot):
        st.update(q, v)
        d = reference(robot, q, v)["data"]
        for fid in range(m.nframes):
            f = st.frame(fid)
            close(f.R, d.oMf[fid].rotation)
            close(f.p, d.oMf[fid].translation)
            close(f.J, pin.getFrameJacobian(m, d, fid, LWA) @ S)
        for name in names:
            fid = robot.frame_id(name)
            f = st.frame(name)
            close(f.p, d.oMf[fid].translation)
            close(f.J, pin.getFrameJacobian(m, d, fid, LWA) @ S)
            assert np.abs(f.J).max() > 0.1


def test_pairs(robot):
    """The pairs against a reference built from pinocchio: segment end points from oMf of the
    segments' frames (and from oMi), witness points, parameters and distances from
    wbc.geometry.closest_points, clearance d - r_a - r_b, normal (pa - pb) / d, Ja and Jb the
    linear LOCAL_WORLD_ALIGNED Jacobians (times S) of frames added at the witness points on the
    segments' joints, grad = n^T (Ja - Jb), and min_pair the smallest clearance's index."""
    m, S, sk = robot.model, robot.coupling, robot.skeleton
    st = wbc.State(robot)
    ia, ib = sk.pair_index[:, 0], sk.pair_index[:, 1]
    for q, v in samples(robot):
        st.update(q, v)
        d = reference(robot, q, v)["data"]
        A = np.array([d.oMf[m.getFrameId(s.frame)].act(np.array(s.a)) for s in sk.segments])
        B = np.array([d.oMf[m.getFrameId(s.frame)].act(np.array(s.b)) for s in sk.segments])
        X = [d.oMi[int(j)] for j in sk.joint]  # the same from the joints' placements
        close(A, np.array([Xk.act(a) for Xk, a in zip(X, sk.a_joint, strict=True)]))
        close(B, np.array([Xk.act(b) for Xk, b in zip(X, sk.b_joint, strict=True)]))
        close(st.evaluator.end_a, A)
        close(st.evaluator.end_b, B)
        pa, pb, sa, sb, dist = closest_points(A[ia], B[ia], A[ib], B[ib])
        r = st.pairs
        close(r.pa, pa)
        close(r.pb, pb)
        close(r.sa, sa)
        close(r.sb, sb)
        close(r.d, dist)
        close(r.clearance, dist - sk.radius[ia] - sk.radius[ib])
        n = (pa - pb) / dist[:, None]
        close(r.normal, n)
        # frames at the witness points, rigid on the segments' joints
        probe = pin.Model(m)
        ids = []
        for k, (x, j) in enumerate(zip(np.concatenate([pa, pb]), np.concatenate([sk.joint[ia], sk.joint[ib]]),
                                       strict=True)):
            local = pin.SE3(np.eye(3), d.oMi[int(j)].actInv(x))
            ids.append(probe.addFrame(pin.Frame(f"witness_{k}", int(j), local, pin.FrameType.OP_FRAME)))
        pd = probe.createData()
        pin.computeJointJacobians(probe, pd, robot.full(q))
        pin.updateFramePlacements(probe, pd)
        P = len(sk.pairs)
        Ja = np.array([pin.getFrameJacobian(probe, pd, f, LWA)[:3] @ S for f in ids[:P]])
        Jb = np.array([pin.getFrameJacobian(probe, pd, f, LWA)[:3] @ S for f in ids[P:]])
        close(np.array([pd.oMf[f].translation for f in ids]), np.concatenate([pa, pb]))
        close(r.Ja, Ja)
        close(r.Jb, Jb)
        close(r.grad, np.einsum("pk,pkj->pj", n, Ja - Jb))
        assert np.abs(r.grad).max() > 0.1
        clearance = dist - sk.radius[ia] - sk.radius[ib]  # the closest pair (ties, e.g. at the symmetric neutral
        assert clearance[st.min_pair] <= clearance.min() + 1e-12  # posture, may go either way by one rounding)


def test_pair_jacobian_through_the_mimic_joint(mobile_arm):
    """The finger's segment hangs on the mimic joint, so its witness point moves with the elbow
    through the coupling (q_finger = -0.5 q_elbow + 0.1): Ja / Jb against central differences
    (eps = 1e-6, error ~1e-10) of the body-fixed point, followed through oMi, along each independent
    coordinate (with robot.integrate, so the base and the yaw stay on their manifolds)."""
    robot, m, sk = mobile_arm, mobile_arm.model, mobile_arm.skeleton
    st = wbc.State(robot)
    fin = sk.index("finger")
    rows = [k for k in range(len(sk.pairs)) if sk.pair_index[k, 0] == fin or sk.pair_index[k, 1] == fin]
    assert rows
    d = m.createData()

    def body_point(j, local):
        """The world position (3,) of a point fixed on joint j's body, as a function of q."""
        def at(q):
            pin.forwardKinematics(m, d, robot.full(q))
            return d.oMi[j].act(local)
        return at

    for q, v in samples(robot, range(3)):
        st.update(q, v)
        r = st.pairs.copy()
        for k in rows:
            on_a = sk.pair_index[k, 0] == fin
            x, J = (r.pa[k], r.Ja[k]) if on_a else (r.pb[k], r.Jb[k])
            j = int(sk.joint[fin])
            pin.forwardKinematics(m, d, robot.full(q))
            close(J, jacobian(body_point(j, d.oMi[j].actInv(x)), robot, q), 1e-8)
            assert np.abs(J[:, robot.joint_index("elbow")]).max() > 1e-3


def test_integrate_and_difference(robot):
    """robot.integrate / difference against pin.integrate / pin.difference on the model (the
    coupled coordinate follows: full(integrate(q, dv)) = pin.integrate(full(q), S dv)), and the
    round trips difference(q, integrate(q, dv)) = dv, integrate(q0, difference(q0, q1)) = q1."""
    m, S = robot.model, robot.coupling
    rng = np.random.default_rng(11)
    for q0, _ in samples(robot):
        q1 = robot.random_configuration(rng)
        dv = rng.uniform(-1.0, 1.0, robot.nv)
        qi = robot.integrate(q0, dv)
        assert qi.shape == (robot.nq,)
        close(robot.full(qi), pin.integrate(m, robot.full(q0), S @ dv))
        close(robot.difference(q0, qi), dv)
        diff = robot.difference(q0, q1)
        assert diff.shape == (robot.nv,)
        close(S @ diff, pin.difference(m, robot.full(q0), robot.full(q1)))
        close(robot.integrate(q0, diff), q1)
        close(robot.difference(q0, q0), np.zeros(robot.nv), 0.0)


def test_random_configurations_are_valid(mobile_arm):
    """Within the limits of the 1-DoF joints, unit (cos, sin) for the base and the yaw."""
    r, m = mobile_arm, mobile_arm.model
    for q, _ in samples(r, range(20)):
        lim = np.isfinite(r.lower)
        assert np.all(q[lim] >= r.lower[lim]) and np.all(q[lim] <= r.upper[lim])
        qm = r.full(q)
        for j in ("root_joint", "yaw"):
            iq = m.idx_qs[m.getJointId(j)] + (2 if j == "root_joint" else 0)
            assert np.hypot(qm[iq], qm[iq + 1]) == pytest.approx(1.0, abs=1e-12)
        close(qm, pin.normalize(m, qm), 1e-12)


BAD = {
    "q_short": ("q", lambda r, q, v: (q[:-1], v)),
    "q_nv": ("q", lambda r, q, v: (q[:r.nv], v)),
    "q_model": ("q", lambda r, q, v: (r.full(q), v)),
    "q_2d": ("q", lambda r, q, v: (q[None, :], v)),
    "q_nan": ("q", lambda r, q, v: (np.where(np.arange(r.nq) == 3, np.nan, q), v)),
    "q_inf_list": ("q", lambda r, q, v: ([np.inf] + list(q[1:]), v)),
    "q_text": ("q", lambda r, q, v: ("nope", v)),
    "v_long": ("v", lambda r, q, v: (q, np.append(v, 0.0))),
    "v_nq": ("v", lambda r, q, v: (q, np.zeros(r.nq))),
    "v_model": ("v", lambda r, q, v: (q, r.full_velocity(v))),
    "v_inf": ("v", lambda r, q, v: (q, np.where(np.arange(r.nv) == 2, np.inf, v))),
    "v_nan_int_q": ("v", lambda r, q, v: (q.tolist(), np.full(r.nv, np.nan))),
}


@pytest.mark.parametrize("bad", sorted(BAD))
def test_update_refuses_bad_input(mobile_arm, bad):
    """A ValueError naming q or v, and the State keeps the last tick."""
    r = mobile_arm
    st = wbc.State(r)
    q, v = next(samples(r, [3]))
    st.update(q, v, 1.5)
    M, pairs = st.M.copy(), st.pairs.clearance.copy()
    name, make = BAD[bad]
    args = make(r, q.copy(), v.copy())
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        st.update(*args, 2.0)
    close(st.q, q, 0.0)
    close(st.v, v, 0.0)
    close(st.M, M, 0.0)
    close(st.pairs.clearance, pairs, 0.0)
    assert st.t == 1.5


def test_update_converts_other_array_types(mobile_arm):
    """Lists, non-contiguous views and float32 arrays are accepted and give the state of the
    equal float64 arrays (another state in between, so that each update must recompute)."""
    r = mobile_arm
    st = wbc.State(r)
    (q, v), other = samples(r, [4, 5])
    q32, v32 = q.astype(np.float32), v.astype(np.float32)
    wide = np.zeros((r.nq, 2))
    wide[:, 0] = q
    cases = [((q, v), (q.tolist(), v.tolist())), ((q, v), (wide[:, 0], v)),
             ((q32.astype(float), v32.astype(float)), (q32, v32))]
    for (q_ref, v_ref), (qq, vv) in cases:
        st.update(q_ref, v_ref)
        M, nle, clearance = st.M.copy(), st.nle.copy(), st.pairs.clearance.copy()
        st.update(*other)
        st.update(qq, vv)
        close(st.q, q_ref, 0.0)
        close(st.v, v_ref, 0.0)
        close(st.M, M, 0.0)
        close(st.nle, nle, 0.0)
        close(st.pairs.clearance, clearance, 0.0)


def test_simulation_stays_on_the_manifold(mobile_arm):
    """300 steps of 1 ms under gravity compensation and a posture task, from a random state: q
    stays finite and the (cos, sin) pairs of the planar base and the continuous yaw keep unit norm
    to 1e-9 (the simulator integrates with pinocchio's integrate)."""
    r, m = mobile_arm, mobile_arm.model
    ctrl = wbc.Controller(r, [wbc.tasks.GravityCompensation(r), wbc.tasks.JointPosture(r, stiffness=5.0)])
    q0, v0 = next(samples(r, [5]))
    log = wbc.Simulator(r, ctrl, dt=1e-3).run(0.3, q0=q0, v0=0.5 * v0)
    assert log.q.shape == (300, r.nq)
    assert np.all(np.isfinite(log.q)) and np.all(np.isfinite(log.v)) and np.all(np.isfinite(log.tau))
    cols = robot_q_columns(r)
    for j, first in (("root_joint", 2), ("yaw", 0)):
        iq = cols[m.idx_qs[m.getJointId(j)] + first]
        norm = np.hypot(log.q[:, iq], log.q[:, iq + 1])
        np.testing.assert_allclose(norm, 1.0, rtol=0, atol=1e-9)
        angle = np.unwrap(np.arctan2(log.q[:, iq + 1], log.q[:, iq]))
        assert np.ptp(angle) > 1e-3  # the joint turned
    qm = np.array([r.full(q) for q in log.q])
    fin, elbow = m.idx_qs[m.getJointId("finger_joint")], m.idx_qs[m.getJointId("elbow")]
    close(qm[:, fin], -0.5 * qm[:, elbow] + 0.1, 1e-15)
