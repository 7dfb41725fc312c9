"""The skeleton in the velocity mode, two ways (paper sec. II-C's repulsion, mapped into joint
velocities instead of torques).

- :class:`SkeletonRepulsion` (``mode="sum"``): every pair within d_start asks its clearance to
  grow at h(c) (m/s): "linear", h = speed (d_start - c) / d_start (eq. 16 as a velocity), or
  "hyperbolic", h = speed (d_start - c) / c (speed at c = d_start / 2, unbounded at contact, so
  that it overcomes any finite approach speed of the tasks); the rows G = grad (n^T (J_a - J_b),
  eq. 9) of those pairs give the repulsive joint velocity through a damped pseudo-inverse,
  v_rep = G^T (G G^T + lambda^2 I)^-1 h, summed with the tasks' velocity. The repulsion then
  prevails (:meth:`SkeletonRepulsion.prevail`): if the sum, clipped to the limits, would bring a
  pair below the security distance d_s at the next tick (to first order), the tasks' velocity is
  scaled down until it does not, else dropped, else the robot stops.
- :class:`SkeletonDamper` (``mode="qp"``): every pair within the influence distance d_i gets the
  velocity-damper row of Faverjon and Tournassoud, c-dot = grad . v >= -xi (c - d_s) / (d_i - d_s),
  which lets the clearance c fall at most at xi (m/s) at d_i and not at all at the security distance
  d_s (c then decays exponentially towards d_s and never crosses it in continuous time).

External capsules (:class:`wbc.External`): their pairs use the external's ``d_start`` where it sets
one (as d_start of the repulsion, as d_i of the damper; its torque-mode shape and stiffness do not
apply here), and their motion enters as the clearance rate it makes,
``state.obstacle_rate`` = n^T (w_a - w_b): the repulsion asks the robot for h minus that rate, the
damper row becomes grad . v >= -xi (c - d_s) / (d_i - d_s) - n^T (w_a - w_b). The rows act on the
robot's joints only.
"""

from __future__ import annotations

from functools import cache

import numba
import numpy as np

from wbc.checks import choice, integer, numbers, positive
from wbc.collision import shapes
from wbc.collision.shapes import hyperbolic_rate, linear_rate
from wbc.kinematic.kernels import damper_rows, prevail
from wbc.model.robot import check_robot
from wbc.qp.constraints.pairs import resting_margins


def pair_distances(robot, default: float) -> np.ndarray:
    """(pairs,) the clearance (m) below which each pair acts: default, or for a pair with an
    external capsule that sets ``d_start``, the external's."""
    out = np.full(len(robot.skeleton.pairs), float(default))
    for p, ext in robot.skeleton.pair_externals():
        if ext.d_start is not None:
            out[p] = ext.d_start
    return out


def _security(value, above: float, name: str) -> float:
    """value as d_s (m), a number in [0, above), or a ValueError naming d_security and the range."""
    what = f"a number in [0, {name} = {above}) (m)"
    d_s = numbers("d_security", value, what)
    if d_s.ndim or not np.isfinite(d_s) or not 0.0 <= d_s < above:
        raise ValueError(f"d_security must be {what}, got {value!r}")
    return float(d_s)


HYPERBOLIC, LINEAR = 0, 1  # the built-in velocity shapes' codes (wbc.collision.shapes.names("velocity"))


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def rate_value(code, c, speed, d_start):  # pragma: no cover - compiled
    """The clearance rate (m/s) a built-in velocity shape asks at clearance c < d_start."""
    if code == HYPERBOLIC:
        return hyperbolic_rate(c, speed, d_start)
    return linear_rate(c, speed, d_start)


@numba.njit(cache=True, error_model="numpy")
def rates(code, c, speed, d_start, out):  # pragma: no cover - compiled
    """out (n,) = the rates (m/s) of shape code at the clearances c (n,) below their d_start (n,) (m)."""
    for i in range(c.shape[0]):
        out[i] = rate_value(code, c[i], speed, d_start[i])
    return out


