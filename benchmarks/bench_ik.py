"""Velocity (IK) mode with the skeleton, side by side with mink and pink on one problem.

The problem (the same for every library): a fixed-base two-arm robot (Justin with its coupled
torso; TALOS, its legs, head and grippers locked as in its spec; the dual Panda, whose wrist pairs
link5-link7 start within d_s at the neutral posture), its skeleton's capsules and pairs, and at
dt = 1 ms for 4 s:

- two TCP frame tasks, position cost 1, orientation cost 0.1; the left target holds the left TCP's
  neutral placement, the right target moves (minimum jerk, 2 s out and 2 s back) from the right
  TCP's neutral position through the left arm, to 0.15 m past the left TCP along the line between
  the two TCPs, orientation held;
- a posture task towards the neutral posture, cost 1e-2;
- joint position limits (gain 0.5 on the distance to the limit per tick, both mink and pink) and
  velocity limits (the URDF's);
- self-collision avoidance over the skeleton's pairs, security distance d_s = 0.02 m, influence
  (detection) distance d_i = 0.10 m, velocity-damper gain xi = 0.5: the damper
  d' >= -xi (d - d_s) / (d_i - d_s) for the pairs within d_i. Mapped as follows:

  * pink: ``SelfCollisionBarrier(gain=g, d_min=d_s, safe_displacement_gain=0)``: the CBF
    d' >= -g (d - d_s) on every pair, always (pink has no influence distance); g = xi / (d_i - d_s)
    = 6.25 1/s is the damper's slope. The barrier's safe-displacement cost is off so that the cost
    is the tasks' alone.
  * mink: ``CollisionAvoidanceLimit(gain=k, minimum_distance_from_collisions=d_s,
    collision_detection_distance=d_i)``: for the pairs within d_i, the displacement dq of the tick
    obeys -n^T J dq <= k (d - d_s) / dt, i.e. d' >= -(k / dt^2) (d - d_s) (mink's bound is divided
    by dt once more than a velocity would be); k = xi dt^2 / (d_i - d_s) = 6.25e-6 gives the same
    slope. ``mink (gain 0.5)`` runs mink with k = xi as given, which at 1 ms allows an approach
    of 500 (d - d_s) per tick: no damping until d_s, then d' >= 0.
  * the costs: mink and pink minimise |cost (J v - gain e)|^2, the cost weighing the residual;
    ours minimises (A v - gain e)^T W (A v - gain e) with the task's weights W (the normal
    equations' H = A^T W A), so ours gets the squared costs (position 1, orientation 0.01,
    posture 1e-4) and the three minimise the same function.
  * ours: ``wbc.kinematic.SkeletonDamper(d_influence=d_i, d_security=d_s, xi=xi)``: the damper's
    rows for the pairs within d_i in a ProxQP velocity QP, relaxed by one slack (cost 1e4) so
    that it stays feasible; ``KinematicController`` defaults otherwise (|v|^2 damping 1e-6,
    ``VelocityLimits`` gain 0.5 with the URDF's velocity limits).

Justin's torso_4 is coupled, q4 = -(q2 + q3): mink and pink get the model's 18 joints and the
coupling as a linear equality written as two inequalities (a Limit each, ``_Coupling``), with the
residual corrected in one tick; the dual Panda's fingers (locked at 0 in wbc's model, present in
MuJoCo's) are held at 0 the same way in mink. Their posture task covers the model's joints
(torso_4 included); ours covers the independent joints. mink's MuJoCo model is built from the
URDF the way ``wbc.sim.mujoco_plant`` does (its capsules, one geom per segment, and one site per
TCP at pinocchio's frame placement); mink's geom pairs are set to exactly the skeleton's pairs
(mink's own pair filter would drop pairs of welded or parent-child bodies and of contype 0 geoms).
pink's GeometryModel is the coal backend's of ``wbc.collision.pairs.PairEvaluator`` (a
coal.Capsule per segment, the pairs as collision pairs).

The libraries run tick by tick in one loop, in rotating order, each on its own state. A tick's
time is what a user's loop costs: setting the moving target, the solve, and the integration with
the kinematics update of the next tick (mink and pink: ``solve_ik`` then
``configuration.integrate_inplace``; ours: ``ctrl.compute`` then ``robot.integrate``), both QPs
with DAQP. After each tick, outside the timed region, every library's q is mapped to wbc's
independent q and measured with the same code: the smallest clearance over all pairs
(``PairEvaluator(robot).evaluate``), the TCP position errors, the joint limits. A tick whose solve
raises or returns a non-finite velocity counts as failed and holds still (v = 0).
Run: .venv/bin/python benchmarks/run.py --only ik
"""

