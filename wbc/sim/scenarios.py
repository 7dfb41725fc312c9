"""The paper's experiments (sec. III) and the virtual human that drives them.

In the paper a user guides Justin's arms by hand. Here a :class:`HumanPush` stands in for the hand:
a saturated spring that drags a frame towards a target point during a time window, fading in and
out over ``ramp`` seconds as a hand would. ``experiment1`` and ``experiment2`` build the task stack
of :func:`justin_stack` and simulate at 1 kHz.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import wbc.robots
from wbc.checks import choice, finite, flag, nonnegative, positive, string, vector
from wbc.control.controller import MODES, Controller
from wbc.geometry import closest_points
from wbc.model.robot import Robot, check_robot
from wbc.sim.faults import Faults
from wbc.sim.human import Human, HumanMotion, human_reach_path
from wbc.sim.humanoid import Push, StandRecord, humanoid_stack, reach_across, run_standing, squat, stand_push  # noqa: F401 - wbc.scenarios.<name>
from wbc.sim.simulator import ENGINES, Log, Simulator
from wbc.state import State
from wbc.tasks import CartesianImpedance, GravityCompensation, JointLimitAvoidance, JointPosture, SkeletonAvoidance

D_START = 0.30  #: the paper's starting distance (m)
CONTACT_FORCE = 60.0  #: the linear repulsion's force at contact (N): 200 N/m over the paper's 0.30 m


class HumanPush:
    """A virtual hand dragging ``frame`` towards ``target`` (world, m).

    f = K (target - p) - D pdot, its norm clipped to max_force (N), scaled by a smooth window that
    rises over ``ramp`` s from ``start`` and falls over ``ramp`` s before start + duration. As a
    disturbance it returns the generalised torque J^T f (nv,); ``last_force`` holds f. Each argument
    is checked (a ValueError names it); the frame is checked against the robot on the first call,
    so an unknown frame fails at the first tick of a run, not when the push starts.
    """

    def __init__(self, frame: str, target, stiffness: float = 300.0, max_force: float = 40.0,
                 start: float = 0.5, duration: float = 3.0, damping: float = 0.0, ramp: float = 0.3,
                 name: str | None = None):
        self.frame = string("frame", frame)
        self.target = vector("target (m)", target, 3)
        self.stiffness = positive("stiffness", stiffness)
        self.max_force = positive("max_force", max_force)
        self.start = float(nonnegative("start", start))
        self.duration = positive("duration", duration)
        self.damping = float(nonnegative("damping", damping))
        self.ramp = float(nonnegative("ramp", ramp))
        self.name = f"push_{frame}" if name is None else string("name", name)
        self.last_force = np.zeros(3)
        self._checked = None  # the robot whose frames were checked against self.frame

    def window(self, t: float) -> float:
        """0 outside [start, start + duration], 1 inside, with C1 ramps."""
        s, e = self.start, self.start + self.duration
        if t <= s or t >= e:
            return 0.0
        if self.ramp == 0.0:
            return 1.0
        x = min(1.0, (t - s) / self.ramp, (e - t) / self.ramp)
        return x * x * (3.0 - 2.0 * x)

    def __call__(self, t: float, state: State) -> np.ndarray:
        if self._checked is not state.robot:
            if not state.robot.model.existFrame(self.frame):
                raise ValueError(f"frame {self.frame!r} of {self.name!r} is not a frame of robot {state.robot.name!r}")
            self._checked = state.robot
        w = self.window(t)
        if w == 0.0:
            self.last_force = np.zeros(3)
            return np.zeros(state.robot.nv)
        fs = state.frame(self.frame)
        f = self.stiffness * (self.target - fs.p) - self.damping * (fs.J[:3] @ state.v)
        norm = np.linalg.norm(f)
        if norm > self.max_force:
            f *= self.max_force / norm
        f *= w
        self.last_force = f
        return fs.J[:3].T @ f


def arm_stack(robot: Robot, mode: str = "sum", d_start: float | None = None,
              tcp_stiffness: dict[str, float] | None = None, avoidance: dict | None = None,
              master_levels: bool = True, delay: float = 0.0) -> Controller:
    """A stack for any robot with arms: gravity, an impedance at each arm's TCP holding its neutral
    pose (``tcp_stiffness`` {arm: N/m}, default 400), a weak posture task towards neutral, skeleton
    avoidance (linear shape, CONTACT_FORCE / d_start N/m: 60 N at contact, 200 N/m for the paper's
    0.30 m; critical damping; d_start defaults to ``robot.d_start``, else
    the paper's 0.30 m; ``avoidance`` overrides its arguments) and the joint limits
    (:class:`wbc.tasks.JointLimitAvoidance`). When the avoidance names a master or slaves, the
    paper's priority levels (sec. II-D): [gravity, master TCPs], [avoidance, limits], [slave TCPs,
    posture]. The TCP tasks are ``ctrl.tasks[1:1 + len(robot.arms)]``, in ``robot.arms`` order.
    delay: the sensing-to-actuation delay (s) the controller is told (:class:`wbc.Controller`'s
    delay: it bounds every damping term for it); the priority levels need it (measured with
    wbc.scenarios.human_reach: a 2 ms delay the controller is not told makes the levelled stack
    unstable, told it is stable up to 3 ms at least)."""
    check_robot(robot)
    choice("mode", mode, MODES)
    if tcp_stiffness is not None and not isinstance(tcp_stiffness, dict):
        raise ValueError(f"tcp_stiffness must be a dict {{arm: stiffness N/m}} or None, got {tcp_stiffness!r}")
    unknown = sorted(set(tcp_stiffness or {}) - set(robot.arms), key=repr)
    if unknown:
        raise ValueError(f"tcp_stiffness: unknown arms {unknown}; robot {robot.name!r} has {list(robot.arms)}")
    stiffness = {arm: 400.0 for arm in robot.arms} | (tcp_stiffness or {})
    for arm, k in (tcp_stiffness or {}).items():
        if nonnegative(f"tcp_stiffness[{arm!r}] (N/m)", k).shape not in ((), (3,), (6,)):
            raise ValueError(f"tcp_stiffness[{arm!r}] must be a number, 3 or 6 values (N/m, N m/rad), got {k!r}")
    if avoidance is not None and not isinstance(avoidance, dict):
        raise ValueError(f"avoidance must be a dict of SkeletonAvoidance arguments or None, got {avoidance!r}")
    _avoidance_arguments(avoidance or {}, SkeletonAvoidance)
    master_levels = flag("master_levels", master_levels)
    if d_start is None:
        d_start = robot.d_start if robot.d_start is not None else D_START
    d_start = positive("d_start", d_start)
    gravity = GravityCompensation(robot)
    tcp = {arm: CartesianImpedance(robot, robot.arms[arm].tcp, stiffness=stiffness[arm], damping_ratio=0.7)
           for arm in robot.arms}
    posture = JointPosture(robot, robot.neutral(), stiffness=5.0)
    sca = SkeletonAvoidance(robot, d_start=d_start, **({"stiffness": CONTACT_FORCE / d_start} | (avoidance or {})))
    limits = JointLimitAvoidance(robot)
    tasks = [gravity, *tcp.values(), posture, limits, sca]
    levels = None
    if master_levels and (sca.master is not None or sca.slaves):
        masters = [tcp[a] for a in tcp if a not in sca.slaves]
        levels = [[gravity, *masters], [sca, limits], [*(tcp[a] for a in sca.slaves), posture]]
    return Controller(robot, tasks, mode=mode, levels=levels, delay=delay)


def _avoidance_arguments(avoidance: dict, task) -> None:
    """The keys of arm_stack's avoidance must be arguments of the avoidance task other than robot and
    d_start (arm_stack's own argument)."""
    allowed = [p for p in inspect.signature(task).parameters if p not in ("robot", "d_start")]
    if "d_start" in avoidance:
        raise ValueError("avoidance: 'd_start' is arm_stack's own argument; pass arm_stack(..., d_start=...) "
                         "instead")
    unknown = sorted((k for k in avoidance if k not in allowed), key=repr)
    if unknown:
        raise ValueError(f"avoidance: unknown SkeletonAvoidance arguments {unknown}; they are {allowed}")


ARMS = ("left", "right")  #: the experiments' two arms by default: Justin's (the paper's left and right)


def justin_stack(robot: Robot, mode: str = "sum", d_start: float = D_START, tcp_stiffness=(400.0, 400.0),
                 avoidance: dict | None = None, arms: tuple[str, str] = ARMS) -> Controller:
    """The experiments' controller: :func:`arm_stack` for a robot with the two arms ``arms`` (a, b),
    default ("left", "right"); tcp_stiffness (a, b) N/m, d_start the paper's 0.30 m."""
    check_robot(robot)
    arms = experiment_arms(robot, arms)
    choice("mode", mode, MODES)
    if isinstance(tcp_stiffness, str) or not isinstance(tcp_stiffness, tuple | list) or len(tcp_stiffness) != 2:
        raise ValueError(f"tcp_stiffness must be two stiffnesses ({', '.join(arms)}) N/m, got {tcp_stiffness!r}")
    return arm_stack(robot, mode, d_start, dict(zip(arms, tcp_stiffness, strict=True)), avoidance)


def experiment_arms(robot: Robot, arms) -> tuple[str, str]:
    """arms (a, b) checked: two distinct names of the robot's arms, in the roles of the paper's left
    (a) and right (b) arm. The ValueError names the argument and lists robot.arms."""
    if isinstance(arms, str) or not isinstance(arms, tuple | list) or len(arms) != 2 \
            or not all(isinstance(a, str) for a in arms) or arms[0] == arms[1]:
        raise ValueError(f"arms must be two distinct arm names (a, b) of the robot, {list(robot.arms)}, got {arms!r}")
    if any(a not in robot.arms for a in arms):
        raise ValueError(f"robot: the experiments need arms {arms[0]!r} and {arms[1]!r} (arms={tuple(arms)!r}); "
                         f"robot {robot.name!r} has {list(robot.arms)}: pass arms=(a, b) naming two of them")
    return tuple(arms)


def _robot(robot: Robot | None) -> Robot:
    return wbc.robots.load("justin") if robot is None else check_robot(robot)


def _faults(faults: Faults | None) -> Faults | None:
    if faults is not None and not isinstance(faults, Faults):
        raise ValueError(f"faults must be a wbc.sim.faults.Faults or None, got {faults!r}")
    return faults


def experiment1(mode: str = "sum", duration: float = 5.0, robot: Robot | None = None,
                progress: bool | None = None, faults: Faults | None = None, arms: tuple[str, str] = ARMS) -> Log:
    """Paper Fig. 5: a user drives the right arm towards the left arm; the left forearm moves away.

    The user's hand pulls the right TCP towards a point beside the left hand (world (0.55, 0.35,
    1.15) m, Justin's). The right arm's impedance is soft (the user guides it), the left arm's holds
    its pose, so the left arm yields only to the repulsion. arms: the robot's arms (a, b) in the
    roles of left and right (:func:`experiment_arms`). faults: :class:`wbc.sim.faults.Faults` of the run.
    """
    choice("mode", mode, MODES)
    duration = positive("duration", duration)
    faults = _faults(faults)
    robot = _robot(robot)
    ctrl = justin_stack(robot, mode, tcp_stiffness=(400.0, 50.0), arms=arms)
    push = HumanPush(robot.arms[arms[1]].tcp, target=[0.55, 0.35, 1.15], stiffness=400.0, max_force=80.0,
                     start=min(0.5, 0.1 * duration), duration=max(duration - 1.5, 0.5 * duration), damping=10.0)
    return Simulator(robot, ctrl, faults=faults).run(duration, disturbance=push, progress=progress)


def experiment2(mode: str = "sum", duration: float = 6.0, robot: Robot | None = None,
                progress: bool | None = None, faults: Faults | None = None, arms: tuple[str, str] = ARMS) -> Log:
    """Paper Fig. 6: both hands are pushed towards each other and held closer than d_start.

    Two virtual hands pull the TCPs towards the mid-plane and past it (world (0.55, -+0.10, 1.12) m,
    Justin's), then hold; the repulsion between the forearms and hands keeps the capsules apart
    while the push lasts. arms: the robot's arms (a, b) in the roles of left and right
    (:func:`experiment_arms`). faults: :class:`wbc.sim.faults.Faults` of the run.
    """
    choice("mode", mode, MODES)
    duration = positive("duration", duration)
    faults = _faults(faults)
    robot = _robot(robot)
    ctrl = justin_stack(robot, mode, arms=arms)
    pushes = [HumanPush(robot.arms[arm].tcp, target=[0.55, y, 1.12], stiffness=400.0, max_force=100.0,
                        start=min(0.5, 0.1 * duration), duration=max(duration - 2.0, 0.5 * duration), damping=10.0)
              for arm, y in zip(arms, (-0.10, 0.10), strict=True)]
    return Simulator(robot, ctrl, faults=faults).run(duration, disturbance=pushes, progress=progress)


def master_slave(master: str = "left", mode: str = "sum", duration: float = 9.0, robot: Robot | None = None,
                 progress: bool | None = None, arms: tuple[str, str] = ARMS) -> tuple[Log, np.ndarray]:
    """Paper II-D: the master arm's TCP target lies just past the slave arm's hand; the master
    reaches it while the slave yields. Returns the log and the master's target position (m).

    master: one of ``arms`` (default "left" or "right"); the other of the two is the slave.
    """
    choice("mode", mode, MODES)
    duration = positive("duration", duration)
    robot = _robot(robot)
    arms = experiment_arms(robot, arms)
    choice("master", master, arms)
    slave = next(a for a in arms if a != master)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
    slave_tcp = data.oMf[robot.frame_id(robot.arms[slave].tcp)].translation
    master_pose = data.oMf[robot.frame_id(robot.arms[master].tcp)].copy()
    side = np.sign(slave_tcp[1])
    target = slave_tcp + np.array([-0.05, -side * 0.10, 0.05])
    # a stiffer repulsion than the experiments': the slave must clear the master's way on its own
    ctrl = justin_stack(robot, mode, avoidance={"master": master, "stiffness": 600.0}, arms=arms)
    ctrl.tasks[1 + list(robot.arms).index(master)].set_target(pin.SE3(master_pose.rotation, target))
    log = Simulator(robot, ctrl).run(duration, progress=progress)
    return log, target


def _trunk_centre(robot: Robot, arm: str, p: np.ndarray, data) -> np.ndarray:
    """The centre (world, m) of the torso segment the arm hangs from: of the segments on the
    nearest body above the arm's first joint that carries any, the one nearest p. data holds the
    forward kinematics of the configuration."""
    model, sk = robot.model, robot.skeleton
    joint = model.getJointId(robot.v_names[min(robot.arms[arm].joints)].split("[")[0])
    carriers = set(int(j) for j in sk.joint)
    body = model.parents[joint]
    while body > 0 and body not in carriers:
        body = model.parents[body]
    centres = [data.oMi[body].act(0.5 * (sk.a_joint[k] + sk.b_joint[k])) for k in range(len(sk.segments))
               if sk.joint[k] == body]
    if not centres:
        raise ValueError(f"robot {robot.name!r}: no segment on the body arm {arm!r} hangs from; the torso push "
                         "needs one")
    return min(centres, key=lambda c: np.linalg.norm(c - p))


def resistible_force(robot: Robot, arm: str, q: np.ndarray, share: float = 0.5, cap: float = 50.0) -> float:
    """The largest TCP force (N) whose torque J^T f stays within share of every arm joint's torque
    limit whatever its direction, at configuration q; at most cap. A hand pushing harder would
    overpower the drives (Talos's wrists hold 3 N m), which no controller can resist. share is a
    fraction in (0, 1], cap a finite force > 0 (N)."""
    check_robot(robot)
    choice("arm", arm, tuple(robot.arms))
    q = robot.check_configuration(q)
    share = finite("share", share)
    if not 0.0 < share <= 1.0:
        raise ValueError(f"share must be in (0, 1] (of the torque limits), got {share!r}")
    cap = positive("cap", cap)
    fid = robot.frame_id(robot.arms[arm].tcp)
    data = robot.model.createData()
    pin.computeJointJacobians(robot.model, data, robot.full(q))
    J = pin.getFrameJacobian(robot.model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3] @ robot.coupling
    cols = list(robot.arms[arm].joints)
    lever = np.linalg.norm(J[:, cols], axis=0)
    limit = robot.torque_limit[cols]
    with np.errstate(divide="ignore"):
        f = np.where(lever > 1e-9, share * limit / lever, np.inf)
    return float(min(cap, f.min()))


@dataclass(frozen=True)
class ArmDrag:
    """Where :func:`arm_push` drags a hand through another arm, chosen from the skeleton at neutral
    (world frame, m): the pushed arm's TCP ``start``; of the segments another arm moves (and the
    pushed arm does not), the one whose capsule surface is nearest ``start``: ``segment``, on arm
    ``other``; ``point``, the point of its axis nearest ``start``; ``target``, DRAG_PAST beyond
    ``point`` on the line from ``start`` through it, so that a hand dragged there meets the capsule."""

    pushed: str
    other: str
    segment: str
    start: np.ndarray
    point: np.ndarray
    target: np.ndarray


DRAG_PAST = 0.25  #: how far beyond the other arm's nearest axis point the hand is dragged (m)


def arm_segments(robot: Robot, arm: str) -> np.ndarray:
    """(segments,) bool: the skeleton's segments that arm's joints move (its own, not the torso's)."""
    check_robot(robot)
    choice("arm", arm, tuple(robot.arms))
    cols = list(robot.arms[arm].joints)
    moved = robot.support[robot.skeleton.joint] @ robot.coupling
    return np.any(moved[:, cols] != 0, axis=1) & ~robot.skeleton.external


def arm_pairs(robot: Robot, arm: str, other: str | None = None) -> np.ndarray:
    """(pairs,) bool: the skeleton's pairs of a segment arm moves with a segment it does not move
    that arm ``other`` moves (None: any segment arm does not move, the other arms', the torso's and
    external capsules)."""
    own = arm_segments(robot, arm)
    if other is not None:
        choice("other", other, tuple(robot.arms))
    rest = ~own if other is None else arm_segments(robot, other) & ~own
    i, k = robot.skeleton.pair_index.T
    return (own[i] & rest[k]) | (own[k] & rest[i])


def arm_drag(robot: Robot, pushed: str | None = None) -> ArmDrag:
    """The drag of :func:`arm_push` through another arm (:class:`ArmDrag`) for the pushed arm
    (default "right", else the first arm) at ``robot.neutral()``. Raises a ValueError when the robot
    has fewer than two arms or when no other arm carries a segment."""
    check_robot(robot)
    if len(robot.arms) < 2:
        raise ValueError(f"robot {robot.name!r} has arms {list(robot.arms)}; a drag through another arm needs two")
    pushed = _pushed_arm(robot) if pushed is None else choice("pushed", pushed, tuple(robot.arms))
    sk = robot.skeleton
    own = arm_segments(robot, pushed)
    owner = np.full(len(sk.segments), "", dtype=object)
    for arm in robot.arms:
        if arm != pushed:
            owner[arm_segments(robot, arm) & ~own & (owner == "")] = arm
    candidates = np.flatnonzero(owner != "")
    if not len(candidates):
        raise ValueError(f"robot {robot.name!r}: no arm but {pushed!r} moves a segment of the skeleton; arm_push "
                         "drags the hand into another arm's capsule")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
    start = data.oMf[robot.frame_id(robot.arms[pushed].tcp)].translation.copy()
    a = np.array([data.oMi[int(sk.joint[k])].act(sk.a_joint[k]) for k in candidates])
    b = np.array([data.oMi[int(sk.joint[k])].act(sk.b_joint[k]) for k in candidates])
    _, point, _, _, d = closest_points(start, start, a, b)
    i = int(np.argmin(d - sk.radius[candidates]))
    k = int(candidates[i])
    through = point[i] - start
    target = point[i] + DRAG_PAST * through / max(np.linalg.norm(through), 1e-9)
    return ArmDrag(pushed=pushed, other=str(owner[k]), segment=sk.segments[k].name, start=start,
                   point=point[i].copy(), target=target)


def _pushed_arm(robot: Robot) -> str:
    return "right" if "right" in robot.arms else next(iter(robot.arms))


def push_stack(robot: Robot, mode: str = "sum", pushed: str | None = None) -> Controller:
    """:func:`arm_push`'s controller: :func:`arm_stack` at robot.d_start with the pushed arm's TCP
    impedance off (stiffness 0: the hand that drags it guides it, as the user's hand guides the
    paper's right arm) and the other arms holding their poses (400 N/m)."""
    check_robot(robot)
    pushed = _pushed_arm(robot) if pushed is None else choice("pushed", pushed, tuple(robot.arms))
    return arm_stack(robot, mode, tcp_stiffness={pushed: 0.0})


def arm_push(robot: Robot, mode: str = "sum", duration: float = 7.0, max_force: float | None = None,
             progress: bool | None = None, faults: Faults | None = None, engine: str = "own",
             controller: Controller | None = None) -> Log:
    """Experiment 1 for any robot with arms: from 0.5 s a virtual hand drags one TCP (arm "right",
    else the first arm) through the other arm's nearest capsule (:func:`arm_drag`: DRAG_PAST beyond
    the point of its axis nearest the TCP at neutral), so that the pushed arm's segments come inside
    d_start of it; from 0.55 duration it drags the TCP into the torso (the centre of the segment on
    the body the arm hangs from). The stack is :func:`push_stack`. The hand pulls with at most
    max_force (N), default :func:`resistible_force` at neutral: the largest force whose torque stays
    within half of every pushed-arm joint's torque limit in any direction, at most 50 N (the linear
    repulsion's 60 N at contact exceeds it). One-armed robots get the torso push only. duration must
    leave both pushes a time: > 0.7 / 0.55 s (1.273 s) with two arms, > 0.5 / 0.45 s with one.
    engine: the plant, "own" or "mujoco" (:class:`wbc.Simulator`). controller: the
    :class:`wbc.Controller` to run instead of :func:`push_stack`'s (built for ``robot``, e.g. with
    priority levels; its own mode applies and ``mode`` is ignored)."""
    check_robot(robot)
    choice("mode", mode, MODES)
    duration = positive("duration", duration)
    if controller is not None and not (isinstance(controller, Controller) and controller.robot is robot):
        raise ValueError(f"controller must be None or a wbc.Controller built for robot {robot.name!r}, "
                         f"got {controller!r}")
    faults = _faults(faults)
    progress = flag("progress", progress, none=True)
    if not robot.arms:
        raise ValueError(f"robot {robot.name!r} has no arms; arm_push drags an arm's TCP")
    pushed = _pushed_arm(robot)
    two = len(robot.arms) > 1
    half = 0.55 * duration
    if (two and half - 0.7 <= 0.0) or duration - half - 0.5 <= 0.0:
        shortest = max(0.7 / 0.55 if two else 0.0, 0.5 / 0.45)
        raise ValueError(f"duration must be > {shortest:.3f} s for arm_push's pushes (through the other arm for "
                         f"0.55 duration - 0.7 s, into the torso for 0.45 duration - 0.5 s), got {duration!r}")
    q0 = robot.neutral()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(q0))
    tcp = data.oMf[robot.frame_id(robot.arms[pushed].tcp)].translation.copy()
    max_force = resistible_force(robot, pushed, q0) if max_force is None else positive("max_force", max_force)
    ctrl = push_stack(robot, mode, pushed) if controller is None else controller
    pushes = []
    frame = robot.arms[pushed].tcp
    if two:
        pushes.append(HumanPush(frame, arm_drag(robot, pushed).target, stiffness=400.0, max_force=max_force,
                                start=0.5, duration=half - 0.7, damping=10.0, name="through_arm"))
    pushes.append(HumanPush(frame, _trunk_centre(robot, pushed, tcp, data), stiffness=400.0,
                            max_force=max_force, start=half, duration=duration - half - 0.5, damping=10.0,
                            name="into_torso"))
    return Simulator(robot, ctrl, faults=faults, engine=engine).run(duration, disturbance=pushes, progress=progress)


