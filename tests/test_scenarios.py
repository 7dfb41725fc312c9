"""The paper's experiments (sec. III) in summation mode, and the report built from them."""

import numpy as np
import pytest

import wbc
from wbc.sim import report
from wbc.sim.scenarios import D_START


def arm_to_arm(log):
    return [k for k, (a, b) in enumerate(log.pair_names) if a.startswith("left") and b.startswith("right")]


@pytest.fixture(scope="module")
def logs(justin):
    return {1: wbc.scenarios.experiment1("sum", robot=justin), 2: wbc.scenarios.experiment2("sum", robot=justin)}


def test_experiment1_right_arm_driven_in_left_arm_yields(justin, logs):
    log = logs[1]
    cols = arm_to_arm(log)
    assert log.clearance[0, cols].min() > D_START  # apart at the start
    assert log.clearance[:, cols].min() < D_START - 0.05  # the driven hand gets well inside d_start
    assert log.min_clearance > 0.0  # no capsule ever touches
    left = list(justin.arms["left"].joints)
    assert np.abs(log.q[:, left] - log.q[0, left]).max() > 0.1  # the left arm moves away
    assert not log.saturated.any() and not log.fallback


def test_experiment2_hands_held_inside_d_start(justin, logs):
    log = logs[2]
    k = log.pair("left_hand", "right_hand")
    held = (log.t > 1.5) & (log.t < 4.0)
    assert log.clearance[0, k] > D_START
    assert np.all(log.clearance[held, k] < D_START)  # held closer than d_start while pushed
    assert log.min_clearance > 0.0
    assert log.clearance[-1, k] > D_START  # released, they part again
    assert not log.saturated.any()


def test_torso_takes_a_small_part_when_the_hands_meet(justin, logs):
    """The paper's symmetry remark: the torso joints take a much smaller part than the arm joints."""
    assert report.torso_share(logs[2], justin, (1.5, 4.0)) < 0.2


def test_report_and_figures(justin, logs, tmp_path):
    text = report.summary(logs[2], D_START)
    assert "left_hand - right_hand" in text and "capsules touched: no" in text
    paths = report.fig6(logs[2], justin, D_START, tmp_path, "e2")
    assert [p.name for p in paths] == ["e2_fig6a_distances.png", "e2_fig6b_torques.png"]
    assert all(p.stat().st_size > 20_000 for p in paths)


def test_unknown_mode_is_named(justin):
    with pytest.raises(ValueError, match=r"mode must be one of"):
        wbc.scenarios.experiment1("pid", robot=justin)