from __future__ import annotations

import logging
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import stats  # noqa: E402

import wbc  # noqa: E402
from wbc.collision.pairs import PairEvaluator  # noqa: E402

DT = 1e-3  #: the tick (s)
DURATION = 4.0  #: the trajectory's length (s)
D_SECURITY = 0.02  #: d_s (m)
D_INFLUENCE = 0.10  #: d_i (m)
XI = 0.5  #: the velocity damper's gain
POSITION_COST, ORIENTATION_COST, POSTURE_COST = 1.0, 0.1, 1e-2
LIMIT_GAIN = 0.5  #: mink's and pink's configuration-limit gain
PAST = 0.15  #: how far past the left TCP the right target goes (m)
SOLVER = "daqp"  #: mink's and pink's QP solver (qpsolvers name)
ROBOTS = ("justin", "talos", "dual_panda")
LIBRARIES = ("wbc", "mink", "mink (gain 0.5)", "pink")


def pink_gain() -> float:
    """pink's barrier gain (1/s): the damper's slope xi / (d_i - d_s)."""
    return XI / (D_INFLUENCE - D_SECURITY)


def mink_gain(dt: float = DT) -> float:
    """mink's collision gain that gives the damper's slope (its bound is k (d - d_s) / dt on dq = v dt)."""
    return pink_gain() * dt * dt


# --- the problem ---------------------------------------------------------------------------------

