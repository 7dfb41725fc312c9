"""Master/slave prioritisation (paper II-D): null-space projectors, the scenario in both modes, pHRI."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.control.priority import projector, segment_arms
from wbc.sim.scenarios import justin_stack


def close_state(justin):
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.45
    q[justin.joint_index("right_arm_1")] -= 0.45
    st = wbc.State(justin)
    st.update(q, np.random.default_rng(0).normal(size=justin.nv) * 0.2)
    return st


def test_projector_is_dynamically_consistent(justin):
    st = close_state(justin)
    J = st.frame("left_tcp").J
    NT = projector(J, st.Minv)
    tau = np.random.default_rng(1).normal(size=justin.nv) * 10
    # a projected torque accelerates the TCP by nothing
    assert np.abs(J @ st.Minv @ (NT @ tau)).max() < 1e-4 * np.abs(J @ st.Minv @ tau).max()
    np.testing.assert_allclose(NT @ NT, NT, atol=1e-4)  # a projector (up to the EPS regularisation)
    np.testing.assert_allclose(NT @ J.T, 0.0, atol=1e-4)  # TCP forces are not passed on


def test_segments_know_their_arm(justin):
    arms = dict(zip(justin.skeleton.names, segment_arms(justin), strict=True))
    assert arms["left_fore"] == "left" and arms["right_hand"] == "right" and arms["chest"] == ""


def test_priority_arguments_are_checked(justin):
    with pytest.raises(ValueError, match=r"master must be one of \['left', 'right'\] or None"):
        wbc.tasks.SkeletonAvoidance(justin, master="middle")
    with pytest.raises(ValueError, match="slaves must be arms"):
        wbc.tasks.SkeletonAvoidance(justin, master="left", slaves=["left"])
    sca = wbc.tasks.SkeletonAvoidance(justin, master="right")
    assert sca.slaves == ("left",)


def test_master_tcp_is_not_disturbed_by_lower_levels(justin):
    """With master = left, the torque's effect on the left TCP acceleration is the left impedance's."""
    ctrl = justin_stack(justin, avoidance={"master": "left"})
    st = close_state(justin)
    tau = ctrl.compute(st.q, st.v)
    st = ctrl.state
    J = st.frame("left_tcp").J
    d = ctrl.diagnostics
    own = d.task_torques["gravity"] + d.task_torques["impedance_left_tcp"]
    np.testing.assert_allclose(J @ st.Minv @ tau, J @ st.Minv @ own, atol=1e-4)
    assert np.abs(tau - d.torques.sum(axis=0)).max() > 0.1  # the projection did something


def test_phri_both_slaves_put_the_tcp_tasks_behind_the_avoidance_of_a_person():
    """slaves=("left", "right") without a master: the rows are the arms' pairs with external
    capsules (a person's forearm above each hand), not the arms' pairs with each other."""
    robot = wbc.robots.load("justin")
    probe = close_state(wbc.robots.load("justin"))
    for k, seg in enumerate(("left_fore", "right_fore")):
        s = probe.evaluator.robot.skeleton.index(seg)
        a, b = probe.evaluator.end_a[s], probe.evaluator.end_b[s]
        robot.add_external(wbc.External(f"person_{k}", a + (0, 0, 0.15), b + (0, 0, 0.15), 0.04))
    ctrl = justin_stack(robot, avoidance={"slaves": ("left", "right")})
    sca = ctrl.tasks[ctrl.task_names.index("skeleton")]
    np.testing.assert_array_equal(sca.level_pairs, robot.skeleton.external_pairs
                                  & np.array([p.a.startswith(("left", "right")) for p in robot.skeleton.pairs]))
    ctrl.compute(probe.q, probe.v)
    st, d = ctrl.state, ctrl.diagnostics
    assert ctrl.levels == [[0], [5, 4], [1, 2, 3]]  # gravity; avoidance, limits; both TCPs and the posture
    full = sca.level_pairs & (st.pairs.clearance < 0.30 - 0.2 * 0.30)  # rows at full weight
    assert full.sum() >= 2
    G = st.pairs.grad[full]
    tcp = d.task_torques["impedance_left_tcp"] + d.task_torques["impedance_right_tcp"]
    tau = ctrl.compute(st.q.copy(), st.v.copy())
    others = tau - d.task_torques["gravity"] - d.task_torques["skeleton"] - d.task_torques["joint_limits"]
    # what the TCP and posture tasks add does not accelerate the active pairs' clearances
    assert np.abs(G @ st.Minv @ others).max() < 1e-3 * np.abs(G @ st.Minv @ tcp).max() + 1e-9


def tcp_error(justin, log, master, target):
    data = justin.model.createData()
    errs = []
    for q in log.q[-1000::100]:
        pin.framesForwardKinematics(justin.model, data, justin.full(q))
        errs.append(np.linalg.norm(data.oMf[justin.frame_id(f"{master}_tcp")].translation - target))
    return max(errs)


@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("master", ["left", "right"])
def test_master_reaches_past_the_yielding_slave(justin, master, mode):
    log, target = wbc.scenarios.master_slave(master, mode, robot=justin)
    slave = "right" if master == "left" else "left"
    assert tcp_error(justin, log, master, target) < 2e-3  # steady state over the last second
    assert log.min_clearance > 0.0
    s = list(justin.arms[slave].joints)
    assert np.abs(log.q[-1, s] - log.q[0, s]).max() > 0.3  # the slave yields
    assert not log.fallback


def test_levels_are_checked_and_named(justin):
    tasks = justin_stack(justin).tasks
    grav, left, right, posture, limits, sca = tasks
    with pytest.raises(ValueError, match=r"every task must be in a level; missing \['skeleton'\]"):
        wbc.Controller(justin, tasks, levels=[[grav, left], [right, posture, limits]])
    with pytest.raises(ValueError, match="'posture' is in more than one level"):
        wbc.Controller(justin, tasks, levels=[[grav, posture], [sca, limits], [left, right, "posture"]])
    with pytest.raises(ValueError, match=r"levels\[1\]: 'nobody' is not one of the controller's tasks"):
        wbc.Controller(justin, tasks, levels=[[grav], ["nobody"]])
    with pytest.raises(ValueError, match=r"levels\[0\] must be a non-empty list"):
        wbc.Controller(justin, tasks, levels=[[], tasks])
    master = wbc.tasks.SkeletonAvoidance(justin, master="left")
    with pytest.raises(ValueError, match="names a master or slaves: give the controller its priority levels"):
        wbc.Controller(justin, [grav, left, right, posture, master])


def test_one_level_is_the_sum_and_levels_accept_names(justin):
    """All tasks in one level: no projection, the summation torque; names and objects mix. (The
    same gain bounds on both: a levelled controller keeps no margin for an untold delay by default.)"""
    st = close_state(justin)
    flat = wbc.Controller(justin, justin_stack(justin).tasks, delay_margin=0.0)
    one = wbc.Controller(justin, flat.tasks, levels=[["gravity", flat.tasks[1], "impedance_right_tcp", "posture",
                                                      "joint_limits", "skeleton"]])
    assert one.delay_margin == 0.0 and one.state.loop_rates.tolist() == flat.state.loop_rates.tolist()
    np.testing.assert_allclose(one.compute(st.q, st.v), flat.compute(st.q, st.v), rtol=0, atol=1e-12)


def test_a_users_task_with_a_jacobian_protects_its_space(justin):
    """A user's task in the first level, with its own jacobian(): what the levels below add does
    not accelerate its task space (here the x and y of the right TCP)."""

    class HoldXY(wbc.tasks.Task):
        name = "hold_xy"

        def compute(self, state, out):
            out[:] = 0.0
            return 0.0

        def jacobian(self, state):
            return state.frame("right_tcp").J[:2], np.full(2, 1e-6)

    st = close_state(justin)
    base = justin_stack(justin)
    hold = HoldXY()
    ctrl = wbc.Controller(justin, [*base.tasks, hold], levels=[[base.tasks[0], hold], base.tasks[1:]])
    tau = ctrl.compute(st.q, st.v)
    st = ctrl.state
    J = st.frame("right_tcp").J[:2]
    g = ctrl.diagnostics.task_torques["gravity"]
    assert np.abs(J @ st.Minv @ (tau - g)).max() < 1e-4 * max(1.0, np.abs(J @ st.Minv @ (base.compute(st.q, st.v)
                                                                                            - g)).max())