def human_reach(mode: str = "sum", duration: float | None = None, robot: Robot | None = None,
                progress: bool | None = None, faults: Faults | None = None, engine: str = "own",
                recording=None, human=None, viewer=None) -> Log:
    """Paper sec. IV and II-D (pHRI): a tracked person reaches across the robot's workspace and
    retracts, while the robot holds both TCP poses; both arms are slaves to the human.

    The person is a :class:`wbc.sim.human.Human` (ten capsules, head and torso with larger
    d_start) replayed from a marker recording (default the packaged reach, 0.5-1.5 m/s hand
    speed: :func:`wbc.sim.human.human_reach_path`), added to the robot (default Justin; a robot
    given here must not have States or controllers yet). The stack is :func:`arm_stack` with the
    avoidance's slaves all arms: levels [gravity], [avoidance, limits], [TCP tasks, posture], so
    the TCP tasks act in the avoidance's null space while a pair is active and hold the poses
    again once the person has left; the controller is told the faults' delay, as it would be
    on hardware (:func:`arm_stack`). duration: default the recording's. ``log.clearance`` holds
    the human pairs (``robot.skeleton.external_pairs``), ``log.externals`` the human's capsules.
    human: the :class:`wbc.sim.human.Human` to drive, already added to robot (to build a viewer
    first, which needs the robot's externals); default a new one, added here. viewer: a
    :class:`wbc.viz.LiveViewer` of the robot to watch the run live (the person in orange).
    """
    choice("mode", mode, MODES)
    faults = _faults(faults)
    robot = _robot(robot)
    if recording is None:
        recording = HumanMotion.from_csv(human_reach_path())
    elif not isinstance(recording, HumanMotion):
        raise ValueError(f"recording must be a wbc.sim.human.HumanMotion or None, got {recording!r}")
    duration = recording.duration if duration is None else positive("duration", duration)
    if human is None:
        human = Human()
        human.add_to(robot)
    elif not isinstance(human, Human) or any(e.robot is not robot for e in human.externals):
        raise ValueError(f"human must be a wbc.sim.human.Human added to the robot (human.add_to(robot)) or None, "
                         f"got {human!r}")
    delay = 0.0 if faults is None else faults.delay
    ctrl = arm_stack(robot, mode, avoidance={"slaves": tuple(robot.arms)}, delay=delay)
    return Simulator(robot, ctrl, faults=faults, engine=engine).run(duration, motion=recording.drive(human),
                                                                   progress=progress, viewer=viewer)


