"""The velocity (IK) mode, :mod:`wbc.kinematic`, checked independently: each task's error and
Jacobian against central differences along random directions (de/dt = -A v), the skeleton's pair
gradients against central differences of the clearances, the velocity-damper rows and the summed
repulsive velocity against their formulas computed here, the joint-limit box, the controller (sum
and QP agree without avoidance, one step of a gain-1 task closes its error to first order, the QP's
damper rows hold, a failing QP falls back), bad inputs, and closed-loop runs where the right TCP's
target moves through the left arm."""

import numpy as np
import pinocchio as pin
import pytest
import wbc.robots
from fd import directional
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wbc.collision.config import PairConfig
from wbc.kinematic import (
    FrameTask,
    KinematicController,
    KinematicState,
    PostureTask,
    RelativeFrameTask,
    SkeletonDamper,
    SkeletonRepulsion,
    VelocityLimits,
)
from wbc.qp.constraints import Constraint
from wbc.qp.solvers import Solver, SolverResult

H = 1e-5  # central-difference step (rad, m along a unit direction)
SEEDS = st.integers(0, 2**32 - 1)
FD = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# Justin with the right hand driven towards the left one (no avoidance): an asymmetric posture with
# arm-arm pairs at about 0.04, 0.07, 0.12 and 0.12 m and every other pair beyond 0.2 m
ARMS_CLOSE = np.array([0.256, 0.13, 0.063, 0.814, 0.551, -0.136, 1.67, -1.783, 0.61, 0.14, -0.907, 0.682, 0.064,
                       1.674, 1.785, 0.575, 0.0])


@pytest.fixture(scope="module")
def pr2():
    """A second robot, with continuous joints (nq = 19 > nv = 15: integrate/difference matter)."""
    return wbc.robots.load("pr2")


@pytest.fixture(scope="module")
def robots(justin, pr2):
    return {"justin": justin, "pr2": pr2}


def random_rotation(rng, max_angle):
    axis = rng.normal(size=3)
    return pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0.0, max_angle))


def random_pose(rng, near: pin.SE3, max_angle=2.5, spread=0.3):
    return pin.SE3(near.rotation @ random_rotation(rng, max_angle), near.translation + rng.uniform(-spread, spread, 3))


def errors(task, robot, q):
    s = KinematicState(robot)
    s.update(q)
    A, e = task.residual(s)
    return A.copy(), e.copy()


def check_task_jacobian(task, robot, q, rng, n_dirs=3):
    """(e(q (+) h dv) - e(q (+) -h dv)) / 2h == -A(q) dv for random unit directions dv."""
    A, e = errors(task, robot, q)
    assert np.all(np.isfinite(A)) and np.all(np.isfinite(e))
    for _ in range(n_dirs):
        dv = rng.normal(size=robot.nv)
        dv /= np.linalg.norm(dv)
        de = directional(lambda x: errors(task, robot, x)[1], robot, q, dv, H)
        np.testing.assert_allclose(de, -A @ dv, rtol=0, atol=1e-6 * max(1.0, np.abs(A @ dv).max()))
    return A, e


def frames(robot):
    return robot.arms["left"].tcp, robot.arms["right"].tcp


# --- 1. tasks: errors and Jacobians against central differences --------------------------------


@pytest.mark.parametrize("name", ["justin", "pr2"])
@FD
@given(seed=SEEDS)
def test_frame_task_jacobian(robots, name, seed):
    """Position and orientation rows of a FrameTask (target up to 2.5 rad away from the frame)."""
    robot, rng = robots[name], np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    s = KinematicState(robot)
    s.update(q)
    for frame in frames(robot):
        fs = s.frame(frame)
        target = random_pose(rng, pin.SE3(fs.R.copy(), fs.p.copy()))
        A, e = check_task_jacobian(FrameTask(robot, frame, target), robot, q, rng)
        np.testing.assert_allclose(e[:3], target.translation - fs.p, atol=1e-12)
        np.testing.assert_allclose(pin.exp3(e[3:]) @ fs.R, target.rotation, atol=1e-9)


@pytest.mark.parametrize("name", ["justin", "pr2"])
def test_frame_task_large_orientation_error(robots, name):
    """A target rotated by 2.5 rad (Jlog3 far from the identity): the orientation rows still match
    the central differences, and the error is the 2.5 rad rotation."""
    robot, rng = robots[name], np.random.default_rng(7)
    for _ in range(3):
        q = robot.random_configuration(rng)
        s = KinematicState(robot)
        s.update(q)
        fs = s.frame(frames(robot)[1])
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        target = pin.SE3(pin.exp3(2.5 * axis) @ fs.R, fs.p.copy())
        task = FrameTask(robot, frames(robot)[1], target, position_cost=0.0)
        A, e = check_task_jacobian(task, robot, q, rng, n_dirs=4)
        np.testing.assert_allclose(e[3:], 2.5 * axis, atol=1e-9)
        np.testing.assert_allclose(e[:3], 0.0, atol=1e-12)
        assert np.abs(A[3:] - s.frame(frames(robot)[1]).J[3:]).max() > 0.1  # Jlog3 is not the identity here


