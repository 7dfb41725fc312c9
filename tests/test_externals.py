"""External capsules (wbc.External): their pairs with the robot, checked against independent
computations: the torque against finite differences of the potential, the damping against its
formula with a moving obstacle, the per-pair d_start and shape, the QP barrier's c-dot and c-ddot
against central differences along a trajectory in which the obstacle moves too, coal's distances,
and closed-loop runs with an obstacle approaching at 1.5 m/s in both modes."""

import numba
import numpy as np
import pytest
from fd import gradient, in_time
from hypothesis import given, settings
from hypothesis import strategies as st
from obstacles import beside, flight
from wbc.tasks import SkeletonAvoidance

import wbc
from wbc.collision import shapes as registry
from wbc.collision.config import PairConfig
from wbc.collision.pairs import PairEvaluator
from wbc.collision.repulsion import smoothstep
from wbc.qp.constraints import pairs as pair_constraint
from wbc.qp.constraints.pairs import PairBarriers

D_START = 0.30
H = 1e-4  # central-difference step (s)
smoothstep = smoothstep.py_func


def justin_with(*externals):
    robot = wbc.robots.load("justin")
    for e in externals:
        robot.add_external(e)
    return robot


def external_rows(robot):
    return np.flatnonzero(robot.skeleton.external_pairs)


def test_externals_become_universe_segments_paired_with_every_robot_segment():
    ext = wbc.External("ball", (1.0, 0.0, 1.0), (1.0, 0.0, 1.0), 0.05)
    robot = justin_with(ext)
    sk = robot.skeleton
    own = [s.name for s in sk.segments if s.name != "ball"]
    assert sk.segments[-1].frame == "universe" and sk.external.tolist() == [False] * len(own) + [True]
    assert [(p.a, p.b) for p in sk.pairs if p.b == "ball"] == [(n, "ball") for n in own]
    assert robot.externals == [ext] and ext.robot is robot
    # the chosen pairs only
    ext2 = wbc.External("box", (1.0, 0.5, 1.0), (1.0, 0.6, 1.0), 0.05)
    robot.add_external(ext2, pairs=["left_hand", "right_hand"])
    assert [p.a for p in robot.skeleton.pairs if p.b == "box"] == ["left_hand", "right_hand"]
    # set() after add_external moves the skeleton's segment
    ext.set((1.1, 0.0, 1.0), (1.2, 0.0, 1.0), (0, 0, 0), (0, 0, 0))
    k = robot.skeleton.index("ball")
    np.testing.assert_array_equal(robot.skeleton.local_ends[:, k], [[1.1, 0.0, 1.0], [1.2, 0.0, 1.0]])


def test_add_external_refuses_bad_input():
    robot = wbc.robots.load("justin")
    with pytest.raises(ValueError, match=r"external must be a wbc\.External"):
        robot.add_external(wbc.Segment("s", "universe", (0, 0, 0), (0, 0, 1), 0.1))
    with pytest.raises(ValueError, match=r"the name 'left_hand' is taken"):
        robot.add_external(wbc.External("left_hand", (1, 0, 1), (1, 0, 1), 0.05))
    with pytest.raises(ValueError, match=r"pairs: \['knee'\] are not segments of the robot"):
        robot.add_external(wbc.External("ball", (1, 0, 1), (1, 0, 1), 0.05), pairs=["knee"])
    with pytest.raises(ValueError, match=r"pairs must be a list of the robot's segment names"):
        robot.add_external(wbc.External("ball", (1, 0, 1), (1, 0, 1), 0.05), pairs="left_hand")
    ext = wbc.External("ball", (1, 0, 1), (1, 0, 1), 0.05)
    robot.add_external(ext)
    with pytest.raises(ValueError, match=r"already added to robot 'justin'"):
        wbc.robots.load("justin").add_external(ext)
    wbc.State(robot)
    with pytest.raises(ValueError, match=r"add externals before building States or controllers"):
        robot.add_external(wbc.External("late", (1, 0, 1), (1, 0, 1), 0.05))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"radius": 0.0}, r"radius must be finite and > 0"),
    ({"a": (0, 0)}, r"a must be 3 finite numbers"),
    ({"b": (0, 0, np.nan)}, r"b must be 3 finite numbers"),
    ({"d_start": -0.1}, r"d_start must be finite and > 0"),
    ({"shape": "cubic"}, r"shape must be one of \['linear', 'hyperbolic', 'exponential'.*\] "
                         r"\(wbc.collision.shapes.names\(\)\) or None"),
    ({"stiffness": 0.0}, r"stiffness must be finite and > 0"),
    ({"max_acceleration": -1.0}, r"max_acceleration must be >= 0"),
    ({"velocity_cutoff": 0.0}, r"velocity_cutoff must be finite and > 0"),
    ({"static": 1}, r"static must be True or False"),
    ({"name": ""}, r"name must be a non-empty string"),
])
def test_external_refuses_bad_arguments(kwargs, message):
    args = {"name": "e", "a": (0, 0, 0), "b": (0, 0, 1), "radius": 0.1} | kwargs
    with pytest.raises(ValueError, match=message):
        wbc.External(**args)


