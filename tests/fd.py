"""Central finite differences shared by the tests: along the velocity coordinates of a robot (steps
taken with robot.integrate, so continuous joints and floating bases stay on their manifolds) and
along time.

With a step eps the error of a central difference is about eps^2/6 |f'''| (truncation) plus
eps_machine |f| / eps (round-off): eps = 1e-6 gives about 1e-10 relative for smooth functions of
order 1, which is why the tests compare at 1e-5 of the largest entry."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

import wbc

EPS = 1e-6  # rad, or m along a unit velocity coordinate


def jacobian(f: Callable[[np.ndarray], np.ndarray], robot: wbc.Robot, q: np.ndarray,
             eps: float = EPS) -> np.ndarray:
    """d f / d v at q (nq,): f(q) of any shape S, the result of shape S + (nv,); column j is
    (f(q (+) eps e_j) - f(q (+) -eps e_j)) / (2 eps)."""
    cols = [(np.array(f(robot.integrate(q, eps * e)), dtype=float)
             - np.array(f(robot.integrate(q, -eps * e)), dtype=float)) / (2 * eps) for e in np.eye(robot.nv)]
    return np.stack(cols, axis=-1)


def gradient(f: Callable[[np.ndarray], float], robot: wbc.Robot, q: np.ndarray, eps: float = EPS) -> np.ndarray:
    """d f / d v (nv,) of a scalar function f(q), e.g. a potential (J -> N m or N)."""
    return jacobian(f, robot, q, eps)


def directional(f: Callable[[np.ndarray], np.ndarray], robot: wbc.Robot, q: np.ndarray, dv: np.ndarray,
                eps: float = EPS) -> np.ndarray:
    """d f / d v . dv at q: (f(q (+) eps dv) - f(q (+) -eps dv)) / (2 eps), of the shape of f(q)."""
    return (np.array(f(robot.integrate(q, eps * dv)), dtype=float)
            - np.array(f(robot.integrate(q, -eps * dv)), dtype=float)) / (2 * eps)


def in_time(f: Callable[[float], np.ndarray], h: float) -> tuple[np.ndarray, np.ndarray]:
    """The first and second central differences of f(t) at t = 0 with step h (s):
    ((f(h) - f(-h)) / 2h, (f(h) - 2 f(0) + f(-h)) / h^2)."""
    minus, zero, plus = (np.array(f(t), dtype=float) for t in (-h, 0.0, h))
    return (plus - minus) / (2 * h), (plus - 2 * zero + minus) / h**2
