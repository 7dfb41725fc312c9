"""Capsules that are not the robot's: a tracked person, an object, the static environment (paper
sec. IV, the extension to humans in the workspace; sec. II-D for their priority).

An :class:`External` is a capsule around the segment [a, b] in world coordinates (m). Added to a
robot (:meth:`wbc.Robot.add_external`), it becomes a segment of the robot's skeleton on the
"universe" frame, paired with the robot's segments (never with another external): the pairs'
distances, witness points and normals come from the same kernel as the robot's own pairs, and the
collision-point Jacobian on the external side is zero (the joints cannot move it), so its force
acts on the robot side only. ``set(a, b, va, vb)`` moves it, every tick, from a tracker; the
endpoint velocities (m/s) enter the damping (relative velocity of the collision points) and the
QP barrier (c-dot and c-ddot; the obstacle's acceleration is unknown and bounded by
``max_acceleration``).

Velocities not given are estimated from successive positions: the finite difference
(p_k - p_k-1) / (t_k - t_k-1) through a first-order low-pass filter of cut-off
``velocity_cutoff`` (Hz), v_k = v_k-1 + alpha (raw - v_k-1), alpha = 1 - exp(-2 pi f dt); the first
sample gives v = 0. Fallbacks, counted in :attr:`External.held`, the last one's reason in
:attr:`External.fallback`: a sample with a non-finite entry, or an implausible one (a given
endpoint velocity, or the estimated one from the last accepted sample, faster than ``max_speed``:
a tracker's jump), keeps the last pose and velocity; a time that does not advance keeps the last
velocity. A held jump is measured again from the last accepted sample, so a capsule that really
moved is accepted once the time since then makes the jump plausible.
"""

from __future__ import annotations

import numpy as np

from wbc.checks import positive, string, vector
from wbc.collision import shapes
from wbc.model.bounds import MAX_D_START, MAX_RADIUS, bounded

#: the frame an external segment is attached to in the robot's model (pinocchio's world frame)
WORLD_FRAME = "universe"
MAX_SPEED = 20.0  #: m/s: the default fastest plausible endpoint speed of an External (its max_speed)


def _point(name: str, value) -> np.ndarray:
    return vector(name, value, 3)