def min_jerk(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s ** 3 * (10 - 15 * s + 6 * s * s)


class Problem:
    """The robot, its TCPs' neutral placements and the targets along the trajectory."""

    def __init__(self, name: str, ticks: int | None = None, dt: float = DT):
        self.name, self.dt = name, dt
        self.robot = robot = wbc.robots.load(name)
        if set(robot.arms) != {"left", "right"}:
            raise ValueError(f"{name}: needs arms 'left' and 'right', has {sorted(robot.arms)}")
        self.ticks = int(round(DURATION / dt)) if ticks is None else int(ticks)
        self.q0 = robot.neutral()
        self.tcp = {a: robot.arms[a].tcp for a in ("left", "right")}
        self.fid = {a: robot.frame_id(f) for a, f in self.tcp.items()}
        self.data = robot.model.createData()
        self.home = self.placements(self.q0)
        pl, pr = self.home["left"].translation, self.home["right"].translation
        u = (pl - pr) / np.linalg.norm(pl - pr)
        self.far = pl + PAST * u  #: the right target's turning point (m)
        # the right target's position per tick: out in the first half, back in the second
        k = np.arange(self.ticks + 1)
        half = 0.5 * self.ticks
        s = np.where(k <= half, min_jerk(k / half), min_jerk(2.0 - k / half))
        self.right = pr + s[:, None] * (self.far - pr)  #: (ticks + 1, 3)
        self.evaluator = PairEvaluator(robot)
        #: (pairs,) the pairs clear of d_s at the neutral posture
        self.neutral_clearance = self.evaluator.evaluate(self.q0).clearance.copy()
        self.clear = self.neutral_clearance >= D_SECURITY
        self.last_clear = np.inf
        sk = robot.skeleton
        self.pairs = len(sk.pairs)
        self.segments = len(sk.segments)

    def placements(self, q: np.ndarray) -> dict[str, pin.SE3]:
        """The TCPs' world placements at the independent q (a copy)."""
        model, data = self.robot.model, self.data
        pin.forwardKinematics(model, data, self.robot.full(q))
        return {a: pin.updateFramePlacement(model, data, f).copy() for a, f in self.fid.items()}

    def target(self, k: int, arm: str) -> pin.SE3:
        if arm == "left":
            return self.home["left"]
        return pin.SE3(self.home["right"].rotation, self.right[min(k, self.ticks)])

    def measure(self, k: int, q: np.ndarray) -> tuple[float, float, float, float]:
        """At tick k: the smallest clearance (m), the left and right TCP position errors (m) and
        the largest joint-limit excess (rad or m, model joints) of the independent q."""
        c = self.evaluator.evaluate(q, copy=False).clearance
        clearance = float(c.min())
        self.last_pair = int(np.argmin(c))
        self.last_clear = float(c[self.clear].min()) if self.clear.any() else np.inf
        pl = self.placements(q)
        e = [float(np.linalg.norm(pl[a].translation - self.target(k, a).translation)) for a in ("left", "right")]
        model = self.robot.model
        qm = self.robot.full(q)
        excess = float(max(0.0, np.max(qm - model.upperPositionLimit), np.max(model.lowerPositionLimit - qm)))
        return clearance, e[0], e[1], excess


# --- the runners: start(problem) -> runner with .tick(k) (timed) and .q() (wbc's independent q) ------

class _Wbc:
    """Ours: wbc.kinematic.KinematicController in qp mode."""

    def __init__(self, p: Problem):
        from wbc.kinematic import FrameTask, KinematicController, PostureTask, SkeletonDamper

        self.p, robot = p, p.robot
        # our weights w enter H = A^T diag(w) A; mink's and pink's costs weigh the residual, |cost (J v - e)|^2
        self.tasks = [FrameTask(robot, p.tcp[a], target=p.target(0, a), position_cost=POSITION_COST ** 2,
                                orientation_cost=ORIENTATION_COST ** 2) for a in ("left", "right")]
        self.tasks.append(PostureTask(robot, robot.neutral(), cost=POSTURE_COST ** 2))
        self.ctrl = KinematicController(robot, self.tasks, avoidance=SkeletonDamper(
            robot, d_influence=D_INFLUENCE, d_security=D_SECURITY, xi=XI), dt=p.dt, mode="qp")
        self._q = p.q0.copy()
        self.fallbacks = 0
        self.slack_ticks = 0
        self.paths = {"unconstrained": 0, "active set": 0, "solver": 0}  #: how each tick was answered

    def tick(self, k: int) -> bool:
        self.tasks[1].set_target(self.p.target(k, "right"))
        v = self.ctrl.compute(self._q)
        ok = v is not None and bool(np.all(np.isfinite(v)))
        self._q = self.p.robot.integrate(self._q, (v if ok else np.zeros(self.p.robot.nv)) * self.p.dt)
        return ok

    def after(self) -> None:
        """Outside the timed region: the controller's own failure report of the tick."""
        d = getattr(self.ctrl, "diagnostics", None)
        if d is not None and bool(getattr(d, "fallback", False)):
            self.fallbacks += 1
        if d is not None and float(getattr(d, "slack", 0.0)) > 1e-9:
            self.slack_ticks += 1
        if d is not None:
            status = str(d.status)
            self.paths[status if status == "unconstrained" else
                       "active set" if status.startswith("active set") else "solver"] += 1

    def q(self) -> np.ndarray:
        return self._q


def _joint_maps(robot: wbc.Robot, mj_model) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(pinocchio model q indices, MuJoCo qpos addresses, pinocchio v indices, MuJoCo dof addresses)
    of the model's joints (1-DoF joints only)."""
    import mujoco

    model = robot.model
    qi, qa, vi, va = [], [], [], []
    for j in range(1, model.njoints):
        jm = model.joints[j]
        if jm.nq != 1 or jm.nv != 1:
            raise ValueError(f"{model.names[j]}: only 1-DoF joints are mapped to MuJoCo")
        i = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, model.names[j])
        if i < 0:
            raise ValueError(f"MuJoCo's model has no joint {model.names[j]!r}")
        qi.append(jm.idx_q)
        qa.append(mj_model.jnt_qposadr[i])
        vi.append(jm.idx_v)
        va.append(mj_model.jnt_dofadr[i])
    return tuple(np.array(x, dtype=np.int64) for x in (qi, qa, vi, va))


def mujoco_model(robot: wbc.Robot):
    """The robot in MuJoCo for mink: the bare URDF, one capsule geom per segment
    (``wbc_<segment>``, as MujocoPlant places them) and one site per TCP (``wbc_tcp_<arm>``)."""
    import mujoco

    from wbc.sim.mujoco_plant import add_capsules, bare_urdf

    text, _ = bare_urdf(robot.urdf_path)
    with tempfile.TemporaryDirectory() as tmp:
        bare = Path(tmp) / Path(robot.urdf_path).name
        bare.write_text(text)
        spec = mujoco.MjSpec.from_file(str(bare))
    spec.compiler.fusestatic = False
    for geom in spec.geoms:
        geom.contype, geom.conaffinity = 0, 0
    add_capsules(spec, mujoco, robot, DT)
    model = robot.model
    for arm, spec_arm in robot.arms.items():
        frame = model.frames[model.getFrameId(spec_arm.tcp)]
        body = spec.joint(model.names[frame.parentJoint]).parent
        x, y, z, w = pin.Quaternion(frame.placement.rotation).coeffs()
        body.add_site(name=f"wbc_tcp_{arm}", pos=frame.placement.translation, quat=[w, x, y, z])
    return spec.compile()