def test_set_checks_shapes_and_holds_non_finite_samples():
    ext = wbc.External("e", (0, 0, 0), (0, 0, 1), 0.1)
    with pytest.raises(ValueError, match=r"a and b must be 3 numbers each"):
        ext.set((0, 0), (0, 0, 1), (0, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match=r"give both va and vb"):
        ext.set((0, 0, 0), (0, 0, 1), va=(0, 0, 0))
    with pytest.raises(ValueError, match=r"t \(s\) is needed"):
        ext.set((0, 0, 0), (0, 0, 1))
    ext.set((0, 0, 0.1), (0, 0, 1.1), (1, 0, 0), (1, 0, 0))
    ext.set((np.nan, 0, 0), (0, 0, 1), (0, 0, 0), (0, 0, 0))  # a tracker dropout: the last pose stays
    np.testing.assert_array_equal(ext.a, [0, 0, 0.1])
    np.testing.assert_array_equal(ext.velocity, [[1, 0, 0], [1, 0, 0]])
    assert ext.held == 1
    static = wbc.External("table", (0, 0, 0), (1, 0, 0), 0.1, static=True)
    with pytest.raises(ValueError, match=r"static"):
        static.set((0, 0, 0), (1, 0, 0), (0, 0, 0), (0, 0, 0))


def test_estimated_velocity_is_the_filtered_finite_difference():
    """Without va, vb: v_k = v_k-1 + alpha ((p_k - p_k-1) / dt - v_k-1), alpha = 1 - exp(-2 pi f dt),
    v = 0 at the first sample; a constant velocity is approached geometrically."""
    f, dt, w = 10.0, 0.01, np.array([0.5, -1.0, 0.2])
    ext = wbc.External("e", (0, 0, 0), (0, 0, 1), 0.1, velocity_cutoff=f)
    alpha = 1.0 - np.exp(-2.0 * np.pi * f * dt)
    expect = np.zeros(3)
    for k in range(60):
        t = k * dt
        ext.set(w * t, w * t + (0, 0, 1), t=t)
        if k:
            expect += alpha * (w - expect)
        np.testing.assert_allclose(ext.velocity, [expect, expect], rtol=0, atol=1e-12)
    np.testing.assert_allclose(ext.velocity[0], w, rtol=1e-6)
    ext.set(w, w, t=59 * dt)  # time does not advance: the velocity is kept
    assert ext.held == 1


def obstacle_scene(gap=0.08, radius=0.06, seed=0, **kw):
    """Justin and a sphere at `gap` above the middle of its left forearm at neutral."""
    probe = wbc.robots.load("justin")
    p, n = beside(probe, "left_fore", probe.neutral(), gap, radius)
    ext = wbc.External("ball", p, p, radius, **kw)
    return justin_with(ext), ext, n


@settings(max_examples=15, deadline=None)
@given(gap=st.floats(0.01, 0.25), seed=st.integers(0, 2**16), side=st.sampled_from([(0, 0, 1), (0, 1, 0), (1, 0, 0)]))
def test_external_torque_is_minus_the_gradient_of_the_potential(gap, seed, side):
    """At rest (no damping) the avoidance torque is -dU/dq (eq. 14-20) with the external pairs in U:
    central differences of the potential over every joint, the obstacle fixed in the world."""
    probe = wbc.robots.load("justin")
    rng = np.random.default_rng(seed)
    q = probe.neutral() + 0.05 * rng.normal(size=probe.nv)
    p, _ = beside(probe, "left_fore", q, gap, 0.06, side=side)
    robot = justin_with(wbc.External("ball", p, p + (0.0, 0.05, 0.0), 0.06))
    sca = SkeletonAvoidance(robot, d_start=D_START, stiffness=300.0, max_force=1e4)
    state = wbc.State(robot)
    state.update(q, np.zeros(robot.nv))
    tau = np.zeros(robot.nv)
    sca.compute(state, tau)
    ext = external_rows(robot)
    assert sca.active[ext].any()
    grad = gradient(sca.potential, robot, q)
    np.testing.assert_allclose(tau, -grad, rtol=0, atol=1e-5 * max(1.0, np.abs(tau).max()))
    # the external side has no Jacobian: the gradient row is the robot point's alone
    pr = state.pairs
    np.testing.assert_array_equal(pr.Jb[ext], 0.0)
    np.testing.assert_allclose(pr.grad[ext], np.einsum("pk,pkj->pj", pr.normal[ext], pr.Ja[ext]), atol=1e-14)


def test_obstacle_velocity_enters_the_damping_as_relative_velocity():
    """A standing robot and a moving obstacle: f_a = (h - c_a n.(pdot_a - w_b)) n with pdot_a = 0, so
    the torque changes by J_a^T n c_a (n . w_b), c_a the fixed damping (N s/m), w_b the obstacle's
    witness-point velocity (interpolated between its end points' velocities)."""
    robot, ext, n = obstacle_scene(gap=0.05)
    ext.set(ext.a, ext.a + (0.0, 0.1, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    c_a = 40.0
    sca = SkeletonAvoidance(robot, d_start=D_START, damping=c_a, extra_damping=1.0, damping_ramp=0.01)
    state = wbc.State(robot)
    q, v = robot.neutral(), np.zeros(robot.nv)
    state.update(q, v)
    tau0 = np.zeros(robot.nv)
    sca.compute(state, tau0)
    va, vb = np.array([-0.4, 0.3, -1.5]), np.array([0.2, -0.1, -1.0])
    ext.set(ext.a, ext.b, va, vb)
    state.update(q, v)
    tau1 = np.zeros(robot.nv)
    sca.compute(state, tau1)
    pr, expect = state.pairs, np.zeros(robot.nv)
    for p in external_rows(robot):
        if pr.clearance[p] < D_START:
            w_b = (1 - pr.sb[p]) * va + pr.sb[p] * vb
            assert pr.clearance[p] < D_START - 0.01  # the damping ramp is complete
            expect += pr.Ja[p].T @ pr.normal[p] * (c_a * (pr.normal[p] @ w_b))
    assert np.abs(expect).max() > 1.0
    np.testing.assert_allclose(tau1 - tau0, expect, rtol=1e-10, atol=1e-10)


def test_per_pair_d_start_and_shape_are_used():
    """Two spheres at 0.35 m and 0.10 m clearance from the left forearm: the far one has
    d_start = 0.5 m and the exponential shape (its pair repels although beyond the task's 0.30 m,
    with h = k L exp((d1 - c) / L) below d1 = d_start / 3), the near one uses the task's linear
    shape; the controller computes the far pair's Jacobians (its cut-off is 0.5 m)."""
    probe = wbc.robots.load("justin")
    q = probe.neutral()
    far_p, _ = beside(probe, "left_fore", q, 0.35, 0.05, side=(0, 0, 1))
    near_p, _ = beside(probe, "left_upper", q, 0.10, 0.05, side=(0, 0, 1))
    far = wbc.External("far", far_p, far_p, 0.05, d_start=0.5, shape="exponential", stiffness=80.0)
    near = wbc.External("near", near_p, near_p, 0.05)
    robot = justin_with(far, near)
    ctrl = wbc.Controller(robot, [SkeletonAvoidance(robot, d_start=D_START, stiffness=200.0, max_force=1e4)])
    ctrl.compute(q, np.zeros(robot.nv), 0.0)
    sca, pr = ctrl.tasks[0], ctrl.state.pairs
    k_far = robot.skeleton.pairs.index(wbc.Pair("left_fore", "far"))
    k_near = robot.skeleton.pairs.index(wbc.Pair("left_upper", "near"))
    c_far, c_near = pr.clearance[k_far], pr.clearance[k_near]
    assert 0.30 < c_far < 0.5 and c_near < 0.30
    assert sca.active[k_far] and sca.active[k_near]
    assert ctrl.pair_config.jacobian_cutoff[k_far] == 0.5 and ctrl.pair_config.jacobian_cutoff[k_near] == D_START
    assert np.abs(pr.grad[k_far]).max() > 0
    np.testing.assert_allclose(sca.h[k_far], 80.0 * (0.5 - c_far), rtol=1e-12)  # linear part, c > d1
    np.testing.assert_allclose(sca.h[k_near], 200.0 * (D_START - c_near), rtol=1e-12)
    c = 0.1  # below the far pair's d1 = 0.5 / 3: the exponential part
    h = sca.pair_values(np.where(np.arange(len(pr.clearance)) == k_far, c, 1.0))[0][k_far]
    d1, L = 0.5 / 3, 0.5 - 0.5 / 3
    np.testing.assert_allclose(h, 80.0 * L * np.exp((d1 - c) / L), rtol=1e-12)


def test_custom_shape_with_an_external_d_start_needs_a_shape():
    robot, _, _ = obstacle_scene(d_start=0.5)
    h = lambda c: 100.0 * (D_START - c)  # noqa: E731
    U = lambda c: 50.0 * (D_START - c) ** 2  # noqa: E731
    with pytest.raises(ValueError, match=r"external 'ball' sets d_start = 0.5 but the avoidance's shape is custom"):
        SkeletonAvoidance(robot, d_start=D_START, shape=(h, U))
    robot, _, _ = obstacle_scene(shape="hyperbolic")
    with pytest.raises(ValueError, match=r"external 'ball': its shape 'hyperbolic' takes its stiffness in other units"):
        SkeletonAvoidance(robot, d_start=D_START)


def rows(robot, q, v, k1, a_obs=None):
    """The pair rows' l with k2 = margin = a_relax = 0 and a tiny band: l = -drift - k1 cdot; the
    obstacles' acceleration bounds a_obs (pairs,), default 0."""
    state = wbc.State(robot)
    state.update(q, v)
    pr, sk = state.pairs.copy(), robot.skeleton
    P, nv, ev = len(sk.pairs), robot.nv, state.evaluator
    G, l, u = np.zeros((P, nv + 1)), np.zeros(P), np.zeros(P)
    active = np.zeros(P, dtype=np.bool_)
    a_obs = np.zeros(P) if a_obs is None else a_obs
    ja, jb = sk.joint[sk.pair_index[:, 0]].copy(), sk.joint[sk.pair_index[:, 1]].copy()
    pair_constraint.pair_rows(ev.ends, ev.points, ev.scalars, pr.grad, ev.pair_index, ja, jb, state.placements,
                              *state.body_motions,
                              robot.model.gravity.linear.copy(), state.v, sk.velocity, a_obs, k1, 0.0, np.zeros(P),
                              np.full(P, D_START), np.full(P, 1e-9), 0.0, G, l, u, nv, np.arange(P), active,
                              np.zeros((4, 3, 3)))
    return pr, l, active


@pytest.mark.parametrize("seed", range(3))
def test_barrier_rate_and_acceleration_include_the_obstacle_motion(seed):
    """Robot moving (q + v t + qdd t^2 / 2) and a capsule moving at constant end-point velocities:
    the rows' c-dot and grad . qdd + drift (obstacle acceleration bound 0) against central
    differences of the clearance of the external pairs."""
    rng = np.random.default_rng(seed)
    probe = wbc.robots.load("justin")
    q = probe.neutral()
    p, n = beside(probe, "left_fore", q, 0.06, 0.05, side=(0, 0, 1), at=0.4)
    a0, b0 = p, p + rng.normal(size=3) * 0.1
    va, vb = rng.normal(size=3) * 0.8, rng.normal(size=3) * 0.8
    ext = wbc.External("bar", a0, b0, 0.05, max_acceleration=0.0)
    robot = justin_with(ext)
    v, qdd = 0.4 * rng.normal(size=robot.nv), 1.5 * rng.normal(size=robot.nv)
    ext.set(a0, b0, va, vb)
    pr, l0, active = rows(robot, q, v, 0.0)
    _, l1, _ = rows(robot, q, v, 1.0)
    ext_rows = external_rows(robot)
    sel = ext_rows[active[ext_rows]]
    drift, cdot = -l0[sel], l0[sel] - l1[sel]
    assert len(sel) >= 2

    def clearance(t):
        ext.set(a0 + va * t, b0 + vb * t, va, vb)
        return PairEvaluator(robot).evaluate(q + v * t + 0.5 * qdd * t * t).clearance

    c1, c2 = in_time(clearance, H)
    assert np.abs(cdot).max() > 0.1
    np.testing.assert_allclose(cdot, c1[sel], rtol=0, atol=1e-6)
    np.testing.assert_allclose((pr.grad @ qdd)[sel] + drift, c2[sel], rtol=0, atol=2e-4)


def test_barrier_bounds_the_obstacle_acceleration():
    """max_acceleration enters the drift at its worst: the row's bound rises by exactly that much."""
    robot, ext, _ = obstacle_scene(gap=0.05, max_acceleration=7.5)
    ext.set(ext.a, ext.b, (0.0, 0.0, -0.5), (0.0, 0.0, -0.5))
    k = external_rows(robot)
    barriers = PairBarriers(robot, PairConfig.from_distances(len(robot.skeleton.pairs), [D_START]))
    np.testing.assert_array_equal(barriers.a_obstacle[k], 7.5)
    np.testing.assert_array_equal(np.delete(barriers.a_obstacle, k), 0.0)
    q, v = robot.neutral(), np.zeros(robot.nv)
    _, l_bound, active = rows(robot, q, v, 0.0, barriers.a_obstacle)
    _, l_free, _ = rows(robot, q, v, 0.0)
    sel = k[active[k]]
    assert len(sel)
    np.testing.assert_allclose(l_bound[sel] - l_free[sel], 7.5, rtol=0, atol=1e-12)


def test_coal_agrees_with_the_analytic_kernel_on_moving_externals():
    robot, ext, _ = obstacle_scene(gap=0.05)
    analytic, coal = PairEvaluator(robot), PairEvaluator(robot, backend="coal")
    rng = np.random.default_rng(3)
    k = external_rows(robot)
    for _ in range(5):
        a = ext.a + 0.05 * rng.normal(size=3)
        ext.set(a, a + 0.2 * rng.normal(size=3), (0, 0, 0), (0, 0, 0))
        q = robot.neutral() + 0.1 * rng.normal(size=robot.nv)
        ra, rc = analytic.evaluate(q), coal.evaluate(q)
        np.testing.assert_allclose(rc.clearance[k], ra.clearance[k], rtol=0, atol=1e-6)
        np.testing.assert_allclose(rc.grad[k], ra.grad[k], rtol=0, atol=1e-5)


def approach(mode, speed=1.5):
    """Justin holding its neutral posture; a 0.06 m sphere flies at `speed` (m/s) towards the middle
    of its right forearm from 0.6 m away and stops where it would overlap the forearm by 0.02 m."""
    probe = wbc.robots.load("justin")
    radius = 0.06
    target, n = beside(probe, "right_fore", probe.neutral(), -0.02, radius, side=(0, 0, 1))
    start = target + 0.6 * n
    ext = wbc.External("ball", start, start, radius, max_acceleration=20.0)
    robot = justin_with(ext)
    ctrl = wbc.scenarios.justin_stack(robot, mode)
    log = wbc.Simulator(robot, ctrl, dt=1e-3).run(1.5, motion=flight(ext, start, target, speed), progress=False)
    return log, robot


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_an_obstacle_approaching_at_1_5_m_s_is_met_without_contact(mode):
    log, robot = approach(mode)
    ext = external_rows(robot)
    clearance = log.clearance[:, ext]
    assert clearance.min() > 0.0, f"{mode}: contact with the obstacle, clearance {clearance.min():.4f} m"
    assert np.all(np.isfinite(log.tau))
    # the forearm had to move: where the sphere stops it overlaps the forearm's neutral place by 0.02 m
    moved = np.abs(log.q[-1] - robot.neutral()).max()
    assert moved > 0.02, f"{mode}: the arm moved {moved:.3f} rad at most"


def test_a_pair_row_budget_keeps_the_closest_pairs_and_the_same_torque():
    """QPSettings.pair_rows = K: K barrier rows, filled with the K pairs of smallest clearance
    within d_start; while at most K pairs are active the torque is the one with a row per pair."""
    probe = wbc.robots.load("justin")
    balls = []
    for k, (name, gap) in enumerate([("left_fore", 0.04), ("right_fore", 0.06), ("left_upper", 0.12)]):
        p, _ = beside(probe, name, probe.neutral(), gap, 0.05, side=(0, 0, 1))
        balls.append(wbc.External(f"ball{k}", p, p, 0.05))
    torques, ctrls = [], []
    for K in (None, 40, 4):
        robot = justin_with(*[wbc.External(b.name, b.a, b.b, b.radius) for b in balls])
        tasks = wbc.scenarios.justin_stack(robot, "qp").tasks
        ctrl = wbc.Controller(robot, tasks, mode="qp", qp_settings=wbc.qp.QPSettings(pair_rows=K))
        q, v = robot.neutral(), np.zeros(robot.nv)
        v[3] = 0.8  # moving, so that the barriers bind
        torques.append(ctrl.compute(q, v, 0.0))
        ctrls.append(ctrl)
    full, forty, four = ctrls
    assert full.qp.pairs.rows == len(full.robot.skeleton.pairs) and forty.qp.pairs.rows == 40
    assert four.qp.pairs.rows == 4
    c = full.state.pairs.clearance
    within = np.flatnonzero(c < full.qp.pairs.d_start)
    assert 4 < len(within) <= 40
    np.testing.assert_allclose(torques[1], torques[0], rtol=0, atol=1e-6)
    chosen = four.qp.pairs.chosen
    np.testing.assert_array_equal(np.sort(chosen), np.sort(within[np.argsort(c[within])[:4]]))
    np.testing.assert_array_equal(np.flatnonzero(four.qp.pairs.active), np.sort(chosen))


@numba.njit
def _quadratic(c, k, d_start, d1):
    x = d_start - c
    return k * x * x, k * x * x * x / 3.0, 2.0 * k * x


def test_an_external_takes_a_registered_compiled_shape_and_its_units():
    """An External with a user's shape from wbc.collision.shapes: its pair's h in the kernel is the
    shape's (k (d_start - c)^2); without its own stiffness (N/m^2 against the task's N/m) it is refused."""
    if "test_ext_quadratic" not in registry.names():
        registry.register("test_ext_quadratic", _quadratic, "N/m^2")
    robot, ext, _ = obstacle_scene(shape="test_ext_quadratic", stiffness=3000.0)
    ctrl = wbc.Controller(robot, [SkeletonAvoidance(robot, d_start=D_START, stiffness=200.0, max_force=1e4)])
    q = robot.neutral()
    ctrl.compute(q, np.zeros(robot.nv), 0.0)
    sca, k = ctrl.tasks[0], external_rows(robot)
    c = ctrl.state.pairs.clearance[k]
    assert sca.active[k].any()
    np.testing.assert_allclose(sca.h[k], np.where(c < D_START, 3000.0 * (D_START - c) ** 2, 0.0), rtol=1e-12)
    robot, _, _ = obstacle_scene(shape="test_ext_quadratic")
    with pytest.raises(ValueError, match=r"its shape 'test_ext_quadratic' takes its stiffness in other units "
                                         r"\(N/m\^2\) than the avoidance's 'linear' \(N/m\)"):
        SkeletonAvoidance(robot, d_start=D_START)
