"""Passivity (paper II-D): the storage function V = T + U_tasks + U_c,tot does not increase in free
motion, and without damping it is conserved up to integration error."""

import numpy as np
import pytest

import wbc
from wbc.sim.scenarios import justin_stack


@pytest.fixture(scope="module")
def start(justin):
    """Arms turned inwards (several pairs inside d_start) and velocities driving the active pairs
    together."""
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.45
    q[justin.joint_index("right_arm_1")] -= 0.45
    st = wbc.State(justin)
    st.update(q, np.zeros(justin.nv))
    active = st.pairs.clearance < 0.30
    assert active.sum() >= 4
    v = -st.pairs.grad[active].sum(axis=0)
    v *= 0.6 / np.abs(v).max()
    assert np.all(st.pairs.grad[active] @ v < 0)  # every active pair closes
    return q, v


def test_storage_function_never_increases(justin, start):
    q0, v0 = start
    log = wbc.Simulator(justin, justin_stack(justin), torque_limits=False).run(10.0, q0=q0, v0=v0)
    active = log.clearance[0] < 0.30
    assert np.all(log.clearance[3, active] < log.clearance[0, active])  # the pairs do approach first
    assert log.min_clearance > 0
    assert np.diff(log.V).max() <= 1e-9 * log.V[0]
    assert log.V[-1] < 0.2 * log.V[0]


def conservative_stack(justin):
    ctrl = justin_stack(justin, avoidance={"damping": 0.0})
    for task in ctrl.tasks:
        if task.name.startswith("impedance"):
            task.damping_ratio = 0.0
        if task.name == "posture":
            task.damping = np.zeros(task.joints.size)
        if task.name == "joint_limits":
            task.damping_ratio = 0.0
            task.speed_gain = 0.0
    # undamped, the stiff joint-limit springs ring at high frequency and the oscillation watch would
    # lower the repulsion's stiffness bound, which then depends on M(q): not the potential tested here
    return wbc.Controller(justin, ctrl.tasks, oscillation_watch=False)


def test_without_damping_V_is_conserved_to_first_order(justin, start):
    q0, v0 = start
    drift = []
    for dt in (1e-3, 5e-4):
        log = wbc.Simulator(justin, conservative_stack(justin), dt=dt, torque_limits=False).run(1.5, q0=q0, v0=v0)
        assert (log.clearance < 0.30).any(axis=0).sum() >= 4
        drift.append(np.abs(log.V - log.V[0]).max() / log.V[0])
    assert drift[0] < 0.05  # the joint-limit springs are the stiffest terms: 3.7 % at 1 ms, 2.2 % at 0.5 ms
    assert drift[1] < 0.6 * drift[0]  # integration error, not a wrong potential
