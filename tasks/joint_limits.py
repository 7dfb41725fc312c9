"""Joint position and speed limits in sum mode: a repulsion potential from each position limit
and damping near the limits (docs/theory.md, "Joint limits in sum mode")."""

from __future__ import annotations

import numba
import numpy as np

from wbc.bound import bind
from wbc.checks import nonnegative, positive, read_only, scalar
from wbc.collision.repulsion import SHAPES, saturation_clearance, shape_value, smoothstep
from wbc.model.robot import Robot
from wbc.state import State

from .base import Task

#: the speed damping's rate (1/s) on a State without a loop bound: a 1 kHz loop, pi / (4 * 1 ms)
DEFAULT_RATE = np.pi / 4e-3
#: the largest share of a coordinate's range its band may take (a short range's band)
BAND_SHARE = 0.25


class JointLimitAvoidance(Task):
    """Keeps every joint inside its position limits and below its speed limit, passively.

    For a coordinate i with position limits [lo, hi] the gaps g_u = hi - q_i and g_l = q_i - lo play
    the role of a pair's clearance in the skeleton's repulsion (eq. 14-17 with d_start = band):
    tau_i = h(g_l) - h(g_u) with the same shapes, saturated at max_torque, and the potential
    U = int h over both gaps enters V. Within the band the motion is damped by
    c = 2 zeta sqrt(kappa m_i) w, kappa = -dh/dg, m_i = 1 / (M^-1)_ii the joint's effective inertia
    and w a C1 ramp over the band. Near the speed limit a damping -b_i v_i with
    b_i = gamma m_i smoothstep((|v_i| / vmax_i - v_on) / (1 - v_on)) acts: zero below v_on vmax,
    the full gamma m_i at the limit (by default gamma is the largest rate the loop holds). Both
    damping terms only dissipate (-c v_i^2 <= 0), and their sum on a joint is capped at r m_i,
    r = ``State.max_damping_rate``, what the delayed loop holds.

    Args:
        robot: the robot; its position limits (coordinates of 1-DoF joints) and speed limits.
        band: gap (rad or m) below which a position limit repels; a coordinate whose range is
            narrower than band / BAND_SHARE gets BAND_SHARE of its range instead (``bands``), so
            that no limit repels across most of a short range (PR2's 0.31 m torso lift sat 0.107 m
            from its upper limit at neutral, inside a 0.2 m band, pushed down by 4.7 kN).
        shape: "linear", "hyperbolic" or "exponential" (as :class:`SkeletonAvoidance`).
        stiffness: k (N m/rad), a number or one per coordinate; None: max_torque / (0.5 band_i),
            so the linear shape saturates half-way into the coordinate's band.
        max_torque: h's saturation (N m), a number or one per coordinate; None: half the effort limit.
        damping_ratio: zeta of the damping in the band.
        speed_on: v_on, the fraction of the speed limit where the speed damping starts, in [0, 1).
        speed_gain: gamma (1/s), the speed damping at the limit per unit of effective inertia (the
            inverse of the time constant m_i / b_i); None: the largest the loop holds,
            ``State.max_damping_rate`` (a 1 kHz loop's, :data:`DEFAULT_RATE`, on a State of its
            own); 0 turns it off.
        name: the task's name.

    The gains may be set (validated); band and shape are fixed.
    """

    protected = True

    def __init__(self, robot: Robot, band: float = 0.2, shape: str = "linear", stiffness=None, max_torque=None,
                 damping_ratio: float = 1.0, speed_on: float = 0.7, speed_gain: float | None = None,
                 name: str = "joint_limits"):
        self.robot = robot
        self.name = name
        self._band = positive("band", band)
        span = robot.upper_v - robot.lower_v
        #: each coordinate's band (nv,) rad or m: band, or BAND_SHARE of a shorter range
        self.bands = read_only(np.where(np.isfinite(span), np.minimum(self._band, BAND_SHARE * span), self._band))
        if shape not in SHAPES:
            raise ValueError(f"shape must be one of {SHAPES}, got {shape!r}")
        self._code = SHAPES.index(shape)
        self._lower, self._upper, self._vmax = robot.lower_v, robot.upper_v, robot.speed_limit
        nv = robot.nv
        if max_torque is None:
            effort = robot.effort_limit
            bad = [robot.v_names[i] for i in range(nv) if robot.limited[i] and not (0 < effort[i] < np.inf)]
            if bad:
                raise ValueError(f"max_torque: the effort limits of {bad} are not > 0 and finite; give max_torque")
            max_torque = np.where(robot.limited, 0.5 * np.where(np.isfinite(effort), effort, 0.0), 0.0)
        self._k = np.zeros(nv)
        self._tmax = np.zeros(nv)
        self._csat = np.zeros(nv)
        self._k_view, self._tmax_view = read_only(self._k), read_only(self._tmax)
        self.stiffness = stiffness
        self.max_torque = max_torque
        self.damping_ratio = damping_ratio
        self.speed_on = speed_on
        self.speed_gain = speed_gain
        self.h = np.zeros((2, nv))  #: last tick: repulsion of the (upper, lower) limit per coordinate (N m)
        self._bound, self._args = None, None  # the State whose arrays the bound kernel arguments hold

    @property
    def band(self) -> float:
        """The gap (rad or m) below which a limit repels."""
        return self._band

    @property
    def max_torque(self) -> np.ndarray:
        """h's saturation (nv,) N m (read-only: set the attribute to change it)."""
        return self._tmax_view

    @max_torque.setter
    def max_torque(self, value) -> None:
        self._tmax[:] = nonnegative("max_torque", value, self.robot.nv)
        self._refresh()

    @property
    def stiffness(self) -> np.ndarray:
        """k (nv,) N m/rad (read-only: set the attribute to change it)."""
        return self._k_view

    @stiffness.setter
    def stiffness(self, value) -> None:
        self._given_k = None if value is None else nonnegative("stiffness", value, self.robot.nv).copy()
        self._refresh()

    def _refresh(self) -> None:
        if self._given_k is None:
            self._k[:] = self._tmax / (0.5 * self.bands)
        else:
            self._k[:] = self._given_k
        for i in range(self.robot.nv):
            k, tmax, band = self._k[i], self._tmax[i], self.bands[i]
            self._csat[i] = saturation_clearance(self._code, k, band, band / 3, tmax) if k > 0 else -np.inf

    @property
    def damping_ratio(self) -> float:
        """zeta of the damping in the band."""
        return self._zeta

    @damping_ratio.setter
    def damping_ratio(self, value) -> None:
        self._zeta = scalar("damping_ratio", value)

    @property
    def speed_on(self) -> float:
        """v_on in [0, 1)."""
        return self._von

    @speed_on.setter
    def speed_on(self, value) -> None:
        x = scalar("speed_on", value)
        if not x < 1.0:
            raise ValueError(f"speed_on must be in [0, 1), got {value!r}")
        self._von = x

    @property
    def speed_gain(self) -> float | None:
        """gamma (1/s), or None for the loop's bound State.max_damping_rate."""
        return None if self._gamma < 0 else self._gamma

    @speed_gain.setter
    def speed_gain(self, value) -> None:
        self._gamma = -1.0 if value is None else scalar("speed_gain", value)

    def compute(self, state: State, out: np.ndarray) -> float:
        """The limits' torque (nv,) N m into out; returns their potential (J)."""
        minv_diag = state.Minv_diag  # this tick's
        if self._bound is not state:  # a State's arrays keep their identity: bind them once
            self._bound = state
            self._args = bind((state.q, self.robot.q_index_of_v, state.v, self._lower, self._upper, self._vmax,
                               self._k, self.bands, self._tmax, self._csat, minv_diag, state.loop_rates, self.h))
        return limit_bound(self._args, self._code, self._zeta, self._von, self._gamma, out)


