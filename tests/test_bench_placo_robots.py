"""The TALOS and G1 comparison with placo (benchmarks/bench_placo_robots.py) compares the same
problem: placo's model, from bench_placo.reduced_urdf, has our joints and no more, and its
collision model holds exactly our capsules and pairs, with our clearances."""

import os
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
placo = pytest.importorskip("placo")
import bench_placo  # noqa: E402

import wbc  # noqa: E402


@pytest.mark.parametrize("name", ["talos", "g1"])
def test_placo_gets_our_reduced_model_and_capsules(name, tmp_path, monkeypatch):
    robot = wbc.robots.load(name)
    monkeypatch.setenv("ROS_PACKAGE_PATH", os.pathsep.join(str(d) for d in robot.source.package_dirs))
    urdf = bench_placo.reduced_urdf(robot, tmp_path)
    placo_robot, _, to_placo, tasks = bench_placo.build(robot, d_start=robot.d_start, coupled=False, urdf=urdf)
    assert placo_robot.model.nv - 6 == robot.nv  # a floating base that the solver masks, then our joints
    assert set(tasks) == set(robot.arms)
    rng = np.random.default_rng(0)
    qs = [robot.neutral()] + [robot.random_configuration(rng) for _ in range(3)]
    assert bench_placo.check_distances(robot, placo_robot, to_placo, qs) < 1e-9


def test_a_lock_off_zero_is_refused(tmp_path):
    robot = SimpleNamespace(name="bent", source=SimpleNamespace(lock={"leg_*": 0.1}))
    with pytest.raises(ValueError, match="locks joints at non-zero positions"):
        bench_placo.reduced_urdf(robot, tmp_path)
