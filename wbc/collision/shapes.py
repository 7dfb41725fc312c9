"""The registry of repulsion shapes, for both modes (paper sec. II-C, eq. 14-17).

A shape is registered once, with a name, its compiled function (numba ``njit``) and the unit of
the gain it takes; :func:`names` lists them, :func:`get` finds one. Two modes, two quantities:

- ``"torque"`` (:class:`wbc.tasks.SkeletonAvoidance`, :class:`wbc.External`): ``function(c, k,
  d_start, d1) -> (h, U, kappa)`` at a clearance c < d_start (m): the force magnitude h (N), its
  potential U = int_c^d_start h (J) and the stiffness kappa = -dh/dc (N/m) of the default damping;
  k is the stiffness, in the shape's ``unit``; d1 (m) a second length (the exponential's). The
  kernel (:mod:`wbc.collision.repulsion`) adds the saturation at max_force and the zero beyond
  d_start. Built in: "linear" (eq. 16-17, N/m), "hyperbolic" (N m), "exponential" (N/m).
- ``"velocity"`` (:class:`wbc.kinematic.SkeletonRepulsion`): ``function(c, speed, d_start) ->
  rate``, the clearance rate (m/s) a pair asks at clearance c < d_start; speed in the shape's
  ``unit`` (m/s). Built in: "hyperbolic", "linear".

A user shape is one :func:`register` call; its code follows the built-in ones, and the compiled
kernels that meet it are compiled again once per process with it inside (a few seconds).
"""

from __future__ import annotations

import types
from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

TORQUE, VELOCITY = "torque", "velocity"
MODES = (TORQUE, VELOCITY)


@numba.njit(cache=True, error_model="numpy")
def linear(c, k, d_start, d1):  # pragma: no cover - compiled
    """Eq. (16-17): h = k (d_start - c), U = k (d_start - c)^2 / 2, kappa = k; k in N/m."""
    x = d_start - c
    return k * x, 0.5 * k * x * x, k


@numba.njit(cache=True, error_model="numpy")
def hyperbolic(c, k, d_start, d1):  # pragma: no cover - compiled
    """h = k (1/c - 1/d_start), unbounded as c -> 0 (the kernel saturates it); k in N m."""
    return k * (1.0 / c - 1.0 / d_start), k * (np.log(d_start / c) - (d_start - c) / d_start), k / (c * c)


@numba.njit(cache=True, error_model="numpy")
def exponential(c, k, d_start, d1):  # pragma: no cover - compiled
    """Linear for d1 <= c < d_start, k L exp((d1 - c) / L) below d1 with L = d_start - d1 (h and
    its slope continuous at d1); k in N/m."""
    L = d_start - d1
    if c >= d1:
        x = d_start - c
        return k * x, 0.5 * k * x * x, k
    e = np.exp((d1 - c) / L)
    return k * L * e, 0.5 * k * L * L + k * L * L * (e - 1.0), k * e


@numba.njit(cache=True, error_model="numpy")
def linear_saturation(k, d_start, d1, max_force):  # pragma: no cover - compiled
    """The clearance (m) below which the linear h exceeds max_force."""
    return d_start - max_force / k


@numba.njit(cache=True, error_model="numpy")
def hyperbolic_saturation(k, d_start, d1, max_force):  # pragma: no cover - compiled
    """The clearance (m) below which the hyperbolic h exceeds max_force."""
    return 1.0 / (max_force / k + 1.0 / d_start)


@numba.njit(cache=True, error_model="numpy")
def exponential_saturation(k, d_start, d1, max_force):  # pragma: no cover - compiled
    """The clearance (m) below which the exponential h exceeds max_force."""
    L = d_start - d1
    if max_force <= k * L:
        return d_start - max_force / k
    return d1 - L * np.log(max_force / (k * L))


@numba.njit(cache=True, error_model="numpy")
def hyperbolic_rate(c, speed, d_start):  # pragma: no cover - compiled
    """speed (d_start - c) / c (m/s): speed at d_start / 2, unbounded at contact; a clearance at or
    below 0 (contact, penetration) asks the rate at 1 mm."""
    return speed * (d_start - c) / max(c, 1e-3)


