"""The experiments in the velocity mode (wbc.kinematic.scenarios): a TCP target dragged through the
other arm (experiment 1) and both targets crossing (experiment 2), in both modes: contact free,
joint limits never exceeded, no solver fallback."""

import numpy as np
import pytest

from wbc.kinematic import scenarios


@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("experiment", [scenarios.experiment1, scenarios.experiment2], ids=["exp1", "exp2"])
def test_velocity_mode_experiments_are_contact_free_within_the_limits(experiment, mode):
    log = experiment(mode)
    assert log.min_clearance > 0.01, f"{experiment.__name__} {mode}: clearance {log.min_clearance:.4f} m"
    assert log.limit_excess == 0.0
    assert log.fallbacks == 0
    assert np.all(np.isfinite(log.v))
    # the targets asked for contact: the arms were dragged to the skeleton's security distance
    assert log.min_clearance < 0.05
    if mode == "qp":  # the damper rows keep c >= d_s = 0.02 m up to the discrete tick
        assert log.min_clearance > scenarios.D_SECURITY - 1e-3


def test_the_targets_are_tracked_when_reachable():
    """Without the other arm in the way (a target 0.1 m forward), the TCP converges on it."""
    import pinocchio as pin

    import wbc

    robot = wbc.robots.load("justin")
    ctrl = scenarios.stack(robot, "qp")
    right = next(t for t in ctrl.tasks if t.name == "right")
    goal = right.target.translation + np.array([0.10, 0.0, 0.0])
    right.set_target(pin.SE3(right.target.rotation, goal))
    log = scenarios.run(ctrl, 1.5)
    assert log.tracking_error("right")[-1] < 2e-3


@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("name", ["talos", "dual_panda"])
def test_experiment1_on_shipped_robots(name, mode):
    """The same drag on two generated skeletons (the dual Panda starts with its wrist pairs at
    0.0116 m, inside d_s, which they keep half of: SkeletonDamper.pair_security): contact free,
    within the limits, the QP keeps every pair above its own d_s (to 1 mm)."""
    import wbc
    from wbc.kinematic import SkeletonDamper

    robot = wbc.robots.load(name)
    log = scenarios.experiment1(mode, robot=robot)
    assert log.min_clearance > 0.0 and log.limit_excess == 0.0 and log.fallbacks == 0
    if mode == "qp":
        d_s = SkeletonDamper(robot, scenarios.D_INFLUENCE, scenarios.D_SECURITY, scenarios.XI).pair_security
        assert np.min(log.clearance - d_s) > -1e-3