def _link(previous, shape: shapes.Shape):
    """rate_value for shape's code, previous for the others."""
    function, code = shape.function, shape.code

    @numba.njit(error_model="numpy", no_cpython_wrapper=True)
    def value(cd, c, speed, d_start):  # pragma: no cover - compiled
        if cd == code:
            return function(c, speed, d_start)
        return previous(cd, c, speed, d_start)

    return value


@cache
def rate_kernel(shape: shapes.Shape):
    """:func:`rates` for a velocity shape: the cached kernel for a built-in one, else the same code
    compiled once per process with the shape's function inside."""
    return rates if shape.builtin else shapes.recompiled(rates, rate_value=_link(rate_value, shape))


class SkeletonRepulsion:
    """The summed repulsive velocity (module docstring).

    Args:
        robot: the robot. d_start: clearance (m) below which a pair repels, > 0 (an external
            capsule's own d_start for its pairs, :attr:`pair_d_start`).
        speed: the clearance rate (m/s): at contact ("linear") or at d_start / 2 ("hyperbolic"), > 0.
        shape: a registered velocity shape, ``wbc.collision.shapes.names("velocity")``: "hyperbolic"
            (default), "linear" or a user's (compiled, ``shapes.register(..., mode="velocity")``).
        damping: lambda of the pseudo-inverse (m/s per rad/s), > 0: bounds v_rep near
            singular configurations of the pairs' rows.
        d_security: d_s (m), 0 <= d_s < d_start: the clearance no tick may bring a pair below
            (:meth:`prevail`; default 5 mm, below what the velocity experiments reach), or None
            for no priority (the plain sum, which a task asking more than the repulsion drives
            through the other arm).
    """

    mode = "sum"
    SHAPES = shapes.names(shapes.VELOCITY)  #: the built-in velocity shapes (the registry may hold more)

    def __init__(self, robot, d_start: float = 0.10, speed: float = 2.0, shape: str = "hyperbolic",
                 damping: float = 0.05, d_security: float | None = 0.005):
        self.robot = check_robot(robot)
        self.d_start = positive("d_start", d_start)
        self.d_security = None if d_security is None else _security(d_security, self.d_start, "d_start")
        self.speed = positive("speed", speed)
        self.shape = choice("shape", shape, shapes.names(shapes.VELOCITY))
        self._code = shapes.get(shape, shapes.VELOCITY).code
        self._rates = rate_kernel(shapes.get(shape, shapes.VELOCITY))
        self.damping = positive("damping", damping)
        #: (pairs,) the clearance (m) below which each pair repels
        self.pair_d_start = pair_distances(robot, self.d_start)
        self.active = np.zeros(len(robot.skeleton.pairs), dtype=bool)  #: last tick: pairs within d_start

    def velocity(self, state) -> np.ndarray:
        """v_rep (nv,) at this state (rad/s, m/s); zero when no pair is within its d_start. The
        robot's share of each pair's rate is h(c) - state.obstacle_rate (an approaching obstacle
        asks for more)."""
        c = state.pairs.clearance
        np.less(c, self.pair_d_start, out=self.active)
        sel = np.flatnonzero(self.active)
        if not len(sel):
            return np.zeros(self.robot.nv)
        G = state.pairs.grad[sel]
        c = c[sel]
        d0 = self.pair_d_start[sel]
        h = self._rates(self._code, c, self.speed, d0, np.empty(len(sel))) - state.obstacle_rate[sel]
        return G.T @ np.linalg.solve(G @ G.T + self.damping ** 2 * np.eye(len(sel)), h)

    def prevail(self, state, v: np.ndarray, v_tasks: np.ndarray, v_rep: np.ndarray, lb: np.ndarray, ub: np.ndarray,
                dt: float) -> float:
        """The repulsion's priority over the tasks, after :meth:`velocity` at this state: v (nv,)
        = clip(v_tasks + v_rep, lb, ub) on entry, changed in place when a pair within d_start
        would fall below min(d_s, its clearance) at the next tick, c + dt (grad . v +
        obstacle_rate) (m): the tasks' velocity scaled by the largest s in [0, 1] that keeps
        every pair above, else dropped (s = 0), else v = clip(0) (s = -1, the robot stops).
        Returns s (1: v unchanged; also without d_security)."""
        if self.d_security is None or not self.active.any():
            return 1.0
        return float(prevail(v, v_tasks, v_rep, lb, ub, state.pairs.clearance, state.pairs.grad,
                             state.obstacle_rate, self.active, float(dt), self.d_security))


