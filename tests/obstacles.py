"""Helpers of the external-capsule tests: where to put an obstacle next to a robot segment, and a
straight flight of an obstacle at constant speed (tests/test_externals.py, test_kinematic_externals.py)."""

import numpy as np
import pinocchio as pin


def segment_world(robot, name, q):
    """World end points (2, 3) of the robot's segment `name` at q (pinocchio directly: an evaluator
    would fix the skeleton before the externals are added)."""
    sk, data = robot.skeleton, robot.model.createData()
    pin.forwardKinematics(robot.model, data, robot.full(q))
    k = sk.index(name)
    X = data.oMi[int(sk.joint[k])]
    return np.array([X.act(sk.a_joint[k]), X.act(sk.b_joint[k])])


def beside(robot, name, q, gap, radius, side=(0.0, 0.0, 1.0), at=0.5):
    """A point at `gap` (m) of clearance from segment `name` (of its radius) for a sphere of
    `radius`, off its point at parameter `at` in the direction `side` made normal to it; and that
    direction."""
    a, b = segment_world(robot, name, q)
    u = (b - a) / np.linalg.norm(b - a)
    n = np.asarray(side, dtype=float) - np.dot(side, u) * u
    n /= np.linalg.norm(n)
    r = robot.skeleton.segments[robot.skeleton.index(name)].radius
    return a + at * (b - a) + (r + radius + gap) * n, n


def flight(ext, start, target, speed, delay=0.2):
    """motion(t): the sphere `ext` rests at start until `delay` (s), flies to target at `speed`
    (m/s) and stops there; each call sets its position and velocity."""
    start, target = np.asarray(start, dtype=float), np.asarray(target, dtype=float)
    T = np.linalg.norm(target - start) / speed

    def motion(t):
        s = min(max(t - delay, 0.0), T)
        p = start + (target - start) * s / T
        w = (target - start) / T if 0.0 < t - delay < T else np.zeros(3)
        ext.set(p, p, w, w)

    return motion
