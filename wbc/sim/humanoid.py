"""Standing humanoids: the standard standing stack and its scenarios (pushes, reaching across the
chest, a squat), measured in MuJoCo against its own contact forces.

:func:`humanoid_stack` builds, for a robot with a free base and soles (``robot.soles``): gravity,
a :class:`wbc.tasks.Contact` per sole, the centre of mass over the middle of the support polygon
(at the neutral's height), the trunk's orientation,
an impedance at each arm's TCP, a posture on the drives' joints, the joint limits and the
skeleton over every limb. :func:`stand_push`, :func:`reach_across` and :func:`squat` run it and
return a :class:`StandRecord` of what the floor saw.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

import wbc.robots
from wbc.checks import choice, integer, nonnegative, positive, string, vector
from wbc.control.controller import MODES, Controller
from wbc.geometry import closest_points
from wbc.model.robot import Robot, check_robot
from wbc.model.standing import balance, margin, support_polygon
from wbc.qp import QPSettings
from wbc.sim.mujoco_plant import Floor
from wbc.sim.simulator import Log, Simulator
from wbc.state import State
from wbc.tasks import (
    CartesianImpedance,
    CenterOfMass,
    Contact,
    GravityCompensation,
    JointLimitAvoidance,
    JointPosture,
    SkeletonAvoidance,
)

#: the skeleton's repulsion at contact (N), as the fixed-base stacks' (wbc.sim.scenarios.CONTACT_FORCE)
CONTACT_FORCE = 60.0
#: the QP's pair rows on a full humanoid: the closest pairs within d_start (hundreds of pairs are kept)
PAIR_ROWS = 24
#: the QP's joint-limit rows: the joints nearest their limits (a dense solver pays for every row)
JOINT_ROWS = 10
#: the floor's friction coefficient (MuJoCo's)
FRICTION = 0.8
#: the contacts' friction coefficient in the standing stack: 3/4 of the floor's, a margin for a sole
#: that rocks onto an edge and for a floor known only roughly (with the floor's own 0.8, G1's qp-mode
#: pushes slid its soles 4.6 mm and held TALOS's floor force on its cone's edge; with 0.6, 0.8 mm and a
#: largest ratio of 0.70)
CONTACT_FRICTION = 0.6
#: the skeleton's d_start (m) on a robot whose spec gives none
D_START = 0.10
#: s: the start's settling on the floor (MuJoCo's soft contacts take a few ms and the feet bounce), after
#: which a record's slip, cone and margins are taken
SETTLE = 0.1


def _base_frame(robot: Robot) -> str:
    """The free base's body frame (the root link: G1's pelvis, TALOS's base_link)."""
    model = robot.model
    for f in model.frames:
        if f.parentJoint == 1 and f.type == pin.FrameType.BODY:
            return f.name
    raise ValueError(f"robot {robot.name!r} has no body on its first joint")


def _d_start(robot: Robot, d_start: float | None) -> float:
    """d_start (m, > 0), or the robot's (``robot.d_start``), else D_START."""
    if d_start is None:
        d_start = robot.d_start if robot.d_start is not None else D_START
    return positive("d_start", d_start)


def _check_humanoid(robot: Robot) -> None:
    check_robot(robot)
    if robot.model.joints[1].shortname() != "JointModelFreeFlyer" or robot.na == robot.nv:
        raise ValueError(f"robot {robot.name!r} needs a free base without drives (base = \"free\", unactuated = "
                         "[\"root_joint\"] in its spec) to stand on its feet")
    if len(robot.soles) < 1:
        raise ValueError(f"robot {robot.name!r} has no soles (robot.soles, the spec's [soles] tables): a standing "
                         "stack needs the feet it stands on")


#: the centre of mass's and the trunk's default stiffness per kg of the robot (N/m/kg, N m/rad/kg):
#: 1000 N/m and 1000 N m/rad on G1's 33 kg (with 200 N m/rad a lateral push of 56 N tipped G1 off
#: one foot, and the lifted foot landed 6 cm away)
COM_PER_KG = 30.0
TRUNK_PER_KG = 30.0
#: the contacts' damping k_v (1/s): in sum mode it brakes a foot that rocks or slides
CONTACT_DAMPING = 40.0

