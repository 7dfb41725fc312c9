"""examples/extensions/quadprog_solver.py, the solver of docs/extending.md, in both modes."""

import numpy as np

import wbc
from examples.extensions.quadprog_solver import QuadProg
from wbc.kinematic import scenarios as ks
from wbc.sim.scenarios import justin_stack


def test_torque_qp_matches_daqp_along_experiment_2(justin):
    """On the constrained ticks of experiment 2 (qp mode) QuadProg's torque is DAQP's."""
    log = wbc.scenarios.experiment2("qp", duration=3.0, robot=justin)
    ours = justin_stack(justin, "qp")
    ours.qp.solver, ours.qp.rescue, ours.qp.path.active_set = QuadProg(), None, False
    ref = justin_stack(justin, "qp")
    ref.qp.solver, ref.qp.rescue = "daqp", None
    compared = 0
    for q, v, t in zip(log.q[::5], log.v[::5], log.t[::5], strict=True):
        tau = ours.compute(q, v, t)
        if ours.diagnostics.qp.status == "unconstrained":
            ref.compute(q, v, t)
            continue
        assert ours.diagnostics.qp.status == "solved" and ours.diagnostics.fallback is None
        np.testing.assert_allclose(tau, ref.compute(q, v, t), atol=1e-6 * max(1.0, np.abs(tau).max()))
        compared += 1
    assert compared > 5


def test_velocity_qp_matches_daqp(justin):
    """The velocity mode's experiment 1 with QuadProg as its solver (no active-set guesses, no
    rescue): the same joint velocities as with DAQP, tick by tick."""
    a = ks.stack(justin, "qp")
    b = ks.stack(justin, "qp")
    for ctrl, solver in ((a, QuadProg()), (b, "daqp")):
        ctrl.solver, ctrl.rescue, ctrl.path.active_set = wbc.qp.solvers.make_solver(solver), None, False
    q = np.array([0.256, 0.13, 0.063, 0.814, 0.551, -0.136, 1.67, -1.783, 0.61, 0.14, -0.907, 0.682, 0.064,
                  1.674, 1.785, 0.575, 0.0])
    solved = 0
    for _ in range(200):
        va, vb = a.compute(q), b.compute(q)
        np.testing.assert_allclose(va, vb, atol=1e-6 * max(1.0, np.abs(va).max()))
        solved += a.diagnostics.status == "solved"
        q = justin.integrate(q, va * a.dt)
    assert solved > 0