@pytest.mark.parametrize("name", ["justin", "pr2"])
@FD
@given(seed=SEEDS)
def test_relative_frame_task_jacobian(robots, name, seed):
    """The right TCP relative to the left one: random relative targets and the default one."""
    robot, rng = robots[name], np.random.default_rng(seed)
    left, right = frames(robot)
    q = robot.random_configuration(rng)
    default = RelativeFrameTask(robot, right, left)
    check_task_jacobian(default, robot, q, rng, n_dirs=2)
    target = random_pose(rng, default.target)
    A, e = check_task_jacobian(RelativeFrameTask(robot, right, left, target), robot, q, rng)
    s = KinematicState(robot)
    s.update(q)
    rel = pin.SE3(s.frame(left).R.copy(), s.frame(left).p.copy()).actInv(
        pin.SE3(s.frame(right).R.copy(), s.frame(right).p.copy()))
    np.testing.assert_allclose(e[:3], target.translation - rel.translation, atol=1e-12)
    np.testing.assert_allclose(pin.exp3(e[3:]) @ rel.rotation, target.rotation, atol=1e-9)


@pytest.mark.parametrize("name", ["justin", "pr2"])
@FD
@given(seed=SEEDS)
def test_posture_task_jacobian(robots, name, seed):
    robot, rng = robots[name], np.random.default_rng(seed)
    q, q_ref = robot.random_configuration(rng), robot.random_configuration(rng)
    A, e = check_task_jacobian(PostureTask(robot, q_ref), robot, q, rng)
    np.testing.assert_allclose(robot.integrate(q, e), q_ref, atol=1e-12)
    np.testing.assert_array_equal(A, np.eye(robot.nv))


@pytest.mark.parametrize("name", ["justin", "pr2"])
@FD
@given(seed=SEEDS)
def test_pair_gradients_are_the_clearance_derivatives(robots, name, seed):
    """state.pairs.grad dv == the central difference of the clearances (the rows the damper and the
    repulsion use)."""
    robot, rng = robots[name], np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    s = KinematicState(robot)
    s.update(q)
    G, c = s.pairs.grad.copy(), s.pairs.clearance.copy()
    assert np.all(np.isfinite(G)) and np.all(np.isfinite(c))
    dv = rng.normal(size=robot.nv)
    dv /= np.linalg.norm(dv)

    def clearance(x):
        s.update(x)
        return s.pairs.clearance.copy()

    np.testing.assert_allclose(directional(clearance, robot, q, dv, H), G @ dv, rtol=0, atol=1e-5)


# --- 2./3. the skeleton: damper rows and repulsive velocity ------------------------------------


def close_state(justin, q=ARMS_CLOSE):
    s = KinematicState(justin)
    s.update(q)
    return s


@pytest.mark.parametrize("max_rows", [None, 4, 2, 1, 0])
@FD
@given(seed=SEEDS)
def test_damper_rows(justin, max_rows, seed):
    """G == grad of the chosen pairs, l == -xi (c - d_s) / (d_i - d_s); the other rows empty with
    l = -1e20; max_rows keeps the K smallest clearances within d_i."""
    rng = np.random.default_rng(seed)
    q = ARMS_CLOSE + rng.uniform(-0.02, 0.02, justin.nv)
    s = close_state(justin, q)
    d_i, d_s, xi = 0.15, 0.02, 0.5
    damper = SkeletonDamper(justin, d_influence=d_i, d_security=d_s, xi=xi, max_rows=max_rows)
    P = len(justin.skeleton.pairs)
    rows = P if max_rows is None else max_rows
    assert damper.rows == rows
    G, l = np.full((rows, justin.nv), np.nan), np.full(rows, np.nan)
    damper.fill(s, G, l)
    c = s.pairs.clearance
    within = np.flatnonzero(c < d_i)
    assert 3 <= len(within) <= 5  # several pairs inside d_i, most outside
    expected = within[np.argsort(c[within])][:rows]
    k = len(expected)
    chosen = damper.chosen[:k]
    assert sorted(chosen) == sorted(expected)
    np.testing.assert_array_equal(damper.chosen[k:], -1)
    np.testing.assert_array_equal(np.flatnonzero(damper.active), np.sort(expected))
    np.testing.assert_array_equal(G[:k], s.pairs.grad[chosen])
    np.testing.assert_allclose(l[:k], -xi * (c[chosen] - d_s) / (d_i - d_s), rtol=1e-14, atol=0)
    np.testing.assert_allclose(damper.bound(c[chosen]), l[:k], rtol=1e-14, atol=0)
    np.testing.assert_array_equal(G[k:], 0.0)
    np.testing.assert_array_equal(l[k:], -1e20)
    assert np.all(np.abs(G[:k]).sum(axis=1) > 0)  # the chosen pairs have their Jacobians


