"""No chatter in QP mode: the torque changes continuously when a pair's barrier switches on and off.

Bound (docs/theory.md, "No chatter"). While one barrier row binds, the QP torque is the nominal
torque tau0 plus g^T m (b - cddot0), a force along the pair's normal through the gradient g of its
clearance, m the effective mass. Per tick the row's bound b changes by at most
(k2 |cdot| + a_relax |w'| |cdot| + k1 |cddot|) dt with |w'| <= 1.5 / band; for |cdot| <= 1 m/s,
|cddot| <= 10 m/s^2 and the default gains (k1 = 12, k2 = 36, a_relax = 20, band = 0.1 m) that is
0.46 m/s^2, and with |g|_inf <= 1.5 m/rad, m <= 3 kg the correction moves by at most 2.0 N m per tick.
So max |tau_k+1 - tau_k| <= max |tau0_k+1 - tau0_k| + 2.0 N m.
"""

import numpy as np
import pytest

import wbc
from wbc.collision.config import PairConfig
from wbc.qp import QPSettings, TorqueQP
from wbc.sim.scenarios import HumanPush, justin_stack

BOUND = 2.0  # N m per tick, derived above


def run(robot, settings):
    # weak repulsion, so that the barrier rows, not the repulsion, keep the hands apart
    ctrl = justin_stack(robot, mode="qp", avoidance={"stiffness": 5.0})
    ctrl.qp = TorqueQP(robot, PairConfig.from_distances(len(robot.skeleton.pairs), [0.30]), settings=settings)
    pushes = [HumanPush(f"{arm}_tcp", target=[0.55, y, 1.12], stiffness=400.0, max_force=100.0, start=0.3,
                        duration=2.0, damping=10.0) for arm, y in (("left", -0.10), ("right", 0.10))]
    binding, tau0 = [], []
    compute = ctrl.compute

    def recording(q, v, t=0.0, tau_ext=None):
        tau = compute(q, v, t, tau_ext)
        binding.append(len(ctrl.diagnostics.qp.binding))
        tau0.append(ctrl.diagnostics.torques.sum(axis=0))
        return tau

    ctrl.compute = recording
    log = wbc.Simulator(robot, ctrl).run(3.0, disturbance=pushes)
    return log, np.array(binding), np.array(tau0)


@pytest.fixture(scope="module")
def smooth(justin):
    return run(justin, QPSettings())


def test_barrier_binds_and_releases(smooth):
    log, binding, _ = smooth
    on = binding > 0
    assert on.sum() > 5 and np.any(np.diff(on.astype(int)) == 1) and np.any(np.diff(on.astype(int)) == -1)
    assert log.min_clearance > 0.02  # the barrier's margin holds


def test_per_tick_torque_change_is_bounded(smooth):
    log, _, tau0 = smooth
    step = np.abs(np.diff(log.tau, axis=0)).max()
    nominal = np.abs(np.diff(tau0, axis=0)).max()
    assert step <= nominal + BOUND


def test_a_hard_switching_barrier_jumps(justin, smooth):
    """Without the smooth switch-on the same run jumps when a pair enters d_start."""
    log, _, tau0 = run(justin, QPSettings(band=1e-6, a_relax=0.0))
    hard = np.abs(np.diff(log.tau, axis=0)).max()
    soft = np.abs(np.diff(smooth[0].tau, axis=0)).max()
    assert hard > 2 * soft
