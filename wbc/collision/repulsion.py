"""Repulsion between collision points (paper sec. II-C, eq. 12-19).

A shape h(c) gives the magnitude of the repulsion as a function of the clearance c = d - d0 (the
gap between the capsule surfaces; the paper writes h(d_min, d0, d_start)); the force is zero for
c >= d_start. Its potential is U(c) = int_c^inf h (eq. 14 with the sign that makes U >= 0 and
f = -dU/dp, eq. 15). The shapes, built-in and registered ones, each with its exact potential and
the unit of its stiffness, are those of the registry :mod:`wbc.collision.shapes`
(``wbc.collision.shapes.names()``); a :class:`CustomShape` of Python callables is the slower
alternative, evaluated before the kernel (code CUSTOM).

Every shape saturates at ``max_force`` (N): below the clearance where h would exceed it, h stays at
max_force and U grows linearly, so the force is finite for any clearance, penetration included.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numba
import numpy as np

from wbc.collision import shapes
from wbc.collision.layout import CLEARANCE, NORMAL, SA, SB, SIDE_A, SIDE_B
from wbc.collision.shapes import (
    exponential,
    exponential_saturation,
    hyperbolic,
    hyperbolic_saturation,
    linear,
    linear_saturation,
)
from wbc.linalg import inverse_quadratic

#: the built-in torque shapes, codes 0, 1, 2 (the registry, :func:`wbc.collision.shapes.names`, adds the user's)
SHAPES = shapes.names(shapes.TORQUE)
LINEAR, HYPERBOLIC, EXPONENTIAL, CUSTOM = 0, 1, 2, -1

#: the columns of the kernels' per-pair parameters, params (P, PARAMS): stiffness k (the shape's unit),
#: d_start (m), d1 (m), max_force (N), c_sat (m), damping (N s/m, < 0: critical), zeta, extra
#: damping factor, extra-damping band (m), damping ramp (m), relative (1: damp the pair's relative
#: normal velocity, equal and opposite on both points, for a robot pair on a floating base; 0: each
#: point's own, as in the paper)
K, D_START, D1, MAX_FORCE, C_SAT, DAMPING, ZETA, EXTRA, EXTRA_BAND, RAMP, RELATIVE = range(11)
PARAMS = 11


@dataclass(frozen=True)
class CustomShape:
    """A user-given repulsion shape: vectorised h(c) >= 0 (N) and its potential U(c) = int_c^inf h
    (J), both zero for c >= d_start, and optionally the stiffness -dh/dc (N/m) used for the default
    damping; without it, a central difference of h is used."""

    h: Callable[[np.ndarray], np.ndarray]
    potential: Callable[[np.ndarray], np.ndarray]
    stiffness: Callable[[np.ndarray], np.ndarray] | None = None

    def evaluate(self, c: np.ndarray, d_start: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(h, U, -dh/dc) at clearances c (m), zero where c >= d_start."""
        c = np.asarray(c, dtype=float)
        active = c < d_start
        cc = np.where(active, c, d_start)
        h = np.where(active, self.h(cc), 0.0)
        U = np.where(active, self.potential(cc), 0.0)
        if self.stiffness is not None:
            kappa = self.stiffness(cc)
        else:
            eps = 1e-6 * max(d_start, 1e-3)
            kappa = -(self.h(cc + eps) - self.h(cc - eps)) / (2 * eps)
        kappa = np.where(active, np.maximum(kappa, 0.0), 0.0)
        return h, U, kappa


def check_custom_shape(shape: CustomShape, d_start: float, name: str = "shape") -> None:
    """Raise ValueError, naming the argument, unless h >= 0, h and U vanish at d_start and
    -dU/dc matches h on (0, d_start)."""
    c = np.linspace(0.05, 0.95, 19) * d_start
    h = np.asarray(shape.h(c), dtype=float)
    U = np.asarray(shape.potential(c), dtype=float)
    if h.shape != c.shape or U.shape != c.shape:
        raise ValueError(f"{name}: h and potential must be vectorised (array in, same-shape array out)")
    if not (np.all(np.isfinite(h)) and np.all(np.isfinite(U)) and np.all(h >= 0)):
        raise ValueError(f"{name}: h must be finite and >= 0 on (0, d_start), and potential finite")
    edge = np.array([d_start])
    if abs(float(np.asarray(shape.h(edge))[0])) > 1e-9 or abs(float(np.asarray(shape.potential(edge))[0])) > 1e-9:
        raise ValueError(f"{name}: h and potential must vanish at c = d_start = {d_start}")
    eps = 1e-6 * d_start
    dU = (np.asarray(shape.potential(c + eps)) - np.asarray(shape.potential(c - eps))) / (2 * eps)
    if not np.allclose(-dU, h, rtol=1e-4, atol=1e-6 * max(1.0, float(np.max(h)))):
        raise ValueError(f"{name}: potential is not the integral of h (-dU/dc differs from h)")


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _raw(code, c, k, d_start, d1):  # pragma: no cover - compiled
    """(h, U, -dh/dc) of the unsaturated built-in shape at clearance c < d_start."""
    if code == LINEAR:
        return linear(c, k, d_start, d1)
    if code == HYPERBOLIC:
        return hyperbolic(c, k, d_start, d1)
    return exponential(c, k, d_start, d1)