def _hold_rows(robot: wbc.Robot, nv: int, q_index, v_index, locked: dict[int, float]):
    """C (m, nv), a function r(q) (m,) of the rows the solvers must hold at 0: each coupled joint's
    q_c - sum_j c_j q_j - offset, and each locked coordinate (index into q, into v): q - value."""
    model = robot.model
    rows, terms = [], []
    independent = set(robot.joint_names)
    for j in range(1, model.njoints):
        if model.names[j] in independent:
            continue
        k = model.idx_qs[j]  # the coupled joint's model q index, also its v index (1-DoF joints)
        row = np.zeros(nv)
        term = [(q_index[k], 1.0)]
        row[v_index[k]] = 1.0
        for col in np.flatnonzero(robot.coupling_q[k]):
            src = robot._q_index[col]
            row[v_index[src]] -= robot.coupling_q[k, col]
            term.append((q_index[src], -robot.coupling_q[k, col]))
        rows.append(row)
        terms.append((term, robot.coupling_offset[k]))
    for qa, (va, value) in locked.items():
        row = np.zeros(nv)
        row[va] = 1.0
        rows.append(row)
        terms.append(([(qa, 1.0)], value))
    C = np.array(rows).reshape(-1, nv)

    def residual(q: np.ndarray) -> np.ndarray:
        return np.array([sum(c * q[i] for i, c in term) - off for term, off in terms])

    return C, residual


def _locked_mujoco(robot: wbc.Robot, mj_model) -> dict[int, tuple[int, float]]:
    """{qpos address: (dof address, value)} of MuJoCo's joints that wbc's model does not have
    (the spec's locked joints: the Panda's fingers), held at the spec's value (default 0)."""
    import mujoco

    from wbc.model.urdf import locked_joints

    values = locked_joints(robot.source) if robot.source is not None else {}
    names = set(robot.model.names)
    out = {}
    for i in range(mj_model.njnt):
        n = mujoco.mj_id2name(mj_model, mujoco.mjtObj.mjOBJ_JOINT, i)
        if n not in names:
            out[int(mj_model.jnt_qposadr[i])] = (int(mj_model.jnt_dofadr[i]), float(values.get(n, 0.0)))
    return out