@numba.njit(cache=True, error_model="numpy")
def linear_rate(c, speed, d_start):  # pragma: no cover - compiled
    """speed (d_start - c) / d_start (m/s): eq. (16) as a velocity, speed at contact."""
    return speed * (d_start - c) / d_start


@dataclass(frozen=True)
class Shape:
    """A registered shape (module docstring): its name, mode, code (its index among the mode's
    shapes, what the kernels dispatch on), compiled function and the unit of its gain; a torque
    shape may give ``saturation(k, d_start, d1, max_force) -> c_sat`` (m), the clearance below which
    h exceeds max_force (else it is found by bisection)."""

    name: str
    mode: str
    code: int
    function: Callable
    unit: str
    saturation: Callable | None = None

    @property
    def builtin(self) -> bool:
        """True for the shapes this module defines."""
        return self.code < len(_BUILTIN[self.mode])

    def values(self, c, k: float, d_start: float, d1: float) -> np.ndarray:
        """The unsaturated function at the clearances c (m), all < d_start: (3, n) h, U, kappa for a
        torque shape, (n,) rates for a velocity shape."""
        c = np.atleast_1d(np.asarray(c, dtype=float))
        if self.mode == VELOCITY:
            return np.array([self.function(x, k, d_start) for x in c], dtype=float).reshape(c.shape)
        return np.array([self.function(x, k, d_start, d1) for x in c], dtype=float).reshape(c.shape + (3,)).T

    def saturation_clearance(self, k: float, d_start: float, d1: float, max_force: float) -> float:
        """The clearance c_sat (m) below which h would exceed max_force (N): the shape's own
        ``saturation``, or the bisection of h(c) = max_force on h's nonincreasing range; -inf if h
        stays below max_force down to c = -2^40 d_start (torque shapes)."""
        if self.saturation is not None:
            return float(self.saturation(k, d_start, d1, max_force))
        lo, hi = 1e-9 * d_start, d_start
        for scale in 2.0 ** np.arange(41):  # bounded on (0, d_start): look for it in penetration
            if self.function(lo, k, d_start, d1)[0] >= max_force:
                break
            lo = -scale * d_start
        else:
            return -np.inf
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if self.function(mid, k, d_start, d1)[0] >= max_force:
                lo = mid
            else:
                hi = mid
        return lo

    def check(self, k: float, d_start: float, d1: float, name: str = "shape") -> None:
        """Raise ValueError, naming the argument, unless the torque shape's h and kappa are finite
        and >= 0 on (0, d_start), h and U vanish at d_start, -dU/dc matches h (eq. 14) and kappa
        matches -dh/dc without growing with the clearance."""
        c = np.linspace(0.05, 0.95, 19) * d_start
        try:
            h, U, kappa = self.values(c, k, d_start, d1)
            edge = self.values([d_start], k, d_start, d1)[:2, 0]
            eps = 1e-6 * d_start
            dU = (self.values(c + eps, k, d_start, d1)[1] - self.values(c - eps, k, d_start, d1)[1]) / (2 * eps)
        except Exception as exc:  # noqa: BLE001 - a user's function may raise anything
            raise ValueError(f"{name}: shape {self.name!r} raised {type(exc).__name__}: {exc} when called as "
                             "function(c, k, d_start, d1) -> (h, U, kappa) with floats") from None
        if not (np.all(np.isfinite(h)) and np.all(np.isfinite(U)) and np.all(h >= 0) and np.all(kappa >= 0)):
            raise ValueError(f"{name}: shape {self.name!r}: h and kappa must be finite and >= 0 on (0, d_start), "
                             "and U finite")
        if np.abs(edge).max() > 1e-9:
            raise ValueError(f"{name}: shape {self.name!r}: h and U must vanish at c = d_start = {d_start}")
        if not np.allclose(-dU, h, rtol=1e-4, atol=1e-6 * max(1.0, float(np.max(h)))):
            raise ValueError(f"{name}: shape {self.name!r}: U is not the integral of h (-dU/dc differs from h)")
        dh = (self.values(c + eps, k, d_start, d1)[0] - self.values(c - eps, k, d_start, d1)[0]) / (2 * eps)
        scale = 1e-6 * max(1.0, float(np.max(kappa)))
        if not np.allclose(kappa, -dh, rtol=1e-3, atol=scale) or np.any(np.diff(kappa) > scale):
            raise ValueError(f"{name}: shape {self.name!r}: kappa must be -dh/dc and must not grow with the clearance "
                             "(the loop's stiffness cap bends the shape where kappa reaches it, "
                             "wbc.collision.repulsion.capped_value)")