@numba.njit(cache=True, error_model="numpy")
def saturation_clearance(code, k, d_start, d1, max_force):  # pragma: no cover - compiled
    """The clearance below which the built-in shape's h would exceed max_force."""
    if code == LINEAR:
        return linear_saturation(k, d_start, d1, max_force)
    if code == HYPERBOLIC:
        return hyperbolic_saturation(k, d_start, d1, max_force)
    return exponential_saturation(k, d_start, d1, max_force)


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def shape_value(code, c, k, d_start, d1, max_force, c_sat):  # pragma: no cover - compiled
    """(h, U, kappa) of a built-in shape (of any registered one in :func:`kernels`) at clearance c:
    force magnitude (N), potential (J) and the stiffness -dh/dc (N/m) used for the default damping
    (taken at c_sat when saturated)."""
    if c >= d_start:
        return 0.0, 0.0, 0.0
    if c >= c_sat:
        return _raw(code, c, k, d_start, d1)
    h_s, U_s, kappa_s = _raw(code, c_sat, k, d_start, d1)
    return max_force, U_s + max_force * (c_sat - c), kappa_s


#: bisection steps of :func:`capped_value` (the cap's corner c* to 2^-48 d_start)
CAP_STEPS = 48


@numba.njit(cache=True, error_model="numpy")
def capped_value(code, c, k, d_start, d1, max_force, c_sat, kappa_max):  # pragma: no cover - compiled
    """:func:`shape_value` of the shape whose stiffness -dh/dc is capped at kappa_max (N/m): the
    same h and U down to the clearance c* where the unsaturated shape's stiffness reaches
    kappa_max, below it h(c*) + kappa_max (c* - c) and the matching potential, then saturated at
    max_force. The force stays continuous, nonincreasing in c and the integral of h is still U
    (scaling h by kappa_max / kappa(c), as before, made a hyperbolic barrier's force fall to zero
    at contact). Exact for shapes whose stiffness does not grow with the clearance (every built-in
    one, and what :meth:`wbc.collision.shapes.Shape.check` asks of a registered one); c* in closed
    form for the built-in shapes, by bisection (:data:`CAP_STEPS`) for a registered one."""
    if c >= d_start:
        return 0.0, 0.0, 0.0
    x0 = max(c, c_sat)  # below c_sat the shape is flat at max_force
    if shape_value(code, x0, k, d_start, d1, np.inf, -np.inf)[2] <= kappa_max:
        return shape_value(code, c, k, d_start, d1, max_force, c_sat)
    edge = shape_value(code, d_start - 1e-12 * d_start, k, d_start, d1, np.inf, -np.inf)[2]
    if edge > kappa_max:  # stiffer than kappa_max up to d_start: the whole shape is the line
        star = d_start
    elif code == HYPERBOLIC:  # kappa = k / c^2
        star = np.sqrt(k / kappa_max)
    elif code == EXPONENTIAL:  # kappa = k exp((d1 - c) / L) below d1, k (<= kappa_max here) above
        star = d1 - (d_start - d1) * np.log(kappa_max / k)
    else:  # a registered shape: bisection, kappa(lo) > kappa_max >= kappa(hi)
        lo, hi = x0, d_start
        for _ in range(CAP_STEPS):
            mid = 0.5 * (lo + hi)
            if shape_value(code, mid, k, d_start, d1, np.inf, -np.inf)[2] > kappa_max:
                lo = mid
            else:
                hi = mid
        star = lo
    star = max(star, x0)
    if star >= d_start:
        h_s, U_s = 0.0, 0.0
    else:
        h_s, U_s, _ = shape_value(code, star, k, d_start, d1, np.inf, -np.inf)
    if h_s >= max_force:  # saturated above c*, where the shape is not capped
        h, U, kappa = shape_value(code, c, k, d_start, d1, max_force, c_sat)
        return h, U, min(kappa, kappa_max)
    x = star - c
    h = h_s + kappa_max * x
    if h <= max_force:
        return h, U_s + h_s * x + 0.5 * kappa_max * x * x, kappa_max
    xs = (max_force - h_s) / kappa_max  # the capped line meets max_force at c* - xs
    return max_force, U_s + h_s * xs + 0.5 * kappa_max * xs * xs + max_force * (x - xs), kappa_max


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def smoothstep(x):  # pragma: no cover - compiled
    """0 for x <= 0, 1 for x >= 1, C1 in between (compiled callers; ``smoothstep.py_func`` from Python)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    return x * x * (3.0 - 2.0 * x)


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def witness_velocity(seg_vel, s, t, out):  # pragma: no cover - compiled
    """out (3,) = the world velocity (m/s) of the point at parameter t of segment s from its end
    points' velocities seg_vel (2, segments, 3) (external segments; zero for the robot's own)."""
    for c in range(3):
        out[c] = (1.0 - t) * seg_vel[0, s, c] + t * seg_vel[1, s, c]
    return out


@numba.njit(cache=True, error_model="numpy")
def avoidance(scalars, points, jacobians, pair_index, v, L, Ld, rate, code, params, given, seg_min, seg_vel, tau,
              h_out, forces, active, work):  # pragma: no cover - compiled
    """Repulsion and damping forces of every active pair (c < its d_start) and their joint torque.

    f_a = (h - c_a n^T (pdot_a - w_b)) n, f_b = (-h - c_b n^T (pdot_b - w_a)) n (eq. 12-13,
    18-19, with D_a = c_a n n^T), tau = sum J_a^T f_a + J_b^T f_b (eq. 20); a pair whose RELATIVE
    parameter is 1 (the robot's own pairs on a floating base) is damped on its relative normal
    velocity instead, f_a = -f_b = (h - c n^T (pdot_a - pdot_b)) n, c = 2 zeta sqrt(kappa m_rel) capped
    at rate[0] m_rel: equal and opposite, so that it puts no wrench on the free base (damping each
    point's own velocity would brake the whole robot against the world); w_a, w_b are the
    velocities of the witness points of external segments (:func:`witness_velocity`; zero for the
    robot's own segments, so that a robot pair damps each point's own velocity as in the paper,
    and a robot point facing a moving obstacle is damped on their relative velocity). c_a is
    `damping` (N s/m) if >= 0, else 2 zeta sqrt(kappa m_a) with m_a = 1 / (n^T J_a M^-1 J_a^T n)
    the effective mass along the normal (M = L L^T, Ld = 1 / diag(L)), either capped at rate[0]
    m_a (State.max_damping_rate); the shape's stiffness capped at rate[1] m_rel
    (State.max_stiffness_rate; 1 / m_rel = (J_a - J_b)^T M^-1 (J_a - J_b) along n, the pair's
    relative inverse mass; :func:`capped_value`, a CustomShape's h, U, kappa scaled instead), so
    that no pair's spring outruns the loop; the damping times
    smoothstep((d_start - c) / ramp) so that it fades in
    continuously, and times up to `extra` on every collision point that is not the closest one of
    its segment (paper II-C): the factor is 1 + (extra - 1) smoothstep((c - c_min) / extra_band),
    c_min the smallest active clearance on that segment, so it too changes continuously when the
    closest pair changes.
    code (P,): each pair's shape (its registry code, :mod:`wbc.collision.shapes`, or CUSTOM); params
    (P, PARAMS): each pair's parameters, columns K, D_START, D1, MAX_FORCE, C_SAT, DAMPING, ZETA,
    EXTRA, EXTRA_BAND, RAMP; given: (3, P) h, U, kappa of a :class:`CustomShape` (code CUSTOM),
    seg_min: (segments,) scratch. The pairs come as
    the evaluator's arrays grouped by shape (scalars: sa, sb, d, clearance; points: pa, pb, normal;
    jacobians: Ja, Jb; pair_index: pair_a, pair_b, see
    :func:`wbc.collision.kernels.evaluate_pairs`). Returns the total potential U_c,tot (J); writes
    tau (nv,), h_out (P,), forces (2, P, 3) = (f_a, f_b) and active (P,); work (6, max(nv, 3)) is
    scratch.
    """
    sa_, sb_, clearance, normal = scalars[SA], scalars[SB], scalars[CLEARANCE], points[NORMAL]
    Ja, Jb, pair_a, pair_b = jacobians[SIDE_A], jacobians[SIDE_B], pair_index[SIDE_A], pair_index[SIDE_B]
    fa, fb = forces[SIDE_A], forces[SIDE_B]
    P = clearance.shape[0]
    nv = v.shape[0]
    tau[:] = 0.0
    seg_min[:] = np.inf
    for p in range(P):
        active[p] = clearance[p] < params[p, D_START]
        if active[p]:
            seg_min[pair_a[p]] = min(seg_min[pair_a[p]], clearance[p])
            seg_min[pair_b[p]] = min(seg_min[pair_b[p]], clearance[p])
    U_tot = 0.0
    ja, jb, ya, yb = work[0, :nv], work[1, :nv], work[2, :nv], work[3, :nv]  # ya, yb: L^-1 ja and L^-1 jb
    wa, wb = work[4, :3], work[5, :3]
    for p in range(P):
        if not active[p]:
            h_out[p] = 0.0
            fa[p] = 0.0
            fb[p] = 0.0
            continue
        k, d_start, d1, max_force, c_sat = params[p, K], params[p, D_START], params[p, D1], params[p, MAX_FORCE], \
            params[p, C_SAT]
        damping, zeta, extra = params[p, DAMPING], params[p, ZETA], params[p, EXTRA]
        extra_band, ramp = params[p, EXTRA_BAND], params[p, RAMP]
        c = clearance[p]
        n0, n1, n2 = normal[p, 0], normal[p, 1], normal[p, 2]
        witness_velocity(seg_vel, pair_a[p], sa_[p], wa)
        witness_velocity(seg_vel, pair_b[p], sb_[p], wb)
        va = -(n0 * wb[0] + n1 * wb[1] + n2 * wb[2])
        vb = -(n0 * wa[0] + n1 * wa[1] + n2 * wa[2])
        for j in range(nv):
            ja[j] = n0 * Ja[p, 0, j] + n1 * Ja[p, 1, j] + n2 * Ja[p, 2, j]
            jb[j] = n0 * Jb[p, 0, j] + n1 * Jb[p, 1, j] + n2 * Jb[p, 2, j]
            va += ja[j] * v[j]
            vb += jb[j] * v[j]
        w = smoothstep((d_start - c) / ramp)
        ma_inv = inverse_quadratic(L, Ld, ja, ya)
        mb_inv = inverse_quadratic(L, Ld, jb, yb)
        relative = params[p, RELATIVE] > 0.0
        rel_inv = 0.0  # the pair's spring at most rate[1] times its relative mass
        if rate[1] < np.inf or relative:  # rel_inv = |L^-1 (ja - jb)|^2 from the two solves above
            for j in range(nv):
                rel_inv += (ya[j] - yb[j]) ** 2
        kappa_max = rate[1] / rel_inv if rel_inv > 0.0 else np.inf
        if code[p] == CUSTOM or (code[p] == LINEAR and c >= c_sat):
            # scaled: a Python shape cannot be evaluated at c*, and a line capped is the line scaled
            if code[p] == CUSTOM:
                h, U, kappa = given[0, p], given[1, p], given[2, p]
            else:
                h, U, kappa = shape_value(LINEAR, c, k, d_start, d1, max_force, c_sat)
            if kappa * rel_inv > rate[1]:
                scale = rate[1] / (kappa * rel_inv)
                h, U, kappa = h * scale, U * scale, kappa * scale
        else:
            h, U, kappa = capped_value(code[p], c, k, d_start, d1, max_force, c_sat, kappa_max)
        U_tot += U
        h_out[p] = h
        ca = 0.0  # a point the joints cannot move along n (an external's) gets no damping
        cb = 0.0
        if ma_inv > 1e-12:
            ca = min(damping if damping >= 0.0 else 2.0 * zeta * np.sqrt(kappa / ma_inv), rate[0] / ma_inv) * w
        if mb_inv > 1e-12:
            cb = min(damping if damping >= 0.0 else 2.0 * zeta * np.sqrt(kappa / mb_inv), rate[0] / mb_inv) * w
        ca *= 1.0 + (extra - 1.0) * smoothstep((c - seg_min[pair_a[p]]) / extra_band)
        cb *= 1.0 + (extra - 1.0) * smoothstep((c - seg_min[pair_b[p]]) / extra_band)
        if relative:
            cr = 0.0
            if rel_inv > 1e-12:
                cr = min(damping if damping >= 0.0 else 2.0 * zeta * np.sqrt(kappa / rel_inv), rate[0] / rel_inv) * w
                cr *= 1.0 + (extra - 1.0) * smoothstep((c - max(seg_min[pair_a[p]], seg_min[pair_b[p]])) / extra_band)
            sa_f = h - cr * (va - vb)
            sb_f = -sa_f
        else:
            sa_f = h - ca * va
            sb_f = -h - cb * vb
        fa[p, 0], fa[p, 1], fa[p, 2] = sa_f * n0, sa_f * n1, sa_f * n2
        fb[p, 0], fb[p, 1], fb[p, 2] = sb_f * n0, sb_f * n1, sb_f * n2
        for j in range(nv):
            tau[j] += ja[j] * sa_f + jb[j] * sb_f
    return U_tot


@numba.njit(cache=True, error_model="numpy")
def pair_values(code, c, params, given):  # pragma: no cover - compiled
    """(h, U, kappa) arrays (P,) of every pair's shape (code (P,), params (P, PARAMS) as in
    :func:`avoidance`; given (3, P) for custom-shaped pairs) at its clearance c (P,)."""
    P = c.shape[0]
    h = np.zeros(P)
    U = np.zeros(P)
    kappa = np.zeros(P)
    for p in range(P):
        if code[p] == CUSTOM:
            h[p], U[p], kappa[p] = given[0, p], given[1, p], given[2, p]
        else:
            h[p], U[p], kappa[p] = shape_value(code[p], c[p], params[p, K], params[p, D_START], params[p, D1],
                                               params[p, MAX_FORCE], params[p, C_SAT])
    return h, U, kappa


@numba.njit(cache=True, error_model="numpy")
def shape_values(code, c, k, d_start, d1, max_force, c_sat):  # pragma: no cover - compiled
    """(h, U, kappa) arrays of a built-in shape at the clearances c (array)."""
    h = np.zeros(c.shape[0])
    U = np.zeros(c.shape[0])
    kappa = np.zeros(c.shape[0])
    for i in range(c.shape[0]):
        h[i], U[i], kappa[i] = shape_value(code, c[i], k, d_start, d1, max_force, c_sat)
    return h, U, kappa


@numba.njit(error_model="numpy", no_cpython_wrapper=True)
def _saturated(function, c, k, d_start, d1, max_force, c_sat):  # pragma: no cover - compiled
    """:func:`shape_value` of a registered shape's compiled function."""
    if c >= d_start:
        return 0.0, 0.0, 0.0
    if c >= c_sat:
        return function(c, k, d_start, d1)
    h_s, U_s, kappa_s = function(c_sat, k, d_start, d1)
    return max_force, U_s + max_force * (c_sat - c), kappa_s


def _link(previous, shape: shapes.Shape):
    """shape_value for shape's code, previous for the others."""
    function, code = shape.function, shape.code

    @numba.njit(error_model="numpy", no_cpython_wrapper=True)
    def value(cd, c, k, d_start, d1, max_force, c_sat):  # pragma: no cover - compiled
        if cd == code:
            return _saturated(function, c, k, d_start, d1, max_force, c_sat)
        return previous(cd, c, k, d_start, d1, max_force, c_sat)

    return value


@numba.njit(cache=True, error_model="numpy")
def avoidance_bound(b, tau):  # pragma: no cover - compiled
    """:func:`avoidance` into tau (nv,) with its other arguments bound in b (:func:`wbc.bound.bind`):
    b.args = (the arguments before tau, those after it)."""
    head, tail = b.args
    return avoidance(*head, tau, *tail)


@cache
def kernels(user: tuple[shapes.Shape, ...] = ()) -> tuple[Callable, Callable, Callable]:
    """(avoidance_bound, pair_values, shape_values) for pairs whose codes include the
    registered shapes ``user`` (:func:`wbc.collision.shapes.user_shapes`): the cached kernels of
    this module when there are none, else the same code compiled once per process with those
    shapes' functions inside (no Python between the kernel and a user's shape)."""
    if not user:
        return avoidance_bound, pair_values, shape_values
    value = shape_value
    for shape in user:
        value = _link(value, shape)
    capped = shapes.recompiled(capped_value, shape_value=value)
    tick, pair, shape = (shapes.recompiled(k, shape_value=value, capped_value=capped)
                         for k in (avoidance, pair_values, shape_values))
    return shapes.recompiled(avoidance_bound, avoidance=tick), pair, shape