#: the legs' share of the posture stiffness: with the feet held, the centre of mass and the trunk set
#: the legs' joints, and a stiff leg posture would fight them (a squat)
LEG_POSTURE = 0.1


def _posture_gains(robot: Robot, k) -> np.ndarray:
    """The posture stiffness (na,) of the drives' joints: k, and LEG_POSTURE k on the joints
    that move a sole."""
    k = float(nonnegative("posture_stiffness", k))
    legs = np.zeros(robot.nv, dtype=bool)
    for sole in robot.soles.values():
        legs |= robot.support[robot.model.frames[robot.frame_id(sole.frame)].parentJoint][robot._v_index]
    return np.where(legs[robot.actuated_v], LEG_POSTURE * k, k)


def _balanced(robot: Robot) -> np.ndarray:
    """(3,) m: the centre of mass's target, over the middle of the support polygon (the centroid of
    the soles' corners' hull at the neutral posture, :func:`wbc.model.standing.balance`), at the
    neutral's height."""
    b = balance(robot.model, robot.full(robot.neutral()), robot.soles.values())
    return np.array([*b.centre, b.com[2]])


def humanoid_stack(robot: Robot, mode: str = "sum", d_start: float | None = None, com_stiffness=None,
                   trunk_stiffness=None, tcp_stiffness=300.0, posture_stiffness=30.0,
                   friction: float = CONTACT_FRICTION,
                   contact_damping: float = CONTACT_DAMPING, delay: float = 0.0) -> Controller:
    """The standard standing stack (module docstring) of a free-base robot with soles, in mode
    "sum" (the base wrench distributed to the soles, :mod:`wbc.control.balance`) or "qp" (the
    torque QP with the contact forces, :class:`wbc.qp.constraints.contacts.ContactDynamics`).

    com_stiffness (N/m, a number or per axis; None: COM_PER_KG times the robot's mass, 1000 N/m on
    G1), trunk_stiffness (N m/rad, the root link's orientation; None: TRUNK_PER_KG times the
    mass), tcp_stiffness (N/m at each arm's TCP, rotational 1 %), posture_stiffness (N m/rad on
    the drives' joints, LEG_POSTURE of it on the legs'); d_start: the skeleton's (default
    ``robot.d_start``, else D_START, 0.10 m); friction: the soles' coefficient (CONTACT_FRICTION, 3/4 of the
    floor's FRICTION); contact_damping: the
    contacts' k_v (1/s, :class:`wbc.tasks.Contact`). The contacts are ``ctrl.contacts``; the TCP
    tasks are named ``tcp_<arm>``."""
    _check_humanoid(robot)
    choice("mode", mode, MODES)
    mass = pin.computeTotalMass(robot.model)
    com_stiffness = COM_PER_KG * mass if com_stiffness is None else com_stiffness
    trunk_stiffness = TRUNK_PER_KG * mass if trunk_stiffness is None else trunk_stiffness
    d_start = _d_start(robot, d_start)
    contacts = [Contact(robot, name, mu=friction, f_min=5.0, k_v=contact_damping, name=f"contact_{name}")
                for name in robot.soles]
    tasks = [GravityCompensation(robot), *contacts,
             CenterOfMass(robot, target=_balanced(robot), stiffness=nonnegative("com_stiffness", com_stiffness, 3)),
             CartesianImpedance(robot, _base_frame(robot), stiffness=[0, 0, 0, *nonnegative(
                 "trunk_stiffness", trunk_stiffness, 3)], name="trunk"),
             *(CartesianImpedance(robot, arm.tcp, stiffness=tcp_stiffness, damping_ratio=0.7, name=f"tcp_{name}")
               for name, arm in robot.arms.items()),
             JointPosture(robot, stiffness=_posture_gains(robot, posture_stiffness), joints=robot.actuated),
             JointLimitAvoidance(robot),
             SkeletonAvoidance(robot, d_start=d_start, stiffness=CONTACT_FORCE / d_start, resting=True)]
    # the oscillation watch is off: the feet's landing on the floor at the start and the pushes' impacts
    # ring through the ankles at 40-80 Hz for a few ticks, which it took for the loop's own oscillation
    ctrl = Controller(robot, tasks, mode=mode, qp_solver="daqp", delay=delay, oscillation_watch=False,
                      qp_settings=QPSettings(pair_rows=PAIR_ROWS, joint_rows=JOINT_ROWS, active_set=False))
    # DAQP from the last tick's active set on the least-distance QP (wbc.qp.assembly.least_distance: 69
    # variables, 93 rows on G1 full, its Hessian the identity), ProxQP its rescue; the active-set
    # guesses first took 2.3 ms p99 (their KKT systems grow with the contacts' equality rows)
    ctrl.qp.rescue = "proxqp"
    return ctrl


