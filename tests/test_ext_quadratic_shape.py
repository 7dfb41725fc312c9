"""examples/extensions/quadratic_shape.py, the torque-mode repulsion shape of docs/extending.md."""

import numpy as np
from fd import gradient
from wbc.tasks import SkeletonAvoidance

import wbc
from examples.extensions.quadratic_shape import QUADRATIC
from wbc.collision import shapes

ARMS_CLOSE = np.array([0.256, 0.13, 0.063, 0.814, 0.551, -0.136, 1.67, -1.783, 0.61, 0.14, -0.907, 0.682, 0.064,
                       1.674, 1.785, 0.575, 0.0])


def test_registered_with_its_unit_and_consistent():
    assert "quadratic" in shapes.names() and shapes.get("quadratic").unit == "N/m^2"
    QUADRATIC.check(2000.0, 0.3, 0.1)  # -dU/dc = h, h and U vanish at d_start


def test_avoidance_torque_is_minus_the_gradient(justin):
    """With the shape, the avoidance's torque at rest is -dU_c/dq (finite differences), and the
    kernel's h at the pairs' clearances is k (d_start - c)^2."""
    sca = SkeletonAvoidance(justin, d_start=0.3, shape="quadratic", stiffness=2000.0, max_force=1e6)
    st = wbc.State(justin, pairs=wbc.collision.config.PairConfig.from_distances(len(justin.skeleton.pairs),
                                                                              [sca.pair_d_start]))

    def potential(q):
        st.update(q, np.zeros(justin.nv))
        return sca.compute(st, np.zeros(justin.nv))

    st.update(ARMS_CLOSE, np.zeros(justin.nv))
    tau = sca.torque(st)
    c = st.pairs.clearance
    near = c < 0.3
    assert near.any() and np.abs(tau).max() > 1.0
    np.testing.assert_allclose(sca.h[near], 2000.0 * (0.3 - c[near]) ** 2, rtol=1e-12)
    np.testing.assert_allclose(tau, -gradient(potential, justin, ARMS_CLOSE), atol=1e-5 * np.abs(tau).max())
