"""Constraints of the velocity QP: the torque QP's :class:`wbc.qp.constraints.Constraint`, with
rows l <= G x <= u over x = (v (nv,), the slacks) filled from the
:class:`~wbc.kinematic.KinematicState` (m/s, rad/s), each constraint owning its slack columns.
The skeleton damper's rows are the first of them (:class:`DamperRows`), the user's follow
(``KinematicController(constraints=...)``)."""

from __future__ import annotations

import numpy as np

from wbc.kinematic.avoidance import SkeletonDamper
from wbc.qp.constraints import Constraint

__all__ = ["DamperRows"]


class DamperRows(Constraint):
    """The :class:`~wbc.kinematic.SkeletonDamper`'s rows grad . v + s >= bound, relaxed by one slack
    s >= 0 of their own (column ``ctx.slack``, +1 in every row, the empty ones included).

    Args:
        damper: the SkeletonDamper, or None (no rows; the slack stays, at zero).
        slack_weight: the cost of the slack, > 0.
    """

    name = "skeleton_damper"
    slacks = 1

    def __init__(self, damper: SkeletonDamper | None, slack_weight: float):
        self.damper = damper
        self.rows = 0 if damper is None else damper.rows
        self.slack_weight = slack_weight
        #: (rows,) the pair of each row at the last tick (-1: none), the active-set guesses' keys
        self.keys = np.zeros(0, dtype=np.int64) if damper is None else damper.chosen
        self.filled = 0  #: the rows filled at the last tick

    def fill(self, state, ctx, G, l, u) -> None:
        """The damper's rows at this state (:meth:`~wbc.kinematic.SkeletonDamper.fill`)."""
        (Gv,) = self.bound_arguments(state, ctx, G, l, u)
        self.filled = self.damper.fill(state, Gv, l)

    def arguments(self, state, ctx, G, l, u) -> tuple:
        """The v columns of G; the slack column set to +1 here, once per buffer (the damper writes
        only the v columns)."""
        G[:, ctx.slack] = 1.0
        return (G[:, :ctx.nv],)
