"""examples/extensions/slow_torso.py, the torque-QP constraint of docs/extending.md."""

import numpy as np

import wbc
from examples.extensions.slow_torso import SlowTorso
from wbc.qp.solvers import DAQP
from wbc.sim.scenarios import justin_stack


def test_its_rows_and_its_own_slack(justin):
    """The constraint gets 6 rows and one slack column of its own, after the library's two; in a
    push of the torso the QP keeps every torso acceleration within a_max plus its slack, and the
    answer is DAQP's optimum of the same problem."""
    tasks = justin_stack(justin).tasks
    ctrl = wbc.Controller(justin, tasks, mode="qp", constraints=[SlowTorso(justin, a_max=0.5)])
    ref = wbc.Controller(justin, tasks, mode="qp", constraints=[SlowTorso(justin, a_max=0.5)], qp_solver=DAQP())
    nv = justin.nv
    assert ctrl.qp.slack_columns["slow_torso"] == slice(nv + 2, nv + 3)
    assert ctrl.qp.row_slices["slow_torso"].stop - ctrl.qp.row_slices["slow_torso"].start == 6
    joints = [justin.joint_index(j) for j in ("torso_1", "torso_2", "torso_3")]
    q, v = justin.neutral(), np.zeros(nv)
    tau_ext = np.zeros(nv)
    tau_ext[joints] = 40.0  # a push on the torso the posture torque alone would follow quickly
    solved = 0
    for _ in range(5):
        tau = ctrl.compute(q, v, 0.0, tau_ext)
        info = ctrl.diagnostics.qp
        ctrl.reset()
        if info.status == "unconstrained":
            continue
        solved += 1
        st = ctrl.state
        qdd = st.solve(tau + tau_ext - st.nle)
        s = info.slacks["slow_torso"]
        assert np.all(np.abs(qdd[joints]) <= 0.5 + s + 1e-6)
        np.testing.assert_allclose(tau, ref.compute(q, v, 0.0, tau_ext), atol=1e-5 * np.abs(tau).max())
        ref.reset()
        q = justin.integrate(q, 0.01 * np.ones(nv))
    assert solved > 0
