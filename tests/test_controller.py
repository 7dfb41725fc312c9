"""Controller in sum mode: tau is the sum of the tasks' torques (eq. 21), diagnostics, input checks,
fallback on a non-finite task."""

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
