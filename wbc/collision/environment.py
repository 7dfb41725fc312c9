"""The static environment as capsules: a box (a table, a shelf, a wall) becomes the few static
:class:`wbc.External` capsules that enclose it, so that the skeleton's one capsule-capsule kernel
covers it too (the spec's ``[[world]]`` entries, :mod:`wbc.model.spec`).

The rule (:func:`box_capsules`): with the box's sides sorted l >= m >= s, the capsules run along
the longest side, their segments spanning its full length l; the middle side is cut into n equal
strips, n the least number with half the strip's cross-section diagonal, 0.5 sqrt((m / n)^2 + s^2),
within RADIUS_RATIO times s / 2 (at most MAX_CAPSULES strips, the radius is larger then); each
capsule's radius is that half diagonal, so every point of its strip is within the radius of its
segment and the capsules' union holds the whole box. The caps stick out by the radius at both ends.

A spec's ``[[world]]`` entries (:mod:`wbc.model.spec`) become static externals of its robot with
:func:`add_world`, which :func:`wbc.robots.load_spec` calls.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.checks import vector
from wbc.collision.externals import External
from wbc.geometry import closest_points
from wbc.model.bounds import MAX_D_START, MAX_RADIUS, in_range
from wbc.model.robot import Robot
from wbc.model.skeleton import SkeletonError
from wbc.model.spec import _number

WORLD_KEYS = {"name", "a", "b", "radius", "box", "d_start", "pairs"}  #: the keys of a [[world]] entry
CAPSULE_KEYS = ("a", "b", "radius")  #: those of a capsule entry
BOX_KEYS = {"center", "size", "rpy"}  #: those of a box entry's box table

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


def add_world(robot: Robot, world, path: str | Path) -> None:
    """Check the ``world`` value of the spec at path (an array of tables: capsules or boxes, module
    docstring and :mod:`wbc.model.spec`) and add each entry's static capsules to robot, paired with
    the robot's segments it names (default all); none may overlap the robot's capsules at the
    neutral posture. Raises SkeletonError naming the file and the entry."""

    def fail(msg: str):
        raise SkeletonError(f"{path}: {msg}")

    _add_world(robot, _world(world, fail), fail)


def _triple(x) -> bool:
    return isinstance(x, list) and len(x) == 3 and all(_number(v) for v in x)


def _world(raw, fail) -> list[tuple[str, list, list[str] | None]]:
    """The [[world]] entries checked: [(where, static externals, pairs or None)]."""
    if not isinstance(raw, list):
        fail(f"world must be an array of tables ([[world]]), got {raw!r}")
    out = []
    for k, w in enumerate(raw):
        if not isinstance(w, dict):
            fail(f"world[{k}] must be a table, got {w!r}")
        where = f"world[{k}] ({w.get('name')!r})"
        bad = set(w) - WORLD_KEYS
        if bad:
            fail(f"{where}: unknown keys {sorted(bad)}; allowed are {sorted(WORLD_KEYS)}")
        if not isinstance(w.get("name"), str) or not w["name"]:
            fail(f"{where}: name must be a non-empty string, got {w.get('name')!r}")
        capsule = [key for key in CAPSULE_KEYS if key in w]
        if capsule and "box" in w:
            fail(f"{where}: give either a capsule (a, b, radius) or a box, not both; got {sorted(capsule)} and box")
        if "box" not in w and len(capsule) < len(CAPSULE_KEYS):
            fail(f"{where}: missing keys {sorted(set(CAPSULE_KEYS) - set(capsule))}: a capsule has a, b and radius, "
                 "a box has box = {center, size, rpy}")
        d_start = w.get("d_start")
        if d_start is not None and not (_number(d_start) and in_range(d_start, MAX_D_START)):
            fail(f"{where}: d_start must be a number > 0 (m), at most {MAX_D_START:g}, got {d_start!r}")
        pairs = w.get("pairs")
        if pairs is not None and not (isinstance(pairs, list) and all(isinstance(n, str) for n in pairs)):
            fail(f"{where}: pairs must be a list of the robot's segment names, got {pairs!r}")
        if "box" in w:
            box = w["box"]
            if not isinstance(box, dict):
                fail(f"{where}: box must be a table {{center = [x, y, z], size = [lx, ly, lz], rpy = [r, p, y]}}, "
                     f"got {box!r}")
            bad, missing = set(box) - BOX_KEYS, {"center", "size"} - set(box)
            if bad or missing:
                fail(f"{where}: box: unknown keys {sorted(bad)}, missing keys {sorted(missing)}; a box has center, "
                     "size and an optional rpy")
            if not _triple(box["center"]):
                fail(f"{where}: center must be 3 numbers [x, y, z] (m), got {box['center']!r}")
            if not (_triple(box["size"]) and all(v > 0 for v in box["size"])):
                fail(f"{where}: size must be 3 numbers > 0 (m), got {box['size']!r}")
            rpy = box.get("rpy", [0.0, 0.0, 0.0])
            if not _triple(rpy):
                fail(f"{where}: rpy must be 3 numbers [roll, pitch, yaw] (rad), got {rpy!r}")
            externals = box_capsules(w["name"], box["center"], box["size"], rpy, d_start=d_start)
        else:
            for key in ("a", "b"):
                if not _triple(w[key]):
                    fail(f"{where}: {key} must be 3 numbers [x, y, z] (m), got {w[key]!r}")
            if not (_number(w["radius"]) and in_range(w["radius"], MAX_RADIUS)):
                fail(f"{where}: radius must be a number > 0 (m), at most {MAX_RADIUS:g}, got {w['radius']!r}")
            externals = [External(w["name"], w["a"], w["b"], float(w["radius"]), d_start=d_start, static=True)]
        out.append((where, externals, pairs))
    return out


def _add_world(robot: Robot, world: list[tuple[str, list, list[str] | None]], fail) -> None:
    """Add the checked [[world]] entries' externals to robot; none may overlap the robot's
    capsules at the neutral posture (the repulsion would push for ever)."""
    owner = {}
    for where, externals, pairs in world:
        for e in externals:
            try:
                robot.add_external(e, pairs)
            except ValueError as exc:
                fail(f"{where}: {exc}")
            owner[e.name] = where
    sk = robot.skeleton
    if not owner or not sk.external_pairs.any():
        return
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.full(robot.neutral()))
    A = np.array([data.oMi[int(j)].act(a) for j, a in zip(sk.joint, sk.a_joint, strict=True)])
    B = np.array([data.oMi[int(j)].act(b) for j, b in zip(sk.joint, sk.b_joint, strict=True)])
    i, j = sk.pair_index[sk.external_pairs].T
    clearance = closest_points(A[i], B[i], A[j], B[j])[4] - sk.radius[i] - sk.radius[j]
    for k in np.flatnonzero(~(clearance > 0)):
        a, b = sk.segments[i[k]].name, sk.segments[j[k]].name
        fail(f"{owner[b]}: capsule {b!r} overlaps the robot's segment {a!r} at the neutral posture (clearance "
             f"{clearance[k]:.3f} m); move it, or leave {a!r} out of its pairs")
