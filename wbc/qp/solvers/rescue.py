"""One solve with a rescue, for both QPs (the torque QP and the velocity QP): the solver first,
and on a problem it does not solve (stopped at its iteration cap, reported the always feasible
problem infeasible, raised, or returned a non-finite x) the rescue solver on the same problem.

Warm-started ProxQP (:class:`~wbc.qp.solvers.ProxQP`) converged on all but 1 of 3,023 recorded
torque QPs of Justin's experiments (a false report of infeasibility, which DAQP then solved), so
by default every problem goes to the solver first (``RESCUE_TICKS = 0``). For a solver that fails
on stretches of similar problems, ``ticks`` > 0 sends the next ``ticks`` problems of the same key
to the rescue solver first after a rescue (docs/theory.md, "The rescue"): a hard stretch then costs
one failed attempt, not one per tick.
"""

from __future__ import annotations

import numpy as np

from wbc.checks import integer
from wbc.qp.solvers.base import Solver, SolverResult

__all__ = ["RESCUE_TICKS", "RescueChain"]

#: after a rescue, how many problems of the same key go to the rescue solver first (the torque QP's)
RESCUE_TICKS = 0


def attempt(solver: Solver, key: str, H, g, C, l, u, lb, ub) -> SolverResult:
    """``solver.solve`` on one problem; an exception or a non-finite x is a failure (x None)."""
    try:
        res = solver.solve(key, H, g, C, l, u, lb, ub)
    except Exception as exc:  # noqa: BLE001 - a solver error must not stop the control loop
        return SolverResult(None, f"error: {type(exc).__name__}: {exc}", 0)
    if res.x is not None and not np.all(np.isfinite(res.x)):
        return SolverResult(None, res.status, res.iterations)
    return res


class RescueChain:
    """The solver, then the rescue solver (module docstring); solves like a
    :class:`~wbc.qp.solvers.Solver` and never raises.

    Args:
        solver: the first :class:`~wbc.qp.solvers.Solver`.
        rescue: the Solver that gets the problems ``solver`` does not solve, or None.
        ticks: after a rescue, how many problems of the same key go to the rescue first, >= 0.
        rescued: the status of a rescued solve, a format with the fields ``first`` (the solver's
            status), ``rescue`` (the rescue's name) and ``status`` (the rescue's status).

    The status of a solve: the solver's word when it solves or when both fail; ``rescued`` when
    the rescue solves after it; "<rescue> solved (after a rescue)" when the rescue, taking the
    problem first after an earlier rescue, solves. The iterations are those of every solve that
    ran, except a failed first try of the rescue after an earlier rescue; ``iterate`` is the
    solver's (its last iterate when it stopped at its cap).
    """

    def __init__(self, solver: Solver, rescue: Solver | None = None, ticks: int = RESCUE_TICKS,
                 rescued: str = "{first}: {rescue} solved"):
        self.solver, self.rescue = solver, rescue
        self.ticks = integer("ticks", ticks, 0)
        self.rescued = rescued
        self.left: dict[str, int] = {}  #: per problem key: problems left that go to the rescue first

    @property
    def max_iterations(self) -> int:
        """The most iterations of the solver and the rescue together."""
        return self.solver.max_iterations + (self.rescue.max_iterations if self.rescue is not None else 0)

    def reset(self) -> None:
        """Forget the rescues: every key goes to the solver first again."""
        self.left.clear()

    def solve(self, key: str, H, g, C, l, u, lb, ub) -> SolverResult:
        """min 1/2 x^T H x + g^T x s.t. l <= C x <= u, lb <= x <= ub (see the class docstring)."""
        rescue = self.rescue
        if rescue is not None and self.left.get(key, 0) > 0:
            self.left[key] -= 1
            res = attempt(rescue, key, H, g, C, l, u, lb, ub)
            if res.x is not None:
                return SolverResult(res.x, f"{rescue.name} solved (after a rescue)", res.iterations, by=rescue.name)
        res = attempt(self.solver, key, H, g, C, l, u, lb, ub)
        if res.x is not None:
            return SolverResult(res.x, res.status, res.iterations, by=self.solver.name)
        if rescue is None:
            return res
        again = attempt(rescue, key, H, g, C, l, u, lb, ub)
        iterations = res.iterations + again.iterations
        if again.x is None:
            return SolverResult(None, res.status, iterations, res.iterate)
        if self.ticks:
            self.left[key] = self.ticks
        return SolverResult(again.x, self.rescued.format(first=res.status, rescue=rescue.name, status=again.status),
                            iterations, by=rescue.name)
