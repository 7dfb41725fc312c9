"""Smoke test of benchmarks/bench_externals.py: the scenes build as described, and a run with
tiny repeat counts gives finite figures (no timing is asserted: the machines are shared)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import bench_externals  # noqa: E402

from wbc.collision.pairs import PairEvaluator  # noqa: E402

STAGES = ("analytic", "coal", "endpoints", "closest", "closest_full", "jacobians")


@pytest.fixture(scope="module")
def results():
    return bench_externals.run(n_configs=3, repeat=2, warmup=2)


def test_scene_a_has_the_person_and_the_environment_near_justin():
    robot, externals = bench_externals.scene_a()
    assert len(externals) == 16 and sum(e.static for e in externals) == 6
    sk = robot.skeleton
    assert len(sk.pairs) == 19 + 16 * 8
    res = PairEvaluator(robot).evaluate(robot.neutral())
    near = res.clearance[sk.external_pairs]
    assert np.all(res.clearance > 0)  # collision-free at the neutral posture
    assert np.any(near < bench_externals.D_START)  # the reaching hand is within d_start


def test_scene_b_is_collision_free_at_neutral():
    robot, externals = bench_externals.scene_b()
    sk = robot.skeleton
    assert len(sk.segments) == 64 + 20 and len(externals) == 20
    assert int(sk.external_pairs.sum()) == 64 * 20
    assert len(sk.pairs) - 64 * 20 == 64 * 63 // 2 - 4 * 15  # every pair minus chain neighbours
    res = PairEvaluator(robot).evaluate(robot.neutral())
    assert np.all(res.clearance > 0)


def test_generated_d_start_cutoffs():
    robot, _ = bench_externals.scene_b()
    ext = robot.skeleton.external_pairs
    cut = bench_externals._cutoffs(robot, bench_externals.D_START_GENERATED)
    assert np.all(cut[~ext] == 0.10) and np.all(cut[ext] == 0.30)
    assert np.all(bench_externals._cutoffs(robot) == 0.30)


def test_results_are_finite(results):
    assert [bench_externals.label(r) for r in results] == ["A", "B", "B, generated d_start"]
    assert [r["d_start_robot"] for r in results] == [0.30, 0.30, 0.10]
    assert all(r["d_start_external"] == [0.30] for r in results)
    for r in results:
        assert r["pairs"] == r["robot_pairs"] + r["external_pairs"]
        assert r["calls"] == 6
        for key in STAGES:
            for field in ("median_us", "p99_us", "ns_per_pair"):
                assert math.isfinite(r[key][field]) and r[key][field] > 0, (r["scene"], key, field)
        for field in ("active_mean", "active_robot_mean", "active_external_mean", "ratio_coal_over_analytic",
                      "cull_exact_mean"):
            assert math.isfinite(r[field]), (r["scene"], field)
        assert 0 <= r["cull_exact_mean"] <= r["pairs"]
        # coal and the dense Jacobians agree with the kernel, and the broadphase is conservative
        assert r["max_clearance_diff_m"] < 1e-9
        assert r["dense_jacobian_diff"] < 1e-12 and r["cull_bound_excess_m"] < 1e-12
    assert bench_externals.report(results)


def test_the_section_renders(results):
    import run

    text = "\n".join(run.externals_markdown(results, "today"))
    assert "## Pair phase with external capsules" in text and "python benchmarks/run.py --only externals" in text
    assert "≤ 100 µs median" in text and "scene B, generated d_start" in text
