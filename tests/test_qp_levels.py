"""Strict priority levels in QP mode (wbc.qp.TorqueQP.solve with levels): any number of them, each
optimal subject to the rows and to the levels above, none depending on a level below."""

import numpy as np
import pinocchio as pin
import pytest
import qpsolvers
from test_qp import closing_state

import wbc
from wbc.control.priority import prioritised
from wbc.qp.problem import LEVEL_REGULARISER
from wbc.sim.scenarios import arm_push, arm_stack, justin_stack


def hierarchy(robot, mode="qp", stack=None):
    """Safety first (gravity, avoidance, joint limits), then each arm's TCP in its own level, then
    the posture: a level per arm below the safety level."""
    base = (stack or arm_stack(robot, mode)).tasks
    by = {t.name: t for t in base}
    tcps = [t for t in base if isinstance(t, wbc.tasks.CartesianImpedance)]
    safety = [by["gravity"], by["skeleton"], by["joint_limits"]]
    levels = [safety, *([t] for t in tcps), [by["posture"]]]
    return wbc.Controller(robot, base, mode=mode, levels=levels)


def task_acceleration(ctrl, task, tau):
    """J qdd (m/s^2, rad/s^2) of a task at the controller's state under the torque tau."""
    st = ctrl.state
    J = task.jacobian(st)[0]
    return J @ st.Minv @ (tau - st.nle)


@pytest.fixture(scope="module")
def closing(justin):
    """The forearms closing on the abdomen at about 1 m/s (pairs inside d_start, rows binding)."""
    return closing_state(justin)


def test_levels_are_strict(justin, closing):
    """At a state where rows bind: moving the lowest level's posture target or the third level's
    right TCP target changes no higher level's task acceleration beyond 1e-6, while the third
    level's own acceleration follows its target."""
    q, v = closing
    ctrls = [hierarchy(justin, stack=justin_stack(justin, "qp")) for _ in range(3)]
    base, low, mid = ctrls
    low.tasks[[t.name for t in low.tasks].index("posture")].q_ref = justin.neutral() + 0.2
    right = mid.tasks[[t.name for t in mid.tasks].index("impedance_right_tcp")]
    R, p = right.target_at(0.0)
    right.set_target(pin.SE3(R, p + [0.0, 0.1, -0.1]))
    taus = [c.compute(q, v) for c in ctrls]
    for c in ctrls:
        assert c.diagnostics.qp.status != "unconstrained" and c.diagnostics.fallback is None
    names = [t.name for t in base.tasks]
    left, right_b = base.tasks[names.index("impedance_left_tcp")], base.tasks[names.index("impedance_right_tcp")]
    a = {k: task_acceleration(c, left, tau) for k, (c, tau) in enumerate(zip(ctrls, taus, strict=True))}
    np.testing.assert_allclose(a[1], a[0], atol=1e-6)
    np.testing.assert_allclose(a[2], a[0], atol=1e-6)
    ar = [task_acceleration(c, right_b, tau) for c, tau in zip(ctrls, taus, strict=True)]
    np.testing.assert_allclose(ar[1], ar[0], atol=1e-6)
    assert np.abs(ar[2] - ar[0]).max() > 1e-2  # the third level moved with its own target


def test_the_first_level_is_optimal(justin, closing):
    """Level 2 (the left TCP, below safety) against an independent solve of its QP with DAQP
    through qpsolvers: min |J M^-1 (tau - tau0_1)|^2_Lambda + LEVEL_REGULARISER |tau - tau0_1|^2_M^-1
    plus the slack costs, subject to the same rows and bounds; the hierarchy's left-TCP acceleration
    is that optimum's to 1e-6."""
    q, v = closing
    ctrl = hierarchy(justin, stack=justin_stack(justin, "qp"))
    tau = ctrl.compute(q, v)
    assert ctrl.diagnostics.qp.status != "unconstrained"
    st, qp = ctrl.state, ctrl.qp
    # the torque the levels down to the left TCP command (gravity, avoidance, limits, then left)
    torques = ctrl.diagnostics.torques
    _, per_level = prioritised(st, torques, ctrl.levels, ctrl.tasks)
    J, tau0_1 = per_level[1]
    JM = J @ st.Minv
    Lam = np.linalg.inv(JM @ J.T)
    nv, n = justin.nv, qp.H.shape[0]
    H = qp.H.copy()
    H[:nv, :nv] = JM.T @ Lam @ JM + LEVEL_REGULARISER * st.Minv
    g = np.zeros(n)
    g[:nv] = -H[:nv, :nv] @ tau0_1
    fin_u, fin_l = np.isfinite(qp.u), np.isfinite(qp.l)
    G = np.vstack([qp.C[fin_u], -qp.C[fin_l]])
    h = np.concatenate([qp.u[fin_u], -qp.l[fin_l]])
    x = qpsolvers.solve_qp(H, g, G, h, lb=np.maximum(qp.lb, -1e20), ub=np.minimum(qp.ub, 1e20), solver="daqp")
    np.testing.assert_allclose(JM @ tau, JM @ x[:nv], atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["justin", "talos", "g1", "tiago", "baxter", "pr2", "icub", "dual_panda"])
def test_a_three_level_hierarchy_runs_every_push(name):
    """Safety, one level per arm's TCP, posture: each shipped robot's push (wbc.scenarios.arm_push)
    in QP mode without a fallback tick and without contact."""
    robot = wbc.robots.load(name)
    ctrl = hierarchy(robot)
    log = arm_push(robot, "qp", controller=ctrl, progress=False)
    assert log.peaks.fallbacks == 0, list(log.fallback.items())[:3]
    assert log.clearance.min() > 0.0


def test_arm_push_checks_its_controller(justin):
    with pytest.raises(ValueError, match="controller must be None or a wbc.Controller built for robot 'justin'"):
        arm_push(justin, "qp", controller="mine")
