"""The interface of the torque QP's constraints: rows over the joint accelerations, from the State.

The QP's decision variables are x = (tau (nv,), s, sigma): torques and two slacks. A constraint
writes its rows over y = (qdd (nv,), s, sigma), the accelerations being what barrier and limit
rows bound: l <= G y <= u. The problem substitutes qdd = M^-1 (tau + tau_ext - h) once for all
rows (:class:`wbc.qp.problem.TorqueQP`), and checks the summation torque against the rows in
acceleration space, so a tick where nothing binds needs neither M^-1 nor the torque rows.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QPContext:
    """The layout of the variables: nv accelerations (torques in x), then the pair barriers'
    slack s at column ``slack`` and the joint rows' slack sigma at column ``joint_slack``."""

    nv: int
    slack: int
    joint_slack: int


class Constraint:
    """A block of rows l <= G y <= u over y = (qdd, s, sigma) (see the module docstring).

    A constraint has a ``name`` (it appears in the diagnostics) and a fixed number of ``rows``;
    ``fill(state, ctx, G, l, u)`` writes them for the tick: G (rows, nv + 2), l and u (rows,), in
    m/s^2 or rad/s^2 (use -inf/inf for an inactive row). ``bounds(state, lb, ub)`` may tighten the
    box bounds lb <= x <= ub (nv + 2,) on the torques and slacks in place. Rows that must always
    be feasible should include a slack column (ctx.slack or ctx.joint_slack), which the cost
    penalises.
    """

    name: str = "constraint"
    rows: int = 0
    _key: tuple = ()
    _args: tuple = ()

    def bound_arguments(self, state, ctx: QPContext, G, l, u) -> tuple:
        """``self.arguments(state, ctx, G, l, u)``, built once per (ctx, state, G, l, u): the arrays
        of one State and one QP keep their identity, so a compiled kernel's arguments are bound
        once and reused every tick."""
        key = (ctx, state, G, l, u)
        if len(self._key) != 5 or any(a is not b for a, b in zip(self._key, key, strict=True)):
            self._key, self._args = key, self.arguments(state, ctx, G, l, u)
        return self._args

    def arguments(self, state, ctx: QPContext, G, l, u) -> tuple:
        """The arguments of this constraint's kernel (for :meth:`bound_arguments`)."""
        raise NotImplementedError

    def fill(self, state, ctx: QPContext, G, l, u) -> None:
        """Write this block's rows for the tick."""

    def bounds(self, state, lb, ub) -> None:
        """Tighten the box bounds of x = (tau, s, sigma) in place (default: none)."""
