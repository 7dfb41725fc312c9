"""Compiled SO(3) logarithm and its Jacobian, as pinocchio's ``log3`` and ``Jlog3``.

log3(R) is the rotation vector w (|w| <= pi) with R = exp([w]x); Jlog3(R) is the right Jacobian
of the logarithm, d log3(R exp([d]x)) / dd at d = 0. Tests compare both with pinocchio.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def log3(R):  # pragma: no cover - compiled
    """Rotation vector (3,) of the rotation matrix R (3, 3)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    vx = 0.5 * (R[2, 1] - R[1, 2])
    vy = 0.5 * (R[0, 2] - R[2, 0])
    vz = 0.5 * (R[1, 0] - R[0, 1])
    # |v| = sin(theta), (tr - 1)/2 = cos(theta): atan2 keeps full precision near 0 and pi
    theta = np.arctan2(np.sqrt(vx * vx + vy * vy + vz * vz), 0.5 * (tr - 1.0))
    c = np.cos(theta)
    w = np.empty(3)
    if theta < 1e-4:
        f = 1.0 + theta * theta / 6.0  # theta / sin(theta)
        w[0], w[1], w[2] = f * vx, f * vy, f * vz
    elif theta < np.pi - 1e-3:
        f = theta / np.sin(theta)
        w[0], w[1], w[2] = f * vx, f * vy, f * vz
    else:
        # near pi: (R + R^T)/2 - cos(theta) I = (1 - cos(theta)) a a^T
        one_c = 1.0 - c
        k = 0
        best = -1.0
        for i in range(3):
            dii = R[i, i] - c
            if dii > best:
                best, k = dii, i
        a = np.empty(3)
        for i in range(3):
            a[i] = 0.5 * (R[i, k] + R[k, i]) - (c if i == k else 0.0)
        norm = np.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
        if norm == 0.0 or one_c == 0.0:
            a[:] = 0.0
            a[k] = 1.0
            norm = 1.0
        for i in range(3):
            a[i] /= norm
        if a[0] * vx + a[1] * vy + a[2] * vz < 0.0:
            a = -a
        w[0], w[1], w[2] = theta * a[0], theta * a[1], theta * a[2]
    return w


@numba.njit(cache=True)
def jlog3(w):  # pragma: no cover - compiled
    """Jlog3 (3, 3) at the rotation with rotation vector w: I + 1/2 [w]x + b [w]x^2 with
    b = 1/theta^2 - cot(theta/2) / (2 theta) (series near theta = 0)."""
    theta2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    theta = np.sqrt(theta2)
    if theta < 1e-4:
        b = 1.0 / 12.0 + theta2 / 720.0
    else:
        b = 1.0 / theta2 - np.cos(0.5 * theta) / (np.sin(0.5 * theta) * 2.0 * theta)
    # [w]x^2 = w w^T - theta^2 I
    J = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            J[i, j] = b * w[i] * w[j]
        J[i, i] += 1.0 - b * theta2
    J[0, 1] -= 0.5 * w[2]
    J[1, 0] += 0.5 * w[2]
    J[0, 2] += 0.5 * w[1]
    J[2, 0] -= 0.5 * w[1]
    J[1, 2] -= 0.5 * w[0]
    J[2, 1] += 0.5 * w[0]
    return J