class Push:
    """A push of constant force (3,) N (world) on a frame from ``start`` for ``duration`` s, with
    C1 ramps of ``ramp`` s at both ends; as a disturbance, J^T f (nv,) (:class:`wbc.Simulator`)."""

    def __init__(self, frame: str, force, start: float, duration: float = 0.2, ramp: float = 0.02):
        self.frame = string("frame", frame)
        self.force = vector("force (N)", force, 3)
        self.start, self.duration = float(nonnegative("start", start)), positive("duration", duration)
        self.ramp = float(nonnegative("ramp", ramp))

    def window(self, t: float) -> float:
        """0 outside the push, 1 inside, C1 ramps between."""
        s, e = self.start, self.start + self.duration
        if t <= s or t >= e:
            return 0.0
        x = 1.0 if self.ramp == 0 else min(1.0, (t - s) / self.ramp, (e - t) / self.ramp)
        return x * x * (3.0 - 2.0 * x)

    def __call__(self, t: float, state: State) -> np.ndarray:
        w = self.window(t)
        if w == 0.0:
            return np.zeros(state.robot.nv)
        return state.frame(self.frame).J[:3].T @ (w * self.force)


@dataclass
class StandRecord:
    """What a standing run did, per tick (N ticks, F feet), measured on the plant.

    t (N,) s; height (N,) the root link's height over its start; slip (F,) each sole centre's
    largest horizontal displacement from where it stood at SETTLE s (m); forces (N, F, 3) the floor's force on each
    foot (N, world; MuJoCo's); cone (N, F) |f_t| / (mu f_n) of each loaded foot (0 unloaded): <= 1
    inside the friction cone; com_margin (N,) the centre of mass's ground projection's distance to
    the support polygon's nearest edge (m, > 0 inside); cop_margin (N, F) each foot's centre of
    pressure to its sole's nearest edge (m, > 0 inside; the controller's forces); plan_cone (N, F)
    |f_t| / (mu f_n) of each contact's resultant force as the controller commands it, about the
    sole's normal (0 unloaded; <= 1 by construction: every pyramid edge lies on the cone);
    tcp_error (N, H)
    each hand's TCP distance to its task's target (m, the tasks named tcp_<arm>); com (N, 3) the
    centre of mass (m, world); support (k, 2) the support polygon of all soles at SETTLE s (m,
    counter-clockwise); min_clearance
    the run's smallest skeleton clearance (m); fallbacks the controller's; log the Simulator's.
    ``settled`` (N,) marks the ticks from SETTLE s, over which :meth:`worst` takes its maxima.
    """

    t: np.ndarray
    height: np.ndarray
    slip: np.ndarray
    forces: np.ndarray
    cone: np.ndarray
    com_margin: np.ndarray
    cop_margin: np.ndarray
    plan_cone: np.ndarray
    min_clearance: float
    fallbacks: int
    log: Log
    feet: list[str] = field(default_factory=list)
    tcp_error: np.ndarray | None = None
    com: np.ndarray | None = None
    support: np.ndarray | None = None

    @property
    def settled(self) -> np.ndarray:
        """(N,) bool: the ticks from SETTLE s on."""
        return self.t >= SETTLE

    def worst(self) -> dict[str, float]:
        """The run's figures from SETTLE s: lowest height (of the start's), largest slip (m), cone
        ratio (MuJoCo's floor force, and the controller's commanded force: plan_cone) and the least
        centre-of-mass and centre-of-pressure margins (m)."""
        k = self.settled
        return {"height": float(self.height.min()), "slip": float(self.slip.max()),
                "cone": float(self.cone[k].max(initial=0.0)), "plan_cone": float(self.plan_cone[k].max(initial=0.0)),
                "com_margin": float(self.com_margin[k].min(initial=np.inf)),
                "cop_margin": float(np.nanmin(self.cop_margin[k], initial=np.inf)), "clearance": self.min_clearance}

    @property
    def fell(self) -> bool:
        """The root link dropped below 0.9 of its start height."""
        return bool(np.min(self.height) < 0.9)


