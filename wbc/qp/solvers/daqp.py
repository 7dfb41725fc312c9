"""DAQP called directly (Arnström et al., a dual active-set solver for small dense QPs): the box
bounds are its simple bounds, the work is capped by its own iteration and time limits, and each
solve starts from the previous solution's active set."""

from __future__ import annotations

import daqp
import numpy as np

from wbc.checks import flag, integer, positive
from wbc.qp.solvers.base import Solver, SolverResult

INF = 1e30  #: DAQP's infinity

_ACTIVE_UPPER, _ACTIVE_LOWER = 1, 3  # DAQP's sense flags: active constraint (bit 0), at its lower bound (bit 1)


class DAQP(Solver):
    """daqp.solve, warm-started with the last active set of the same problem.

    Args:
        iter_limit: active-set iterations per solve.
        time_limit: seconds per solve (DAQP stops and reports when exceeded).
        primal_tol: feasibility tolerance, > 0.
        eq_reduction: DAQP's elimination of the equality rows before a solve (True: DAQP's automatic
            choice, its default; False: off, the equalities enter its active set like any binding
            row). Off here: on the floating base's least-distance QP (18 equalities, 69 variables)
            the elimination took three quarters of the solve (136 against 50 us median, warm, G1).
    """

    name = "daqp"

    def __init__(self, iter_limit: int = 200, time_limit: float = 1e-3, primal_tol: float = 1e-7,
                 eq_reduction: bool = False):
        self.iter_limit = integer("iter_limit", iter_limit, 1)
        self.time_limit, self.primal_tol = positive("time_limit", time_limit), positive("primal_tol", primal_tol)
        self.eq_reduction = flag("eq_reduction", eq_reduction)
        self._daqp = daqp
        self.max_iterations = self.iter_limit
        self._buffers: dict[str, tuple[np.ndarray, ...]] = {}  # per problem: upper, lower bounds, active set, start

    def solve(self, key, H, g, C, l, u, lb, ub) -> SolverResult:
        """One solve; x None unless DAQP reports an optimal solution. The bounds are written into
        buffers kept per problem (DAQP's infinity for inf), with the last active set."""
        n, m = lb.shape[0], l.shape[0]
        buf = self._buffers.get(key)
        if buf is None or buf[0].shape[0] != n + m:
            buf = self._buffers[key] = (np.zeros(n + m), np.zeros(n + m), np.zeros(n + m, dtype=np.int32),
                                        np.zeros(n + m, dtype=np.int32))
        bu, bl, sense, start = buf
        np.clip(ub, -INF, INF, out=bu[:n])
        np.clip(u, -INF, INF, out=bu[n:])
        np.clip(lb, -INF, INF, out=bl[:n])
        np.clip(l, -INF, INF, out=bl[n:])
        start[:] = sense  # DAQP writes the final active set into the array it is given
        try:
            x, _, exitflag, info = self._daqp.solve(H, g, C, bu, bl, start, iter_limit=self.iter_limit,
                                                    time_limit=self.time_limit, primal_tol=self.primal_tol,
                                                    eq_reduction=0 if self.eq_reduction else -1)
        except Exception as exc:  # noqa: BLE001 - a solver error must not stop the control loop
            sense[:] = 0
            return SolverResult(None, f"error: {type(exc).__name__}: {exc}", 0)
        iters = int(info.get("iterations", 0))
        if exitflag != 1 or not np.all(np.isfinite(x)):
            sense[:] = 0
            return SolverResult(None, f"exitflag {exitflag}", iters)
        lam = np.asarray(info["lam"])
        sense[:] = 0
        sense[lam > 0] = _ACTIVE_UPPER
        sense[lam < 0] = _ACTIVE_LOWER
        return SolverResult(np.array(x, dtype=float), "solved", iters)
