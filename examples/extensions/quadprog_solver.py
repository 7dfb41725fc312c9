"""A QP solver for both modes: quadprog's dual active set (docs/extending.md)."""

import numpy as np
import quadprog

from wbc.qp.solvers import Solver, SolverResult


class QuadProg(Solver):
    """quadprog (Goldfarb-Idnani) on min 1/2 x^T H x + g^T x, l <= C x <= u, lb <= x <= ub: the
    finite bounds become rows A^T x >= b; its work is bounded by the number of rows (active-set
    changes), so max_iterations stays 0 (not counted)."""

    name = "quadprog"

    def solve(self, key, H, g, C, l, u, lb, ub):
        n = H.shape[0]
        A = np.vstack([C, -C, np.eye(n), -np.eye(n)])
        b = np.concatenate([l, -u, lb, -ub])
        keep = np.isfinite(b) & (np.abs(b) < 1e19)
        try:
            x = quadprog.solve_qp(H, -g, A[keep].T, b[keep])[0]
        except ValueError as exc:  # quadprog reports infeasible or non-convex problems this way
            return SolverResult(None, f"quadprog: {exc}", 0)
        return SolverResult(x, "solved", 0)
