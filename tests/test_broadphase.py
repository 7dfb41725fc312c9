"""The pair kernel's broadphase (wbc.collision.kernels.closest_all): a pair whose bounding spheres
are beyond its cut-off is certified without its exact distance; every other pair, and the
closest, is exact, bit for bit the computation without the broadphase."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import wbc
from wbc.collision.config import PairConfig
from wbc.collision.pairs import PairEvaluator
from wbc.sim.scenarios import arm_stack

ROBOTS = ("justin", "g1", "talos")


@pytest.fixture(scope="module")
def robots():
    return {name: wbc.robots.load(name) for name in ROBOTS}


def evaluators(robot, cutoff):
    """(with the broadphase, without) at one cut-off (m) for every pair."""
    cfg = PairConfig.from_distances(len(robot.skeleton.pairs), [np.full(len(robot.skeleton.pairs), cutoff)])
    return PairEvaluator(robot, pairs=cfg), PairEvaluator(robot, pairs=cfg, broadphase=False)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(ROBOTS), seed=st.integers(0, 2**32 - 1),
       cutoff=st.sampled_from([0.01, 0.05, 0.1, 0.3, 1.0]))
def test_certified_pairs_are_beyond_their_cut_off_and_the_rest_exact(robots, name, seed, cutoff):
    """At random configurations: a certified pair's clearance is a lower bound of the exact one and
    at least the cut-off; the other pairs' entries (points, parameters, distance, normal,
    Jacobians) equal the exact computation's bit for bit; the closest pair is exact (index and
    clearance), even when every pair is beyond the cut-off; PairEvaluator.clearances gives every
    pair's exact clearance."""
    robot = robots[name]
    fast, full = evaluators(robot, cutoff)
    q = robot.random_configuration(np.random.default_rng(seed))
    a, b = fast.evaluate(q), full.evaluate(q)
    ex = a.exact
    assert b.exact.all()
    assert np.all(a.clearance[~ex] >= cutoff) and np.all(a.clearance <= b.clearance + 1e-12)
    for field in ("pa", "pb", "sa", "sb", "d", "clearance", "normal"):
        np.testing.assert_array_equal(getattr(a, field)[ex], getattr(b, field)[ex])
    for field in ("Ja", "Jb", "grad"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert fast.min_index == full.min_index and ex[fast.min_index]
    assert np.all(ex[b.clearance < cutoff])
    np.testing.assert_array_equal(fast.clearances(), b.clearance)  # the logs' exact clearances


def test_the_broadphase_certifies_most_pairs_of_a_humanoid(robots):
    """G1 at random configurations with the 0.10 m cut-off its spec gives: most of its 183 pairs
    are certified (so the broadphase is not vacuous), and the coal backend reports every pair exact."""
    robot = robots["g1"]
    fast, _ = evaluators(robot, 0.10)
    rng = np.random.default_rng(1)
    share = np.mean([fast.evaluate(robot.random_configuration(rng)).exact.mean() for _ in range(30)])
    assert share < 0.5
    cfg = PairConfig.from_distances(len(robot.skeleton.pairs), [np.full(len(robot.skeleton.pairs), 0.10)])
    coal = PairEvaluator(robot, "coal", cfg).evaluate(robot.neutral())
    assert coal.exact.all()


def test_the_diagnostics_clearance_is_exact(robots):
    """A controller's diagnostics report the exact smallest clearance (the State's evaluator uses
    the broadphase), along a push of G1."""
    robot = robots["g1"]
    ctrl = arm_stack(robot, "sum")
    _, full = evaluators(robot, 1.0)
    rng = np.random.default_rng(2)
    certified = 0
    for _ in range(20):
        q = robot.random_configuration(rng)
        ctrl.reset()
        ctrl.compute(q, np.zeros(robot.nv), 0.0)
        certified += int((~ctrl.state.pairs.exact).sum())
        assert ctrl.diagnostics.min_clearance == full.evaluate(q).clearance.min()
    assert certified > 0
