"""wbc.tasks.GravityCompensation: tau = S^T g(S q), zero potential, and a compensated robot stays put."""

import numpy as np
import pinocchio as pin
from wbc.tasks import GravityCompensation, JointPosture

import wbc


def test_torque_is_the_gravity_torque(justin):
    state = wbc.State(justin)
    task = GravityCompensation(justin)
    m, d, S = justin.model, justin.model.createData(), justin.coupling
    rng = np.random.default_rng(40)
    for _ in range(20):
        q, v = justin.random_configuration(rng), rng.normal(size=justin.nv)  # v must not matter
        state.update(q, v, 0.0)
        out = np.full(justin.nv, np.nan)
        U = task.compute(state, out)
        g = S.T @ pin.computeGeneralizedGravity(m, d, S @ q)
        assert np.abs(g).max() > 1.0
        np.testing.assert_allclose(out, g, rtol=0, atol=1e-9)
        np.testing.assert_allclose(task.torque(state), g, rtol=0, atol=1e-9)
        assert U == 0.0


def test_compensated_robot_stays_at_rest():
    robot = wbc.robots.load("justin")
    ctrl = wbc.Controller(robot, [GravityCompensation(robot)])
    log = wbc.Simulator(robot, ctrl, dt=1e-3).run(1.0)
    q0 = robot.neutral()
    assert log.q.shape == (1000, robot.nv)
    assert not log.saturated.any()
    assert np.abs(log.q - q0).max() < 1e-6
    assert np.abs(log.v).max() < 1e-6
    # and without it the same robot falls: the check above can fail
    idle = wbc.Controller(robot, [JointPosture(robot, stiffness=0.0, damping=0.0)])  # tau = 0
    falling = wbc.Simulator(robot, idle, dt=1e-3).run(0.2)
    assert np.abs(falling.q - q0).max() > 1e-3
