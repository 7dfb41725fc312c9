"""ProxQP (proxsuite's dense solver), the default: built once per problem, warm-started.

ProxQP's ``max_iter`` bounds its outer (augmented Lagrangian) iterations; each of them may run up
to ``max_iter_in`` inner iterations, so ``max_iter`` alone does not bound the work (measured: 1.1 s
and 300,200 iterations in one solve with max_iter = 200 when torque limits bind). Both are set
here, so one solve takes at most max_iter * max_iter_in inner iterations.
"""

from __future__ import annotations

import numpy as np
import proxsuite

from wbc.checks import integer, positive
from wbc.qp.solvers.base import Solver, SolverResult

_OK = (proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED,
       proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE)


class ProxQP(Solver):
    """proxsuite.proxqp.dense, warm-started with the previous result of the same problem.

    Args:
        eps_abs: absolute tolerance.
        max_iter: outer iterations; max_iter_in: inner iterations per outer one.
    """

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-7, max_iter: int = 2, max_iter_in: int = 3):
        self.max_iter, self.max_iter_in = integer("max_iter", max_iter, 1), integer("max_iter_in", max_iter_in, 1)
        self.eps_abs = positive("eps_abs", eps_abs)
        # each outer iteration runs up to max_iter_in inner ones and one more (measured: 1050
        # iterations with 50 x 20)
        self.max_iterations = self.max_iter * (self.max_iter_in + 1)
        self._qps: dict[str, proxsuite.proxqp.dense.QP] = {}

    def _build(self, n: int, n_in: int) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(n, 0, n_in, True)
        s = qp.settings
        s.eps_abs, s.eps_rel = self.eps_abs, 0.0
        s.max_iter, s.max_iter_in = self.max_iter, self.max_iter_in
        s.verbose = False
        s.initial_guess = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        return qp

    def solve(self, key, H, g, C, l, u, lb, ub) -> SolverResult:
        """One solve; x None unless ProxQP reports solved."""
        qp = self._qps.get(key)
        try:
            if qp is None or qp.model.n_in != C.shape[0]:
                qp = self._qps[key] = self._build(H.shape[0], C.shape[0])
                qp.init(H, g, None, None, C, l, u, lb, ub)
            else:
                qp.update(H, g, None, None, C, l, u, lb, ub)
            qp.solve()
        except Exception as exc:  # noqa: BLE001 - a solver error must not stop the control loop
            self._qps.pop(key, None)
            return SolverResult(None, f"error: {type(exc).__name__}: {exc}", 0)
        res = qp.results
        finite = bool(np.all(np.isfinite(res.x)))
        ok = res.info.status in _OK and finite
        capped = res.info.status == proxsuite.proxqp.QPSolverOutput.PROXQP_MAX_ITER_REACHED and finite
        return SolverResult(res.x.copy() if ok else None, str(res.info.status).rsplit(".", 1)[-1], int(res.info.iter),
                            res.x.copy() if capped else None)