class External:
    """A capsule in world coordinates (m): a person's forearm, a box on a table, a wall.

    Args:
        name: unique among the robot's segments.
        a, b: the segment's end points, world frame (m), shape (3,); a == b makes a sphere.
        radius: capsule radius (m), in (0, MAX_RADIUS = 2] (:mod:`wbc.model.bounds`).
        d_start: the clearance (m) below which its pairs repel (a head or torso wants more than a
            forearm), in (0, MAX_D_START = 2]; None: the avoidance task's d_start.
        shape: the name of a registered torque shape for its pairs (``wbc.collision.shapes.names()``:
            the built-in ones and the user's, compiled); None: the task's shape.
        stiffness: k of that shape, in its unit (``wbc.collision.shapes.get(shape).unit``); None: the
            task's stiffness (refused by the task when the units differ).
        max_acceleration: bound (m/s^2) on the obstacle's unknown acceleration along the normal,
            used by the QP barrier's prediction of c-ddot.
        velocity_cutoff: cut-off (Hz) of the filter on estimated velocities (module docstring).
        static: True for the environment (tables, walls): :meth:`set` is refused.
        max_speed: the fastest plausible endpoint speed (m/s), > 0 (a person's hand moves at up to
            about 5 m/s): a sample of :meth:`set` moving faster is held (module docstring).
    """

    def __init__(self, name: str, a, b, radius: float, d_start: float | None = None, shape: str | None = None,
                 stiffness: float | None = None, max_acceleration: float = 10.0, velocity_cutoff: float = 10.0,
                 static: bool = False, max_speed: float = MAX_SPEED):
        self.name = string("name", name)
        if not self.name:
            raise ValueError("name must be a non-empty string, got ''")
        self._ends = np.array([_point("a", a), _point("b", b)])  #: (2, 3) a, b (m); a view into the skeleton once added
        self._vel = np.zeros((2, 3))  #: (2, 3) their velocities (m/s); a view too
        self.radius = bounded("radius", radius, MAX_RADIUS, "m")
        self.d_start = None if d_start is None else bounded("d_start", d_start, MAX_D_START, "m")
        if shape is not None and shape not in shapes.names():
            raise ValueError(f"shape must be one of {list(shapes.names())} (wbc.collision.shapes.names()) or None, "
                             f"got {shape!r}")
        self.shape = shape
        self.stiffness = None if stiffness is None else positive("stiffness", stiffness)
        self.max_acceleration = float(vector("max_acceleration", [max_acceleration], 1)[0])
        if self.max_acceleration < 0:
            raise ValueError(f"max_acceleration must be >= 0 (m/s^2), got {max_acceleration!r}")
        self.velocity_cutoff = positive("velocity_cutoff", velocity_cutoff)
        if not isinstance(static, bool | np.bool_):
            raise ValueError(f"static must be True or False, got {static!r}")
        self.static = bool(static)
        self.max_speed = positive("max_speed", max_speed)
        self.robot = None  #: the robot it was added to (None before :meth:`wbc.Robot.add_external`)
        self.held = 0  #: samples of :meth:`set` that fell back (non-finite, implausible, time not advancing)
        self.fallback: str | None = None  #: why the last sample of :meth:`set` fell back, or None
        self._t: float | None = None

    @property
    def a(self) -> np.ndarray:
        """End point a (3,), world frame (m), as last set (a copy)."""
        return self._ends[0].copy()

    @property
    def b(self) -> np.ndarray:
        """End point b (3,), world frame (m), as last set (a copy)."""
        return self._ends[1].copy()

    @property
    def velocity(self) -> np.ndarray:
        """(2, 3) the velocities of a and b (m/s), given or estimated (a copy)."""
        return self._vel.copy()

    def bind(self, ends: np.ndarray, velocity: np.ndarray) -> None:
        """Make ends (2, 3) and velocity (2, 3), views into a skeleton's arrays, this capsule's
        storage (called by :meth:`wbc.Robot.add_external`)."""
        ends[:] = self._ends
        velocity[:] = self._vel
        self._ends, self._vel = ends, velocity

    def set(self, a, b, va=None, vb=None, t: float | None = None) -> None:
        """Move the capsule: end points a, b (3,) in the world (m), their velocities va, vb (3,)
        (m/s) if the tracker gives them, else estimated from the previous call's positions and
        the time t (s) of this sample (module docstring). A sample with a non-finite entry, or
        one faster than ``max_speed``, keeps the last pose and velocity (counted in :attr:`held`,
        the reason in :attr:`fallback`)."""
        if self.static:
            raise ValueError(f"external {self.name!r} is static (part of the environment): it cannot be moved")
        pa, pb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        if pa.shape != (3,) or pb.shape != (3,):
            raise ValueError(f"a and b must be 3 numbers each (m), got shapes {pa.shape} and {pb.shape}")
        given = va is not None or vb is not None
        if given and (va is None or vb is None):
            raise ValueError("give both va and vb (m/s), or neither (then they are estimated from t)")
        if not given and t is None:
            raise ValueError("t (s) is needed to estimate the velocities when va and vb are not given")
        self.fallback = None
        if given:
            wa, wb = np.asarray(va, dtype=float), np.asarray(vb, dtype=float)
            if wa.shape != (3,) or wb.shape != (3,):
                raise ValueError(f"va and vb must be 3 numbers each (m/s), got shapes {wa.shape} and {wb.shape}")
            if not (np.all(np.isfinite(pa)) and np.all(np.isfinite(pb)) and np.all(np.isfinite(wa))
                    and np.all(np.isfinite(wb))):
                self._hold("a, b, va or vb not finite")
                return
            if not self._plausible(wa, wb):
                self._hold(f"va or vb faster than max_speed = {self.max_speed:g} m/s")
                return
            self._ends[0], self._ends[1] = pa, pb
            self._vel[0], self._vel[1] = wa, wb
            if t is not None:
                self._t = float(t)
            return
        t = float(t)
        if not (np.all(np.isfinite(pa)) and np.all(np.isfinite(pb)) and np.isfinite(t)):
            self._hold("a, b or t not finite")
            return
        if self._t is not None:
            dt = t - self._t
            if dt > 0:
                raw_a, raw_b = (pa - self._ends[0]) / dt, (pb - self._ends[1]) / dt
                if not self._plausible(raw_a, raw_b):
                    self._hold(f"a or b moved faster than max_speed = {self.max_speed:g} m/s since the last "
                               "accepted sample")
                    return
                alpha = 1.0 - np.exp(-2.0 * np.pi * self.velocity_cutoff * dt)
                self._vel[0] += alpha * (raw_a - self._vel[0])
                self._vel[1] += alpha * (raw_b - self._vel[1])
            else:
                self._hold("t did not advance: the velocity is kept")
        self._ends[0], self._ends[1] = pa, pb
        self._t = t

    def _plausible(self, wa: np.ndarray, wb: np.ndarray) -> bool:
        """Whether both endpoint velocities (3,) (m/s) are within max_speed."""
        limit = self.max_speed * self.max_speed
        return bool(wa @ wa <= limit and wb @ wb <= limit)

    def _hold(self, why: str) -> None:
        self.held += 1
        self.fallback = why

    def __repr__(self) -> str:
        return (f"External({self.name!r}, a={self._ends[0].tolist()}, b={self._ends[1].tolist()}, "
                f"radius={self.radius}{', static' if self.static else ''})")
