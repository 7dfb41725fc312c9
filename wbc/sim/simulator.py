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

from wbc.checks import positive
from wbc.control.controller import Controller
from wbc.model.robot import Robot
from wbc.state import State

Disturbance = Callable[[float, State], np.ndarray]


@dataclass
class Log:
    """A simulation run, one row per control tick (N ticks, P pairs, nv joints).

    Attributes:
        t (N,) s; q, v, tau (N, nv): positions (rad), velocities (rad/s), applied torques (N m);
        tau_ext (N, nv): generalised external torque of the disturbances (N m);
        clearance (N, P): clearance of every skeleton pair (m); pair_names (P,);
        task_torques: {task name: (N, nv)}; V, U_c, T (N,): storage function, repulsion potential,
        kinetic energy (J); forces: {disturbance name: (N, 3)} the disturbance forces (N);
        saturated (N,) bool: the controller's torque exceeded a limit and was clipped;
        command_ratio (N,): max_i |tau_i| / effort_i of the controller's torque, before any clip;
        fallback: {tick index: reason} where the controller reported a fallback;
        repulsion (N, P): the avoidance task's repulsion magnitude h per pair (N), or None;
        targets: {impedance task name: (N, 3)} its target position (m);
        force_frames, force_targets: {disturbance name: frame name / target (3,)} of the pushes;
        d_start: the avoidance task's d_start (m), or None.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    tau_ext: np.ndarray
    clearance: np.ndarray
    pair_names: list[tuple[str, str]]
    task_torques: dict[str, np.ndarray]
    V: np.ndarray
    U_c: np.ndarray
    T: np.ndarray
    forces: dict[str, np.ndarray]
    saturated: np.ndarray
    command_ratio: np.ndarray
    fallback: dict[int, str] = field(default_factory=dict)
    repulsion: np.ndarray | None = None
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    force_frames: dict[str, str] = field(default_factory=dict)
    force_targets: dict[str, np.ndarray] = field(default_factory=dict)
    d_start: float | None = None

    @property
    def min_clearance(self) -> float:
        """Smallest clearance of any pair over the run (m); > 0 means no capsule touched."""
        return float(self.clearance.min())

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
        torque_limits: clip the commanded torque to the robot's effort limits (as the drives do)
            and flag the ticks where that happened.
    """

    def __init__(self, robot: Robot, controller: Controller, dt: float = 1e-3, torque_limits: bool = True):
        self.robot = robot
        self.controller = controller
        self.dt = positive("dt", dt)
        self.torque_limits = bool(torque_limits)

    def run(self, duration: float, q0: np.ndarray | None = None, v0: np.ndarray | None = None,
            disturbance: Disturbance | Sequence[Disturbance] | None = None,
            progress: bool | None = None, viewer=None) -> Log:
        """Simulate for `duration` s from (q0, v0) (defaults: robot.neutral(), zeros).

        disturbance: callables (t, state) -> generalised external torque (nv,), such as
        :class:`wbc.sim.scenarios.HumanPush`. progress: a tqdm bar; None shows one for runs longer than
        3 s outside pytest. viewer: a :class:`wbc.viz.LiveViewer` fed every tick (it redraws at its
        own rate).
        """
        robot, ctrl, dt = self.robot, self.controller, self.dt
        duration = positive("duration", duration)
        q = robot.neutral() if q0 is None else robot.check_configuration(q0, "q0").copy()
        v = np.zeros(robot.nv) if v0 is None else robot.check_velocity(v0, "v0").copy()
        dists = [] if disturbance is None else ([disturbance] if callable(disturbance) else list(disturbance))
        for k, dist in enumerate(dists):
            if not callable(dist):
                raise ValueError(f"disturbance[{k}] must be callable (t, state) -> tau_ext, got {dist!r}")
        n = int(round(duration / dt))
        nv, P = robot.nv, len(robot.skeleton.pairs)
        log = Log(t=np.arange(n) * dt, q=np.zeros((n, robot.nq)), v=np.zeros((n, nv)), tau=np.zeros((n, nv)),
                  tau_ext=np.zeros((n, nv)), clearance=np.zeros((n, P)), pair_names=list(ctrl.state.pairs.names),
                  task_torques={t.name: np.zeros((n, nv)) for t in ctrl.tasks}, V=np.zeros(n), U_c=np.zeros(n),
                  T=np.zeros(n), forces={_name(d, k): np.zeros((n, 3)) for k, d in enumerate(dists)},
                  saturated=np.zeros(n, dtype=bool), command_ratio=np.zeros(n))
        sca = [t for t in ctrl.tasks if hasattr(t, "d_start") and hasattr(t, "h")]
        imps = [t for t in ctrl.tasks if hasattr(t, "target_at")]
        if sca:
            log.repulsion, log.d_start = np.zeros((n, P)), sca[0].d_start
        log.targets = {t.name: np.zeros((n, 3)) for t in imps}
        for k, d in enumerate(dists):
            if hasattr(d, "frame") and hasattr(d, "target"):
                log.force_frames[_name(d, k)] = d.frame
                log.force_targets[_name(d, k)] = np.asarray(d.target, dtype=float).copy()
        if progress is None:
            progress = duration > 3.0 and "PYTEST_CURRENT_TEST" not in os.environ
        lo, hi = -robot.effort_limit, robot.effort_limit
        tau_ext = np.zeros(nv)
        for i in tqdm(range(n), disable=not progress, unit="tick", desc="simulating"):
            t = i * dt
            # the controller sees the last tick's external torque, as a joint torque sensor reports it
            tau = ctrl.compute(q, v, t, tau_ext)
            st = ctrl.state
            diag = ctrl.diagnostics
            log.command_ratio[i] = np.max(np.abs(tau) / robot.torque_limit)
            if self.torque_limits:
                clipped = np.clip(tau, lo, hi)
                log.saturated[i] = not np.array_equal(clipped, tau)
                tau = clipped
            tau_ext = np.zeros(nv)
            for k, dist in enumerate(dists):
                tau_ext += dist(t, st)
                f = getattr(dist, "last_force", None)
                if f is not None:
                    log.forces[_name(dist, k)][i] = f
            log.q[i], log.v[i], log.tau[i], log.tau_ext[i] = q, v, tau, tau_ext
            log.clearance[i] = st.pairs.clearance
            for k, name in enumerate(diag.task_names):
                log.task_torques[name][i] = diag.torques[k]
            log.V[i], log.U_c[i], log.T[i] = diag.V, diag.U_c, diag.T
            if diag.fallback:
                log.fallback[i] = diag.fallback
            if sca:
                log.repulsion[i] = sca[0].h
            for task in imps:
                log.targets[task.name][i] = task.target_at(t)[1]
            if viewer is not None:
                viewer.update(q, _overlay(log, i))
            qdd = st.solve(tau + tau_ext - st.nle)
            v = v + dt * qdd
            q = robot.integrate(q, dt * v)
        return log


def _overlay(log: Log, i: int):
    from wbc.viz import overlay_from_log

    return overlay_from_log(log, i)


def _name(dist, k: int) -> str:
    return getattr(dist, "name", None) or f"disturbance{k}"