HANDS_PAST = 0.10  #: how far past the mid-point between the hands each hand is pulled (m)
HANDS_YIELD = 0.25  #: how far a TCP impedance of hands_stack yields to its push (m): Justin's 400 N/m to 100 N


def _hands_arms(robot: Robot, arms) -> tuple[str, str]:
    """hands_together's arms: default ("left", "right") when the robot has both, else its first two."""
    if arms is None:
        names = list(robot.arms)
        if len(names) < 2:
            raise ValueError(f"robot {robot.name!r} has arms {names}; hands_together pushes two hands together")
        arms = ARMS if all(a in robot.arms for a in ARMS) else tuple(names[:2])
    return experiment_arms(robot, arms)


def hands_forces(robot: Robot, force: float | None = None, arms: tuple[str, str] | None = None) -> dict[str, float]:
    """{arm: pull (N)} of :func:`hands_together`'s two hands: force for both when given, else for
    each arm :func:`resistible_force` at neutral with share 0.5 and cap 100 N (the push its drives
    can resist)."""
    check_robot(robot)
    arms = _hands_arms(robot, arms)
    if force is not None:
        force = positive("force (N)", force)
        return {arm: force for arm in arms}
    q0 = robot.neutral()
    return {arm: resistible_force(robot, arm, q0, share=0.5, cap=100.0) for arm in arms}


