"""Any solver that qpsolvers finds installed (daqp, osqp, quadprog, clarabel, ...), warm-started
with the previous solution where the solver takes initial values."""

from __future__ import annotations

import numpy as np

from wbc.qp.solvers.base import Solver, SolverResult

#: iteration caps passed to the solvers that take one (their own option names)
_CAPS = {"daqp": {"iter_limit": 1000}, "osqp": {"max_iter": 4000}, "clarabel": {"max_iter": 100}}


class QPSolversBackend(Solver):
    """qpsolvers.solve_qp with the named solver; rows l <= C x <= u become G x <= h.

    Args:
        solver: a name of qpsolvers.available_solvers.
    """

    def __init__(self, solver: str):
        import qpsolvers  # on first use (wbc.qp.solvers.available_solvers says why)

        if not isinstance(solver, str) or solver not in qpsolvers.available_solvers:
            raise ValueError(f"solver must be one of {qpsolvers.available_solvers}, got {solver!r}")
        self.name = f"qpsolvers:{solver}"
        self.solver = solver
        self._qpsolvers = qpsolvers
        self._options = _CAPS.get(solver, {})
        self.max_iterations = next(iter(self._options.values()), 0)
        self._last: dict[str, np.ndarray] = {}

    def solve(self, key, H, g, C, l, u, lb, ub) -> SolverResult:
        """One solve; x None on failure."""
        upper, lower = np.isfinite(u), np.isfinite(l)
        G = np.vstack([C[upper], -C[lower]])
        h = np.concatenate([u[upper], -l[lower]])
        big = 1e20  # some solvers take no infinite bounds
        try:
            x = self._qpsolvers.solve_qp(H, g, G, h, lb=np.maximum(lb, -big), ub=np.minimum(ub, big),
                                         solver=self.solver, initvals=self._last.get(key), **self._options)
        except Exception as exc:  # noqa: BLE001 - a solver error must not stop the control loop
            return SolverResult(None, f"error: {type(exc).__name__}: {exc}", 0)
        if x is None or not np.all(np.isfinite(x)):
            return SolverResult(None, "failed", 0)
        self._last[key] = x
        return SolverResult(np.asarray(x, dtype=float), "solved", 0)