@numba.njit(cache=True, error_model="numpy")
def limit_torque(q_config, q_index, v, lower, upper, vmax, code, k, band, tmax, csat, zeta, v_on, gamma, minv_diag,
                 rate, out, h):  # pragma: no cover - compiled
    """out = the limits' torque (see :class:`JointLimitAvoidance`); h (2, nv) the (upper, lower)
    repulsions; band (nv,) each coordinate's band; minv_diag = diag(M^-1), so m_i = 1 / minv_diag[i];
    a joint's damping (band and speed terms) capped at rate[0] m_i (rate: State.loop_rates; gamma <
    0: gamma = rate[0], or DEFAULT_RATE when the State has no bound). Returns the potential (J)."""
    nv = v.shape[0]
    U = 0.0
    for i in range(nv):
        out[i] = 0.0
        h[0, i] = 0.0
        h[1, i] = 0.0
        if not np.isfinite(upper[i] - lower[i]) and not np.isfinite(vmax[i]):
            continue
        m_inv = minv_diag[i]
        m = 1.0 / m_inv if m_inv > 1e-12 else 0.0
        q = q_config[q_index[i]]
        c = 0.0  # the joint's damping coefficient, band and speed terms together
        if np.isfinite(upper[i] - lower[i]) and k[i] > 0.0:
            for side in range(2):
                gap = upper[i] - q if side == 0 else q - lower[i]
                hs, Us, kappa = shape_value(code, gap, k[i], band[i], band[i] / 3.0, tmax[i], csat[i])
                h[side, i] = hs
                U += Us
                c += 2.0 * zeta * np.sqrt(kappa * m) * smoothstep((band[i] - gap) / band[i])
                out[i] += -hs if side == 0 else hs
        if np.isfinite(vmax[i]):
            w = smoothstep((abs(v[i]) / vmax[i] - v_on) / (1.0 - v_on))
            c += w * (min(gamma, rate[0]) if gamma >= 0.0 else (rate[0] if np.isfinite(rate[0]) else DEFAULT_RATE)) * m
        out[i] -= min(c, rate[0] * m) * v[i]
    return U


@numba.njit(cache=True, error_model="numpy")
def limit_bound(b, code, zeta, v_on, gamma, out):  # pragma: no cover - compiled
    """:func:`limit_torque` with its arrays but out bound in b (:func:`wbc.bound.bind`)."""
    q_config, q_index, v, lower, upper, vmax, k, band, tmax, csat, minv_diag, rate, h = b.args
    return limit_torque(q_config, q_index, v, lower, upper, vmax, code, k, band, tmax, csat, zeta, v_on, gamma,
                        minv_diag, rate, out, h)

