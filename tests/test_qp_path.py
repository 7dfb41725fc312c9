"""The solve path of the torque QP (wbc.qp.path): warm-started ProxQP converges on the problems of a
run and gives DAQP's torque; the active-set guesses answer most constrained ticks with the same
torque; the counts say who answered."""

import numpy as np
import pytest

import wbc
from wbc.qp.active_set import ActiveSetGuess
from wbc.qp.path import GUESS, NONE
from wbc.qp.solvers import DAQP, ProxQP
from wbc.sim.scenarios import justin_stack


@pytest.fixture(scope="module")
def run_states(justin):
    """Every fourth tick of experiment 1 as the sum mode runs it (the states of the benchmarks: on
    about 60 % of them the QP's rows bind)."""
    log = wbc.scenarios.experiment1("sum", robot=justin, progress=False)
    return list(zip(log.q[::4], log.v[::4], log.t[::4], strict=True))


def daqp_only(justin):
    ctrl = justin_stack(justin, "qp")
    ctrl.qp.solver, ctrl.qp.rescue, ctrl.qp.path.active_set = "daqp", None, False
    return ctrl


def compare(justin, ctrl, states):
    """ctrl's torque against DAQP's on every constrained tick; returns how many were compared."""
    ref = daqp_only(justin)
    compared = 0
    for q, v, t in states:
        tau, tau_ref = ctrl.compute(q, v, t), ref.compute(q, v, t)
        if ref.diagnostics.qp.status == "unconstrained":
            continue
        assert ctrl.diagnostics.fallback is None
        np.testing.assert_allclose(tau, tau_ref, rtol=0, atol=1e-6 * max(1.0, np.abs(tau_ref).max()))
        compared += 1
    return compared


def test_warm_started_proxqp_converges_and_gives_daqps_torque(justin, run_states):
    """ProxQP alone (no guesses, no polish): it reaches eps 1e-6 within its cap on at least 99 % of
    the solved ticks (here all of them), and its torque is DAQP's to 1e-6 relative."""
    ctrl = justin_stack(justin, "qp")
    ctrl.qp.path.active_set = False
    compared = compare(justin, ctrl, run_states)
    answered = ctrl.qp.path.answered
    assert compared > 200 and sum(answered.values()) == compared
    assert answered.get("proxqp", 0) >= 0.99 * compared
    assert answered.get(NONE, 0) == 0


def test_the_guesses_answer_with_daqps_torque(justin, run_states):
    """With the guesses (the default), most constrained ticks are answered by an exact active-set
    solution that passed the KKT check; every tick's torque is DAQP's."""
    ctrl = justin_stack(justin, "qp")
    compared = compare(justin, ctrl, run_states)
    answered = ctrl.qp.path.answered
    assert sum(answered.values()) == compared > 200
    assert answered[GUESS] >= 0.9 * compared
    assert answered.get(NONE, 0) == 0


def test_proxqp_answer_is_polished_to_the_exact_optimum(justin, run_states):
    """ProxQP's answer solved again on its own active set (ActiveSetGuess.polish) is DAQP's optimum
    to 1e-9 relative on the QPs of the run (ProxQP alone at eps 1e-6: up to about 1e-6), so a
    tolerance of the solver does not reach the torque."""
    ctrl = justin_stack(justin, "qp")
    qp = ctrl.qp
    prox, daqp = ProxQP(), DAQP(time_limit=10.0)  # a reference: no time limit of a real-time tick
    guess = ActiveSetGuess(qp.H.shape[0], qp.C.shape[0], qp.C.shape[0])
    keys = np.arange(qp.C.shape[0])
    problems = polished = 0
    raw = exact = 0.0
    for q, v, t in run_states:
        ctrl.compute(q, v, t)
        if ctrl.diagnostics.qp.status == "unconstrained":
            continue
        args = (qp.H, qp.g, qp.C, qp.l, qp.u, qp.lb, qp.ub)
        x, ref = prox.solve("k", *args).x, daqp.solve("k", *args).x
        problems += 1
        if x is None:  # ProxQP did not converge (at most 1 %, below)
            continue
        scale = max(1.0, np.abs(ref[:qp.nv]).max())
        raw = max(raw, np.abs(x - ref)[:qp.nv].max() / scale)
        if guess.polish(x, *args, keys, 1e-5):
            polished += 1
            exact = max(exact, np.abs(guess.x - ref)[:qp.nv].max() / scale)
    assert problems > 200 and polished >= 0.99 * problems
    assert exact <= 1e-9 < raw