def test_damper_rows_fresh_buffers(justin):
    """fill empties the rows it does not use whatever the buffers held: a fresh damper, G of NaN
    and l already at -1e20 (e.g. np.full(rows, -1e20) as in the controller)."""
    s = close_state(justin)
    damper = SkeletonDamper(justin, d_influence=0.15)
    G, l = np.full((damper.rows, justin.nv), np.nan), np.full(damper.rows, -1e20)
    k = damper.fill(s, G, l)
    assert k == np.count_nonzero(s.pairs.clearance < 0.15)
    np.testing.assert_array_equal(G[:k], s.pairs.grad[damper.chosen[:k]])
    np.testing.assert_array_equal(G[k:], 0.0)


def test_damper_bound_endpoints(justin):
    damper = SkeletonDamper(justin, d_influence=0.1, d_security=0.02, xi=0.5)
    np.testing.assert_allclose(damper.bound([0.1, 0.02, 0.06, 0.0]), [-0.5, 0.0, -0.25, 0.125], atol=1e-15)


def test_damper_rows_empty_far_from_contact(justin):
    s = close_state(justin, justin.neutral())  # every pair beyond 0.2 m
    damper = SkeletonDamper(justin, d_influence=0.1)
    G, l = np.full((damper.rows, justin.nv), np.nan), np.full(damper.rows, np.nan)
    damper.fill(s, G, l)
    np.testing.assert_array_equal(G, 0.0)
    np.testing.assert_array_equal(l, -1e20)
    assert not damper.active.any() and np.all(damper.chosen == -1)


def repulsion_rate(shape, speed, d_start, c):
    """h(c): "linear" speed (d_start - c) / d_start, "hyperbolic" speed (d_start - c) / c (c >= 1 mm)."""
    return speed * (d_start - c) / (d_start if shape == "linear" else np.maximum(c, 1e-3))


@pytest.mark.parametrize("shape", ["linear", "hyperbolic"])
@FD
@given(seed=SEEDS, d_start=st.floats(0.05, 0.2), damping=st.floats(1e-3, 0.2))
def test_repulsion_velocity(justin, shape, seed, d_start, damping):
    """v_rep == G^T (G G^T + lambda^2 I)^-1 h over the pairs within d_start, checked here against
    the equivalent (G^T G + lambda^2 I)^-1 G^T h."""
    rng = np.random.default_rng(seed)
    s = close_state(justin, ARMS_CLOSE + rng.uniform(-0.02, 0.02, justin.nv))
    rep = SkeletonRepulsion(justin, d_start=d_start, speed=0.5, shape=shape, damping=damping)
    v = rep.velocity(s)
    c = s.pairs.clearance
    sel = c < d_start
    np.testing.assert_array_equal(rep.active, sel)
    if not sel.any():
        np.testing.assert_array_equal(v, 0.0)
        return
    G, h = s.pairs.grad[sel], repulsion_rate(shape, 0.5, d_start, c[sel])
    ref = np.linalg.solve(G.T @ G + damping**2 * np.eye(justin.nv), G.T @ h)
    np.testing.assert_allclose(v, ref, rtol=1e-8, atol=1e-10)
    assert h @ (G @ v) > 0  # G v = M (M + lambda^2 I)^-1 h with M = G G^T >= 0: the clearances grow on the whole


def test_repulsion_zero_without_close_pairs(justin):
    s = close_state(justin, justin.neutral())
    assert s.pairs.clearance.min() > 0.2
    rep = SkeletonRepulsion(justin, d_start=0.1)
    v = rep.velocity(s)
    assert v.shape == (justin.nv,)
    np.testing.assert_array_equal(v, 0.0)
    assert not rep.active.any()