class _Mink:
    """mink: Configuration on the MuJoCo model, FrameTask on the TCP sites, PostureTask,
    ConfigurationLimit, VelocityLimit, CollisionAvoidanceLimit over the skeleton's pairs, and the
    coupling / locked joints as an equality (two inequalities)."""

    def __init__(self, p: Problem, gain: float | None = None):
        import mink
        import mujoco

        self.p, robot = p, p.robot
        self.mink = mink
        m = self.model = mujoco_model(robot)
        self.qi, self.qa, self.vi, self.va = _joint_maps(robot, m)
        q0 = np.zeros(m.nq)
        locked = _locked_mujoco(robot, m)
        for qa, (_, value) in locked.items():
            q0[qa] = value
        q0[self.qa] = robot.full(p.q0)[self.qi]
        self.cfg = mink.Configuration(m, q0)
        self.tasks = [mink.FrameTask(f"wbc_tcp_{a}", "site", position_cost=POSITION_COST,
                                     orientation_cost=ORIENTATION_COST) for a in ("left", "right")]
        posture = mink.PostureTask(m, cost=POSTURE_COST)
        posture.set_target(q0)
        self.tasks.append(posture)
        for task, a in zip(self.tasks[:2], ("left", "right"), strict=True):
            task.set_target(mink.SE3.from_matrix(p.target(0, a).homogeneous))
        sk = robot.skeleton
        names = [f"wbc_{s.name}" for s in sk.segments]
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names]
        collision = mink.CollisionAvoidanceLimit(m, [], gain=mink_gain(p.dt) if gain is None else gain,
                                                 minimum_distance_from_collisions=D_SECURITY,
                                                 collision_detection_distance=D_INFLUENCE)
        collision.geom_id_pairs = [(min(ids[a], ids[b]), max(ids[a], ids[b])) for a, b in sk.pair_index]
        collision.max_num_contacts = len(collision.geom_id_pairs)
        collision._init_broadphase(m)
        self.geom_pairs = collision.geom_id_pairs
        velocities = {robot.model.names[j]: float(robot.model.velocityLimit[robot.model.idx_vs[j]])
                      for j in range(1, robot.model.njoints)}
        self.limits = [mink.ConfigurationLimit(m, gain=LIMIT_GAIN), mink.VelocityLimit(m, velocities), collision]
        q_index = np.full(robot.model.nq, -1)
        q_index[self.qi] = self.qa
        v_index = np.full(robot.model.nv, -1)
        v_index[self.vi] = self.va
        C, residual = _hold_rows(robot, m.nv, q_index, v_index, {qa: lv for qa, lv in locked.items()})
        if len(C):
            self.limits.append(_mink_hold(mink, C, residual))
        self.nv = m.nv

    def tick(self, k: int) -> bool:
        mink = self.mink
        self.tasks[1].set_target(mink.SE3.from_matrix(self.p.target(k, "right").homogeneous))
        try:
            v = mink.solve_ik(self.cfg, self.tasks, self.p.dt, solver=SOLVER, limits=self.limits)
            ok = bool(np.all(np.isfinite(v)))
        except mink.NoSolutionFound:
            ok = False
        self.cfg.integrate_inplace(v if ok else np.zeros(self.nv), self.p.dt)
        return ok

    def after(self) -> None:
        pass

    def q(self) -> np.ndarray:
        qm = np.zeros(self.p.robot.model.nq)
        qm[self.qi] = self.cfg.q[self.qa]
        return self.p.robot.reduce(qm)

    def distances(self) -> np.ndarray:
        """MuJoCo's distance of every pair at the current configuration (m)."""
        import mujoco

        fromto = np.empty(6)
        return np.array([mujoco.mj_geomDistance(self.model, self.cfg.data, a, b, 10.0, fromto)
                         for a, b in self.geom_pairs])


def _mink_hold(mink, C, residual):
    class Hold(mink.Limit):
        """C dq = -r(q) as C dq <= -r and -C dq <= r."""

        def compute_qp_inequalities(self, configuration, dt):
            r = residual(configuration.q)
            return mink.Constraint(G=np.vstack([C, -C]), h=np.concatenate([-r, r]) + 1e-9)

    return Hold()


class _Pink:
    """pink: Configuration on the pinocchio model with the coal capsules, FrameTask, PostureTask,
    ConfigurationLimit, VelocityLimit, SelfCollisionBarrier over every pair, and the coupling as an
    equality (two inequalities)."""

    def __init__(self, p: Problem):
        import pink
        from pink.barriers import SelfCollisionBarrier
        from pink.limits import ConfigurationLimit, VelocityLimit

        self.p, robot = p, p.robot
        self.pink = pink
        model = robot.model
        co = PairEvaluator(robot, backend="coal")
        self.gmodel = co._gmodel
        self.cfg = pink.Configuration(model, model.createData(), robot.full(p.q0), collision_model=self.gmodel)
        self.tasks = [pink.FrameTask(p.tcp[a], position_cost=POSITION_COST, orientation_cost=ORIENTATION_COST)
                      for a in ("left", "right")]
        for task, a in zip(self.tasks, ("left", "right"), strict=True):
            task.set_target(p.target(0, a))
        posture = pink.PostureTask(cost=POSTURE_COST)
        posture.set_target(robot.full(p.q0))
        self.tasks.append(posture)
        self.barriers = [SelfCollisionBarrier(n_collision_pairs=len(self.gmodel.collisionPairs), gain=pink_gain(),
                                              safe_displacement_gain=0.0, d_min=D_SECURITY)]
        self.limits = [ConfigurationLimit(model, config_limit_gain=LIMIT_GAIN), VelocityLimit(model)]
        ident = np.arange(model.nq)
        C, residual = _hold_rows(robot, model.nv, ident, np.arange(model.nv), {})
        if len(C):
            self.limits.append(_pink_hold(pink, C, residual))

    def tick(self, k: int) -> bool:
        pink = self.pink
        self.tasks[1].set_target(self.p.target(k, "right"))
        try:
            v = pink.solve_ik(self.cfg, self.tasks, self.p.dt, solver=SOLVER, limits=self.limits,
                              barriers=self.barriers, safety_break=False)
            ok = v is not None and bool(np.all(np.isfinite(v)))
        except pink.exceptions.PinkError:
            ok = False
        self.cfg.integrate_inplace(v if ok else np.zeros(self.p.robot.model.nv), self.p.dt)
        return ok

    def after(self) -> None:
        pass

    def q(self) -> np.ndarray:
        return self.p.robot.reduce(self.cfg.q)

    def distances(self) -> np.ndarray:
        """coal's distance of every pair at the current configuration (m)."""
        return np.array([r.min_distance for r in self.cfg.collision_data.distanceResults])


