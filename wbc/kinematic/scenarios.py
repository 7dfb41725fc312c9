"""The experiments in the velocity mode: instead of a virtual hand pushing a compliant arm, a TCP
target moves and drags its arm through the other arm (experiment 1) or both targets cross
(experiment 2); the skeleton keeps the arms apart, the limits keep the joints inside their range.
The integration is kinematic: q_k+1 = integrate(q_k, v_k dt), the robot doing exactly what it is
commanded (a position-controlled robot with a good joint controller)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

import wbc.robots
from wbc.checks import choice, positive
from wbc.kinematic.avoidance import SkeletonDamper, SkeletonRepulsion
from wbc.kinematic.controller import MODES, KinematicController
from wbc.kinematic.tasks import FrameTask, PostureTask
from wbc.model.robot import check_robot

#: the velocity mode's skeleton thresholds (m) and the damper's rate (m/s): influence, security, xi
D_INFLUENCE, D_SECURITY, XI = 0.10, 0.02, 0.5
#: the summed repulsion's clearance rate at d_start / 2 (m/s): 0.5 lets TALOS's and the dual Panda's
#: arms touch in experiment 1 (gain 0.01), 2.0 keeps all shipped two-arm robots tried apart
REPULSION_SPEED = 2.0


@dataclass
class KinematicLog:
    """A velocity-mode run (N ticks, P pairs): t (N,) s, q (N, nq), v (N, nv), clearance (N, P) m,
    targets and positions {frame task name: (N, 3)} m, status (N,) the solver's word per tick,
    fallbacks (ticks that used the fallback), limit_excess: the largest excursion (rad, m) of any
    joint beyond its position limits over the run (0 when none)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    clearance: np.ndarray
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    positions: dict[str, np.ndarray] = field(default_factory=dict)
    status: list[str] = field(default_factory=list)
    fallbacks: int = 0
    limit_excess: float = 0.0

    @property
    def min_clearance(self) -> float:
        """The smallest clearance of any pair over the run (m)."""
        return float(self.clearance.min()) if self.clearance.size else np.inf

    def tracking_error(self, task: str) -> np.ndarray:
        """(N,) the distance (m) between a frame task's target and its frame's position."""
        return np.linalg.norm(self.targets[task] - self.positions[task], axis=1)


def stack(robot, mode: str = "qp", d_influence: float = D_INFLUENCE, dt: float = 1e-3,
          orientation_cost: float = 0.1, gain: float = 0.01) -> KinematicController:
    """A frame task per arm (holding its neutral pose; position cost 1, orientation_cost, gain per
    tick 0.01: 10 1/s at 1 kHz), a posture task towards neutral (cost 1e-3, the same gain: 0.6 mm
    of TCP error with the TCP 0.1 m away from its neutral place) and the skeleton:
    SkeletonDamper(d_influence, D_SECURITY, XI) in "qp" mode, SkeletonRepulsion(d_influence,
    REPULSION_SPEED, hyperbolic) in "sum" mode. A gain of 1 (dead-beat: the whole error in one tick)
    would ask velocities no bounded repulsion outweighs in "sum" mode; the QP's rows hold
    whatever the tasks ask."""
    check_robot(robot)
    choice("mode", mode, MODES)
    tasks = [FrameTask(robot, arm.tcp, orientation_cost=orientation_cost, gain=gain, name=name)
             for name, arm in robot.arms.items()]
    tasks.append(PostureTask(robot, cost=1e-3, gain=gain))
    avoidance = SkeletonDamper(robot, d_influence, D_SECURITY, XI) if mode == "qp" else \
        SkeletonRepulsion(robot, d_influence, REPULSION_SPEED)
    return KinematicController(robot, tasks, avoidance, dt=dt, mode=mode)


