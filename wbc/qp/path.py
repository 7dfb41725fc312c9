"""One solve of either QP, the torque QP (:class:`wbc.qp.TorqueQP`) and the velocity QP
(:class:`wbc.kinematic.KinematicController`): the same steps in the same order.

1. The active-set guesses (:class:`wbc.qp.active_set.ActiveSetGuess`): the active sets of the two
   previous solves of the same problem, carried over by row key, and the rows and bounds that a
   start point (the unconstrained answer) violates, each solved exactly and accepted only when the
   KKT conditions hold (then it is the optimum).
2. Only when every guess fails, the solver and its rescue (:class:`wbc.qp.solvers.RescueChain`:
   ProxQP, then DAQP); the answer of a solver is solved again exactly on its own active set when
   that passes the KKT check (its polish), so that a tolerance of the solver does not reach the
   torque, and the next tick's guess starts from it.

``answered`` counts who answered each solve ("active set", the solvers' names, "none"), for the
diagnostics and the benchmarks.
"""

from __future__ import annotations

import numpy as np

from wbc.qp.active_set import GUESSES, ActiveSetGuess
from wbc.qp.solvers import RescueChain, SolverResult

__all__ = ["GUESS", "NONE", "SolvePath"]

GUESS, NONE = "active set", "none"  #: the ``answered`` keys of a guess and of a solve nobody answered
_STATUS = {which: f"{GUESS} ({which})" for which in GUESSES}  # a guess's status, formed once


class SolvePath:
    """The guesses, the solver chain and the polish of one QP (module docstring).

    Args:
        chain: the solver and its rescue.
        active_set: try the guesses first (True) or send every solve to the chain.
        polish_tol: how near its bound (in the rows' units) an entry of a solver's answer counts
            as active for its polish, > 0 (about ten times the solver's tolerance).
    """

    def __init__(self, chain: RescueChain, active_set: bool = True, polish_tol: float = 1e-5):
        self.chain = chain
        self.active_set = bool(active_set)
        self.polish_tol = float(polish_tol)
        self._guesses: dict[str, ActiveSetGuess] = {}
        self.answered: dict[str, int] = {}  #: solves answered, by who answered

    def guess(self, key: str, n: int, m: int, keys: int) -> ActiveSetGuess | None:
        """The guesses of problem ``key`` (n variables, m rows, row keys in range(keys)), built on
        first use (which compiles or loads their kernels); None with ``active_set`` off."""
        if not self.active_set:
            return None
        g = self._guesses.get(key)
        if g is None or g.row_act.shape[0] != m or g.box_act.shape[0] != n or g.n_keys < keys:
            g = self._guesses[key] = ActiveSetGuess(n, m, keys)
        return g

    def solve(self, key: str, H, g, C, l, u, lb, ub, keys: np.ndarray, key_count: int,
              start: np.ndarray) -> SolverResult:
        """min 1/2 x^T H x + g^T x s.t. l <= C x <= u, lb <= x <= ub. keys (m,): what each row
        stands for, in range(key_count) (-1: an empty row), so that an active set carries over when
        rows change places; start (n,): the point whose violated rows and bounds are a guess. The
        result's status is "active set (previous)", "(earlier)" or "(violated)" for a guess, else
        the chain's."""
        guess = self.guess(key, H.shape[0], C.shape[0], key_count)
        if guess is not None:
            which = guess.solve(H, g, C, l, u, lb, ub, keys, start)
            if which is not None:
                self._count(GUESS)
                return SolverResult(guess.x.copy(), _STATUS[which], 0)
        res = self.chain.solve(key, H, g, C, l, u, lb, ub)
        self._count((res.by or NONE) if res.x is not None else NONE)
        if res.x is not None and guess is not None and guess.polish(res.x, H, g, C, l, u, lb, ub, keys,
                                                                    self.polish_tol) \
                and np.isfinite(guess.x).all():
            res = SolverResult(guess.x.copy(), res.status, res.iterations, by=res.by)
        return res

    def forget(self) -> None:
        """A solve without the QP (nothing bound): no active set to carry to the next one."""
        for g in self._guesses.values():
            g.forget()

    def reset(self) -> None:
        """A new run: the rescue counters and the active sets forgotten (the counts are kept)."""
        self.chain.reset()
        self.forget()

    def _count(self, who: str) -> None:
        a = self.answered
        a[who] = a.get(who, 0) + 1
