"""examples/extensions/tcp_height.py, the velocity-mode task of docs/extending.md."""

import numpy as np
from fd import jacobian

from examples.extensions.tcp_height import TcpHeight
from wbc.kinematic import KinematicController, KinematicState, PostureTask


def test_jacobian_is_minus_de_dv(justin):
    task = TcpHeight(justin, "right_tcp", z=1.0)
    st = KinematicState(justin)

    def error(q):
        st.update(q)
        return task.residual(st)[1].copy()

    q = justin.neutral()
    st.update(q)
    A = task.residual(st)[0].copy()
    np.testing.assert_allclose(-A, jacobian(error, justin, q), atol=1e-6)


def test_the_tcp_reaches_its_height(justin):
    st = KinematicState(justin)
    st.update(justin.neutral())
    z = st.frame("right_tcp").p[2] - 0.1
    ctrl = KinematicController(justin, [TcpHeight(justin, "right_tcp", z), PostureTask(justin, cost=1e-3, gain=0.05)])
    q = justin.neutral()
    for _ in range(500):
        q = ctrl.step(q)
    assert abs(ctrl.state.frame("right_tcp").p[2] - z) < 1e-3