class _Monitor:
    """A disturbance that adds no force and records the plant's feet, forces and centre of mass."""

    def __init__(self, robot: Robot, sim: Simulator, ctrl: Controller, n: int, friction: float):
        self.robot, self.sim, self.ctrl = robot, sim, ctrl
        self.feet = [robot.soles[name] for name in robot.soles]
        self.links = [s.frame for s in self.feet]
        self.base = _base_frame(robot)
        self.mu = friction
        F = len(self.feet)
        self.t = np.zeros(n)
        self.height, self.com_margin, self.com = np.zeros(n), np.zeros(n), np.zeros((n, 3))
        self.centres, self.forces, self.cone = np.zeros((n, F, 3)), np.zeros((n, F, 3)), np.zeros((n, F))
        self.cop_margin, self.plan_cone = np.zeros((n, F)), np.zeros((n, F))
        self.corners = np.zeros((n, 4 * F, 3))
        self.hands = [t for t in ctrl.tasks if t.name.startswith("tcp_")]
        self.tcp_error = np.zeros((n, len(self.hands)))
        self.k, self.data = 0, robot.model.createData()
        self.zero = np.zeros(robot.nv)

    def __call__(self, t: float, state: State) -> np.ndarray:
        k = self.k
        if k >= self.t.size:
            return self.zero
        robot = self.robot
        self.t[k] = t
        self.height[k] = state.frame(self.base).p[2]
        corners = []
        for i, sole in enumerate(self.feet):
            fs = state.frame(sole.frame)
            self.centres[k, i] = fs.p + fs.R @ np.asarray(sole.centre)
            lx, ly = sole.size[0] / 2, sole.size[1] / 2
            corners += [fs.p + fs.R @ (np.asarray(sole.centre) + [sx * lx, sy * ly, 0.0])
                        for sx in (1, -1) for sy in (1, -1)]
        self.corners[k] = corners
        plant = self.sim.plant
        if plant is not None:
            self.forces[k] = plant.floor_forces(self.links)
        for i in range(len(self.feet)):
            f = self.forces[k, i]
            self.cone[k, i] = 0.0 if f[2] <= 1.0 else np.hypot(f[0], f[1]) / (self.mu * f[2])
        com = self.com[k] = pin.centerOfMass(robot.model, self.data, robot.full(state.q), False)
        loaded = [i for i in range(len(self.feet)) if self.forces[k, i, 2] > 1.0] or list(range(len(self.feet)))
        self.com_margin[k] = margin(support_polygon(np.array([c for i in loaded for c in corners[4 * i:4 * i + 4]])),
                                    com)
        for i, task in enumerate(self.hands):
            self.tcp_error[k, i] = np.linalg.norm(state.frame(task.frame_id).p - task.target_at(t)[1])
        diag = self.ctrl.diagnostics
        if diag is not None and diag.contact_forces.size:
            off = 0
            for i, c in enumerate(self.ctrl.contacts[:len(self.feet)]):
                lam = diag.contact_forces[off:off + c.generators]
                off += c.generators
                force, cop = c.resultant(state, lam)
                sole = support_polygon(np.array(corners[4 * i:4 * i + 4]))
                self.cop_margin[k, i] = margin(sole, cop) if lam.sum() > 1e-6 else np.nan
                normal = state.frame(c.frame_id).R[:, 2]  # the cone's axis: the sole's normal
                fn = float(force @ normal)
                self.plan_cone[k, i] = 0.0 if fn <= 1.0 else np.linalg.norm(force - fn * normal) / (c.mu * fn)
        self.k += 1
        return self.zero

    def record(self, log: Log, z0: float) -> StandRecord:
        n = self.k
        k0 = min(int(np.searchsorted(self.t[:n], SETTLE)), max(n - 1, 0))
        slip = np.max(np.linalg.norm(self.centres[k0:n, :, :2] - self.centres[k0, :, :2], axis=2), axis=0)
        return StandRecord(t=self.t[:n], height=self.height[:n] / z0, slip=slip, forces=self.forces[:n],
                           cone=self.cone[:n], com_margin=self.com_margin[:n], cop_margin=self.cop_margin[:n],
                           plan_cone=self.plan_cone[:n],
                           min_clearance=log.min_clearance, fallbacks=log.peaks.fallbacks, log=log,
                           feet=list(self.robot.soles), tcp_error=self.tcp_error[:n], com=self.com[:n],
                           support=support_polygon(self.corners[k0]) if n else np.zeros((0, 2)))


