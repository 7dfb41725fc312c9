"""Rigid-body simulation of a controlled robot, with external forces.

Each step solves M(q) qdd = tau + tau_ext - h(q, v) in the robot's independent coordinates (so the
coupled torso joint is respected: q_model = S q, M = S^T M_model S, h = S^T h_model) and integrates
with the semi-implicit (symplectic) Euler scheme v <- v + dt qdd, q <- q (+) dt v (pinocchio's
integrate, :meth:`wbc.Robot.integrate`, so continuous joints and bases stay on their manifold).
pinocchio's ABA works on the model's own coordinates and cannot impose the coupling; the solve
uses the Cholesky factor and nonlinear effects that the controller's State already holds for the
tick, so the dynamics cost no second kinematics pass.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from wbc.checks import choice, integer, positive, same_sizes
from wbc.control.controller import Controller
from wbc.model.generate import LEG_WORDS, leaf_chains, named_like
from wbc.model.robot import Robot, check_robot
from wbc.sim.faults import Faults, Sensors
from wbc.sim.mujoco_plant import MujocoPlant
from wbc.state import State
from wbc.tasks import CartesianImpedance, SkeletonAvoidance

Disturbance = Callable[[float, State], np.ndarray]
Motion = Callable[[float], object]  #: f(t): moves external capsules (External.set) to where they are at t (s)


#: the plants a Simulator can step
ENGINES = ("own", "mujoco")

#: the fields a Log may record (``Simulator.run(record=...)``)
FIELDS = ("q", "v", "tau", "tau_ext", "clearance", "task_torques", "energy", "forces", "saturated", "repulsion",
          "targets")


@dataclass
class Peaks:
    """Extremes over every tick of a run, recorded or not (nv joints, P pairs).

    clearance (P,): smallest clearance of each pair (m, exact: PairEvaluator.clearances); speed
    (nv,): largest |v_i| / vmax_i; command (nv,): largest |tau_i| / effort_i the controller asked
    for, before the drives clipped;
    beyond (nv,): deepest excursion past a position limit (rad or m; 0 if none); dtau (nv,):
    largest per-tick change of the applied torque (N m); saturated, dropped, fallbacks: ticks
    where the drives clipped, where the command was lost, where the controller reported a fallback.
    """

    clearance: np.ndarray
    speed: np.ndarray
    command: np.ndarray
    beyond: np.ndarray
    dtau: np.ndarray
    saturated: int = 0
    dropped: int = 0
    fallbacks: int = 0


@dataclass
class Log:
    """A simulation run, one row per recorded tick (N rows, P pairs, nv joints).

    Attributes:
        t (N,) s; q, v, tau (N, nv): the plant's positions (rad), velocities (rad/s), applied
        torques (N m); tau_ext (N, nv): generalised external torque of the disturbances (N m);
        clearance (N, P): clearance of every skeleton pair (m, exact: PairEvaluator.clearances);
            pair_names (P,);
        task_torques: {task name: (N, nv)}; V, U_c, T (N,): storage function, repulsion potential,
        kinetic energy (J) (the "energy" field); forces: {disturbance name: (N, 3)} the disturbance
        forces (N); saturated (N,) bool: the drives clipped the controller's torque;
        command_ratio (N,): max_i |tau_i| / effort_i of the controller's torque, before any clip;
        fallback: {tick index: reason} of the first 1000 ticks where the controller reported one;
        repulsion (N, P): the avoidance task's repulsion magnitude h per pair (N), or None;
        targets: {impedance task name: (N, 3)} its target position (m);
        force_frames, force_targets: {disturbance name: frame name / target (3,)} of the pushes;
        d_start: the avoidance task's d_start (m), or None; every: one row per this many ticks;
        peaks: :class:`Peaks` over every tick;
        externals (N, E, 2, 3): world end points a, b (m) of the robot's E external capsules,
            static or moved by the run's motion, recorded whatever record asks, E = 0 without
            externals; external_names (E,).
    A field not recorded is None (an empty dict for task_torques, forces, targets).
    """

    t: np.ndarray
    q: np.ndarray | None
    v: np.ndarray | None
    tau: np.ndarray | None
    tau_ext: np.ndarray | None
    clearance: np.ndarray | None
    pair_names: list[tuple[str, str]]
    task_torques: dict[str, np.ndarray]
    V: np.ndarray | None
    U_c: np.ndarray | None
    T: np.ndarray | None
    forces: dict[str, np.ndarray]
    saturated: np.ndarray | None
    command_ratio: np.ndarray | None
    peaks: Peaks
    fallback: dict[int, str] = field(default_factory=dict)
    repulsion: np.ndarray | None = None
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    force_frames: dict[str, str] = field(default_factory=dict)
    force_targets: dict[str, np.ndarray] = field(default_factory=dict)
    d_start: float | None = None
    every: int = 1
    externals: np.ndarray | None = None
    external_names: list[str] = field(default_factory=list)

    @property
    def min_clearance(self) -> float:
        """Smallest clearance of any pair over the run, every tick (m); > 0 means no capsule touched."""
        return float(self.peaks.clearance.min()) if self.peaks.clearance.size else np.inf

    @property
    def nbytes(self) -> int:
        """Memory held by the log's arrays (bytes)."""
        arrays = [self.t, self.q, self.v, self.tau, self.tau_ext, self.clearance, self.V, self.U_c, self.T,
                  self.saturated, self.command_ratio, self.repulsion, self.externals,
                  *self.task_torques.values(), *self.forces.values(), *self.targets.values()]
        return int(sum(a.nbytes for a in arrays if a is not None))

    def pair(self, a: str, b: str) -> int:
        """Column of the pair (a, b) in clearance (either order)."""
        for k, names in enumerate(self.pair_names):
            if set(names) == {a, b}:
                return k
        raise ValueError(f"no pair ({a!r}, {b!r}); pairs are {self.pair_names}")


