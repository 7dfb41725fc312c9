"""Self-collision avoidance with the skeleton algorithm (paper sec. II-C, II-D, eq. 12-20)."""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from wbc.bound import bind
from wbc.checks import check_same_robot, flag, positive, scalar, string
from wbc.collision import shapes
from wbc.collision.layout import SIDE_A, SIDE_B
from wbc.collision.pairs import PairEvaluator, PairResult
from wbc.collision.repulsion import (
    C_SAT,
    CUSTOM,
    D1,
    D_START,
    MAX_FORCE,
    PARAMS,
    RELATIVE,
    CustomShape,
    K,
    check_custom_shape,
    kernels,
)
from wbc.control.priority import EPS, MU, segment_arms
from wbc.model.bounds import MAX_D_START, bounded
from wbc.model.robot import Robot, check_robot
from wbc.state import State

from .base import Task


def _damping(name: str, value) -> float:
    return -1.0 if value is None else scalar(name, value)


def _at_least_one(name: str, value) -> float:
    x = scalar(name, value)
    if x < 1.0:
        raise ValueError(f"{name} must be >= 1, got {value!r}")
    return x


class _Gain:
    """A gain of :class:`SkeletonAvoidance`: validated by ``check(name, value)`` when set, and
    written into the kernel's parameter vector."""

    def __init__(self, check, doc: str):
        self.check, self.__doc__ = check, doc

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, task, owner=None):
        if task is None:
            return self
        value = task._gains[self.name]
        return None if self.name == "damping" and value < 0 else value

    def __set__(self, task, value) -> None:
        task._set_gain(self.name, self.check(self.name, value))