# --- 4. joint limits ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["justin", "pr2"])
@settings(max_examples=30, deadline=None)
@given(seed=SEEDS, dt=st.floats(1e-4, 0.1), gain=st.floats(0.01, 1.0), scale=st.floats(0.1, 3.0))
def test_velocity_limits_box(robots, name, seed, dt, gain, scale):
    robot, rng = robots[name], np.random.default_rng(seed)
    lim = VelocityLimits(robot, gain=gain, velocity_scale=scale)
    m = robot.limited
    qi = robot.q_index_of_v
    np.testing.assert_allclose(lim.v_max[np.isfinite(robot.speed_limit)],
                               scale * robot.speed_limit[np.isfinite(robot.speed_limit)])
    q = robot.random_configuration(rng)
    lb, ub = (b.copy() for b in lim.bounds(q, dt))
    assert np.all(-lim.v_max <= lb) and np.all(lb <= ub) and np.all(ub <= lim.v_max)
    tol = 1e-12 * (1 + np.abs(robot.upper_v[m]))
    assert np.all(q[qi[m]] + ub[m] * dt <= robot.upper_v[m] + tol)
    assert np.all(q[qi[m]] + lb[m] * dt >= robot.lower_v[m] - tol)
    # beyond a limit: the bound moves the joint back
    j = rng.choice(np.flatnonzero(m))
    for side in (+1, -1):
        qb = q.copy()
        past = rng.uniform(1e-6, 0.5)
        qb[qi[j]] = robot.upper_v[j] + past if side > 0 else robot.lower_v[j] - past
        lb, ub = lim.bounds(qb, dt)
        assert np.all(lb <= ub) and np.all(-lim.v_max <= lb) and np.all(ub <= lim.v_max)
        if side > 0:
            assert ub[j] < 0
        else:
            assert lb[j] > 0


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_unreachable_target_never_leaves_the_joint_limits(justin, mode):
    """A right TCP target 3 m away for 1000 ticks (with the skeleton's avoidance): q stays within
    [lower, upper] at every tick while joints run into their limits."""
    s = close_state(justin, justin.neutral())
    fs = s.frame("right_tcp")
    target = pin.SE3(fs.R.copy(), fs.p + np.array([3.0, -2.0, 1.0]))
    avoidance = SkeletonRepulsion(justin) if mode == "sum" else SkeletonDamper(justin)
    ctrl = KinematicController(justin, [FrameTask(justin, "right_tcp", target)], avoidance, dt=1e-3)
    q = justin.neutral()
    closest = np.inf
    for _ in range(1000):
        q = ctrl.step(q)
        assert np.all(q >= justin.lower) and np.all(q <= justin.upper)
        closest = min(closest, np.min(np.minimum(q - justin.lower, justin.upper - q)))
    assert closest < 1e-3  # some joint did run into its limit


# --- 5. the controller ---------------------------------------------------------------------------


def small_tasks(robot, q, rng, gain=0.01):
    """Tasks with small errors at q (the box does not bind): both TCPs 2 mm / 5 mrad off, a posture
    0.01 rad off."""
    s = close_state(robot, q)
    tasks = []
    for frame in frames(robot):
        fs = s.frame(frame)
        target = pin.SE3(random_rotation(rng, 0.005) @ fs.R, fs.p + rng.uniform(-2e-3, 2e-3, 3))
        tasks.append(FrameTask(robot, frame, target, gain=gain))
    tasks.append(PostureTask(robot, robot.integrate(q, rng.uniform(-0.01, 0.01, robot.nv)), gain=gain))
    return tasks


@pytest.mark.parametrize("name", ["justin", "pr2"])
@FD
@given(seed=SEEDS)
def test_sum_and_qp_agree_without_avoidance(robots, name, seed):
    robot, rng = robots[name], np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    tasks = small_tasks(robot, q, rng)
    def limits():  # PR2's torso lift runs at 13 mm/s: a wider box, so that it does not bind
        return VelocityLimits(robot, velocity_scale=10.0)

    v_sum = KinematicController(robot, tasks, None, mode="sum", limits=limits()).compute(q)
    qp = KinematicController(robot, tasks, None, mode="qp", limits=limits())
    v_qp = qp.compute(q)
    lb, ub = qp.limits.bounds(q, qp.dt)
    if not np.all((lb < v_sum) & (v_sum < ub)):  # a joint next to its limit (rare): the box binds, not this property
        return
    assert qp.diagnostics.fallback is None and qp.diagnostics.slack == 0.0
    np.testing.assert_allclose(v_qp, v_sum, rtol=0, atol=1e-6)
    assert np.abs(v_sum).max() > 1e-3


