"""Solvers of the torque QP (:class:`Solver`): ProxQP by default, or any qpsolvers backend."""

from __future__ import annotations

from .base import Solver, SolverResult
from .daqp import DAQP
from .proxqp import ProxQP
from .qpsolvers_backend import QPSolversBackend
from .rescue import RESCUE_TICKS, RescueChain

__all__ = ["DAQP", "RESCUE_TICKS", "ProxQP", "QPSolversBackend", "RescueChain", "Solver", "SolverResult",
           "available_solvers", "make_solver"]


def available_solvers() -> tuple[str, ...]:
    """"proxqp" (proxsuite's dense solver, the default), "daqp" (DAQP called directly) and
    "qpsolvers:<name>" for every solver qpsolvers finds installed (qpsolvers is imported here, on
    first use: its import, which imports every backend it finds, took 0.29 s of wbc's 0.97 s)."""
    import qpsolvers

    return ("proxqp", "daqp") + tuple(f"qpsolvers:{s}" for s in qpsolvers.available_solvers)


def make_solver(solver: str | Solver) -> Solver:
    """A Solver from its name (see :func:`available_solvers`), or the Solver itself."""
    if isinstance(solver, Solver):
        return solver
    if isinstance(solver, str) and solver in ("proxqp", "daqp"):
        return ProxQP() if solver == "proxqp" else DAQP()
    names = available_solvers()
    if not isinstance(solver, str) or solver not in names:
        raise ValueError(f"solver must be one of {names} or a wbc.qp.solvers.Solver, got {solver!r}")
    return QPSolversBackend(solver.split(":", 1)[1])