def run(ctrl: KinematicController, duration: float, move: Callable[[float], None] | None = None,
        q0: np.ndarray | None = None) -> KinematicLog:
    """Tick the controller for duration (s) from q0 (default neutral), integrating its velocities;
    move(t), if given, moves the targets before each tick."""
    robot = ctrl.robot
    duration = positive("duration", duration)
    n = int(round(duration / ctrl.dt))
    q = robot.neutral() if q0 is None else robot.check_configuration(q0, "q0").copy()
    frames = {t.name: t for t in ctrl.tasks if isinstance(t, FrameTask)}
    P = len(robot.skeleton.pairs)
    log = KinematicLog(t=np.arange(n) * ctrl.dt, q=np.zeros((n, robot.nq)), v=np.zeros((n, robot.nv)),
                       clearance=np.zeros((n, P)), targets={k: np.zeros((n, 3)) for k in frames},
                       positions={k: np.zeros((n, 3)) for k in frames})
    excess = 0.0
    for k, t in enumerate(log.t):
        if move is not None:
            move(float(t))
        q_next = ctrl.step(q)
        st = ctrl.state
        log.q[k], log.v[k] = st.q, ctrl.v
        st.evaluator.clearances(log.clearance[k])  # exact, the broadphase's certified pairs too
        for name, task in frames.items():
            log.targets[name][k] = task.target.translation
            log.positions[name][k] = st.frame(task.frame).p
        log.status.append(ctrl.diagnostics.status)
        log.fallbacks += ctrl.diagnostics.fallback is not None
        excess = max(excess, float(np.max(np.maximum(st.q - robot.upper, robot.lower - st.q), initial=0.0)))
        q = q_next
    log.limit_excess = excess
    return log


def _min_jerk(s: float) -> float:
    s = min(max(s, 0.0), 1.0)
    return s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)


def _tcp_poses(robot) -> dict[str, pin.SE3]:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
    return {name: data.oMf[robot.frame_id(arm.tcp)].copy() for name, arm in robot.arms.items()}


def _drag(ctrl: KinematicController, paths: dict[str, tuple[np.ndarray, np.ndarray]], start: float,
          travel: float) -> Callable[[float], None]:
    """move(t): each named frame task's target from a to b (m, world) on a minimum-jerk path over
    [start, start + travel] s, its orientation kept."""
    tasks = {t.name: t for t in ctrl.tasks}
    poses = {name: tasks[name].target.copy() for name in paths}

    def move(t: float) -> None:
        s = _min_jerk((t - start) / travel)
        for name, (a, b) in paths.items():
            tasks[name].set_target(pin.SE3(poses[name].rotation, a + s * (b - a)))

    return move


def experiment1(mode: str = "qp", duration: float = 4.0, robot=None) -> KinematicLog:
    """Experiment 1 in the velocity mode: the right TCP's target moves from its neutral position
    through the left arm to 0.15 m past the left TCP (along the line between them) in 2 s and
    holds; the left TCP's target holds its pose."""
    choice("mode", mode, MODES)
    robot = wbc.robots.load("justin") if robot is None else check_robot(robot)
    ctrl = stack(robot, mode)
    tcp = _tcp_poses(robot)
    a, b = tcp["right"].translation, tcp["left"].translation
    past = b + 0.15 * (b - a) / np.linalg.norm(b - a)
    return run(ctrl, duration, _drag(ctrl, {"right": (a, past)}, 0.5, 2.0))


def experiment2(mode: str = "qp", duration: float = 5.0, robot=None) -> KinematicLog:
    """Experiment 2 in the velocity mode: both TCP targets move towards each other and 0.10 m past
    the mid-plane between them in 2 s, and hold there; the skeleton keeps the hands and forearms
    apart while the targets ask them to cross."""
    choice("mode", mode, MODES)
    robot = wbc.robots.load("justin") if robot is None else check_robot(robot)
    ctrl = stack(robot, mode)
    tcp = _tcp_poses(robot)
    left, right = tcp["left"].translation, tcp["right"].translation
    mid, u = 0.5 * (left + right), (left - right) / np.linalg.norm(left - right)
    paths = {"left": (left, mid - 0.10 * u), "right": (right, mid + 0.10 * u)}
    return run(ctrl, duration, _drag(ctrl, paths, 0.5, 2.0))