@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("name", ["justin", "pr2"])
@settings(max_examples=10, deadline=None)
@given(seed=SEEDS)
def test_one_gain_one_step_closes_the_error(robots, name, mode, seed):
    """A single FrameTask of gain 1, nothing else (damping 1e-9): one step moves the frame by its
    error up to second order."""
    robot, rng = robots[name], np.random.default_rng(seed)
    q = robot.random_configuration(rng)
    frame = frames(robot)[1]
    s = close_state(robot, q)
    fs = s.frame(frame)
    target = pin.SE3(random_rotation(rng, 0.01) @ fs.R, fs.p + rng.uniform(-1e-3, 1e-3, 3))
    task = FrameTask(robot, frame, target, gain=1.0)
    ctrl = KinematicController(robot, [task], None, mode=mode, damping=1e-9,
                               limits=VelocityLimits(robot, gain=1.0, velocity_scale=1e3))
    _, e0 = errors(task, robot, q)
    q1 = ctrl.step(q)
    np.testing.assert_allclose(q1, robot.integrate(q, ctrl.v * ctrl.dt), atol=1e-15)
    lb, ub = ctrl.limits.bounds(q, ctrl.dt)
    if np.any((ctrl.v <= lb) | (ctrl.v >= ub)):  # a joint at its limit (rare): not this property
        return
    A, _ = errors(task, robot, q)
    np.testing.assert_allclose(A @ ctrl.v * ctrl.dt, e0, rtol=0, atol=1e-5 * np.linalg.norm(e0))  # linearised: all of e
    if np.linalg.svd(A, compute_uv=False)[-1] < 0.05:  # near a singularity the second order is not small
        return
    _, e1 = errors(task, robot, q1)
    assert np.linalg.norm(e1) < 0.1 * np.linalg.norm(e0)  # what is left is second order (a few % near singularities)


def pushing_tasks(justin, gain=1.0):
    """Each TCP's target at the other TCP: the arms pushed into each other."""
    s = close_state(justin)
    left, right = s.frame("left_tcp"), s.frame("right_tcp")
    return [FrameTask(justin, "right_tcp", pin.SE3(right.R.copy(), left.p.copy()), orientation_cost=0.1, gain=gain),
            FrameTask(justin, "left_tcp", pin.SE3(left.R.copy(), right.p.copy()), orientation_cost=0.1, gain=gain),
            PostureTask(justin, gain=gain)]


@pytest.mark.parametrize("gain", [1.0, 0.05, 0.002])
def test_qp_damper_rows_hold(justin, gain):
    """grad . v >= bound(c) - slack for the chosen pairs, while the least-squares velocity alone
    breaks at least one row."""
    damper = SkeletonDamper(justin, d_influence=0.15, d_security=0.02, xi=0.5)
    tasks = pushing_tasks(justin, gain)
    ctrl = KinematicController(justin, tasks, damper)
    v = ctrl.compute(ARMS_CLOSE)
    d = ctrl.diagnostics
    assert d.fallback is None, d.status
    chosen = damper.chosen[damper.chosen >= 0]
    assert d.rows == len(chosen) >= 3
    grad, c = ctrl.state.pairs.grad[chosen], ctrl.state.pairs.clearance[chosen]
    bound = damper.bound(c)
    assert d.slack >= 0.0
    assert np.all(grad @ v >= bound - d.slack - 1e-6)
    v_ls = KinematicController(justin, tasks, None, mode="sum").compute(ARMS_CLOSE)
    assert np.any(grad @ v_ls < bound - 1e-3)
    assert d.min_clearance == pytest.approx(ctrl.state.pairs.clearance.min())


class Plane(Constraint):
    """The TCP on the side n . p >= h of a plane (n a unit vector, h in m): one hard row over v,
    n^T J v >= gain (h - n . p) / dt, so that the TCP approaches the plane geometrically."""

    name = "tcp_plane"
    rows = 1

    def __init__(self, frame: str, n, h: float, dt: float = 1e-3, gain: float = 0.5):
        self.frame, self.n, self.h, self.scale = frame, np.asarray(n, dtype=float), h, gain / dt

    def fill(self, state, ctx, G, l, u):
        fs = state.frame(self.frame)
        G[0, : ctx.nv] = self.n @ fs.J[:3]
        l[0], u[0] = self.scale * (self.h - self.n @ fs.p), np.inf


