"""ProxQP (proxsuite's dense solver), the default: built once per problem, warm-started.

The dense backend that factors the primal-dual KKT system (``DenseBackend.PrimalDualLDLT``) is
used: on the torque QPs recorded along the shipped robots' pushes and Justin's experiments it needs
at most 10 outer iterations from the previous tick's primal and dual solution to eps_abs = 1e-6
(the backend that factors H + C^T C took up to 374 on iCub's push), and each of them is cheaper.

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
        eps_abs: absolute tolerance of the primal and dual residuals (the units of the rows and
            of the cost's gradient), > 0.
        max_iter: outer iterations; max_iter_in: inner iterations per outer one (defaults: at
            most 15 x 4 = 60 inner iterations, against at most 10 outer ones measured warm).
    """

    name = "proxqp"

    def __init__(self, eps_abs: float = 1e-6, max_iter: int = 15, max_iter_in: int = 3):
        self.max_iter, self.max_iter_in = integer("max_iter", max_iter, 1), integer("max_iter_in", max_iter_in, 1)
        self.eps_abs = positive("eps_abs", eps_abs)
        # each outer iteration runs up to max_iter_in inner ones and one more (measured: 1050
        # iterations with 50 x 20)
        self.max_iterations = self.max_iter * (self.max_iter_in + 1)
        self._qps: dict[str, proxsuite.proxqp.dense.QP] = {}

    def _build(self, n: int, n_in: int) -> proxsuite.proxqp.dense.QP:
        dense = proxsuite.proxqp.dense
        qp = dense.QP(n, 0, n_in, True, dense.HessianType.Dense, dense.DenseBackend.PrimalDualLDLT)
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
