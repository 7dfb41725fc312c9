"""The velocity mode's bound on what a task asks (KinematicController(task_rate_bound=K)): one
factor for all the rows of a task, so the direction it asks for is kept; and the IK benchmark's
TALOS run, where clipping each row on its own let the two hands meet 2 cm deep."""

import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wbc.kinematic.kernels import accumulate

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import bench_ik  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000), st.floats(1e-3, 1e3))
def test_a_bounded_task_keeps_its_direction(seed, far):
    """A task asking beyond the bound: its rates are those of the unbounded task times one factor
    f = min(1, max_r top_r / max_r |ask_r|) with top_r = K sum_j |A_rj| v_max,j > 0 (an independent
    computation of f), and the rows above their own bound are counted."""
    rng = np.random.default_rng(seed)
    m, n = 6, 7
    A, e, w = rng.normal(size=(m, n)), far * rng.normal(size=m), rng.uniform(0.1, 1.0, size=m)
    v_max, K, scale = rng.uniform(0.5, 3.0, size=n), 10.0, 1000.0
    H0, g0 = np.zeros((n, n)), np.zeros(n)
    H, g = np.zeros((n, n)), np.zeros(n)
    accumulate(H0, g0, A, e, w, scale, 1.0, v_max, 0.0)
    clipped = accumulate(H, g, A, e, w, scale, 1.0, v_max, K)
    top = K * np.abs(A) @ v_max
    asked = np.abs(scale * e)
    f = min(1.0, float(top.max() / asked.max()))  # every row of a random A moves
    np.testing.assert_allclose(H, H0)
    np.testing.assert_allclose(g, f * g0, rtol=1e-12, atol=1e-12 * np.abs(g0).max())
    assert clipped == int(np.sum(asked > top))


def test_a_row_the_joints_cannot_move_does_not_stop_the_task():
    """A zero row of A (a 6D target on an arm that cannot move along one axis) with an error: the
    other rows still ask their rates (the task is not frozen)."""
    A, e, w = np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([0.1, 0.5]), np.ones(2)
    H, g = np.zeros((2, 2)), np.zeros(2)
    clipped = accumulate(H, g, A, e, w, 1000.0, 1.0, np.ones(2), 10.0)
    assert clipped == 2  # row 0 asks 100 > 10, row 1 asks 500 > 0
    np.testing.assert_allclose(g, [-10.0, 0.0])  # f = 10 / 100 from row 0 alone: row 1 no joint moves


def test_the_ik_benchmarks_talos_run_stays_clear():
    """bench_ik's TALOS trajectory (the right hand driven 15 cm past the left one, 4 s at 1 kHz):
    every pair that starts clear of d_s = 2 cm stays clear of contact, the task bound active."""
    p = bench_ik.Problem("talos")
    runner = bench_ik._Wbc(p)
    clearances, clipped = [], 0
    for k in range(p.ticks):
        assert runner.tick(k)
        clearances.append(p.measure(k + 1, runner._q)[0])
        clipped += runner.ctrl.diagnostics.clipped
    assert clipped > 0
    assert min(clearances) > 0.015
