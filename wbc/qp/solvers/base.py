"""The interface of the QP solvers: one dense QP, min 1/2 x^T H x + g^T x s.t. l <= C x <= u,
lb <= x <= ub, solved with bounded work."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SolverResult:
    """x (n,) or None when the solver did not solve the problem; status: the solver's word;
    iterations: how many it took (0 where the solver does not say); iterate: when the solver
    stopped at its work cap, its last iterate (finite) if it gives one, else None; by: the name of
    the solver that answered ("" when none did, or when a solver reports on itself)."""

    x: np.ndarray | None
    status: str
    iterations: int
    iterate: np.ndarray | None = None
    by: str = ""


class Solver:
    """A QP solver. ``solve(key, H, g, C, l, u, lb, ub)`` solves one problem; ``key`` names a
    problem of fixed dimensions that recurs every tick (so a solver may keep its factorisation and
    warm-start from the last solution). It never raises for numerical reasons: a failure is a
    result with x None. Its work per call is bounded (``max_iterations``)."""

    name: str = "solver"
    max_iterations: int = 0

    def solve(self, key: str, H: np.ndarray, g: np.ndarray, C: np.ndarray, l: np.ndarray, u: np.ndarray,
              lb: np.ndarray, ub: np.ndarray) -> SolverResult:
        """Solve one QP (see the class docstring)."""
        raise NotImplementedError