def _robot(robot: Robot | str) -> Robot:
    return wbc.robots.load(robot) if isinstance(robot, str) else check_robot(robot)


def run_standing(ctrl: Controller, duration: float, disturbances=(), motion=None, armature: float | None = None,
                 friction: float = FRICTION, record=("q", "clearance")) -> StandRecord:
    """Simulate the controller's standing robot in MuJoCo on a floor of ``friction`` for duration
    s with the disturbances and the motion (:meth:`wbc.Simulator.run`'s), recording the feet
    (:class:`StandRecord`)."""
    robot = ctrl.robot
    sim = Simulator(robot, ctrl, engine="mujoco", floor=Floor(0.0, friction), armature=armature)
    n = int(round(duration / sim.dt))
    monitor = _Monitor(robot, sim, ctrl, n, friction)
    log = sim.run(duration, disturbance=[monitor, *disturbances], motion=motion, record=record)
    z0 = monitor.height[0]
    return monitor.record(log, z0)


def stand_push(robot: Robot | str = "g1_full", mode: str = "sum", duration: float = 10.0, pushes: int = 20,
               max_force: float | None = None, seed: int = 0, armature: float | None = None,
               record=("q", "clearance")) -> StandRecord:
    """Standing for ``duration`` s through ``pushes`` random pushes of 0.2 s on the root link or the
    torso (evenly spaced from 0.5 s, random horizontal direction, magnitude uniform in
    [max_force / 2, max_force]; default max_force PUSH_PER_KG N per kg of the robot's mass, at
    most PUSH_MAX: 60 N on G1, 150 N on TALOS). record: the Log's fields (:meth:`wbc.Simulator.run`)."""
    robot = _robot(robot)
    ctrl = humanoid_stack(robot, mode)
    pushes = integer("pushes", pushes, 0)
    duration = positive("duration", duration)
    if max_force is None:
        max_force = min(PUSH_PER_KG * pin.computeTotalMass(robot.model), PUSH_MAX)
    max_force = positive("max_force", max_force)
    rng = np.random.default_rng(seed)
    frames = [_base_frame(robot)] + [f for f in ("torso_link", "torso_2_link") if robot.model.existFrame(f)]
    spacing = (duration - 1.0) / max(pushes, 1)
    events = []
    for i in range(pushes):
        a = rng.uniform(0, 2 * np.pi)
        f = rng.uniform(0.5, 1.0) * max_force
        events.append(Push(frames[int(rng.integers(len(frames)))], [f * np.cos(a), f * np.sin(a), 0.0],
                           0.5 + i * spacing, 0.2))
    return run_standing(ctrl, duration, events, armature=armature, record=record)