class Simulator:
    """Simulates ``robot`` under ``controller`` at a fixed step.

    Args:
        robot: the robot (the plant; the controller's model is the same).
        controller: a :class:`wbc.Controller`.
        dt: step (s), the control period.
        torque_limits: clip the applied torque to the drives' limits (the robot's effort limits,
            times ``faults.drive_limit``) and flag the ticks where that happened.
        faults: :class:`wbc.sim.faults.Faults` between the plant and the controller: measurement
            delay, noise, torque-estimate errors, weak drives, lost commands.
        engine: "own" (the semi-implicit Euler step on the State's M and h, see the module
            docstring; it has no ground, so a robot on a free base with legs is refused) or
            "mujoco" (:class:`wbc.sim.mujoco_plant.MujocoPlant`: MuJoCo's own dynamics of the URDF,
            with joint stops, capsule contacts, the couplings as tendon equalities, free and planar
            bases, and a floor).
        floor, armature: the MuJoCo plant's (:class:`~wbc.sim.mujoco_plant.MujocoPlant`); None
            leaves its defaults (a floor under a free base; no armature).
    """

    def __init__(self, robot: Robot, controller: Controller, dt: float = 1e-3, torque_limits: bool = True,
                 faults: Faults | None = None, engine: str = "own", floor=None, armature=None):
        self.robot = robot = check_robot(robot)
        if not isinstance(controller, Controller):
            raise ValueError(f"controller must be a wbc.Controller, got {controller!r}")
        mine = controller.robot
        if not same_sizes(mine, robot):
            raise ValueError(f"controller: its robot {mine.name!r} (nq = {mine.nq}, nv = {mine.nv}) is not the "
                             f"simulated robot {robot.name!r} (nq = {robot.nq}, nv = {robot.nv}); build the "
                             "controller with the simulated robot")
        self.controller = controller
        self.dt = positive("dt", dt)
        self.torque_limits = bool(torque_limits)
        if faults is not None and not isinstance(faults, Faults):
            raise ValueError(f"faults must be a wbc.sim.faults.Faults or None, got {faults!r}")
        self.faults = faults or Faults()
        self.engine = choice("engine", engine, ENGINES)
        self._mujoco = None
        if self.engine == "mujoco":
            options = {k: x for k, x in (("floor", floor), ("armature", armature)) if x is not None}
            self._mujoco = MujocoPlant(robot, self.dt, **options)
        else:
            if floor is not None or armature is not None:
                raise ValueError("floor and armature are the MuJoCo plant's: give engine='mujoco' with them")
            legs = legged(robot)
            if legs:
                raise ValueError(f"robot {robot.name!r} stands on a free base with legs ({', '.join(legs)}), and the "
                                 "own engine has no ground (it would float): simulate it with engine='mujoco', "
                                 "whose floor it stands on")

    @property
    def plant(self) -> MujocoPlant | None:
        """The MuJoCo plant (engine "mujoco"), or None for the own engine."""
        return self._mujoco

    def run(self, duration: float, q0: np.ndarray | None = None, v0: np.ndarray | None = None,
            disturbance: Disturbance | Sequence[Disturbance] | None = None,
            progress: bool | None = None, viewer=None, record: Sequence[str] | None = None,
            every: int = 1, motion: Motion | Sequence[Motion] | None = None) -> Log:
        """Simulate for `duration` s from (q0, v0) (defaults: robot.neutral(), zeros; in MuJoCo, a
        free-base robot's neutral posture lowered or raised onto the floor, :meth:`MujocoPlant.on_floor
        <wbc.sim.mujoco_plant.MujocoPlant.on_floor>`).

        disturbance: callables (t, state) -> generalised external torque (nv,), such as
        :class:`wbc.sim.scenarios.HumanPush`; they read the plant's state. progress: a tqdm bar;
        None shows one for runs longer than 3 s outside pytest. viewer: a
        :class:`wbc.viz.LiveViewer` fed every recorded tick (it redraws at its own rate).
        record: the fields to keep (:data:`FIELDS`), None for all; every: keep one tick in this
        many. ``log.peaks`` holds the extremes over every tick either way, so a long run can keep
        little: ``record=("q", "clearance"), every=10`` holds 0.3 kB per recorded tick on Justin.
        motion: callables f(t), each called at every tick's time t (s) before the controller
        computes, that move the robot's external capsules (:meth:`wbc.External.set`, e.g. a
        tracked person from a recording); ``log.externals`` records where the capsules are.
        """
        robot, ctrl, dt = self.robot, self.controller, self.dt
        duration = positive("duration", duration)
        every = integer("every", every, 1)
        fields = _fields(record)
        unknown = sorted(str(f) for f in fields - set(FIELDS))
        if unknown:
            raise ValueError(f"record: unknown fields {unknown}; they are {FIELDS}")
        q = robot.neutral() if q0 is None else robot.check_configuration(q0, "q0").copy()
        if q0 is None and self._mujoco is not None and self._mujoco.base == "free" and self._mujoco.floor is not None:
            q = self._mujoco.on_floor(q)
        v = np.zeros(robot.nv) if v0 is None else robot.check_velocity(v0, "v0").copy()
        try:
            dists = [] if disturbance is None else ([disturbance] if callable(disturbance) else list(disturbance))
        except TypeError:
            raise ValueError(f"disturbance must be None, a callable (t, state) -> tau_ext or a list of them, "
                             f"got {disturbance!r}") from None
        for k, dist in enumerate(dists):
            if not callable(dist):
                raise ValueError(f"disturbance[{k}] must be callable (t, state) -> tau_ext, got {dist!r}")
        try:
            motions = [] if motion is None else ([motion] if callable(motion) else list(motion))
        except TypeError:
            raise ValueError(f"motion must be None, a callable f(t) or a list of them, got {motion!r}") from None
        for k, f in enumerate(motions):
            if not callable(f):
                raise ValueError(f"motion[{k}] must be callable f(t) (t in s), got {f!r}")
        n = int(round(duration / dt))
        rows = (n + every - 1) // every
        nv, P = robot.nv, len(robot.skeleton.pairs)

        def arr(name, *shape, dtype=float):
            return np.zeros((rows, *shape), dtype=dtype) if name in fields else None

        sca = [t for t in ctrl.tasks if isinstance(t, SkeletonAvoidance)]
        imps = [t for t in ctrl.tasks if isinstance(t, CartesianImpedance)]
        inf = np.full(P, np.inf)
        log = Log(t=np.arange(0, n, every) * dt, q=arr("q", robot.nq), v=arr("v", nv), tau=arr("tau", nv),
                  tau_ext=arr("tau_ext", nv), clearance=arr("clearance", P), pair_names=list(ctrl.state.pairs.names),
                  task_torques={t.name: np.zeros((rows, nv)) for t in ctrl.tasks} if "task_torques" in fields else {},
                  V=arr("energy"), U_c=arr("energy"), T=arr("energy"),
                  forces={_name(d, k): np.zeros((rows, 3)) for k, d in enumerate(dists)} if "forces" in fields else {},
                  saturated=arr("saturated", dtype=bool), command_ratio=arr("saturated"),
                  peaks=Peaks(inf.copy(), np.zeros(nv), np.zeros(nv), np.zeros(nv), np.zeros(nv)), every=every)
        sk = robot.skeleton
        E = len(sk.externals)
        ext_ends = np.swapaxes(sk.local_ends[:, len(sk.segments) - E:], 0, 1)  # (E, 2, 3) a view: world end points
        log.externals, log.external_names = np.zeros((rows, E, 2, 3)), [e.name for e in sk.externals]
        if sca:
            log.d_start = sca[0].d_start
            log.repulsion = arr("repulsion", P)
        if "targets" in fields:
            log.targets = {t.name: np.zeros((rows, 3)) for t in imps}
        for k, d in enumerate(dists):
            if hasattr(d, "frame") and hasattr(d, "target"):
                log.force_frames[_name(d, k)] = d.frame
                log.force_targets[_name(d, k)] = np.asarray(d.target, dtype=float).copy()
        if progress is None:
            progress = duration > 3.0 and "PYTEST_CURRENT_TEST" not in os.environ
        ctrl.reset()
        mj = self._mujoco
        if mj is not None:
            mj.reset(q, v)
        faults = self.faults
        sensors = Sensors(robot, faults, dt)
        # the plant has its own State when what the controller's State holds differs from it
        # (measurement faults, or the controller's own prediction or velocity filter)
        plant = ctrl.state if faults.measurement_exact and ctrl.state_is_measurement else State(robot)
        limit = sensors.drive_limit
        speed_limit, limited = robot.speed_limit, robot.limited
        lower, upper, qi = robot.lower_v, robot.upper_v, robot.q_index_of_v
        pk = log.peaks
        exact_clearance = np.empty(len(robot.skeleton.pairs))  # each tick's, the certified pairs' too
        tau_ext = np.zeros(nv)
        tau_prev = None
        shape, outs = (nv,), [None] * len(dists)
        # a free base has no drive: its coordinates' torque is neither applied nor logged
        unactuated = None if mj is None or mj.actuated.all() else ~mj.actuated
        for i in tqdm(range(n), disable=not progress, unit="tick", desc="simulating"):
            t = i * dt
            for f in motions:
                f(t)
            # the controller sees the last tick's external torque, as a joint torque sensor reports it
            tm, qm, vm, ext = sensors.measure(t, q, v, tau_ext)
            if tau_prev is not None and sensors.dropped():
                tau = tau_prev
                pk.dropped += 1
                diag = None
            else:
                tau = ctrl.compute(qm, vm, tm, ext)
                diag = ctrl.diagnostics
                if ctrl.floating:  # the drives' torques, zero on the unactuated coordinates
                    tau = robot.expand_torque(tau)
                if unactuated is not None:
                    tau = np.where(unactuated, 0.0, tau)
            if plant is not ctrl.state or diag is None:  # a lost command left ctrl.state at the last tick
                plant.update(q, v, t)
            ratio = np.abs(tau) / robot.torque_limit
            np.maximum(pk.command, ratio, out=pk.command)
            sat = False
            if self.torque_limits:
                clipped = np.clip(tau, -limit, limit)
                sat = not np.array_equal(clipped, tau)
                tau = clipped
            pk.saturated += sat
            if tau_prev is not None:
                np.maximum(pk.dtau, np.abs(tau - tau_prev), out=pk.dtau)
            tau_prev = tau
            tau_ext = np.zeros(nv)
            if dists:
                for k, dist in enumerate(dists):
                    out = outs[k] = dist(t, plant)
                    try:
                        ok = np.shape(out) == shape
                        if ok:
                            tau_ext += out
                    except (TypeError, ValueError):  # ragged, strings, complex
                        ok = False
                    if not ok:
                        raise _bad_disturbance(dists, k, out, t, nv)
                if not np.isfinite(tau_ext).all():
                    bad = next((k for k, out in enumerate(outs) if not np.isfinite(out).all()), None)
                    raise _bad_disturbance(dists, bad, None if bad is None else outs[bad], t, nv)
            clearance = plant.evaluator.clearances(exact_clearance)
            np.minimum(pk.clearance, clearance, out=pk.clearance)
            np.maximum(pk.speed, np.abs(v) / speed_limit, out=pk.speed)
            qv = q[qi]
            np.maximum(pk.beyond, np.where(limited, np.maximum(qv - upper, lower - qv), 0.0), out=pk.beyond)
            if diag is not None and diag.fallback:
                pk.fallbacks += 1
                if len(log.fallback) < 1000:
                    log.fallback[i] = diag.fallback
            if i % every == 0:
                self._record(log, i // every, q, v, tau, tau_ext, clearance, diag, dists, sca, imps, t, sat, ratio)
                log.externals[i // every] = ext_ends
                if viewer is not None:
                    viewer.update_from_log(q, log, i // every)
            if mj is not None:
                q, v = mj.step(tau, tau_ext)
            else:
                qdd = plant.solve(tau + tau_ext - plant.nle)
                v = v + dt * qdd
                q = robot.integrate(q, dt * v)
        return log

    @staticmethod
    def _record(log: Log, r: int, q, v, tau, tau_ext, clearance, diag, dists, sca, imps, t: float, sat: bool,
                ratio: np.ndarray) -> None:
        """Row r of the recorded fields (clearance: every pair's exact clearance, (P,) m)."""
        for name, value in (("q", q), ("v", v), ("tau", tau), ("tau_ext", tau_ext),
                            ("clearance", clearance)):
            a = getattr(log, name)
            if a is not None:
                a[r] = value
        if log.saturated is not None:
            log.saturated[r], log.command_ratio[r] = sat, ratio.max()
        if diag is not None:
            for k, name in enumerate(diag.task_names):
                if name in log.task_torques:
                    log.task_torques[name][r] = diag.torques[k]
            if log.V is not None:
                log.V[r], log.U_c[r], log.T[r] = diag.V, diag.U_c, diag.T
        for k, dist in enumerate(dists):
            f = getattr(dist, "last_force", None)
            if f is not None and log.forces:
                log.forces[_name(dist, k)][r] = f
        if sca and log.repulsion is not None:
            log.repulsion[r] = sca[0].h
        for task in imps:
            if task.name in log.targets:
                log.targets[task.name][r] = task.target_at(t)[1]


def _name(dist, k: int) -> str:
    return getattr(dist, "name", None) or f"disturbance{k}"


def _fields(record) -> set:
    """The fields to record: record is None (all), a field's name or a sequence of names."""
    if record is None:
        return set(FIELDS)
    if isinstance(record, str):
        return {record}
    try:
        names = list(record)
    except TypeError:
        names = None
    if names is None or not all(isinstance(f, str) for f in names):
        raise ValueError(f"record must be None, a field name or a list of field names of {FIELDS}, got {record!r}")
    return set(names)


def _bad_disturbance(dists, k: int | None, out, t: float, nv: int) -> ValueError:
    """The error of a disturbance whose output at t is not (nv,) finite numbers (k None: every
    output is finite, their sum is not)."""
    if k is None:
        return ValueError(f"disturbance: the sum of the disturbances' torques is not finite at t = {t:.6g} s")
    try:
        got = f"shape {np.shape(out)}" if np.shape(out) != (nv,) else f"{np.asarray(out)!r}"
    except ValueError:
        got = repr(out)
    return ValueError(f"disturbance[{k}] ({_name(dists[k], k)!r}) must return the external torque as {nv} finite "
                      f"numbers (N m), got {got} at t = {t:.6g} s")


def legged(robot: Robot) -> list[str]:
    """The TCP frames of the leg chains of a robot on a free-flyer base (:func:`wbc.model.generate.leaf_chains`:
    a chain of any length whose joints or TCP are named like a leg's, LEG_WORDS, or one of several
    reaching the model's lowest frame); empty for any other robot."""
    model = robot.model
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        return []
    return [c.tcp for c in leaf_chains(model) if c.role == "leg" or named_like((c.tcp, *c.joints), LEG_WORDS)]