def _pink_hold(pink, C, residual):
    from pink.limits import Limit

    class Hold(Limit):
        """C dq = -r(q) as C dq <= -r and -C dq <= r."""

        def compute_qp_inequalities(self, configuration, dt):
            r = residual(configuration.q)
            return np.vstack([C, -C]), np.concatenate([-r, r]) + 1e-9

    return Hold()


def start(library: str, p: Problem):
    """The runner of a library on the problem; ImportError when the library is not there."""
    if library == "wbc":
        return _Wbc(p)
    if library == "mink":
        return _Mink(p)
    if library == "mink (gain 0.5)":
        return _Mink(p, gain=XI)
    if library == "pink":
        return _Pink(p)
    raise ValueError(f"unknown library {library!r}; they are {LIBRARIES}")


def capsule_check(p: Problem, runners: dict) -> dict[str, float]:
    """Each library's own capsule distances against wbc's clearances at the start (m): the same capsules?"""
    ours = p.evaluator.evaluate(p.q0).clearance
    out = {}
    for name, r in runners.items():
        if hasattr(r, "distances"):
            out[name] = float(np.max(np.abs(r.distances() - ours)))
    return out


def versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {}
    for dist in ("mink", "pin-pink", "mujoco", "pin", "coal", "daqp", "proxsuite", "qpsolvers"):
        try:
            out[dist] = md.version(dist)
        except md.PackageNotFoundError:
            out[dist] = "not installed"
    return out


class _quiet:
    """pink warns (logging) at every tick outside the limits with safety_break=False: silenced."""

    def __enter__(self):
        self.level = logging.root.manager.disable
        logging.disable(logging.WARNING)

    def __exit__(self, *exc):
        logging.disable(self.level)


