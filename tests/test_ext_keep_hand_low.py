"""examples/extensions/keep_hand_low.py, the torque task of docs/extending.md."""

import numpy as np
from fd import gradient

import wbc
from examples.extensions.keep_hand_low import KeepHandLow
from wbc.sim.scenarios import justin_stack


def test_torque_is_minus_the_gradient_of_its_potential(justin):
    """Above z_max the task's torque is -dU/dq (finite differences); below, zero torque and U = 0."""
    task = KeepHandLow(justin, z_max=1.0)
    st = wbc.State(justin)
    st.track("left_tcp")

    def potential(q):
        st.update(q, np.zeros(justin.nv))
        return task.compute(st, np.zeros(justin.nv))

    q = justin.neutral()
    st.update(q, np.zeros(justin.nv))
    tau = task.torque(st)
    assert st.frame("left_tcp").p[2] > 1.0 and np.abs(tau).max() > 1.0
    np.testing.assert_allclose(tau, -gradient(potential, justin, q), atol=1e-5 * np.abs(tau).max())
    high = KeepHandLow(justin, z_max=3.0)
    assert high.compute(st, out := np.ones(justin.nv)) == 0.0 and not out.any()


def test_in_a_controller_the_hand_goes_down(justin):
    """Added to the experiments' stack, the left TCP settles lower than without it (1 s, sum mode)."""
    heights = []
    for extra in ([], [KeepHandLow(justin, z_max=1.0, stiffness=2000.0)]):
        ctrl = wbc.Controller(justin, [*justin_stack(justin).tasks, *extra])
        log = wbc.Simulator(justin, ctrl).run(1.0)
        heights.append(ctrl.state.frame("left_tcp").p[2])
        assert log.clearance.min() > 0
    assert heights[1] < heights[0] - 0.01