class SkeletonDamper:
    """Velocity-damper rows of the velocity QP (module docstring).

    Args:
        robot: the robot. d_influence: d_i (m), the clearance below which a pair gets its row (an
            external capsule's own d_start for its pairs, :attr:`pair_d_start`).
        d_security: d_s (m), 0 <= d_s < d_i (and below every external's d_start).
        xi: the clearance rate (m/s) allowed at d_i, > 0.
        max_rows: K, the most rows: the K pairs of smallest clearance within d_i (default 24: the
            QP's size follows the pairs that matter; measured on TALOS's 94 pairs, a row per pair
            made ProxQP stop at its iteration cap on half the ticks of experiment 1 and the tick
            6x slower, with the same clearances), or None for a row per pair.
    """

    mode = "qp"

    def __init__(self, robot, d_influence: float = 0.10, d_security: float = 0.02, xi: float = 0.5,
                 max_rows: int | None = 24):
        self.robot = check_robot(robot)
        self.d_influence = positive("d_influence", d_influence)
        self.d_security = _security(d_security, self.d_influence, "d_influence")
        self.xi = positive("xi", xi)
        #: (pairs,) d_i of each pair (m)
        self.pair_d_start = pair_distances(robot, self.d_influence)
        low = self.pair_d_start <= self.d_security
        if low.any():
            sk = robot.skeleton
            names = sorted({sk.segments[int(sk.pair_index[p, 1])].name for p in np.flatnonzero(low)})
            raise ValueError(f"external capsules {names} set d_start <= d_security = {self.d_security} (m): "
                             f"give them a d_start above d_security or lower d_security")
        P = len(robot.skeleton.pairs)
        #: (pairs,) d_s of each pair (m): d_security, or MARGIN_SHARE of a robot pair's clearance at
        #: the neutral posture where that is less (a pair resting inside d_s is not pushed apart)
        self.pair_security = resting_margins(robot, self.d_security)
        self.rows = P if max_rows is None else min(P, integer("max_rows", max_rows, 0))
        self.active = np.zeros(P, dtype=bool)  #: last tick: pairs with a row
        self.chosen = np.full(self.rows, -1, dtype=np.int64)  #: last tick: the pair of each row (-1: none)

    def bound(self, clearance: np.ndarray, d_influence=None, d_security=None) -> np.ndarray:
        """-xi (c - d_s) / (d_i - d_s): the least clearance rate (m/s) allowed at clearances c (m)
        (d_influence: d_i, default the damper's, a pair's is pair_d_start[p]; d_security: d_s,
        default the damper's, a pair's is pair_security[p])."""
        d_i = self.d_influence if d_influence is None else np.asarray(d_influence, dtype=float)
        d_s = self.d_security if d_security is None else np.asarray(d_security, dtype=float)
        return -self.xi * (np.asarray(clearance, dtype=float) - d_s) / (d_i - d_s)

    def fill(self, state, G: np.ndarray, l: np.ndarray) -> int:
        """Rows G (rows, nv) and lower bounds l (rows,) over v at this state:
        grad . v >= bound(c, d_i) - state.obstacle_rate for the chosen pairs (all within their d_i,
        or the rows of smallest clearance); the other rows empty with l = -1e20. Returns the
        number of rows filled."""
        return int(damper_rows(state.pairs.clearance, state.pairs.grad, state.obstacle_rate, self.pair_d_start,
                               self.pair_security, self.xi, G, l, self.chosen, self.active))