def test_a_user_constraint_is_kept_and_is_daqps_optimum(justin):
    """The right TCP's target 0.2 m beyond a plane 0.05 m away, with the skeleton's damper: over
    600 ticks the TCP stays on its side (to 1e-4 m, the linearisation) and comes to rest against
    it; on every 50th tick the velocity equals DAQP's optimum of the same problem (a controller
    with DAQP alone, no active-set guess). The row is the QP's second block, after the damper's;
    the plane owns no slack. Without the row the TCP crosses the plane by more than 0.1 m."""
    q = justin.neutral()
    p0 = close_state(justin, q).frame("right_tcp").p.copy()
    n, h = np.array([0.0, -1.0, 0.0]), -(p0[1] + 0.05)  # y <= p0_y + 0.05
    target = pin.SE3(close_state(justin, q).frame("right_tcp").R.copy(), p0 + [0.0, 0.2, 0.0])
    tasks = [FrameTask(justin, "right_tcp", target, gain=0.1), PostureTask(justin, gain=0.01)]
    damper = SkeletonDamper(justin)
    plane = Plane("right_tcp", n, h)
    ctrl = KinematicController(justin, tasks, damper, constraints=[plane])
    ref = KinematicController(justin, tasks, damper, constraints=[plane], solver="daqp", rescue=None, active_set=False)
    assert ctrl.row_slices["tcp_plane"] == slice(damper.rows, damper.rows + 1)
    assert ctrl.slack_columns == {"skeleton_damper": slice(justin.nv, justin.nv + 1)}
    side, bound = [], 0
    for k in range(600):
        v = ctrl.compute(q)
        assert ctrl.diagnostics.fallback is None
        side.append(n @ ctrl.state.frame("right_tcp").p - h)
        if ctrl.diagnostics.status != "unconstrained":
            bound += 1
            if k % 50 == 0:
                v_ref = ref.compute(q)
                assert ref.diagnostics.status == "solved" and ref.diagnostics.fallback is None
                np.testing.assert_allclose(v, v_ref, rtol=0, atol=1e-7 * max(1.0, np.abs(v).max()))
        q = justin.integrate(q, v * ctrl.dt)
    assert bound > 100 and min(side) > -1e-4 and side[-1] < 1e-3  # kept, and reached
    free, q = KinematicController(justin, tasks, damper), justin.neutral()
    for _ in range(600):
        q = free.step(q)
    assert n @ free.state.frame("right_tcp").p - h < -0.1  # without the row the TCP crosses the plane


def test_constraints_need_the_qp(justin):
    with pytest.raises(ValueError, match="constraints need mode 'qp'"):
        KinematicController(justin, pushing_tasks(justin), SkeletonRepulsion(justin), constraints=[Plane("right_tcp",
                            [0.0, 1.0, 0.0], 0.0)])
    with pytest.raises(ValueError, match=r"constraints\[0\] must be a wbc\.qp\.constraints\.Constraint"):
        KinematicController(justin, pushing_tasks(justin), constraints=[object()])


class FailingSolver(Solver):
    """A wbc.qp.solvers.Solver whose every solve fails as an exception inside a solver does."""

    name = "failing"

    def solve(self, key, H, g, C, l, u, lb, ub) -> SolverResult:
        return SolverResult(None, "error: RuntimeError: solver exploded", 0)


@pytest.mark.parametrize("warm", [False, True])
def test_failing_qp_falls_back(justin, warm):
    """The QP solver and its rescue both fail: the clipped least-squares velocity, with the
    fallback recorded; with the solvers back the next tick solves again. (Without the active-set
    guesses, which would answer these ticks without a solver.)"""
    damper = SkeletonDamper(justin, d_influence=0.15)
    tasks = pushing_tasks(justin)
    ctrl = KinematicController(justin, tasks, damper, active_set=False)
    if warm:
        ctrl.compute(ARMS_CLOSE)
        assert ctrl.diagnostics.fallback is None
    real = ctrl.solver, ctrl.rescue
    ctrl.solver = ctrl.rescue = FailingSolver()
    v = ctrl.compute(ARMS_CLOSE)
    d = ctrl.diagnostics
    assert d.fallback is not None and "RuntimeError" in d.status and d.slack == 0.0
    expected = KinematicController(justin, tasks, None, mode="sum").compute(ARMS_CLOSE)  # clipped least squares
    np.testing.assert_allclose(v, expected, rtol=0, atol=1e-12)
    ctrl.solver, ctrl.rescue = real  # the solvers back: the next tick solves again
    ctrl.compute(ARMS_CLOSE)
    assert ctrl.diagnostics.fallback is None and ctrl.diagnostics.status.startswith("PROXQP_SOLVED")


def test_a_proxqp_failure_goes_to_the_rescue_solver(justin):
    ctrl = KinematicController(justin, pushing_tasks(justin), SkeletonDamper(justin, d_influence=0.15),
                               active_set=False)
    ctrl.solver = FailingSolver()
    ctrl.compute(ARMS_CLOSE)
    d = ctrl.diagnostics
    assert d.fallback is None and d.status.endswith("daqp: solved")


# --- 6. bad inputs -------------------------------------------------------------------------------


