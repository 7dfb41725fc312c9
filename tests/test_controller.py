"""Controller in sum mode: tau is the sum of the tasks' torques (eq. 21), diagnostics, input checks,
fallback on a non-finite task."""

from pathlib import Path

import numpy as np
import pytest
from wbc.tasks import GravityCompensation, Task

import wbc
from wbc.sim.scenarios import justin_stack


def test_tau_is_the_sum_of_task_torques(justin):
    ctrl = justin_stack(justin)
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.5
    v = np.random.default_rng(0).normal(size=justin.nv) * 0.3
    tau = ctrl.compute(q, v, 0.0)
    ref = wbc.State(justin)
    ref.loop_rates[:] = ctrl.state.loop_rates  # the controller's bounds on the tasks' gains
    ref.update(q, v, 0.0)
    parts = [task.torque(ref) for task in ctrl.tasks]
    np.testing.assert_allclose(tau, np.sum(parts, axis=0), atol=1e-10)
    d = ctrl.diagnostics
    np.testing.assert_allclose(d.tau, tau)
    for name, part in zip(ctrl.task_names, parts, strict=True):
        np.testing.assert_allclose(d.task_torques[name], part, atol=1e-10)
    assert d.mode == "sum" and d.fallback is None
    assert d.min_clearance == pytest.approx(ref.pairs.clearance.min())
    assert d.min_pair == ref.pairs.names[int(np.argmin(ref.pairs.clearance))]
    assert set(d.active) == set(np.flatnonzero(ref.pairs.clearance < 0.30))
    assert d.active_names == [ref.pairs.names[i] for i in d.active]
    sca = ctrl.tasks[-1]
    assert d.U_c == pytest.approx(sca.potential(q))
    assert d.T == pytest.approx(0.5 * v @ ref.M @ v)
    assert d.V == pytest.approx(d.T + sum(d.potentials))


def test_diagnostics_record_is_not_overwritten(justin):
    ctrl = justin_stack(justin)
    ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    first = ctrl.diagnostics
    saved = first.torques.copy()
    ctrl.compute(justin.neutral(), np.ones(justin.nv))
    np.testing.assert_array_equal(first.torques, saved)


def test_bad_input_is_named(justin):
    ctrl = justin_stack(justin)
    with pytest.raises(ValueError, match=r"q must have shape \(17,\)"):
        ctrl.compute(np.zeros(18), np.zeros(17))
    with pytest.raises(ValueError, match="v must be finite"):
        ctrl.compute(np.zeros(17), np.full(17, np.nan))
    with pytest.raises(ValueError, match=r"mode must be one of \('sum',"):
        wbc.Controller(justin, [GravityCompensation(justin)], mode="lqr")
    with pytest.raises(ValueError, match="distinct names"):
        wbc.Controller(justin, [GravityCompensation(justin), GravityCompensation(justin)])
    with pytest.raises(ValueError, match="compute"):
        wbc.Controller(justin, [object()])
    q = [0.0] * 17  # lists are accepted
    assert ctrl.compute(q, q).shape == (17,)


class Broken(Task):
    name = "broken"

    def compute(self, state, out):
        out[:] = np.nan
        return 0.0


def test_non_finite_task_is_dropped_and_flagged(justin):
    ctrl = wbc.Controller(justin, [GravityCompensation(justin), Broken()])
    tau = ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    assert np.all(np.isfinite(tau))
    st = wbc.State(justin)
    st.update(justin.neutral(), np.zeros(justin.nv))
    np.testing.assert_allclose(tau, st.g)
    assert "broken" in ctrl.diagnostics.fallback


class Keepout(Task):
    """A user's avoidance: no torque, but its pair_d_start sizes the controller's pairs."""

    name = "keepout"

    def __init__(self, robot, d_start):
        P = len(robot.skeleton.pairs)
        self.robot, self.pair_d_start, self.active = robot, np.full(P, d_start), np.zeros(P, dtype=bool)

    def compute(self, state, out):
        self.active[:] = state.pairs.clearance < self.pair_d_start
        out[:] = 0.0
        return 0.0


def test_task_declares_every_hook_the_controller_reads():
    """Task's defaults: a task that declares nothing is no avoidance, tracks no frame, is not protected."""
    t = Task()
    assert (t.name, t.robot, t.frames, t.protected, t.pair_d_start, t.active, t.master, t.slaves) == \
        ("task", None, (), False, None, None, None, ())
    assert wbc.tasks.Task is wbc.control.task.Task


def test_the_controller_reads_no_undeclared_task_attribute():
    """No attribute probing: the controller module calls getattr nowhere."""
    source = Path(wbc.control.controller.__file__).read_text()
    assert "getattr(" not in source and "hasattr(" not in source


def test_one_pair_configuration_for_the_state_and_the_qp(justin):
    """The avoidance tasks' pair_d_start (a user's too) make ctrl.pair_config, the State's and the QP's."""
    ctrl = justin_stack(justin)
    P = len(justin.skeleton.pairs)
    user = wbc.Controller(justin, [GravityCompensation(justin), Keepout(justin, 0.4), *ctrl.tasks[1:]])
    for c, d in ((ctrl, 0.30), (user, 0.40)):
        assert c.state.evaluator.config is c.pair_config
        np.testing.assert_array_equal(c.pair_config.d_start, np.full(P, d))
    user.compute(justin.neutral(), np.zeros(justin.nv))
    np.testing.assert_array_equal(user.diagnostics.active_mask, user.state.pairs.clearance < 0.4)
    none = wbc.Controller(justin, [GravityCompensation(justin)])
    assert np.all(none.pair_config.d_start == 0.0) and np.all(np.isinf(none.pair_config.jacobian_cutoff))


def test_a_bad_avoidance_hook_is_named(justin):
    bad = Keepout(justin, 0.3)
    bad.pair_d_start = np.full(3, 0.3)
    with pytest.raises(ValueError, match=r"task 'keepout' \(tasks\[1\]\): pair_d_start must be finite and > 0 m"):
        wbc.Controller(justin, [GravityCompensation(justin), bad])
    bad = Keepout(justin, 0.3)
    bad.active = None
    with pytest.raises(ValueError, match=r"task 'keepout' \(tasks\[0\]\) declares pair_d_start: its active must be"):
        wbc.Controller(justin, [bad])


def test_diagnostics_are_built_by_keyword(justin):
    ctrl = justin_stack(justin)
    ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    d = ctrl.diagnostics
    assert type(d) is wbc.control.diagnostics.Diagnostics
    with pytest.raises(TypeError, match="positional"):
        type(d)(d.t, d.mode, d.tau, d.torques, d.task_names, d.potentials, d.active_mask, d.min_clearance,
                d.min_pair, d.T, d.avoidance)