def hands_stack(robot: Robot, mode: str = "sum", force: float | None = None, arms: tuple[str, str] | None = None,
                delay: float = 0.0) -> Controller:
    """:func:`hands_together`'s controller: :func:`arm_stack` (robot.d_start, told ``delay`` s) with
    each pushed arm's TCP impedance min(400, f / HANDS_YIELD) N/m, f its pull (:func:`hands_forces`),
    so that every robot's hands yield up to 0.25 m to their pushes, as Justin's 400 N/m TCPs do to
    100 N in experiment 2 (at 400 N/m TALOS's 23.9 N would move its hands by 6 cm, and no pair of the
    two arms would come near)."""
    check_robot(robot)
    choice("mode", mode, MODES)
    forces = hands_forces(robot, force, arms)
    return arm_stack(robot, mode, tcp_stiffness={arm: min(400.0, f / HANDS_YIELD) for arm, f in forces.items()},
                     delay=delay)


def hands_together(robot: Robot, mode: str = "sum", duration: float = 3.0, force: float | None = None,
                   arms: tuple[str, str] | None = None, faults: Faults | None = None, engine: str = "own",
                   progress: bool | None = None, controller=None) -> Log:
    """Experiment 2 for any robot with two arms: both hands pushed together.

    Two virtual hands (:class:`HumanPush`, 400 N/m, 10 N s/m) pull the TCPs of ``arms`` (a, b)
    towards the mid-point m between them at ``robot.neutral()`` and HANDS_PAST (0.10 m) past it,
    each towards the other's side (a to m + 0.10 u, b to m - 0.10 u, u the unit vector from a's TCP
    to b's), from 0.5 s to duration - 0.5 s (0.3 s ramps inside that window). arms: default
    ("left", "right") when the robot has both, else its first two arms (:func:`experiment_arms`).

    force: the pull of each hand (N). By default, for every robot, the push its drives can resist
    (:func:`hands_forces`): :func:`resistible_force` of that arm at neutral with share 0.5 and cap
    100 N, the largest force whose torque stays within half of every one of the arm's joint torque
    limits in any direction, at most 100 N (Justin's arms get 100 N, TALOS's 23.9 N, G1's 28.6 N).
    A force given is used for both arms.

    The controller is :func:`hands_stack` (robot, mode, force, arms): :func:`arm_stack` with TCP
    impedances that yield 0.25 m to the pushes (Justin's 400 N/m), or ``controller(robot, mode)``
    when a callable is given (e.g. ``lambda r, m: hands_stack(r, m, delay=2e-3)``, told a delay).
    faults: :class:`wbc.sim.faults.Faults` of the run; engine: the plant, "own" or "mujoco"
    (:class:`wbc.Simulator`). duration must be > 1 s (the push lasts duration - 1 s).
    """
    check_robot(robot)
    choice("mode", mode, MODES)
    duration = positive("duration", duration)
    if duration <= 1.0:
        raise ValueError(f"duration must be > 1 s (the push lasts from 0.5 s to duration - 0.5 s), got {duration!r}")
    faults = _faults(faults)
    choice("engine", engine, ENGINES)
    progress = flag("progress", progress, none=True)
    if controller is not None and not callable(controller):
        raise ValueError(f"controller must be None or a callable (robot, mode) -> wbc.Controller, got {controller!r}")
    arms = _hands_arms(robot, arms)
    forces = hands_forces(robot, force, arms)
    q0 = robot.neutral()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(q0))
    tcp = [data.oMf[robot.frame_id(robot.arms[a].tcp)].translation.copy() for a in arms]
    gap = tcp[1] - tcp[0]
    if np.linalg.norm(gap) < 1e-6:
        raise ValueError(f"robot {robot.name!r}: the TCPs of arms {arms} coincide at neutral; hands_together pushes "
                         "them together from apart")
    u = gap / np.linalg.norm(gap)
    mid = 0.5 * (tcp[0] + tcp[1])
    ctrl = hands_stack(robot, mode, force, arms) if controller is None else controller(robot, mode)
    pushes = [HumanPush(robot.arms[arm].tcp, target=mid + side * HANDS_PAST * u, stiffness=400.0,
                        max_force=forces[arm], start=0.5, duration=duration - 1.0, damping=10.0, name=f"push_{arm}")
              for arm, side in zip(arms, (1.0, -1.0), strict=True)]
    return Simulator(robot, ctrl, faults=faults, engine=engine).run(duration, disturbance=pushes, progress=progress)
