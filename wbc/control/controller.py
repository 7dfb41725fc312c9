"""The controller: one State per tick, every task read from it, the torques combined (eq. 21),
by priority levels (:mod:`wbc.control.priority`) and through the QP filter (:mod:`wbc.qp`)."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numba
import numpy as np

from wbc.checks import choice, flag, positive, read_only, same_sizes, scalar
from wbc.collision.config import PairConfig
from wbc.collision.repulsion import smoothstep
from wbc.compiled import announcing
from wbc.control.balance import Balance
from wbc.control.diagnostics import Diagnostics
from wbc.control.loop import DELAY_MARGIN, EXT_CUTOFF, OBSERVER_CUTOFF, loop_rates
from wbc.control.observer import EstimateError
from wbc.control.oscillation import HOLD_OFF, MAX_REDUCTIONS, OscillationWatch
from wbc.control.plausibility import Held, Plausibility, compile_hold, q_bounds, symmetric
from wbc.control.priority import prioritised, prioritised_torque, qp_levels, resolve_levels
from wbc.control.saturation import saturate
from wbc.control.task import Task
from wbc.model.robot import Robot, check_robot
from wbc.qp import QPSettings, TorqueQP
from wbc.qp.constraints import Constraint
from wbc.qp.solvers import Solver
from wbc.state import State

MODES = ("sum", "qp")

__all__ = ["MODES", "Controller", "Diagnostics", "Plausibility"]


@numba.njit(cache=True, error_model="numpy")
def _sum_rows(rows, U, out, bad):  # pragma: no cover - compiled
    """out = sum of the rows whose entries and potential U[k] are all finite; a row that is not is
    zeroed, its U set to 0 and bad[k] set. Returns True if every row was finite."""
    out[:] = 0.0
    all_ok = True
    for k in range(rows.shape[0]):
        ok = np.isfinite(U[k])
        for j in range(rows.shape[1]):
            if not np.isfinite(rows[k, j]):
                ok = False
        bad[k] = not ok
        if ok:
            for j in range(rows.shape[1]):
                out[j] += rows[k, j]
        else:
            rows[k] = 0.0
            U[k] = 0.0
            all_ok = False
    return all_ok


class Controller:
    """Combines tasks into a joint torque.

    Args:
        robot: the robot.
        tasks: the task objects (:class:`wbc.tasks.Task` subclasses: a name and ``compute(state,
            out)``, and the hooks Task declares); their names must be distinct. Library and user
            tasks are called the same way.
        mode: "sum": tau = sum of the tasks' torques (eq. 21); "qp": the torque nearest to that sum
            (metric M^-1) that keeps every pair's barrier, the torque limits and the joint limits
            (:mod:`wbc.qp`).
        levels: priority levels, highest first: lists of tasks (or task names), every task in one
            level (:mod:`wbc.control.priority`); None sums all tasks (eq. 21).
        backend: pair evaluation backend of the State, "analytic" or "coal".
        qp_solver: a :class:`wbc.qp.solvers.Solver`, "proxqp" or "qpsolvers:<name>"
            (:func:`wbc.qp.available_solvers`).
        qp_settings: :class:`wbc.qp.QPSettings`.
        constraints: further :class:`wbc.qp.constraints.Constraint` objects for the QP.
        blend_time: when ``mode`` changes between ticks, the torque moves from the old mode's to
            the new mode's over this time (s), with a C1 ramp; a switch back during a blend turns
            the ramp around where it stands.
        period: the control period (s).
        delay: the time (s) from measurement to torque beyond one period, if known (sensor
            filtering, bus, drive latency): the controller predicts the state over it. The period,
            the filter's lag and delay_margin bound every task's damping and stiffness
            (``state.max_damping_rate``, ``state.max_stiffness_rate``,
            :func:`wbc.control.loop.loop_rates`; docs/theory.md, "Delay").
        velocity_cutoff: None, or the cut-off frequency (Hz) of a first-order low-pass filter on the
            measured v (for velocities differentiated from encoders); its lag 1 / (2 pi f_c) counts
            as delay in the damping bound.
        delay_margin: a delay (s) beyond ``delay`` that the gains tolerate without being told of
            it (a loop slower than its owner thinks); it enters the damping and stiffness bounds,
            not the prediction. None: 3 ms (:data:`wbc.control.loop.DELAY_MARGIN`) when no delay is
            told and the tasks are summed, 0 when a delay is told (it was measured, and the
            prediction covers it; a guess 2 ms off is held) or with priority levels (their
            null-space motion needs the full damping bound: with a 1 ms margin the master/slave
            experiment's slave arm oscillated at up to 12 rad/s; tell a levelled controller its
            delay). 0 gives the gains of a loop whose delay is known exactly.
        oscillation_watch: watch the measured velocity for the growing 40-80 Hz oscillation of a
            loop slower than the bounds assume (:mod:`wbc.control.oscillation`); None: on when the
            tasks are summed, off with priority levels (the master/slave experiment's null-space
            motion set it off with no delay, and lower damping made that motion worse). When a
            joint oscillates, halve the damping bound and quarter the stiffness bound (as for a
            loop twice as slow), at most MAX_REDUCTIONS (2) times a run and once per HOLD_OFF s,
            said in the tick's fallback and counted in ``ctrl.gain_reductions``; ``reset``
            restores them.
        torque_limit: the drives' limits (nv,) N m that the sum mode's torque keeps, safety first
            (:mod:`wbc.control.saturation`: the unprotected tasks are scaled down before the
            protected ones are touched); None: the robot's effort limits (``robot.torque_limit``);
            False: no saturation. The QP mode has the torque limits as hard bounds.
        plausibility: the bounds of a plausible sample of q, v and tau_ext
            (:class:`wbc.control.plausibility.Plausibility`; None: its defaults, q within the limits
            +- max(1, 50 % of the range), |v| within max(100x the speed limits, 10), |tau_ext| within
            max(10x the effort limits, 10)). An implausible entry is held (:mod:`wbc.control.plausibility`; for at
            most 2 ticks in a row, then taken as measured), named in ``diagnostics.implausible``
            and the fallback, and counted in ``ctrl.implausible_count``.

    Building the controller calls every task once, on the State at the neutral posture, so that
    no tick compiles. ``compute(q, v, t)`` returns tau (nv,) and keeps the tick's :class:`Diagnostics` in
    ``ctrl.diagnostics``; ``ctrl.state`` is the tick's :class:`wbc.state.State`. The tasks that
    declare a ``pair_d_start`` (the skeleton's avoidance) make ``ctrl.pair_config``, the
    :class:`wbc.collision.config.PairConfig` handed to the State (the pairs whose Jacobians it
    computes) and to the QP (its barrier rows).
    """

    @announcing("the first controller")
    def __init__(self, robot: Robot, tasks: Sequence, mode: str = "sum", levels: Sequence[Sequence] | None = None,
                 backend: str = "analytic", qp_solver: str | Solver = "proxqp", qp_settings: QPSettings | None = None,
                 blend_time: float = 0.2, constraints: Sequence[Constraint] = (), period: float = 1e-3,
                 delay: float = 0.0, velocity_cutoff: float | None = None, delay_margin: float | None = None,
                 oscillation_watch: bool | None = None, torque_limit=None,
                 plausibility: Plausibility | None = None):
        self.robot = robot = check_robot(robot)
        try:
            self.tasks = list(tasks)
        except TypeError:
            raise ValueError(f"tasks must be a list of wbc.tasks.Task objects, got {tasks!r}") from None
        P = len(robot.skeleton.pairs)
        for k, task in enumerate(self.tasks):
            if not (isinstance(task, Task) and isinstance(task.name, str)):
                raise ValueError(f"tasks[{k}] must be a wbc.tasks.Task (a subclass with a name and "
                                 f"compute(state, out)), got {task!r}")
            _check_task_robot(k, task, robot)
            _check_task_pairs(k, task, P)
        names = [t.name for t in self.tasks]
        if len(set(names)) != len(names):
            raise ValueError(f"tasks must have distinct names, got {names}")
        self.task_names = names
        self._mode = choice("mode", mode, MODES)
        self._blend_from: str | None = None
        self._blend_start: float | None = None
        self._blend_x, self._blend_carry = 1.0, 0.0  # the ramp's argument at the last tick; its start
        self.blend_time = scalar("blend_time", blend_time)
        self._avoidance = [k for k, t in enumerate(self.tasks) if t.pair_d_start is not None]
        for k in self._avoidance:
            sca = self.tasks[k]
            if levels is None and (sca.master or sca.slaves):
                raise ValueError(f"task {sca.name!r} names a master or slaves: give the controller its priority "
                                 "levels, e.g. levels=[[gravity, master_tcp], [avoidance], [slave_tcp, posture]]")
        #: priority levels as task indices, highest first, or None (all tasks summed)
        self.levels = None if levels is None else resolve_levels(self.tasks, levels)
        #: per pair, the largest d_start of the avoidance tasks, and the Jacobian cut-off: the State's and the QP's
        self.pair_config = PairConfig.from_distances(P, [self.tasks[k].pair_d_start for k in self._avoidance])
        self.state = State(robot, backend, pairs=self.pair_config)
        self.period, self.delay = positive("period", period), scalar("delay", delay)
        self.velocity_cutoff = None if velocity_cutoff is None else positive("velocity_cutoff", velocity_cutoff)
        lag = 0.0 if velocity_cutoff is None else 1.0 / (2.0 * np.pi * self.velocity_cutoff)
        if delay_margin is None:
            delay_margin = DELAY_MARGIN if self.delay == 0.0 and self.levels is None else 0.0
        self.delay_margin = scalar("delay_margin", delay_margin)
        #: the gain bounds the loop allows, before any lowering by the oscillation watch
        self.loop_rates = loop_rates(self.period, self.delay, lag, self.delay_margin)
        self.state.max_damping_rate, self.state.max_stiffness_rate = self.loop_rates
        watching = flag("oscillation_watch", oscillation_watch, none=True)
        self._watch = OscillationWatch(robot.speed_limit, period) \
            if (self.levels is None if watching is None else watching) else None
        #: how many times the oscillation watch halved the loop's bounds in this run (each as for a loop
        #: twice as slow), and the time of the last
        self.gain_reductions, self._lowered_at = 0, -np.inf
        # the filter's weight per tick, and its state (None until the first tick)
        self._alpha = 1.0 if velocity_cutoff is None else 1.0 - np.exp(-2.0 * np.pi * self.velocity_cutoff * period)
        self._v_filtered: np.ndarray | None = None
        # tau_ext low-passed for the prediction and for the QP (EXT_CUTOFF, docs/theory.md "Delay"),
        # from zero (the observer of the estimate's error starts from zero too), and their weights per tick
        self._ext_filtered = np.zeros((2, robot.nv))
        self._ext_alpha = 1.0 - np.exp(-2.0 * np.pi * np.array(EXT_CUTOFF) * period)
        self._ext_used = np.zeros((2, robot.nv))
        #: the observed error of the tau_ext estimate (:class:`wbc.control.observer.EstimateError`),
        #: added to it where a controller told its delay predicts with it
        self.estimate_error = EstimateError(robot.nv, period, OBSERVER_CUTOFF)
        self._applied: np.ndarray | None = None  # the torque applied between the last two measurements
        self._t_last = -np.inf
        #: the torques of the last delay / period ticks, for the prediction over the delay
        self._inflight: deque = deque(maxlen=int(round(self.delay / self.period)))
        for task in self.tasks:
            for frame in task.frames:
                self.state.track(frame)
        self._names = self.state.pairs.names
        #: the contact tasks, and on a robot with unactuated coordinates the sum mode's force distribution
        self.contacts = [t for t in self.tasks if t.generators > 0]
        self.floating = robot.na < robot.nv
        if self.contacts and not self.floating:
            raise ValueError(f"contact tasks {[c.name for c in self.contacts]} need a robot with unactuated joints "
                             f"(a free base, robot.unactuated); robot {robot.name!r} actuates every joint")
        self.balance = Balance(robot, self.contacts) if self.floating else None
        self.qp = TorqueQP(robot, self.pair_config, qp_solver, qp_settings, constraints, contacts=self.contacts)
        #: the avoidance task whose active pairs the diagnostics record, if any
        self._first_avoidance = self.tasks[self._avoidance[0]] if self._avoidance else None
        self._no_pairs = np.zeros(len(self._names), dtype=bool)
        self._calls = [task.compute for task in self.tasks]
        self._shape = (len(self.tasks), robot.nv)
        self._bad = np.zeros(len(self.tasks), dtype=np.bool_)
        self._tau_ext = np.zeros(robot.nv)
        self._protected = np.array([bool(t.protected) for t in self.tasks], dtype=np.bool_)
        self.torque_limit = torque_limit
        self.plausibility = plausibility
        self.diagnostics: Diagnostics | None = None
        self._warm_tick()
        if self._mode == "qp":
            self.qp.warm(self.state)

    def _warm_tick(self) -> None:
        """Compile (or load from numba's cache) every kernel of the summation path, on the State
        at the neutral posture: every task once, the sum, the saturation and the priority
        projection, so that the first tick of the control loop compiles nothing (it took 20 ms
        with a warm cache, seconds on an empty one)."""
        st, rows = self.state, np.empty(self._shape)
        U = self._task_torques(st, rows)
        tau = np.empty(self._shape[1])
        _sum_rows(rows, U, tau, self._bad)
        if self.levels is not None:
            tau = prioritised_torque(st, rows, self.levels, self.tasks)
        saturate(tau, rows, self._protected, self.robot.torque_limit, np.empty_like(tau))
        if self.floating:
            self.balance.distribute(st, tau, 0.0)

    def _task_torques(self, st: State, rows: np.ndarray) -> np.ndarray:
        """Each task's torque into its row of rows (tasks, nv), N m; returns their potentials
        (tasks,), J (a loop that writes each into its place: a list made into an array took 1.7 us
        more for six tasks)."""
        U = np.empty(rows.shape[0])
        for k, compute in enumerate(self._calls):
            U[k] = compute(st, rows[k])
        return U

    @property
    def torque_limit(self) -> np.ndarray | None:
        """The sum mode's torque limits (nv,) N m, or None (no saturation). Set None for the
        robot's effort limits, False for none, or (nv,) limits > 0 (validated). A read-only view:
        set the attribute to change the limits."""
        return self._torque_limit_view

    @torque_limit.setter
    def torque_limit(self, value) -> None:
        nv = self.robot.nv
        if value is False:
            self._torque_limit = self._torque_limit_view = None
            return
        try:
            lim = np.array(self.robot.torque_limit if value is None else value, dtype=float)
        except (TypeError, ValueError):
            lim = np.zeros(0)
        if lim.shape != (nv,) or np.any(np.isnan(lim)) or np.any(lim <= 0):
            raise ValueError(f"torque_limit must be None, False or ({nv},) limits > 0 N m, got {value!r}")
        self._torque_limit = lim
        self._torque_limit_view = read_only(lim)  # the kernels read lim

    @property
    def plausibility(self) -> Plausibility:
        """The bounds of a plausible sample (:class:`wbc.control.plausibility.Plausibility`). Set a
        Plausibility, or None for the defaults; the held samples and the counts start again."""
        return self._plausibility

    @plausibility.setter
    def plausibility(self, value: Plausibility | None) -> None:
        if value is None:
            value = Plausibility()
        if not isinstance(value, Plausibility):
            raise ValueError(f"plausibility must be a wbc.control.plausibility.Plausibility or None, got {value!r}")
        r = self.robot
        self._plausibility = value
        self._held_q = Held("q", *q_bounds(r.lower, r.upper, value), r.neutral(),
                            f"beyond the joint limits by more than max({value.q_margin:g}, "
                            f"{value.q_margin_fraction:g} x range)", value.max_held_ticks)
        self._held_v = Held("v", *symmetric(r.speed_limit, value.v_ratio, value.v_floor), np.zeros(r.nv),
                            f"beyond max({value.v_ratio:g}x the speed limits, {value.v_floor:g})",
                            value.max_held_ticks)
        self._held_tau_ext = Held("tau_ext", *symmetric(r.torque_limit, value.tau_ext_ratio, value.tau_ext_floor),
                                  np.zeros(r.nv), f"beyond max({value.tau_ext_ratio:g}x the effort limits, "
                                  f"{value.tau_ext_floor:g})", value.max_held_ticks)
        self._held = (self._held_q, self._held_v, self._held_tau_ext)
        compile_hold()

    @property
    def implausible_count(self) -> dict[str, int]:
        """{"q", "v", "tau_ext": the ticks since the last reset whose sample of it had an implausible
        entry, held (:mod:`wbc.control.plausibility`)}."""
        return {h.name: h.count for h in self._held}

    @property
    def state_is_measurement(self) -> bool:
        """Whether ctrl.state holds the measured state as given (no prediction over a delay, no
        velocity filter): a simulator may then share it as the plant's."""
        return not self._inflight.maxlen and self._alpha == 1.0

    @property
    def mode(self) -> str:
        """"sum" or "qp"; setting it between ticks blends the torque over blend_time (the first
    switch to "qp" compiles the QP's kernels, unless numba's cache has them)."""
        return self._mode

    @mode.setter
    def mode(self, value: str) -> None:
        value = choice("mode", value, MODES)
        if value == "qp":
            self.qp.warm(self.state)  # the first switch compiles the QP's kernels here, not inside a tick
        if value != self._mode:
            # switched back during a blend: the new blend starts where the old one stood (the ramp
            # is symmetric, smoothstep(1 - x) = 1 - smoothstep(x)), so the torque does not jump
            if self._blend_from is None:
                self._blend_carry = 0.0
            else:  # where the pending ramp stands: at its start if no tick has run since the switch
                x = self._blend_carry if self._blend_start is None else self._blend_x
                self._blend_carry = 1.0 - min(max(x, 0.0), 1.0)
            self._blend_from, self._blend_start = self._mode, None
        self._mode = value

    def compute(self, q: np.ndarray, v: np.ndarray, t: float = 0.0, tau_ext: np.ndarray | None = None) -> np.ndarray:
        """Joint torque (na,) N m, one per drive in ``robot.actuated_v`` order (nv on a robot that
        actuates every joint), at the configuration q (nq,), velocities v (nv,) (rad/s, m/s),
        time t (s). On a floating base the contact forces carry the tasks' base wrench
        (:mod:`wbc.control.balance` in sum mode, :class:`wbc.qp.constraints.contacts.ContactDynamics`
        in qp mode).

        tau_ext: the external joint torque (nv,) N m as the joint torque sensors estimate it; the
        QP mode uses it to predict the acceleration its barrier rows bound (the sum mode ignores it,
        but checks it); a tick whose tau_ext is not finite predicts with none (a fallback).

        A wrong shape or type, or a non-finite q or v, raises ValueError naming the argument. A
        finite but implausible entry of q, v or tau_ext (``ctrl.plausibility``) is held: the last
        plausible sample's is used, in the velocity filter and the prediction too (a fallback,
        named in ``diagnostics.implausible``, counted in ``ctrl.implausible_count``).
        """
        if not (isinstance(t, float) and math.isfinite(t)) and (  # a float or np.float64 (a float subclass)
                not isinstance(t, int | float | np.integer | np.floating) or isinstance(t, bool) or not np.isfinite(t)):
            raise ValueError(f"t must be a finite number (s), got {t!r}")
        if tau_ext is not None:  # np.copyto below would broadcast a number or a (1,) silently
            try:
                ok = np.shape(tau_ext) == self._tau_ext.shape
            except ValueError:  # ragged
                ok = False
            if not ok:
                raise ValueError(f"tau_ext must be {self._shape[1]} numbers (N m), got {tau_ext!r}")
        if t < self._t_last:
            raise ValueError(f"t must not go backwards: got t = {t!r} s after a tick at {self._t_last!r} s; "
                             "call ctrl.reset() before a new run")
        st = self.state
        q, held_q = self._sample(self._held_q, q, self.robot.check_configuration)
        v, held_v = self._sample(self._held_v, v, self.robot.check_velocity)
        held_tau_ext = 0
        if tau_ext is not None:
            tau_ext, held_tau_ext = self._sample_tau_ext(tau_ext)
        v_measured = v
        if self._alpha < 1.0:  # the filtered velocity is the one the State sees
            vf = self._v_filtered
            if vf is None:
                vf = self._v_filtered = v.copy()
            else:
                vf += self._alpha * (v - vf)
            v = vf.copy()
        st.update(q, v, t)  # checks q and v
        self._t_last = float(t)
        lowered = self._watch_oscillation(v_measured, t) if self._watch is not None else None
        ignored = bool(self._inflight) and tau_ext is not None and held_tau_ext < 0
        ext = None  # told a delay: the prediction's and the QP's external torques, rows of self._ext_used
        if self._inflight.maxlen and tau_ext is not None and held_tau_ext >= 0:
            ext = self._external_torque(tau_ext, v_measured)
        if self._inflight:
            self._predict(q, v, t, None if ext is None else ext[0])
        rows = np.empty(self._shape)  # this tick's own: the diagnostics keep it
        U = self._task_torques(st, rows)
        tau = np.empty(self._shape[1])
        fallback = "tau_ext not finite: the prediction over the delay ignored it this tick" if ignored else lowered
        if not _sum_rows(rows, U, tau, self._bad):
            bad = [n for n, b in zip(self.task_names, self._bad, strict=True) if b]
            fallback = f"non-finite output from {bad}: dropped this tick"
        per_level = ()
        if self.levels is not None:
            tau, per_level = prioritised(st, rows, self.levels, self.tasks)
        info = None
        need_qp = self._mode == "qp" or self._blend_from == "qp"
        alpha, clipped, tau_sum = 1.0, False, tau
        x_sum = tau  # the QP's joint columns' fallback: the sum mode's torque (nv,)
        if self.floating:  # the base wrench to the contacts, the rest to the drives (wbc.control.balance)
            if self._mode == "sum" or self._blend_from is not None:  # else only if the QP falls back
                tau_sum, clipped, why = self._distribute(tau, t)
                fallback = why or fallback
                x_sum = self.robot.expand_torque(tau_sum)
            else:
                self.balance.residual = 0.0  # the QP balances the base exactly (no drive acts there)
                tau_sum = x_sum = None
        elif self._torque_limit is not None:  # the sum mode's torque, and the QP's fallback
            tau_sum = np.empty_like(tau)
            alpha, clipped = saturate(tau, rows, self._protected, self._torque_limit, tau_sum)
            x_sum = tau_sum
        if need_qp and held_tau_ext < 0:  # not finite (its shape and type are checked)
            tau_ext = self._tau_ext
            tau_ext[:] = 0.0
            fallback = "tau_ext not finite: ignored this tick (the QP predicts with no external torque)"
        elif ext is not None:
            tau_ext = ext[1]
        if need_qp:
            levels = qp_levels(per_level, self.levels, self._avoidance) if per_level else ()
            tau_qp, info = self.qp.solve(st, tau, tau_ext, levels, x_sum)
            fallback = info.fallback or fallback
            if self.floating:
                if not self.qp.solved and tau_sum is None:
                    tau_sum, clipped, _ = self._distribute(tau, t)
                tau_qp = self._drive_torque(tau_qp, tau_sum)
        blend = 1.0
        if self._blend_from is not None:
            if self._blend_start is None:
                self._blend_start = t - self._blend_carry * self.blend_time
            self._blend_x = (t - self._blend_start) / self.blend_time if self.blend_time > 0 else 1.0
            blend = smoothstep.py_func(self._blend_x)
            if blend >= 1.0:
                self._blend_from = None
        if self._mode == "qp":
            tau = tau_qp if blend >= 1.0 else blend * tau_qp + (1.0 - blend) * tau_sum
        elif need_qp:
            tau = blend * tau_sum + (1.0 - blend) * tau_qp
        else:
            tau = tau_sum
        implausible = ()
        if held_q > 0 or held_v > 0 or held_tau_ext > 0:
            held = [h for h, k in zip(self._held, (held_q, held_v, held_tau_ext), strict=True) if k > 0]
            implausible = tuple(h.name for h in held)
            r = self.robot
            why = "; ".join(h.describe(r.q_names if h is self._held_q else r.v_names) for h in held)
            fallback = why if fallback is None else f"{why}; {fallback}"
        k = st.min_pair
        sca = self._first_avoidance
        self.diagnostics = Diagnostics(
            t=t, mode=self._mode, tau=tau, torques=rows, task_names=self.task_names, potentials=U,
            active_mask=self._no_pairs if sca is None else sca.active.copy(),
            min_clearance=st.pairs.clearance[k] if k >= 0 else np.inf,
            min_pair=self._names[k] if k >= 0 else ("", ""), T=st.T, avoidance=self._avoidance,
            pair_names=self._names, fallback=fallback, qp=info, blend=blend, saturation=alpha, clipped=clipped,
            implausible=implausible, **self._contact_record(need_qp))
        if self._inflight.maxlen:
            lim = self._torque_limit
            if len(self._inflight) == self._inflight.maxlen:
                self._applied = self._inflight[0]  # over the period between the next two measurements
            if self.floating:  # the generalised force, contact forces included, that the prediction integrates
                qp = self.qp  # the QP's force basis when it answered, else the distribution's (it ran)
                force = qp.x[qp.forces] @ qp.dynamics.A if need_qp and qp.solved else self.balance.force()
                self._inflight.append(self.robot.expand_torque(tau) + force)
            else:
                self._inflight.append(tau.copy() if lim is None else np.clip(tau, -lim, lim))
        return tau

    def _contact_record(self, need_qp: bool) -> dict:
        """The diagnostics' contact fields for the tick: the forces used (the QP's when it
        answered) and the sum mode's base residual; nothing on a fully actuated robot."""
        if not self.floating:
            return {}
        qp = self.qp
        lam = qp.x[qp.forces] if need_qp and qp.solved and self._mode == "qp" else self.balance.lam
        return {"contact_forces": lam.copy(), "base_residual": self.balance.residual}

    def _distribute(self, tau: np.ndarray, t: float) -> tuple[np.ndarray, bool, str | None]:
        """The sum mode's drive torques (na,) for the summed tasks' tau (nv,) (the base wrench to the
        contacts, :mod:`wbc.control.balance`), clipped to the drives' limits; whether they were
        clipped, and the distribution's fallback or None."""
        tau_sum, why = self.balance.distribute(self.state, tau, t)
        clipped = False
        if self._torque_limit is not None:
            lim = self._torque_limit[self.robot.actuated_v]
            clipped = bool(np.any(np.abs(tau_sum) > lim))
            np.clip(tau_sum, -lim, lim, out=tau_sum)
        return tau_sum, clipped, why

    def _drive_torque(self, tau_qp: np.ndarray, tau_sum: np.ndarray) -> np.ndarray:
        """The drives' torques (na,) of the QP's torque (nv,, within the drives' limits and 0 on the
        unactuated coordinates); tau_sum (the sum mode's) when the QP fell back."""
        if not self.qp.solved:
            return tau_sum.copy()
        return tau_qp[self.robot.actuated_v]

    def reset(self) -> None:
        """Start a new run: time may start again from any value, a mode switch in progress is
        completed (the current mode applies at once), the velocity and external-torque filters,
        the prediction's torques, the QP's rescue counters and its carried-over active sets are
        cleared. :meth:`wbc.Simulator.run` calls it."""
        self._t_last = -np.inf
        self._blend_from, self._blend_start = None, None
        self._blend_x, self._blend_carry = 1.0, 0.0
        self._v_filtered = None
        self._ext_filtered[:] = 0.0
        self._inflight.clear()
        self._applied = None
        self.estimate_error.reset()
        if self._watch is not None:
            self._watch.reset()
        self.state.max_damping_rate, self.state.max_stiffness_rate = self.loop_rates
        self.gain_reductions, self._lowered_at = 0, -np.inf
        self.qp.reset()
        for held in self._held:
            held.reset()

    def _sample(self, held: Held, x, convert) -> tuple[np.ndarray, int]:
        """This tick's sample of q or v: the held one (:mod:`wbc.control.plausibility`) and how
        many entries were held; convert (robot.check_configuration or check_velocity) converts a
        sample that is not a float64 array and raises the ValueError naming a wrong one."""
        try:
            k = held.check(x)
        except TypeError:  # not a contiguous float64 array: hold compiles for no other types
            x = convert(x, held.name)
            k = held.check(x)
        if k < 0:
            convert(x, held.name)  # raises the error that names the argument
            raise ValueError(f"{held.name} must have shape ({held.last.size},) and be finite, got {x!r}")
        return held.last, k

    def _sample_tau_ext(self, tau_ext) -> tuple[np.ndarray, int]:
        """This tick's tau_ext (its shape checked): the held one and how many entries were held, or
        the sample as given (converted) and -1 if an entry is not finite (the fallbacks of compute)."""
        held = self._held_tau_ext
        try:
            k = held.check(tau_ext)
        except TypeError:  # not a contiguous float64 array
            try:
                np.copyto(self._tau_ext, tau_ext)
            except (TypeError, ValueError):
                raise ValueError(f"tau_ext must be {self._shape[1]} numbers (N m), got {tau_ext!r}") from None
            tau_ext = self._tau_ext
            k = held.check(tau_ext)
        return (tau_ext, k) if k < 0 else (held.last, k)

    def _watch_oscillation(self, v: np.ndarray, t: float) -> str | None:
        """Feed the measured v (nv,) to the oscillation watch; when a joint oscillates (and the
        last lowering is HOLD_OFF s old, fewer than MAX_REDUCTIONS so far), halve the State's
        damping bound and quarter its stiffness bound. Returns the fallback text, or None."""
        joint = self._watch.update(v)
        if joint < 0 or self.gain_reductions >= MAX_REDUCTIONS or t - self._lowered_at < HOLD_OFF:
            return None
        self.gain_reductions += 1
        self._lowered_at = t
        st = self.state
        st.max_damping_rate, st.max_stiffness_rate = st.max_damping_rate / 2.0, st.max_stiffness_rate / 4.0
        return (f"{self.robot.v_names[joint]} oscillates: the gain bounds lowered as for a loop "
                f"{2 ** self.gain_reductions}x slower (damping rate {st.max_damping_rate:.3g} 1/s)")

    def _external_torque(self, tau_ext: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(2, nv) N m, for a controller told its delay (told none, both read the sample tau_ext):
        the external torque the prediction over the delay integrates and the one the QP reads, the
        sample low-passed at EXT_CUTOFF (5 and 20 Hz: noise integrated over the delay becomes a
        velocity the robot does not have; the QP acts on this tick's acceleration, where lag costs
        more), both filters from zero, plus the observed error of the estimate
        (:attr:`estimate_error`, from the measured v (nv,) and the torque applied since the last
        measurement), which takes a bias out (docs/theory.md, "Delay")."""
        used = self._ext_used
        _low_pass(self._ext_filtered, tau_ext, self._ext_alpha)
        used[:] = self._ext_filtered
        st = self.state
        used += self.estimate_error.update(st.M, st.nle, v, self._applied, tau_ext)
        return used

    def _predict(self, q: np.ndarray, v: np.ndarray, t: float, ext: np.ndarray | None) -> None:
        """Move the State from the measurement (q, v) at t to the prediction at t + delay: the
        torques commanded during the last delay / period ticks, still on their way to (or
        through) the plant, integrated with the measured state's M and h (semi-implicit Euler,
        as :class:`wbc.Simulator` steps) and the external torque ext (:meth:`_external_torque`;
        None: none). Model errors and unmeasured forces stay uncompensated."""
        st, dt = self.state, self.period
        bias = st.nle if ext is None else st.nle - ext
        qh, vh = q, np.array(v, dtype=float)
        for tau in self._inflight:
            vh = vh + dt * st.solve(tau - bias)
            qh = self.robot.integrate(qh, dt * vh)
        st.update(qh, vh, t + dt * len(self._inflight))


def _low_pass(filtered: np.ndarray, x: np.ndarray, alpha: np.ndarray) -> None:
    """filtered (k, n) <- filtered + alpha_k (x - filtered), first-order low-passes of x (n,)."""
    for row, a in zip(filtered, alpha, strict=True):
        row += a * (x - row)


def _check_task_robot(k: int, task: Task, robot: Robot) -> None:
    """Raise ValueError naming the task unless its robot, if it names one, is the controller's
    robot or one of its sizes (the criterion of the tasks' own guard at compute)."""
    mine = task.robot
    if mine is None or mine is robot:
        return
    if not isinstance(mine, Robot):
        raise ValueError(f"task {task.name!r} (tasks[{k}]) has a robot attribute that is not a wbc.Robot: {mine!r}; "
                         "build the task with the controller's robot")
    if not same_sizes(mine, robot):
        raise ValueError(f"task {task.name!r} (tasks[{k}]) was built for robot {mine.name!r} (nq = {mine.nq}, "
                         f"nv = {mine.nv}) but the controller's robot is {robot.name!r} (nq = {robot.nq}, "
                         f"nv = {robot.nv}); build the task with the controller's robot")


def _check_task_pairs(k: int, task: Task, P: int) -> None:
    """Raise ValueError naming the task unless it is no avoidance (pair_d_start None) or gives a
    d_start > 0 m (one number or one per pair) and an ``active`` (P,) array of the pairs it acts on."""
    d = task.pair_d_start
    if d is None:
        return
    try:
        a = np.asarray(d, dtype=float)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape not in ((), (P,)) or not np.all((a > 0) & np.isfinite(a)):
        raise ValueError(f"task {task.name!r} (tasks[{k}]): pair_d_start must be finite and > 0 m, one number or one "
                         f"per pair ({P},), or None (no avoidance), got {d!r}")
    if np.shape(task.active) != (P,):
        raise ValueError(f"task {task.name!r} (tasks[{k}]) declares pair_d_start: its active must be a ({P},) array "
                         f"(the pairs it acted on at the last tick), got {task.active!r}")
