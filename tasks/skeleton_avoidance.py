"""Self-collision avoidance with the skeleton algorithm (paper sec. II-C, II-D, eq. 12-20)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.checks import nonnegative, positive
from wbc.collision.pairs import PairEvaluator, PairResult
from wbc.collision.repulsion import (
    CUSTOM,
    SHAPES,
    CustomShape,
    avoidance,
    check_custom_shape,
    saturation_clearance,
    shape_values,
)
from wbc.model.robot import Robot
from wbc.state import State

from .base import Task


class SkeletonAvoidance(Task):
    """Repulsion between every pair of skeleton capsules closer than d_start (eq. 12-20).

    For each pair with clearance c = d - d0 < d_start, forces f_a = (h(c) - c_a n^T pdot_a) n and
    f_b = -(h(c) + c_b n^T pdot_b) n act on the collision points (n: unit normal from b to a), and
    tau_c = J_a^T f_a + J_b^T f_b (eq. 20). The potential U_c = sum int_c^inf h (eq. 14, 17).

    Args:
        robot: the robot; its skeleton gives the pairs.
        d_start: clearance (m) below which a pair repels; the paper uses 0.30 m.
        shape: "linear", "hyperbolic", "exponential", a :class:`wbc.collision.repulsion.CustomShape`, or a
            tuple (h, potential) of vectorised callables of the clearance.
        stiffness: k of the built-in shapes: N/m for linear and exponential, N m for hyperbolic.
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
        master: the master arm (a name of robot.arms) or None (paper II-D): its TCP task is primary
            and the avoidance acts in its null space; the other arms are slaves unless ``slaves``
            says otherwise. See :mod:`wbc.control.priority`.
        slaves: the slave arms: the avoidance is their primary task and their TCP tasks act in its
            null space; with master=None and both arms slaves, a human arm plays the master (pHRI).

    The parameters are read once, at construction: to change them, build a new task.
    """

    def __init__(self, robot: Robot, d_start: float = 0.30, shape: str | CustomShape | tuple = "linear",
                 stiffness: float = 200.0, damping: float | None = None, damping_ratio: float = 1.0,
                 d1: float | None = None, max_force: float = 200.0, extra_damping: float = 3.0,
                 extra_damping_band: float = 0.02, damping_ramp: float | None = None,
                 master: str | None = None, slaves: Sequence[str] | None = None, name: str = "skeleton"):
        self.robot = robot
        self.name = name
        self.d_start = positive("d_start", d_start)
        self.stiffness = positive("stiffness", stiffness)
        self.max_force = positive("max_force", max_force)
        self.damping = -1.0 if damping is None else float(nonnegative("damping", damping))
        self.damping_ratio = float(nonnegative("damping_ratio", damping_ratio))
        self.extra_damping = float(nonnegative("extra_damping", extra_damping))
        if self.extra_damping < 1.0:
            raise ValueError(f"extra_damping must be >= 1, got {extra_damping!r}")
        self.extra_damping_band = positive("extra_damping_band", extra_damping_band)
        self.damping_ramp = positive("damping_ramp", 0.2 * self.d_start if damping_ramp is None else damping_ramp)
        arms = list(robot.arms)
        if master is not None and master not in arms:
            raise ValueError(f"master must be one of {arms} or None, got {master!r}")
        if slaves is None:
            slaves = [a for a in arms if a != master] if master is not None else []
        slaves = list(slaves)
        for s in slaves:
            if s not in arms or s == master:
                raise ValueError(f"slaves must be arms of {arms} other than the master, got {slaves!r}")
        self.master, self.slaves = master, tuple(slaves)
        self.d1 = self.d_start / 3 if d1 is None else positive("d1", d1)
        if not self.d1 < self.d_start:
            raise ValueError(f"d1 must be < d_start = {self.d_start}, got {d1!r}")
        self.custom: CustomShape | None = None
        if isinstance(shape, str):
            if shape not in SHAPES:
                raise ValueError(f"shape must be one of {SHAPES} or a CustomShape / (h, potential), got {shape!r}")
            self.shape = shape
            self._code = SHAPES.index(shape)
            self._c_sat = float(saturation_clearance(self._code, self.stiffness, self.d_start, self.d1,
                                                     self.max_force))
        else:
            if isinstance(shape, tuple) and len(shape) == 2 and all(callable(f) for f in shape):
                shape = CustomShape(*shape)
            if not isinstance(shape, CustomShape):
                raise ValueError(f"shape must be one of {SHAPES} or a CustomShape / (h, potential), got {shape!r}")
            check_custom_shape(shape, self.d_start)
            self.shape, self.custom, self._code, self._c_sat = "custom", shape, CUSTOM, -np.inf
        sk = robot.skeleton
        P = len(sk.pairs)
        self._pair_a = np.ascontiguousarray(sk.pair_index[:, 0])
        self._pair_b = np.ascontiguousarray(sk.pair_index[:, 1])
        self.h = np.zeros(P)            #: last tick: repulsion magnitude per pair (N)
        self.fa = np.zeros((P, 3))      #: last tick: force on the collision point of segment a (N)
        self.fb = np.zeros((P, 3))      #: last tick: force on the collision point of segment b (N)
        self.active = np.zeros(P, dtype=np.bool_)  #: last tick: pairs with clearance < d_start
        self._given = np.zeros((3, P))
        params = np.array([self.stiffness, self.d_start, self.d1, self.max_force, self._c_sat, self.damping,
                           self.damping_ratio, self.extra_damping, self.extra_damping_band, self.damping_ramp])
        self._kernel_tail = (self._code, params, self._given, np.zeros(len(sk.segments)), self.h, self.fa,
                             self.fb, self.active)
        self._evaluator: PairEvaluator | None = None

    def shape_values(self, clearance: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, U, kappa) at the clearances (m): force magnitude (N), potential (J), -dh/dc (N/m)."""
        c = np.ascontiguousarray(clearance, dtype=float)
        if self.custom is not None:
            return self.custom.evaluate(c, self.d_start)
        return shape_values(self._code, c, self.stiffness, self.d_start, self.d1, self.max_force, self._c_sat)

    def compute(self, state: State, out: np.ndarray) -> float:
        """tau_c of eq. (20) into out (N m); returns U_c,tot (J), eq. (14)."""
        pairs = state.pairs
        if self.custom is not None:
            self._given[:] = self.custom.evaluate(pairs.clearance, self.d_start)
        code, params, given, seg_min, h, fa, fb, active = self._kernel_tail
        return avoidance(pairs.clearance, pairs.normal, pairs.Ja, pairs.Jb, self._pair_a, self._pair_b, state.v,
                         state.L, code, params, given, seg_min, out, h, fa, fb, active)

    def evaluate(self, q: np.ndarray) -> PairResult:
        """Every pair at configuration q (nv,): names, witness points, d, clearance d - d0, ..."""
        if self._evaluator is None:
            self._evaluator = PairEvaluator(self.robot)
        return self._evaluator.evaluate(self.robot.check_configuration(q))

    def potential(self, q: np.ndarray) -> float:
        """U_c,tot at configuration q (J), eq. (14) summed over the pairs."""
        return float(np.sum(self.shape_values(self.evaluate(q).clearance)[1]))


