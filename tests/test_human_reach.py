"""The pHRI scenario (paper sec. IV, II-D): a recorded person reaches across Justin's workspace and
retracts; both arms are slaves to the person. Contact free in both modes, under sensor faults and
saturated drives, and in MuJoCo; the TCPs return to their poses once the person has left."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.collision.pairs import PairEvaluator
from wbc.sim.faults import Faults
from wbc.sim.human import Human, HumanMotion, human_reach_path

D_START = 0.30


def tcp_positions(robot, log):
    """(rows, arms, 3) the TCPs' world positions along the log (m)."""
    data, out = robot.model.createData(), []
    for q in log.q:
        pin.framesForwardKinematics(robot.model, data, robot.full(q))
        out.append([data.oMf[robot.frame_id(robot.arms[a].tcp)].translation.copy() for a in robot.arms])
    return np.array(out)


def run(mode, **kw):
    robot = wbc.robots.load("justin")
    log = wbc.scenarios.human_reach(mode, robot=robot, progress=False, **kw)
    return robot, log, log.clearance[:, robot.skeleton.external_pairs]


def test_the_recorded_reach_would_hit_a_robot_that_does_not_yield():
    """Against the robot frozen at neutral the recording's hand overlaps the left hand's capsule:
    the scenario only stays contact free because the robot moves."""
    robot = wbc.robots.load("justin")
    human = Human()
    human.add_to(robot)
    rec = HumanMotion.from_csv(human_reach_path())
    drive, ev = rec.drive(human), PairEvaluator(robot)
    lowest = np.inf
    for t in np.arange(0.0, rec.duration, 0.01):
        drive(t)
        lowest = min(lowest, ev.evaluate(robot.neutral()).clearance[robot.skeleton.external_pairs].min())
    assert lowest < -0.02


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_human_reach_is_contact_free_and_the_tcps_return(mode):
    robot, log, clearance = run(mode)
    ctrl_levels = [[0], [5, 4], [1, 2, 3]]  # gravity; avoidance, limits; both TCPs and the posture: both arms slaves
    assert wbc.scenarios.arm_stack(wbc.robots.load("justin"), mode,
                                   avoidance={"slaves": ("left", "right")}).levels == ctrl_levels
    assert clearance.min() > 0.05, f"{mode}: the person came within {clearance.min():.3f} m"
    near = np.flatnonzero(clearance.min(axis=1) < D_START)
    assert len(near) and np.all(np.isfinite(log.tau))
    P = tcp_positions(robot, log)
    before, after = near[0] - 1, near[-1] + 1
    moved = np.linalg.norm(P - P[before], axis=2).max(axis=1)
    assert moved.max() > 0.05  # the arms yielded
    assert moved[-1] < 1e-3, f"{mode}: the TCPs are {moved[-1] * 1e3:.2f} mm from their poses after the person left"
    assert log.t[-1] - log.t[after] > 2.0


FAULTS = {
    # the controller is told the 2 ms delay (human_reach passes faults.delay to it), as on hardware
    "delay, noise, weak drives": Faults(delay=0.002, q_noise=1e-4, v_noise=0.01, drive_limit=0.5, seed=1),
    "biased torque estimate, noise": Faults(q_noise=1e-4, v_noise=0.01, tau_ext_bias=2.0, seed=1),
}


@pytest.mark.parametrize("faults", list(FAULTS))
@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_human_reach_under_faults(mode, faults):
    """Contact free, no joint faster than 5 rad/s, and the TCPs back within 2 mm of their pre-reach
    poses (the noise moves them by about 1 mm), under a 2 ms delay with sensor noise and drives
    limited to half their torque, and under a 2 N m bias of the external torque estimate."""
    robot, log, clearance = run(mode, faults=FAULTS[faults])
    assert clearance.min() > 0.05 and np.all(np.isfinite(log.tau))
    assert np.abs(log.v).max() < 5.0
    P = tcp_positions(robot, log)
    before = np.flatnonzero(clearance.min(axis=1) < D_START)[0] - 1
    assert np.linalg.norm(P[-1] - P[before], axis=1).max() < 2e-3


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_human_reach_in_mujoco(mode):
    _, _, clearance = run(mode, engine="mujoco")
    assert clearance.min() > 0.05


def test_wbc_sim_runs_human_reach(capsys, tmp_path):
    from wbc.cli import main

    out = tmp_path / "reach.html"
    assert main(["sim", "human_reach", "--duration", "1.8", "--html", str(out)]) == 0
    text = capsys.readouterr().out
    assert "left_hand - human_right_hand" in text and "capsules touched: no" in text
    assert out.stat().st_size > 1e5