def measure(name: str, ticks: int | None = None, libraries: tuple[str, ...] = LIBRARIES, warmup: int = 50,
            passes: int = 1) -> dict:
    """Every library (that imports) on the problem of robot name, tick by tick in one loop (after
    warmup ticks at the start target on throwaway runners); passes runs of the whole trajectory,
    each on fresh runners, their tick times pooled (the figures of the motion are the first
    pass's; the later passes repeat it, ``repeat_q_diff`` says how exactly)."""
    p = Problem(name, ticks)
    runners, errors = {}, {}
    for lib in libraries:
        try:
            warm = start(lib, p)
        except ImportError as exc:
            errors[lib] = f"not available: {exc}"
            continue
        with _quiet():
            for _ in range(warmup):
                warm.tick(0)
        runners[lib] = start(lib, p)
    check = capsule_check(p, runners)
    n = p.ticks
    order = list(runners)
    times = {k: np.empty((passes, n)) for k in order}
    first = runners
    final = {}
    ok = {k: np.ones(n, dtype=bool) for k in order}
    clearance = {k: np.empty(n) for k in order}
    clear = {k: np.empty(n) for k in order}
    worst = {k: np.empty(n, dtype=np.int64) for k in order}
    err = {k: np.empty((n, 2)) for k in order}
    excess = {k: np.empty(n) for k in order}
    clock = time.perf_counter
    repeat_diff = {k: 0.0 for k in order}
    with _quiet():
        for rep in range(passes):
            if rep:
                runners = {lib: start(lib, p) for lib in order}
            for k in range(n):
                rot = k % max(1, len(order))
                for lib in order[rot:] + order[:rot]:
                    r = runners[lib]
                    t0 = clock()
                    okk = r.tick(k)
                    times[lib][rep, k] = clock() - t0
                    r.after()
                    if not rep:
                        ok[lib][k] = okk
                if rep:
                    continue
                for lib in order:  # measured at the tick's end, against the tick's next target
                    c, el, er, x = p.measure(k + 1, runners[lib].q())
                    clearance[lib][k], err[lib][k], excess[lib][k] = c, (el, er), x
                    clear[lib][k], worst[lib][k] = p.last_clear, p.last_pair
            for lib in order:
                if rep:
                    repeat_diff[lib] = max(repeat_diff[lib], float(np.max(np.abs(runners[lib].q() - final[lib]))))
                else:
                    final[lib] = runners[lib].q()
    runners = first
    out = {"robot": name, "versions": versions(), "solver": SOLVER, "nv": p.robot.nv, "model_nv": p.robot.model.nv,
           "segments": p.segments, "passes": passes,
           "pairs": p.pairs, "ticks": n, "dt": p.dt, "coupled": bool(p.robot.coupled),
           "min_clearance_neutral": float(p.neutral_clearance.min()),
           "pairs_within_d_s_neutral": [list(p.evaluator.result.names[i]) for i in np.flatnonzero(~p.clear)],
           "far_point_past_left_tcp_m": PAST, "capsule_check_m": check, "libraries": {}}
    for lib in order:
        st = stats(times[lib].ravel())
        e = err[lib]
        out["libraries"][lib] = {
            **st, "failed_ticks": int(np.count_nonzero(~ok[lib])),
            "fallback_ticks": int(getattr(runners[lib], "fallbacks", 0)),
            "slack_ticks": int(getattr(runners[lib], "slack_ticks", 0)),
            **({"paths": dict(runners[lib].paths)} if hasattr(runners[lib], "paths") else {}),
            "min_clearance": float(np.min(clearance[lib])),
            "min_clearance_clear_pairs": float(np.min(clear[lib])),
            "min_clearance_pair": list(p.evaluator.result.names[int(worst[lib][np.argmin(clearance[lib])])]),
            "min_clearance_tick": int(np.argmin(clearance[lib])),
            "right_error_mean": float(e[:, 1].mean()), "right_error_max": float(e[:, 1].max()),
            "left_error_mean": float(e[:, 0].mean()), "left_error_max": float(e[:, 0].max()),
            "limit_excess_max": float(excess[lib].max()), "limits_exceeded": bool(excess[lib].max() > 1e-6),
            "final_right_error": float(e[-1, 1]), "repeat_q_diff": repeat_diff[lib],
            "pass_medians_us": [float(np.median(t) * 1e6) for t in times[lib]]}
    for lib, msg in errors.items():
        out["libraries"][lib] = {"error": msg}
    return out


def source_state() -> dict[str, str]:
    """The git commit, and the uncommitted changes to wbc/kinematic at the time of the run."""
    import subprocess

    root = Path(__file__).resolve().parents[1]

    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True, timeout=10).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return "unknown"

    return {"commit": git("rev-parse", "--short", "HEAD"),
            "wbc_kinematic_uncommitted": git("status", "--porcelain", "wbc/kinematic")}


def run(ticks: int | None = None, robots: tuple[str, ...] = ROBOTS, passes: int = 3) -> list[dict]:
    """The problem on each robot (module docstring), all libraries interleaved tick by tick, passes
    runs of the trajectory each."""
    src = source_state()
    return [{**measure(name, ticks, passes=passes), "source": src} for name in robots]


def report(results: list[dict]) -> str:
    lines = ["velocity (IK) mode against mink and pink (per tick: target + solve + integrate; interleaved):"]
    for r in results:
        lines.append(f"  {r['robot']}: {r['segments']} segments, {r['pairs']} pairs, {r['ticks']} ticks, "
                     f"capsules vs wbc at neutral {r['capsule_check_m']}")
        for lib, x in r["libraries"].items():
            if "error" in x:
                lines.append(f"    {lib}: {x['error']}")
                continue
            lines.append(f"    {lib}: {x['median_us']:.0f}, p99 {x['p99_us']:.0f} us; min clearance "
                         f"{x['min_clearance']:.4f} m (pairs clear at neutral "
                         f"{x['min_clearance_clear_pairs']:.4f}); right TCP error mean {x['right_error_mean']:.4f} max "
                         f"{x['right_error_max']:.4f} m, left max {x['left_error_max']:.4f} m; failed "
                         f"{x['failed_ticks']}, fallback {x['fallback_ticks']}, slack {x['slack_ticks']}; limit excess "
                         f"{x['limit_excess_max']:.1e}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