_REGISTRY: dict[str, dict[str, Shape]] = {mode: {} for mode in MODES}


def register(name: str, function: Callable, unit: str, mode: str = TORQUE,
             saturation: Callable | None = None) -> Shape:
    """Register a shape under name for mode ("torque" or "velocity"), with its compiled function
    (numba ``njit``, the signature of its mode in the module docstring), the unit of its gain (a
    string such as "N/m" or "N/m^2") and, for a torque shape, optionally its compiled
    ``saturation(k, d_start, d1, max_force) -> c_sat``. Returns the :class:`Shape`; the name
    may then be given as ``shape=`` to the tasks and externals of that mode."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {list(MODES)}, got {mode!r}")
    if not isinstance(name, str) or not name:
        raise ValueError(f"name must be a non-empty string, got {name!r}")
    if name in _REGISTRY[mode]:
        raise ValueError(f"name: a {mode} shape {name!r} is already registered ({list(names(mode))})")
    for what, f in (("function", function), ("saturation", saturation)):
        if f is not None and not isinstance(f, numba.core.registry.CPUDispatcher):
            raise ValueError(f"{what} must be compiled with numba.njit (it runs inside the kernels), got {f!r}")
    if not isinstance(unit, str) or not unit:
        raise ValueError(f"unit must be a non-empty string such as 'N/m', got {unit!r}")
    if mode == VELOCITY and saturation is not None:
        raise ValueError("saturation applies to torque shapes only; give None for a velocity shape")
    shape = Shape(name, mode, len(_REGISTRY[mode]), function, unit, saturation)
    _REGISTRY[mode][name] = shape
    return shape


def names(mode: str = TORQUE) -> tuple[str, ...]:
    """The names of the registered shapes of mode ("torque" or "velocity"), built-in ones first."""
    return tuple(_REGISTRY[mode])


def get(name: str, mode: str = TORQUE, what: str = "shape") -> Shape:
    """The registered shape of that name and mode; ValueError naming the argument ``what`` otherwise."""
    shape = _REGISTRY[mode].get(name) if isinstance(name, str) else None
    if shape is None:
        raise ValueError(f"{what} must be one of {list(names(mode))} (wbc.collision.shapes.names({mode!r})), "
                         f"got {name!r}")
    return shape


def at(code: int, mode: str = TORQUE) -> Shape:
    """The registered shape of mode whose code is code (what the kernels' code arrays hold)."""
    return list(_REGISTRY[mode].values())[code]


def recompiled(kernel, **bindings):
    """A compiled kernel's Python code compiled again (not cached: once per process) with some of
    its globals bound to other compiled functions, e.g. a dispatch on shape codes that includes the
    user's shapes."""
    f = kernel.py_func
    options = {k: v for k, v in kernel.targetoptions.items() if k not in ("cache", "nopython")}
    return numba.njit(**options)(types.FunctionType(f.__code__, {**f.__globals__, **bindings}, f.__name__,
                                                    f.__defaults__, f.__closure__))


def user_shapes(mode: str = TORQUE) -> tuple[Shape, ...]:
    """The registered shapes of mode that are not built in, in code order."""
    return tuple(s for s in _REGISTRY[mode].values() if not s.builtin)


_BUILTIN = {
    TORQUE: (("linear", linear, "N/m", linear_saturation), ("hyperbolic", hyperbolic, "N m", hyperbolic_saturation),
             ("exponential", exponential, "N/m", exponential_saturation)),
    VELOCITY: (("hyperbolic", hyperbolic_rate, "m/s", None), ("linear", linear_rate, "m/s", None)),
}
for _mode, _shapes in _BUILTIN.items():
    for _shape in _shapes:
        register(*_shape[:3], _mode, _shape[3])
del _mode, _shapes, _shape