#: reach_across: each hand's target past the body's midline (m), at least REACH_FORWARD m forward, and up
#: (the left hand at least REACH_UP above the right's, so that the forearms cross one over the other)
REACH_PAST, REACH_FORWARD, REACH_UP = 0.02, 0.08, 0.15
#: reach_across's gap: the hands' capsules at their targets (moved with the TCP, at the neutral
#: orientation) clear the body's capsules and each other by at least REACH_GAP of d_start, so that the
#: targets are reachable without contact while the arm-arm and arm-torso pairs stay within d_start
REACH_GAP = 0.8
#: m: the step by which reach_across moves a target forward (or the left one up) until it clears
REACH_STEP = 0.01
#: reach_across's TCP stiffness per kg of the robot (N/m/kg, as COM_PER_KG: 1000 N/m on G1's 33 kg,
#: 2800 N/m on TALOS's 93 kg), rotational stiffness (N m/rad) and posture stiffness (N m/rad): the
#: hands must outpull the posture and the skeleton; the targets are positions (the neutral
#: orientation, 0.5 rad from the crossed hands' at rest, would pull against the reach)
REACH_TCP_PER_KG, REACH_ROTATION, REACH_POSTURE = 30.0, 0.0, 2.0


def _subtree(model: pin.Model, root: int) -> set[int]:
    """The joints moved by joint root (itself included)."""
    out = {root}
    for j in range(root + 1, model.njoints):
        if model.parents[j] in out:
            out.add(j)
    return out


def reach_goals(robot: Robot, d_start: float | None = None) -> dict[str, np.ndarray]:
    """{arm: (3,) m} reach_across's TCP targets (world) for the robot at its neutral posture: each
    TCP REACH_PAST past the midline on the other side, REACH_FORWARD forward, the left one REACH_UP
    up; then, in REACH_STEP steps, every target forward until the capsules of its hand (the TCP's
    link's, moved with the TCP at the neutral orientation) clear the body's (every segment on
    neither arm) by REACH_GAP d_start, and the left target up (then forward again) until the two
    hands also clear each other by as much. d_start: the skeleton's (default ``robot.d_start``, else
    D_START, 0.10 m)."""
    gap = REACH_GAP * _d_start(robot, d_start)
    model, sk = robot.model, robot.skeleton
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.full(robot.neutral()))
    joint = np.asarray(sk.joint, dtype=int)
    ends = np.array([[data.oMi[int(j)].act(a), data.oMi[int(j)].act(b)]
                     for j, a, b in zip(joint, sk.a_joint, sk.b_joint, strict=True)])  # (segments, 2, 3)
    arms, hands, p0 = set(), {}, {}
    for name, arm in robot.arms.items():
        first = model.getJointId(robot.v_names[min(arm.joints)])
        arms |= _subtree(model, int(first))
        fid = robot.frame_id(arm.tcp)
        hands[name] = np.flatnonzero(joint == model.frames[fid].parentJoint)
        p0[name] = data.oMf[fid].translation.copy()
    body = np.flatnonzero([int(j) not in arms for j in joint])

    def clearance(i, shift_i, j, shift_j):
        a, b = ends[i] + shift_i, ends[j] + shift_j
        return float(np.min(closest_points(a[:, None, 0], a[:, None, 1], b[None, :, 0], b[None, :, 1])[4]
                            - sk.radius[i][:, None] - sk.radius[j][None, :]))

    goals = {}
    for name, p in p0.items():
        side = np.sign(p[1])
        goals[name] = p + [REACH_FORWARD, -side * REACH_PAST - p[1], REACH_UP if side > 0 else 0.0]
    left = next((n for n in goals if p0[n][1] > 0 and hands[n].size), None)
    right = next((n for n in goals if p0[n][1] < 0 and hands[n].size), None)
    for _ in range(1000):  # at most 10 m of steps
        for name in goals:  # forward, clear of the body
            while hands[name].size and body.size and clearance(hands[name], goals[name] - p0[name], body, 0.0) < gap:
                goals[name][0] += REACH_STEP
        if left is None or right is None or \
                clearance(hands[left], goals[left] - p0[left], hands[right], goals[right] - p0[right]) >= gap:
            break
        goals[left][2] += REACH_STEP  # the left hand up, clear of the right one
    return goals


