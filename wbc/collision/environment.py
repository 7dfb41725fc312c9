"""The static environment as capsules: a box (a table, a shelf, a wall) becomes the few static
:class:`wbc.External` capsules that enclose it, so that the skeleton's one capsule-capsule kernel
covers it too (the spec's ``[[world]]`` entries, :mod:`wbc.model.spec`).

The rule (:func:`box_capsules`): with the box's sides sorted l >= m >= s, the capsules run along
the longest side, their segments spanning its full length l; the middle side is cut into n equal
strips, n the least number with half the strip's cross-section diagonal, 0.5 sqrt((m / n)^2 + s^2),
within RADIUS_RATIO times s / 2 (at most MAX_CAPSULES strips, the radius is larger then); each
capsule's radius is that half diagonal, so every point of its strip is within the radius of its
segment and the capsules' union holds the whole box. The caps stick out by the radius at both ends.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.checks import vector
from wbc.collision.externals import External

RADIUS_RATIO = 1.5  #: the most a capsule's radius should exceed half the box's smallest side (when MAX_CAPSULES allow)
MAX_CAPSULES = 8  #: the most capsules one box becomes


def box_capsules(name: str, center, size, rpy=(0.0, 0.0, 0.0), **kwargs) -> list[External]:
    """Static capsules, named f"{name}_{k}", whose union encloses a box (module docstring).

    Args:
        name: the box's name.
        center: the box's centre, world frame (m), shape (3,).
        size: its side lengths (m) along its own x, y, z, shape (3,), each > 0.
        rpy: its orientation, roll, pitch, yaw (rad) about the world's x, y, z (URDF's convention,
            R = Rz(yaw) Ry(pitch) Rx(roll)), shape (3,).
        kwargs: the other arguments of :class:`wbc.External` (d_start, shape, stiffness, ...);
            ``static`` is always True.
    """
    c = vector("center", center, 3)
    sides = vector("size", size, 3)
    if not np.all(sides > 0):
        raise ValueError(f"size must be 3 numbers > 0 (m), got {size!r}")
    R = pin.rpy.rpyToMatrix(*vector("rpy", rpy, 3))
    if "static" in kwargs:
        raise ValueError("static: the capsules of a box are always static")
    long, mid, short = np.argsort(-sides, kind="stable")
    l, m, s = sides[long], sides[mid], sides[short]
    n = int(min(MAX_CAPSULES, max(1, np.ceil(m / (np.sqrt(RADIUS_RATIO ** 2 - 1.0) * s) - 1e-9))))
    radius = 0.5 * float(np.hypot(m / n, s))
    axis, across = R[:, long], R[:, mid]
    out = []
    for k in range(n):
        middle = c + (-0.5 * m + (k + 0.5) * m / n) * across
        out.append(External(f"{name}_{k}", middle - 0.5 * l * axis, middle + 0.5 * l * axis, radius, static=True,
                            **kwargs))
    return out
