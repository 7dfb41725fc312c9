"""Simulator: dynamics against pinocchio (energy of a free robot), external forces, the Log."""

import numpy as np
import pinocchio as pin
import pytest
from wbc.tasks import GravityCompensation, Task

import wbc
from wbc.sim.scenarios import HumanPush


class Zero(Task):
    name = "zero"

    def compute(self, state, out):
        out[:] = 0.0
        return 0.0


def total_energy(robot, q, v):
    data = robot.model.createData()
    qm, vm = robot.full(q), robot.coupling @ v
    return pin.computeKineticEnergy(robot.model, data, qm, vm) + pin.computePotentialEnergy(robot.model, data, qm)


def test_unactuated_robot_conserves_energy_to_first_order(justin):
    """No torque: T + gravity potential (pinocchio's) drifts only by integration error, halving with dt."""
    q0 = justin.neutral()
    drifts, kinetic = [], []
    for dt in (1e-3, 5e-4):
        sim = wbc.Simulator(justin, wbc.Controller(justin, [Zero()]), dt=dt, torque_limits=False)
        log = sim.run(0.5, q0=q0)
        E = np.array([total_energy(justin, q, v) for q, v in zip(log.q[::25], log.v[::25], strict=True)])
        drifts.append(np.abs(E - E[0]).max())
        kinetic.append(log.T.max())
        assert np.abs(log.q[-1] - q0).max() > 0.05  # it did fall
    assert drifts[0] < 0.02 * kinetic[0] and drifts[1] < 0.6 * drifts[0]


def test_external_push_is_J_transpose_f(justin):
    st = wbc.State(justin)
    st.update(justin.neutral(), np.zeros(justin.nv), 1.0)
    push = HumanPush("left_tcp", target=[1.0, 0.3, 1.2], stiffness=100.0, max_force=20.0, start=0.0,
                     duration=5.0, ramp=0.0)
    tau = push(1.0, st)
    p = st.frame("left_tcp").p
    f = 100.0 * (np.array([1.0, 0.3, 1.2]) - p)
    f *= 20.0 / np.linalg.norm(f)
    np.testing.assert_allclose(push.last_force, f)
    np.testing.assert_allclose(tau, st.frame("left_tcp").J[:3].T @ f)
    assert push.window(0.0) == 0.0 and push.window(6.0) == 0.0


def test_push_window_ramps_smoothly():
    push = HumanPush("left_tcp", target=[0, 0, 0], start=1.0, duration=2.0, ramp=0.5)
    w = np.array([push.window(t) for t in np.linspace(0.5, 3.5, 3001)])
    assert w.min() == 0.0 and w.max() == 1.0 and np.abs(np.diff(w)).max() < 0.01


def test_log_contents(justin):
    ctrl = wbc.Controller(justin, [GravityCompensation(justin)])
    push = HumanPush("right_tcp", target=[0.6, 0.0, 1.1], start=0.0, duration=0.2, ramp=0.05)
    log = wbc.Simulator(justin, ctrl).run(0.2, disturbance=push)
    n, P = 200, len(justin.skeleton.pairs)
    assert log.t.shape == (n,) and log.q.shape == (n, 17) and log.clearance.shape == (n, P)
    assert log.task_torques["gravity"].shape == (n, 17) and log.forces["push_right_tcp"].shape == (n, 3)
    assert np.abs(log.forces["push_right_tcp"]).max() > 1.0
    assert log.pair("right_hand", "left_hand") == log.pair_names.index(("left_hand", "right_hand"))
    with pytest.raises(ValueError, match="no pair"):
        log.pair("chest", "abdomen")


def test_torque_limits_clip_and_flag(justin):
    class Huge(Task):
        name = "huge"

        def compute(self, state, out):
            out[:] = 1e4
            return 0.0

    log = wbc.Simulator(justin, wbc.Controller(justin, [Huge()], torque_limit=False)).run(0.01)
    assert log.saturated.all()
    np.testing.assert_allclose(log.tau[0], justin.effort_limit)


def test_run_arguments_are_checked(justin):
    sim = wbc.Simulator(justin, wbc.Controller(justin, [Zero()]))
    with pytest.raises(ValueError, match="duration must be finite and > 0"):
        sim.run(0.0)
    with pytest.raises(ValueError, match=r"q0 must have shape \(17,\)"):
        sim.run(0.1, q0=np.zeros(3))
    with pytest.raises(ValueError, match=r"disturbance\[0\] must be callable"):
        sim.run(0.1, disturbance=[3])
    with pytest.raises(ValueError, match="dt must be finite and > 0"):
        wbc.Simulator(justin, sim.controller, dt=-1)
