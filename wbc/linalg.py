"""Small dense linear algebra, compiled, for the library's kernels (the State's M^-1 products,
the QPs' reduced solves, the active-set guesses, repulsion's effective masses, the impedance):
Cholesky factors and the solves and inverses they give. Matrices are float64 numpy arrays; L is
lower triangular with M = L L^T; outputs and scratch are preallocated by the caller, nothing is
allocated per call.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def inverse_quadratic(L, Ld, x, y):  # pragma: no cover - compiled
    """x^T M^-1 x = |L^-1 x|^2 for M = L L^T, Ld = 1 / diag(L); y (n,) is scratch (L^-1 x on return)."""
    n = x.shape[0]
    out = 0.0
    for i in range(n):
        s = x[i]
        for k in range(i):
            s -= L[i, k] * y[k]
        y[i] = s * Ld[i]
        out += y[i] * y[i]
    return out


@numba.njit(cache=True, error_model="numpy")
def forward(L, b, out):  # pragma: no cover - compiled
    """out = L^-1 b (forward substitution) for a lower-triangular L (n, n)."""
    for i in range(b.shape[0]):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]


@numba.njit(cache=True, error_model="numpy")
def cholesky_solve(L, b, out):  # pragma: no cover - compiled
    """out = M^-1 b for M = L L^T: L^-1 b (:func:`forward`), then L^-T of it."""
    n = b.shape[0]
    forward(L, b, out)
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


@numba.njit(cache=True, error_model="numpy")
def cholesky(H, L, rel):  # pragma: no cover - compiled
    """L (lower, n x n) = the Cholesky factor of the symmetric H; returns -1, or the first column
    j whose pivot is not above rel * max(1, H[j, j]) (H is not numerically positive definite
    there; with rel > 0: its row j depends on the rows before it). L is complete only on -1."""
    n = H.shape[0]
    for j in range(n):
        s = H[j, j]
        for k in range(j):
            s -= L[j, k] * L[j, k]
        if not s > rel * max(1.0, H[j, j]):
            return j
        L[j, j] = np.sqrt(s)
        for i in range(j + 1, n):
            t = H[i, j]
            for k in range(j):
                t -= L[i, k] * L[j, k]
            L[i, j] = t / L[j, j]
        for i in range(j):
            L[i, j] = 0.0
    return -1


@numba.njit(cache=True, error_model="numpy")
def solve_spd(H, b, L, out):  # pragma: no cover - compiled
    """out = H^-1 b for a symmetric positive definite H (n, n), through its Cholesky factor written
    into L; returns False (out untouched) if H is not numerically positive definite."""
    if cholesky(H, L, 0.0) >= 0:
        return False
    cholesky_solve(L, b, out)
    return True


@numba.njit(cache=True, error_model="numpy")
def lower_inverse(L, W):  # pragma: no cover - compiled
    """W's lower triangle = L^-1 for a lower-triangular L (n, n)."""
    n = L.shape[0]
    for j in range(n):  # column j of L^-1, from the diagonal down
        W[j, j] = 1.0 / L[j, j]
        for i in range(j + 1, n):
            s = 0.0
            for k in range(j, i):
                s -= L[i, k] * W[k, j]
            W[i, j] = s / L[i, i]


@numba.njit(cache=True, error_model="numpy")
def inverse_diagonal(L, out, W):  # pragma: no cover - compiled
    """out = diag(M^-1) (n,) for M = L L^T: sum over k >= i of (L^-1)[k, i]^2; W (n, n) is scratch."""
    n = L.shape[0]
    lower_inverse(L, W)
    for i in range(n):
        s = 0.0
        for k in range(i, n):
            s += W[k, i] * W[k, i]
        out[i] = s


@numba.njit(cache=True, error_model="numpy")
def cholesky_inverse(L, out, W):  # pragma: no cover - compiled
    """out = M^-1 = L^-T L^-1 for M = L L^T; W (n, n) is scratch (L^-1 in its lower triangle)."""
    n = L.shape[0]
    lower_inverse(L, W)
    for i in range(n):  # (L^-T L^-1)[i, j] = sum over k >= max(i, j) of W[k, i] W[k, j]
        for j in range(i + 1):
            s = 0.0
            for k in range(i, n):
                s += W[k, i] * W[k, j]
            out[i, j] = s
            out[j, i] = s
