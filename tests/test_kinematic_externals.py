"""External capsules in the velocity mode (wbc.kinematic): the clearance rate a moving obstacle
makes against central differences of the clearance with the obstacle moved, the damper rows and the
summed repulsion against their formulas with that rate and the externals' own d_start, bad input,
and closed-loop runs where a sphere flies at 1.5 m/s into a forearm of a robot holding its pose."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from obstacles import beside, flight

import wbc
from wbc.collision.config import PairConfig
from wbc.kinematic import KinematicState, SkeletonDamper, SkeletonRepulsion
from wbc.kinematic import scenarios as ik

H = 1e-5  # central-difference step (s)
FD = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def rod_scene(gap, **kw):
    """Justin and a 0.2 m rod of radius 0.04 m at `gap` above its left forearm's middle, along
    the world y axis; returns the robot, the external, its end points and the pairs with it."""
    robot = wbc.robots.load("justin")
    p, _ = beside(robot, "left_fore", robot.neutral(), gap, 0.04)
    a, b = p + [0.0, -0.1, 0.0], p + [0.0, 0.1, 0.0]
    ext = wbc.External("rod", a, b, 0.04, **kw)
    robot.add_external(ext)
    return robot, ext, a, b, np.flatnonzero(robot.skeleton.external_pairs)


@FD
@given(seed=st.integers(0, 2**32 - 1), gap=st.floats(0.02, 0.2))
def test_obstacle_rate_is_the_clearance_rate_the_obstacle_makes(seed, gap):
    """state.obstacle_rate == dc/dt with the robot still and the rod's ends moving at va, vb
    (central differences of the clearances); zero on the robot's own pairs."""
    rng = np.random.default_rng(seed)
    robot, ext, a, b, ext_pairs = rod_scene(gap)
    va, vb = rng.normal(size=3), rng.normal(size=3)
    q = robot.neutral()
    s = KinematicState(robot)

    def clearance(h):
        ext.set(a + h * va, b + h * vb, va, vb)
        s.update(q)
        return s.pairs.clearance.copy()

    fd = (clearance(H) - clearance(-H)) / (2 * H)
    clearance(0.0)
    np.testing.assert_allclose(s.obstacle_rate[ext_pairs], fd[ext_pairs], rtol=0, atol=1e-6)
    own = np.flatnonzero(~robot.skeleton.external_pairs)
    np.testing.assert_array_equal(s.obstacle_rate[own], 0.0)
    np.testing.assert_allclose(fd[own], 0.0, atol=1e-9)
    assert np.abs(s.obstacle_rate[ext_pairs]).max() > 1e-3  # the rod's motion changes some clearance


