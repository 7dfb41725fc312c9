"""Solvers of the torque QP (:class:`Solver`): ProxQP by default, or any qpsolvers backend."""

from __future__ import annotations

import qpsolvers

from .base import Solver, SolverResult
from .proxqp import ProxQP
from .qpsolvers_backend import QPSolversBackend

__all__ = ["ProxQP", "QPSolversBackend", "Solver", "SolverResult", "available_solvers", "make_solver"]


def available_solvers() -> tuple[str, ...]:
    """"proxqp" (proxsuite's dense solver, direct) and "qpsolvers:<name>" for every solver
    qpsolvers finds installed."""
    return ("proxqp",) + tuple(f"qpsolvers:{s}" for s in qpsolvers.available_solvers)


def make_solver(solver: str | Solver) -> Solver:
    """A Solver from its name (see :func:`available_solvers`), or the Solver itself."""
    if isinstance(solver, Solver):
        return solver
    names = available_solvers()
    if solver not in names:
        raise ValueError(f"solver must be one of {names} or a wbc.qp.solvers.Solver, got {solver!r}")
    return ProxQP() if solver == "proxqp" else QPSolversBackend(solver.split(":", 1)[1])
