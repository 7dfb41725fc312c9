"""The fused tick (wbc.tasks.fused) against every task's own compute (Controller(fused=False))."""

import numpy as np
import pinocchio as pin
import pytest
from wbc.tasks import CartesianImpedance, GravityCompensation, JointPosture, SkeletonAvoidance, Task

import wbc
from wbc.scenarios import justin_stack


class Constant(Task):
    """A task the fused tick does not know: computed by its compute()."""

    name = "constant"

    def compute(self, state, out):
        out[:] = np.arange(state.robot.nv) * 0.01 + state.frame("torso_4_link").p[2]
        return 0.5


def pair(justin, build):
    return build(fused=True), build(fused=False)


def states(justin, seed, n):
    rng = np.random.default_rng(seed)
    for k in range(n):
        q = justin.neutral() + rng.normal(0.0, 0.4, justin.nv)
        yield np.clip(q, justin.lower, justin.upper), rng.normal(0.0, 0.5, justin.nv), 0.01 * k


def assert_same(a, b, q, v, t):
    tau_a, tau_b = a.compute(q, v, t), b.compute(q, v, t)
    da, db = a.diagnostics, b.diagnostics
    np.testing.assert_allclose(da.torques, db.torques, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(da.potentials, db.potentials, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(tau_a, tau_b, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(da.active_mask, db.active_mask)
    assert da.T == pytest.approx(db.T, rel=1e-12, abs=1e-12)


def test_justin_stack_fused_equals_unfused(justin):
    a, b = justin_stack(justin), justin_stack(justin)
    b = wbc.Controller(justin, b.tasks, fused=False)
    assert a._fused is not None and a._fused.rows == [0, 1, 2, 3, 4]
    for q, v, t in states(justin, 1, 40):
        assert_same(a, b, q, v, t)


def test_changes_on_the_tasks_reach_the_fused_tick(justin):
    """Targets (fixed and moving), gains changed in place, damping ratio, q_ref and posture damping."""
    def build(fused):
        tasks = [GravityCompensation(justin), CartesianImpedance(justin, "left_tcp", stiffness=300.0),
                 CartesianImpedance(justin, "right_tcp", stiffness=[200.0, 300.0, 400.0]),
                 JointPosture(justin, stiffness=5.0, joints=["torso_1", "left_arm_2"]),
                 JointPosture(justin, stiffness=2.0, damping=1.0, name="posture_all"),
                 SkeletonAvoidance(justin, shape="exponential"), Constant()]
        return wbc.Controller(justin, tasks, fused=fused)

    a, b = pair(justin, build)
    assert a._fused.rows == [0, 1, 2, 3, 4, 5] and a._fused.python_rows == [6]
    samples = list(states(justin, 2, 12))
    for q, v, t in samples[:3]:
        assert_same(a, b, q, v, t)
    for c in (a, b):
        left, right, post, post_all = c.tasks[1], c.tasks[2], c.tasks[3], c.tasks[4]
        left.set_target(pin.SE3(pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), np.array([0.5, 0.3, 1.1])))
        right.set_target(lambda t: pin.SE3(np.eye(3), np.array([0.5, -0.3 + 0.1 * t, 1.0])))
        left.Kp[:] = [100.0, 200.0, 300.0]
        right.Kr[:] *= 2.0
        right.damping_ratio = 0.3
        post.q_ref = justin.neutral() + 0.1
        post.stiffness[1] = 7.0
        post_all.damping = None
    for q, v, t in samples[3:]:
        assert_same(a, b, q, v, t)


def test_tasks_are_fused_by_one_controller_only(justin):
    a = justin_stack(justin)
    b = wbc.Controller(justin, a.tasks)
    assert b._fused.rows == [] and b._fused.python_rows == [0, 1, 2, 3, 4]
    q, v, t = next(states(justin, 3, 1))
    c = wbc.Controller(justin, justin_stack(justin).tasks, fused=False)
    assert_same(b, c, q, v, t)


def test_custom_shape_is_computed_in_python(justin):
    shape = wbc.repulsion.CustomShape(lambda c: np.where(c < 0.3, 100.0 * (0.3 - c), 0.0),
                                      lambda c: np.where(c < 0.3, 50.0 * (0.3 - c) ** 2, 0.0))

    def build(fused):
        return wbc.Controller(justin, [GravityCompensation(justin), SkeletonAvoidance(justin, shape=shape)],
                              fused=fused)

    a, b = pair(justin, build)
    assert a._fused.rows == [0] and a._fused.python_rows == [1]
    for q, v, t in states(justin, 4, 10):
        assert_same(a, b, q, v, t)


def test_fused_tick_refuses_bad_input(justin):
    a = justin_stack(justin)
    q = justin.neutral()
    a.compute(q, np.zeros(justin.nv))
    with pytest.raises(ValueError, match="^v must be finite"):
        a.compute(q, np.full(justin.nv, np.nan))
    with pytest.raises(ValueError, match="^q must have shape"):
        a.compute(q[:-1], np.zeros(justin.nv))
    tau = a.compute(list(q), [0.0] * justin.nv)  # converted
    np.testing.assert_allclose(tau, a.compute(q, np.zeros(justin.nv)), rtol=0, atol=0)
