"""examples/extensions/eased_rate.py, the velocity-mode repulsion shape of docs/extending.md."""

import numpy as np

from examples.extensions.eased_rate import EASED
from wbc.collision import shapes
from wbc.kinematic import KinematicController, KinematicState, PostureTask, SkeletonRepulsion

ARMS_CLOSE = np.array([0.256, 0.13, 0.063, 0.814, 0.551, -0.136, 1.67, -1.783, 0.61, 0.14, -0.907, 0.682, 0.064,
                       1.674, 1.785, 0.575, 0.0])


def test_registered_and_its_rates():
    assert "eased" in shapes.names("velocity") and EASED.unit == "m/s"
    np.testing.assert_allclose(EASED.values([0.0, 0.05, 0.1], 2.0, 0.1, 0.0), [2.0, 0.5, 0.0])


def test_repulsion_with_it_separates_the_arms(justin):
    """From arms close together, the summed repulsion with the eased shape (and only a posture task
    pulling towards the pose they are in) opens the smallest clearance."""
    st = KinematicState(justin)
    st.update(ARMS_CLOSE)
    c0 = st.pairs.clearance.min()
    rep = SkeletonRepulsion(justin, d_start=0.1, speed=1.0, shape="eased")
    assert rep.shape == "eased" and c0 < 0.1
    ctrl = KinematicController(justin, [PostureTask(justin, ARMS_CLOSE, gain=0.001)], rep, mode="sum")
    q = ARMS_CLOSE
    for _ in range(200):
        q = ctrl.step(q)
    assert ctrl.state.pairs.clearance.min() > c0 + 0.01