def reach_across(robot: Robot | str = "g1_full", mode: str = "sum", duration: float = 4.0,
                 armature: float | None = None) -> StandRecord:
    """Both hands cross in front of the chest while standing: each TCP's target moves over 2 s
    (C1) from 0.5 s to its :func:`reach_goals` target (past the body's midline on the other side,
    forward, the left hand above the right, the hands' capsules clearing the body and each other by
    REACH_GAP d_start), so that the forearms pass one over the other and the arm-arm and
    arm-torso pairs bind; then holds. The stack's TCP and posture stiffness are
    REACH_TCP_PER_KG times the robot's mass and REACH_POSTURE, the hands' rotational stiffness
    REACH_ROTATION."""
    robot = _robot(robot)
    ctrl = humanoid_stack(robot, mode, tcp_stiffness=REACH_TCP_PER_KG * pin.computeTotalMass(robot.model),
                          posture_stiffness=REACH_POSTURE)
    sk = next(t for t in ctrl.tasks if isinstance(t, SkeletonAvoidance))
    goals = reach_goals(robot, sk.d_start)
    for name in robot.arms:
        task = next(t for t in ctrl.tasks if t.name == f"tcp_{name}")
        R0, p0 = (x.copy() for x in task.target_at(0.0))
        goal = goals[name]
        task.Kr = REACH_ROTATION

        def target(t, p0=p0, goal=goal, R0=R0):
            return pin.SE3(R0, p0 + _ramp((t - 0.5) / 2.0) * (goal - p0))

        task.set_target(target)
    return run_standing(ctrl, duration, armature=armature)


#: stand_push's default largest push: PUSH_PER_KG N per kg of the robot, at most PUSH_MAX N
PUSH_PER_KG, PUSH_MAX = 1.8, 150.0

#: N/m: the centre of mass's vertical stiffness in a squat on G1 (others: scaled by their mass)
SQUAT_STIFFNESS = 5000.0


def _ramp(x: float) -> float:
    """The C1 smoothstep of x clipped to [0, 1]."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def squat(robot: Robot | str = "g1_full", mode: str = "sum", depth: float = 0.10, duration: float = 6.0,
          armature: float | None = None) -> StandRecord:
    """Down by ``depth`` m and back: the centre of mass's target height follows a C1 ramp down over
    2 s from 0.5 s, holds 1 s, and comes back over 2 s; the hands' targets go down and up with it
    (the hands keep their place before the chest); the centre of mass's vertical stiffness is
    SQUAT_STIFFNESS on G1, scaled by the mass on others (the legs' posture, limits and the
    skeleton's thigh pairs resist a squat).
    ``record.log.q`` has the motion; the centre of mass's lowest target is ``depth`` below its start."""
    robot = _robot(robot)
    depth = positive("depth", depth)
    k = COM_PER_KG * pin.computeTotalMass(robot.model)
    ctrl = humanoid_stack(robot, mode, com_stiffness=(k, k, SQUAT_STIFFNESS / COM_PER_KG * k))
    com = next(t for t in ctrl.tasks if isinstance(t, CenterOfMass))
    c0 = com.target.copy()
    hands = [(t, *(x.copy() for x in t.target_at(0.0))) for t in ctrl.tasks if t.name.startswith("tcp_")]

    def lower(t: float) -> None:  # a motion: the targets at t
        drop = depth * (_ramp((t - 0.5) / 2.0) - _ramp((t - 3.5) / 2.0))
        com.target[2] = c0[2] - drop
        for task, R0, p0 in hands:
            task.set_target(pin.SE3(R0, p0 - [0.0, 0.0, drop]))

    return run_standing(ctrl, duration, motion=lower, armature=armature)