def test_bad_inputs(justin):
    other = wbc.robots.load("justin")
    task = FrameTask(justin, "right_tcp")
    cases = [
        (lambda: KinematicController(justin, task), "tasks"),
        (lambda: KinematicController(justin, 3), "tasks"),
        (lambda: KinematicController(justin, [task, "posture"]), r"tasks\[1\]"),
        (lambda: KinematicController(justin, [FrameTask(other, "right_tcp")]), r"tasks\[0\].*another robot"),
        (lambda: KinematicController(justin, [task], avoidance="skeleton"), "avoidance"),
        (lambda: KinematicController(justin, [task], avoidance=SkeletonDamper(other)), "avoidance"),
        (lambda: KinematicController(justin, [task], SkeletonDamper(justin), mode="sum"), "mode 'sum'"),
        (lambda: KinematicController(justin, [task], SkeletonRepulsion(justin), mode="qp"), "mode 'qp'"),
        (lambda: KinematicController(justin, [task], mode="fast"), "mode"),
        (lambda: KinematicController(justin, [task], dt=0.0), "dt"),
        (lambda: KinematicController(justin, [task], dt=-1e-3), "dt"),
        (lambda: KinematicController(justin, [task], dt=np.nan), "dt"),
        (lambda: KinematicController(justin, [task], damping=0.0), "damping"),
        (lambda: KinematicController(justin, [task], limits="box"), "limits"),
        (lambda: KinematicController(justin, [task], slack_weight=-1.0), "slack_weight"),
        (lambda: KinematicController(justin, [task], max_iter=0), "max_iter"),
        (lambda: KinematicController(justin, [task], active_set="yes"), "active_set"),
        (lambda: KinematicController("justin", [task]), "robot"),
        (lambda: FrameTask(justin, "right_tcp", gain=0.0), "gain"),
        (lambda: FrameTask(justin, "right_tcp", gain=1.5), "gain"),
        (lambda: RelativeFrameTask(justin, "right_tcp", "left_tcp", gain=2.0), "gain"),
        (lambda: PostureTask(justin, gain=0.0), "gain"),
        (lambda: FrameTask(justin, "no_such_frame"), "frame"),
        (lambda: RelativeFrameTask(justin, "right_tcp", "no_such_root"), "frame"),
        (lambda: FrameTask(justin, "right_tcp", target=np.eye(4)), "target"),
        (lambda: task.set_target((0.0, 0.0, 1.0)), "target"),
        (lambda: RelativeFrameTask(justin, "right_tcp", "left_tcp", target="x"), "target"),
        (lambda: FrameTask(justin, "right_tcp", position_cost=-1.0), "position_cost"),
        (lambda: FrameTask(justin, "right_tcp", orientation_cost=-0.1), "orientation_cost"),
        (lambda: RelativeFrameTask(justin, "right_tcp", "left_tcp", position_cost=-1.0), "position_cost"),
        (lambda: PostureTask(justin, cost=-1e-2), "cost"),
        (lambda: PostureTask(justin, q_ref=np.zeros(3)), "q_ref"),
        (lambda: SkeletonDamper(justin, d_influence=0.1, d_security=0.1), "d_security"),
        (lambda: SkeletonDamper(justin, d_influence=0.1, d_security=0.2), "d_security"),
        (lambda: SkeletonDamper(justin, d_security=-0.01), "d_security"),
        (lambda: SkeletonDamper(justin, d_influence=0.0), "d_influence"),
        (lambda: SkeletonDamper(justin, xi=0.0), "xi"),
        (lambda: SkeletonDamper(justin, max_rows=-1), "max_rows"),
        (lambda: SkeletonRepulsion(justin, d_start=0.0), "d_start"),
        (lambda: SkeletonRepulsion(justin, speed=-1.0), "speed"),
        (lambda: SkeletonRepulsion(justin, damping=0.0), "damping"),
        (lambda: VelocityLimits(justin, gain=1.5), "gain"),
        (lambda: VelocityLimits(justin, velocity_scale=0.0), "velocity_scale"),
    ]
    for make, match in cases:
        with pytest.raises(ValueError, match=match):
            make()


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_bad_configurations(justin, mode):
    ctrl = KinematicController(justin, [FrameTask(justin, "right_tcp")], mode=mode)
    q = justin.neutral()
    for bad in (q[:-1], np.append(q, 0.0), np.zeros((justin.nq, 1)), np.where(np.arange(justin.nq) == 3, np.nan, q),
                np.full(justin.nq, np.inf)):
        with pytest.raises(ValueError, match="q"):
            ctrl.compute(bad)
        with pytest.raises(ValueError, match="q"):
            ctrl.step(bad)
    assert np.all(np.isfinite(ctrl.compute(q)))  # still usable


# --- 7. closed loop: the right TCP's target moves through the left arm -------------------------

MINIMA = {}