class SkeletonAvoidance(Task):
    """Repulsion between every pair of skeleton capsules closer than d_start (eq. 12-20).

    For each pair with clearance c = d - d0 < d_start, forces f_a = (h(c) - c_a n^T pdot_a) n and
    f_b = -(h(c) + c_b n^T pdot_b) n act on the collision points (n: unit normal from b to a), and
    tau_c = J_a^T f_a + J_b^T f_b (eq. 20). The potential U_c = sum int_c^inf h (eq. 14, 17).

    Args:
        robot: the robot; its skeleton gives the pairs.
        d_start: clearance (m) below which a pair repels, in (0, 2]; the paper uses 0.30 m.
        shape: the name of a registered torque shape (``wbc.collision.shapes.names()``: "linear",
            "hyperbolic", "exponential" and the user's, compiled), a
            :class:`wbc.collision.repulsion.CustomShape`, or a tuple (h, potential) of vectorised
            callables of the clearance (Python, evaluated before the kernel).
        stiffness: k of the registered shape, in its unit (``wbc.collision.shapes.get(shape).unit``:
            N/m for linear and exponential, N m for hyperbolic); with a CustomShape, N/m (it then
            applies only to the pairs of externals with a registered shape).
        damping: c_a = c_b (N s/m) along the normal; None means critical damping, 2 zeta
            sqrt(kappa m) with m the effective mass of the collision point along the normal and
            kappa = -dh/dc the shape's local stiffness.
        damping_ratio: zeta of the default damping.
        d1: where the exponential shape turns linear (m), 0 < d1 < d_start; default d_start / 3.
        max_force: saturation of h (N); h never exceeds it, at any clearance.
        extra_damping: factor on the damping of every collision point that is not the closest one
            of its segment (paper II-C: one collision point per segment).
        extra_damping_band: clearance band (m) over which that factor grows from 1 to extra_damping
            as a pair falls behind the segment's closest one, so the torque stays continuous.
        damping_ramp: clearance band (m) below d_start over which the damping fades in (C1), so
            the torque stays continuous when a pair becomes active; default 0.2 d_start.
        master: the master arm (a name of robot.arms) or None (paper II-D); the other arms are
            slaves unless ``slaves`` says otherwise.
        slaves: the slave arms: the pairs that involve their segments are this task's rows when
            the controller orders its tasks in priority levels (:mod:`wbc.control.priority`); with
            master=None the slaves yield to external capsules only (pHRI: ``slaves=("left",
            "right")`` makes both arms slaves to a tracked person, :class:`wbc.External`), their
            pairs with each other and the torso staying summed. The controller's ``levels`` set
            the order itself.
        resting: a pair of the robot's own that rests closer than d_start at the neutral posture
            (``robot.neutral_clearance()``) starts repelling at that clearance instead: its d_start
            is its neutral clearance, d1 shrinks with it and its stiffness is scaled so that the
            shape is the task's compressed into the shorter range (the same force at contact), so
            that it is not pushed apart at rest and still guards the last of its clearance; the
            rule the torque QP's margins follow (:func:`wbc.qp.constraints.pairs.resting_margins`).
            Not with a custom shape (made for one d_start). Default False (every pair the task's
            d_start, the paper's).

    The gains (stiffness, max_force, damping, damping_ratio, extra_damping, extra_damping_band,
    damping_ramp) are attributes that may be set (validated); d_start, d1 and the shape are fixed.
    """

    protected = True

    def __init__(self, robot: Robot, d_start: float = 0.30, shape: str | CustomShape | tuple = "linear",
                 stiffness: float = 200.0, damping: float | None = None, damping_ratio: float = 1.0,
                 d1: float | None = None, max_force: float = 200.0, extra_damping: float = 3.0,
                 extra_damping_band: float = 0.02, damping_ramp: float | None = None,
                 master: str | None = None, slaves: Sequence[str] | None = None, resting: bool = False,
                 name: str = "skeleton"):
        self.robot = check_robot(robot)
        self.name = string("name", name)
        if not robot.skeleton.pairs:
            warnings.warn(f"SkeletonAvoidance: robot {robot.name!r} has no skeleton pair (its "
                          f"{len(robot.skeleton.segments)} segments are all excluded or neighbours), so it avoids "
                          "no collision", UserWarning, stacklevel=2)
        self._d_start = bounded("d_start", d_start, MAX_D_START, "m")
        arms = list(robot.arms)
        if master is not None and (not isinstance(master, str) or master not in arms):
            raise ValueError(f"master must be one of {arms} or None, got {master!r}")
        if slaves is None:
            slaves = [a for a in arms if a != master] if master is not None else []
        if isinstance(slaves, str) or not isinstance(slaves, Sequence | set | frozenset):
            raise ValueError(f"slaves must be a list of arms of {arms}, got {slaves!r}")
        slaves = list(slaves)
        if len(set(map(repr, slaves))) != len(slaves):
            raise ValueError(f"slaves lists an arm twice: {slaves!r}")
        for s in slaves:
            if not isinstance(s, str) or s not in arms or s == master:
                raise ValueError(f"slaves must be arms of {arms} other than the master, got {slaves!r}")
        self.master, self.slaves = master, tuple(slaves)
        self._d1 = self._d_start / 3 if d1 is None else positive("d1", d1)
        if not self._d1 < self._d_start:
            raise ValueError(f"d1 must be < d_start = {self._d_start}, got {d1!r}")
        self.custom: CustomShape | None = None
        refused = (f"shape must be one of {list(shapes.names())} (wbc.collision.shapes.names()), a CustomShape or "
                   f"(h, potential), got {shape!r}")
        if isinstance(shape, str):
            if shape not in shapes.names():
                raise ValueError(refused)
            registered = shapes.get(shape)
            self._shape, self._code, self._unit = shape, registered.code, registered.unit
        else:
            if isinstance(shape, tuple) and len(shape) == 2 and all(callable(f) for f in shape):
                shape = CustomShape(*shape)
            if not isinstance(shape, CustomShape):
                raise ValueError(refused)
            try:
                check_custom_shape(shape, self._d_start)
            except ValueError:
                raise
            except Exception as exc:  # noqa: BLE001 - a user's callable may raise anything
                raise ValueError(f"shape: h or potential raised {type(exc).__name__}: {exc} when called with an "
                                 "array of clearances (they must be vectorised: array in, same-shape array out)") \
                    from None
            self._shape, self.custom, self._code, self._unit = "custom", shape, CUSTOM, "N/m"
        sk = robot.skeleton
        P = len(sk.pairs)
        seg_arm = segment_arms(robot)
        slave = np.array([seg_arm[a] in self.slaves or seg_arm[b] in self.slaves for a, b in sk.pair_index],
                         dtype=bool).reshape(P)
        #: (pairs,) the pairs whose rows form this task's space for priority levels: every pair when
        #: no arm is a slave; with a master, the pairs that involve a slave arm's segment; without
        #: one (pHRI, sec. II-D), the slave arms' pairs with external capsules only, so that the
        #: arms' avoidance of each other keeps the default, summed role
        self.level_pairs = slave if master is not None else (slave & sk.external_pairs) if self.slaves else \
            np.ones(P, dtype=bool)
        self.h = np.zeros(P)            #: last tick: repulsion magnitude per pair (N)
        self.forces = np.zeros((2, P, 3))  #: last tick: (fa, fb)
        self.fa = self.forces[SIDE_A]   #: last tick: force on the collision point of segment a (N)
        self.fb = self.forces[SIDE_B]   #: last tick: force on the collision point of segment b (N)
        self.active = np.zeros(P, dtype=np.bool_)  #: last tick: pairs with clearance < their d_start
        self._pair_shapes(sk)
        self.resting = flag("resting", resting)
        if self.resting:
            self._resting_pairs(robot)
        self._given = np.zeros((3, P))
        self._params = np.zeros(PARAMS)
        self._pair_params = np.zeros((P, PARAMS))
        #: (pairs,) 1.0 for the robot's own pairs on a floating base: damped on their relative velocity
        self._relative = np.where(sk.external_pairs, 0.0, 1.0) if robot.na < robot.nv else np.zeros(P)
        self._gains = {"stiffness": 0.0, "max_force": 0.0, "damping": -1.0, "damping_ratio": 0.0,
                       "extra_damping": 1.0, "extra_damping_band": 1.0, "damping_ramp": 1.0}
        self.stiffness = stiffness
        self.max_force = max_force
        self.damping = damping
        self.damping_ratio = damping_ratio
        self.extra_damping = extra_damping
        self.extra_damping_band = extra_damping_band
        self.damping_ramp = 0.2 * self._d_start if damping_ramp is None else damping_ramp
        self._check_user_shapes()
        self._constants = (self._pair_code, self._pair_params, self._given, np.zeros(len(sk.segments)), sk.velocity)
        self._outputs = (self.h, self.forces, self.active, np.zeros((6, max(robot.nv, 3))))  # then the scratch
        self._evaluator: PairEvaluator | None = None
        self._bound: State | None = None  # the State whose arrays _args holds
        self._args = None  # the avoidance kernel's arguments but tau, bound (wbc.bound)

    def _pair_shapes(self, sk) -> None:
        """Each pair's shape code, d_start, d1 and stiffness override: the task's, or for a pair
        with an external capsule the values the :class:`wbc.External` sets."""
        P = len(sk.pairs)
        self._pair_code = np.full(P, self._code, dtype=np.int64)
        #: (pairs,) the clearance (m) below which each pair repels: d_start, or its external's
        self.pair_d_start = np.full(P, self._d_start)
        self._pair_d1 = np.full(P, self._d1)
        self._pair_k = np.full(P, np.nan)  # NaN: the task's stiffness
        self._pair_k_scale = np.ones(P)  # on the task's stiffness (the resting rule's)
        self.resting_pairs = np.zeros(P, dtype=bool)
        for p, ext in sk.pair_externals():
            where = f"external {ext.name!r}"
            if ext.shape is not None:
                self._pair_code[p] = shapes.get(ext.shape, what=f"{where}: shape").code
            elif self.custom is not None and ext.d_start is not None and ext.d_start != self._d_start:
                raise ValueError(f"{where} sets d_start = {ext.d_start} but the avoidance's shape is custom (made for "
                                 f"d_start = {self._d_start}): give the external a built-in shape too")
            if ext.d_start is not None:
                self.pair_d_start[p] = ext.d_start
                self._pair_d1[p] = ext.d_start / 3
            unit = shapes.at(self._pair_code[p]).unit if self._pair_code[p] != CUSTOM else self._unit
            if ext.stiffness is not None:
                self._pair_k[p] = ext.stiffness
            elif unit != self._unit:
                raise ValueError(f"{where}: its shape {ext.shape!r} takes its stiffness in other units ({unit}) than "
                                 f"the avoidance's {self._shape!r} ({self._unit}): give External(..., stiffness=...)")
        user = sorted({int(c) for c in self._pair_code if c != CUSTOM and not shapes.at(c).builtin})
        #: the compiled kernels for these pairs' shapes (the module's cached ones when all are built in)
        self._avoidance, self._pair_kernel, self._shape_kernel = kernels(tuple(shapes.at(c) for c in user))

    def _resting_pairs(self, robot: Robot) -> None:
        """The ``resting`` rule: each robot pair closer than its d_start at the neutral posture gets
        d_start = its neutral clearance, d1 scaled by the same ratio rho = d_start' / d_start, and
        its stiffness k / rho (a shape in N/m: linear, exponential) or k rho (in N m: hyperbolic),
        so that h'(rho c) = h(c)."""
        if self.custom is not None:
            raise ValueError("resting=True needs a registered shape (a custom shape is made for one d_start)")
        own = ~robot.skeleton.external_pairs
        c0 = robot.neutral_clearance()
        #: (pairs,) bool: the pairs the resting rule gave a shorter d_start (their neutral clearance)
        self.resting_pairs = own & (c0 < self.pair_d_start)
        for p in np.flatnonzero(self.resting_pairs):
            rho = c0[p] / self.pair_d_start[p]
            unit = shapes.at(self._pair_code[p]).unit
            k = self._pair_k[p]  # NaN: the task's stiffness, applied when the gains are set
            self._pair_k_scale[p] = 1.0 / rho if unit == "N/m" else rho if unit == "N m" else 1.0
            self.pair_d_start[p] = c0[p]
            self._pair_d1[p] *= rho
            if not np.isnan(k):
                self._pair_k[p] = k * self._pair_k_scale[p]
                self._pair_k_scale[p] = 1.0

    def _check_user_shapes(self) -> None:
        """Check every registered user shape of the pairs at its pair's k, d_start and d1."""
        rows = self._pair_params
        for p in np.unique(rows[:, [K, D_START, D1]], axis=0, return_index=True)[1]:
            code = self._pair_code[p]
            if code != CUSTOM and not shapes.at(code).builtin:
                shapes.at(code).check(rows[p, K], rows[p, D_START], rows[p, D1])

    @property
    def d_start(self) -> float:
        """Clearance (m) below which a pair of the robot's own repels; fixed (the controller sizes
        its State and QP by it); pairs with an external capsule may have their own (pair_d_start)."""
        return self._d_start

    @property
    def d1(self) -> float:
        """Where the exponential shape turns linear (m); fixed."""
        return self._d1

    @property
    def shape(self) -> str:
        """The registered shape's name (``wbc.collision.shapes.names()``) or "custom"; fixed."""
        return self._shape

    def _set_gain(self, name: str, value: float) -> None:
        self._gains[name] = value
        g = self._gains
        c_sat = -np.inf if self.custom is not None else shapes.at(self._code).saturation_clearance(
            g["stiffness"], self._d_start, self._d1, g["max_force"])
        self._params[:RELATIVE] = (g["stiffness"], self._d_start, self._d1, g["max_force"], c_sat, g["damping"],
                           g["damping_ratio"], g["extra_damping"], g["extra_damping_band"], g["damping_ramp"])
        rows = self._pair_params
        rows[:] = self._params
        rows[:, K] = np.where(np.isnan(self._pair_k), g["stiffness"] * self._pair_k_scale, self._pair_k)
        rows[:, D_START], rows[:, D1] = self.pair_d_start, self._pair_d1
        rows[:, RELATIVE] = self._relative
        for p in np.flatnonzero((self._pair_code != self._code) | (rows[:, K] != g["stiffness"])
                                | (rows[:, D_START] != self._d_start)):
            if self._pair_code[p] != CUSTOM:
                rows[p, C_SAT] = shapes.at(self._pair_code[p]).saturation_clearance(
                    rows[p, K], rows[p, D_START], rows[p, D1], g["max_force"])

    stiffness = _Gain(positive, "k of the shape, in its unit (wbc.collision.shapes.get(shape).unit), > 0.")
    max_force = _Gain(positive, "Saturation of h (N), > 0.")
    damping = _Gain(_damping, "c_a = c_b (N s/m) along the normal, or None for critical damping.")
    damping_ratio = _Gain(scalar, "zeta of the default damping, >= 0.")
    extra_damping = _Gain(_at_least_one, "Factor (>= 1) on the damping of collision points that are not their "
                          "segment's closest.")
    extra_damping_band = _Gain(positive, "Clearance band (m) over which extra_damping grows from 1, > 0.")
    damping_ramp = _Gain(positive, "Clearance band (m) below d_start over which the damping fades in, > 0.")

    def jacobian(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """For priority levels: the gradient rows n^T (J_a - J_b) of the level pairs within their d_start
        (:attr:`level_pairs`), and their damping EPS + MU (1 - w), w = smoothstep((d_start - c) /
        damping_ramp), so that a pair joins the level continuously (:mod:`wbc.control.priority`)."""
        c = state.pairs.clearance
        sel = np.flatnonzero(self.level_pairs & (c < self.pair_d_start))
        x = np.clip((self.pair_d_start[sel] - c[sel]) / self.damping_ramp, 0.0, 1.0)
        return state.pairs.grad[sel], EPS + MU * (1.0 - x * x * (3.0 - 2.0 * x))

    def shape_values(self, clearance: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, U, kappa) at the clearances (m): force magnitude (N), potential (J), -dh/dc (N/m)."""
        c = np.ascontiguousarray(clearance, dtype=float)
        if self.custom is not None:
            return self.custom.evaluate(c, self.d_start)
        p = self._params
        return self._shape_kernel(self._code, c, p[K], p[D_START], p[D1], p[MAX_FORCE], p[C_SAT])

    def pair_values(self, clearance: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, U, kappa) (pairs,) of each pair's own shape at its clearance (pairs,) (m)."""
        c = np.ascontiguousarray(clearance, dtype=float)
        given = self.custom.evaluate(c, self._d_start) if self.custom is not None else self._given
        return self._pair_kernel(self._pair_code, c, self._pair_params, np.ascontiguousarray(given))

    def compute(self, state: State, out: np.ndarray) -> float:
        """tau_c of eq. (20) into out (N m); returns U_c,tot (J), eq. (14)."""
        if state.robot is not self.robot:
            check_same_robot(self, state)
        pairs = state.pairs
        if self.custom is not None:
            self._given[:] = self.custom.evaluate(pairs.clearance, self._d_start)
        if self._bound is not state:  # a State's arrays keep their identity: bind them once
            self._bound, ev = state, state.evaluator
            self._args = bind(((ev.scalars, ev.points, ev.jacobians, ev.pair_index, state.v, state.L,
                                state.L_inv_diag, state.loop_rates, *self._constants), self._outputs))
        return self._avoidance(self._args, out)

    def evaluate(self, q: np.ndarray) -> PairResult:
        """Every pair at configuration q (nv,): names, witness points, d, clearance d - d0, ..."""
        if self._evaluator is None:
            self._evaluator = PairEvaluator(self.robot)
        return self._evaluator.evaluate(self.robot.check_configuration(q))

    def potential(self, q: np.ndarray) -> float:
        """U_c,tot at configuration q (J), eq. (14) summed over the pairs."""
        return float(np.sum(self.pair_values(self.evaluate(q).clearance)[1]))


