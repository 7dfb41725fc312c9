"""examples/extensions/tcp_speed.py, the velocity-QP constraint of docs/extending.md."""

import numpy as np
import pinocchio as pin

from examples.extensions.tcp_speed import TcpSpeed
from wbc.kinematic import FrameTask, KinematicController, KinematicState, PostureTask, SkeletonDamper


def test_the_tcp_keeps_its_speed_limit(justin):
    """A target 0.3 m away closed at gain 0.1 per tick asks about 30 m/s of the TCP: with the
    constraint every axis stays within 0.1 m/s (the rows are hard), without it not; the answer is
    DAQP's optimum of the same problem."""
    st = KinematicState(justin)
    st.update(justin.neutral())
    fs = st.frame("left_tcp")
    target = pin.SE3(fs.R.copy(), fs.p + [0.0, 0.0, -0.3])
    tasks = [FrameTask(justin, "left_tcp", target, gain=0.1), PostureTask(justin, cost=1e-3, gain=0.01)]
    ctrl = KinematicController(justin, tasks, SkeletonDamper(justin), constraints=[TcpSpeed("left_tcp", 0.1)])
    ref = KinematicController(justin, tasks, SkeletonDamper(justin), constraints=[TcpSpeed("left_tcp", 0.1)],
                              solver="daqp", rescue=None, active_set=False)
    free = KinematicController(justin, tasks, SkeletonDamper(justin))
    q = justin.neutral()
    assert np.abs(free.state.frame("left_tcp").J[:3] @ free.compute(q)).max() > 1.0
    for k in range(300):
        v = ctrl.compute(q)
        assert ctrl.diagnostics.fallback is None
        assert np.abs(ctrl.state.frame("left_tcp").J[:3] @ v).max() <= 0.1 + 1e-6
        if k % 30 == 0:
            np.testing.assert_allclose(v, ref.compute(q), atol=1e-7 * max(1.0, np.abs(v).max()))
        q = justin.integrate(q, v * ctrl.dt)
    assert ctrl.state.frame("left_tcp").p[2] < fs.p[2] - 0.02  # it moves, at the limited speed