def through_the_left_arm(justin, avoidance, mode, gain, ticks=2000, dt=1e-3):
    """Kinematic integration: the right TCP's target moves linearly from the right TCP to 0.15 m past
    the left TCP in 1 s, then holds; the left TCP holds its pose, a posture task fills the null
    space. Returns the smallest clearance over the run (every tick's configuration) and the
    diagnostics' worst figures."""
    q = justin.neutral()
    s = close_state(justin, q)
    right, left = s.frame("right_tcp"), s.frame("left_tcp")
    start, R = right.p.copy(), right.R.copy()
    d = left.p - start
    goal = left.p + 0.15 * d / np.linalg.norm(d)
    reach = FrameTask(justin, "right_tcp", pin.SE3(R, start), gain=gain)
    hold = FrameTask(justin, "left_tcp", gain=gain)
    ctrl = KinematicController(justin, [reach, hold, PostureTask(justin, gain=gain)], avoidance, dt=dt, mode=mode)
    worst, fallbacks, slack = np.inf, 0, 0.0
    for k in range(ticks):
        reach.set_target(pin.SE3(R, start + min(1.0, k * dt) * (goal - start)))
        q = ctrl.step(q)
        worst = min(worst, ctrl.diagnostics.min_clearance)
        fallbacks += ctrl.diagnostics.fallback is not None
        slack = max(slack, ctrl.diagnostics.slack)
        assert np.all(q >= justin.lower) and np.all(q <= justin.upper)
    s.update(q)
    worst = min(worst, s.pairs.clearance.min())
    return worst, fallbacks, slack, np.linalg.norm(s.frame("right_tcp").p - goal)


@pytest.mark.parametrize("gain", [1.0, 0.02])
def test_closed_loop_qp_damper(justin, gain):
    worst, fallbacks, slack, _ = through_the_left_arm(
        justin, SkeletonDamper(justin, d_influence=0.10, d_security=0.02, xi=0.5), "qp", gain)
    MINIMA[("qp", gain)] = worst
    print(f"qp, SkeletonDamper(0.10, 0.02, 0.5), task gain {gain}: min clearance {worst:.4f} m, "
          f"fallbacks {fallbacks}, max slack {slack:.3g} m/s")
    assert fallbacks == 0
    assert worst >= 0.015


@pytest.mark.parametrize("shape, gain", [("hyperbolic", 0.02), ("linear", 0.002)])
def test_closed_loop_sum_repulsion(justin, shape, gain):
    """The summed repulsion is added to the tasks' velocity, then clipped to the box: the tasks must
    ask less than the repulsion along the pairs. Measured when this test was written: the
    hyperbolic shape (the default) keeps the arms apart for task gains <= 0.05 (time constant dt /
    gain >= 20 ms), the linear one (at most 0.5 m/s at contact) only for about 0.002; with gain 1
    (the tasks ask gain e / dt, tens of m/s) both interpenetrate (min clearance -0.08 m hyperbolic,
    -0.15 m linear)."""
    worst, _, _, _ = through_the_left_arm(
        justin, SkeletonRepulsion(justin, d_start=0.10, speed=0.5, shape=shape), "sum", gain)
    MINIMA[("sum", shape, gain)] = worst
    print(f"sum, SkeletonRepulsion(0.10, 0.5, {shape}), task gain {gain}: min clearance {worst:.4f} m")
    assert worst > 0.0


def test_closed_loop_without_avoidance_collides(justin):
    """The scenario is not trivially safe: without avoidance the arms interpenetrate."""
    worst, _, _, err = through_the_left_arm(justin, None, "qp", 0.02)
    print(f"no avoidance, task gain 0.02: min clearance {worst:.4f} m")
    assert worst < 0.0


def test_a_pair_resting_inside_d_security_is_not_pushed_apart_at_rest():
    """The dual Panda's wrist links rest 12 mm apart, inside the damper's 20 mm d_security: their
    rows keep half the neutral clearance as d_s (a KinematicState of its own at neutral), so at rest
    no row asks a pair to separate (l <= 0); every other pair keeps 20 mm."""
    robot = wbc.robots.load("dual_panda")
    damper = SkeletonDamper(robot, d_influence=0.10, d_security=0.02, max_rows=None)
    s = KinematicState(robot, pairs=PairConfig.from_distances(len(robot.skeleton.pairs), [damper.pair_d_start]))
    s.update(robot.neutral())
    c = s.pairs.clearance
    np.testing.assert_allclose(damper.pair_security, np.minimum(0.02, 0.5 * c), rtol=1e-12)
    assert np.sum(damper.pair_security < 0.02) >= 2
    G, l = np.zeros((damper.rows, robot.nv)), np.zeros(damper.rows)
    k = damper.fill(s, G, l)
    assert k >= 2 and np.all(l[:k] <= 0.0)
    np.testing.assert_allclose(l[:k], damper.bound(c[damper.chosen[:k]], 0.10, damper.pair_security[damper.chosen[:k]]),
                               rtol=1e-14)