@FD
@given(seed=st.integers(0, 2**32 - 1))
def test_damper_row_with_a_moving_obstacle_matches_its_formula(seed):
    """A row per pair within its d_i: l = -xi (c - d_s) / (d_i - d_s) - n^T (w_a - w_b), with d_i
    the rod's own d_start (0.25 m) for its pairs and the damper's (0.10 m) for the others; the
    rod at 0.15 m gets rows only through its own d_start."""
    rng = np.random.default_rng(seed)
    robot, ext, a, b, ext_pairs = rod_scene(0.15, d_start=0.25)
    d_i, d_s, xi = 0.10, 0.02, 0.5
    damper = SkeletonDamper(robot, d_influence=d_i, d_security=d_s, xi=xi, max_rows=None)
    va, vb = rng.normal(size=3), rng.normal(size=3)
    ext.set(a, b, va, vb)
    s = KinematicState(robot, pairs=PairConfig.from_distances(len(robot.skeleton.pairs), [damper.pair_d_start]))
    s.update(robot.neutral())
    G, l = np.full((damper.rows, robot.nv), np.nan), np.full(damper.rows, np.nan)
    k = damper.fill(s, G, l)
    c = s.pairs.clearance
    d_pair = np.where(robot.skeleton.external_pairs, 0.25, d_i)
    np.testing.assert_array_equal(damper.pair_d_start, d_pair)
    within = np.flatnonzero(c < d_pair)
    assert np.isin(within, ext_pairs).any() and not (c[ext_pairs] < d_i).any()
    assert k == len(within) and sorted(damper.chosen[:k]) == sorted(within)
    chosen = damper.chosen[:k]
    rate = np.zeros(len(c))
    n = s.pairs.normal
    for p in ext_pairs:  # the rod is the b side of its pairs: w_a = 0
        sb = s.pairs.sb[p]
        rate[p] = -n[p] @ ((1 - sb) * va + sb * vb)
    expected = -xi * (c[chosen] - d_s) / (d_pair[chosen] - d_s) - rate[chosen]
    np.testing.assert_allclose(l[:k], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(G[:k], s.pairs.grad[chosen])


@FD
@given(seed=st.integers(0, 2**32 - 1), shape=st.sampled_from(SkeletonRepulsion.SHAPES))
def test_repulsion_with_a_moving_obstacle_matches_its_formula(seed, shape):
    """v_rep == G^T (G G^T + lambda^2 I)^-1 (h(c, d_start[p]) - obstacle_rate) over the pairs
    within their d_start, the rod's own (0.25 m) for its pairs."""
    rng = np.random.default_rng(seed)
    robot, ext, a, b, ext_pairs = rod_scene(0.12, d_start=0.25)
    rep = SkeletonRepulsion(robot, d_start=0.10, speed=1.0, shape=shape, damping=0.05)
    ext.set(a, b, rng.normal(size=3), rng.normal(size=3))
    s = KinematicState(robot, pairs=PairConfig.from_distances(len(robot.skeleton.pairs), [rep.pair_d_start]))
    s.update(robot.neutral())
    v = rep.velocity(s)
    c = s.pairs.clearance
    d0 = np.where(robot.skeleton.external_pairs, 0.25, 0.10)
    sel = np.flatnonzero(c < d0)
    assert len(sel) and np.isin(sel, ext_pairs).all()
    cc = c[sel]
    h = 1.0 * (d0[sel] - cc) / (d0[sel] if shape == "linear" else np.maximum(cc, 1e-3)) - s.obstacle_rate[sel]
    G = s.pairs.grad[sel]
    expected = G.T @ np.linalg.solve(G @ G.T + 0.05 ** 2 * np.eye(len(sel)), h)
    np.testing.assert_allclose(v, expected, rtol=1e-10, atol=1e-13)
    np.testing.assert_array_equal(np.flatnonzero(rep.active), sel)


def test_damper_refuses_an_external_d_start_at_or_below_d_security():
    robot, *_ = rod_scene(0.1, d_start=0.02)
    with pytest.raises(ValueError, match=r"rod.*d_start <= d_security"):
        SkeletonDamper(robot, d_influence=0.1, d_security=0.02)


def approach(mode, name="justin", segment="right_fore", speed=1.5):
    """The robot holding its TCP poses and posture (:func:`wbc.kinematic.scenarios.stack`); a
    0.06 m sphere (d_start 0.15 m) flies at `speed` (m/s) towards the middle of a forearm segment
    from 0.6 m away and stops where it would overlap the segment's neutral place by 0.02 m."""
    robot = wbc.robots.load(name)
    radius = 0.06
    target, n = beside(robot, segment, robot.neutral(), -0.02, radius)
    start = target + 0.6 * n
    ext = wbc.External("ball", start, start, radius, d_start=0.15)
    robot.add_external(ext)
    ctrl = ik.stack(robot, mode)
    return ik.run(ctrl, 1.5, flight(ext, start, target, speed)), robot


@pytest.mark.parametrize("name, segment", [("justin", "right_fore"), ("talos", "arm_right_4_link")])
@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_an_obstacle_approaching_at_1_5_m_s_is_met_without_contact(mode, name, segment):
    """Contact free, joint limits kept, no fallback; the forearm had to move out of the way."""
    log, robot = approach(mode, name, segment)
    ext = np.flatnonzero(robot.skeleton.external_pairs)
    c = log.clearance[:, ext].min()
    assert c > 0.0, f"{mode}: contact with the obstacle, clearance {c:.4f} m"
    if mode == "qp":
        assert c > ik.D_SECURITY - 2e-3, f"qp: the damper let the clearance fall to {c:.4f} m"
    assert log.limit_excess == 0.0 and log.fallbacks == 0
    assert np.all(np.isfinite(log.v))
    moved = np.abs(log.q[-1] - robot.neutral()).max()
    assert moved > 0.02, f"{mode}: the arm moved {moved:.3f} rad at most"
