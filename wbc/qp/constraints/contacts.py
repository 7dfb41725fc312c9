"""The floating base's contacts in the torque QP: the contact forces as variables, the contacts
held and their normal forces bounded (docs/theory.md, "QP mode on a floating base").

On a robot with unactuated coordinates (``robot.na < robot.nv``) the torque QP's variables are
x = (tau (nv,), slacks, lambda, ...): tau the drives' torques with the unactuated coordinates'
entries fixed at 0 by the box (:class:`~wbc.qp.constraints.TorqueBounds`: no drive acts on the
base, which is also the base's balance u_b = A_b^T lambda), lambda >= 0 the contacts' pyramid
forces (:class:`wbc.tasks.Contact`), this constraint's own columns, costing eps/2 lambda^2 (the
least internal force). The generalised force is u = tau + A^T lambda, A (n, nv) the contacts'
stacked force bases (``self.A``), so qdd = M^-1 (tau + A^T lambda - h_eff); the problem
substitutes it into every row over qdd, the skeleton's and the joint limits' included
(:func:`wbc.qp.assembly.to_torque`). This constraint's rows, over (qdd, lambda):

- each active contact holds its frame: J_c qdd = -(dJ_c v + k_v J_c v) (6 rows a sole, 3 a point);
- each contact's total normal force within its bounds (``normal_bounds``: [w f_min, f_max], w f_ramp
  while it switches, w its weight; off: lambda = 0).

The drives' limits are the box on tau; the base's balance and the drives' torques take no row.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.qp.constraints.base import Constraint, QPContext

#: the cost of the contact forces (1/N^2 per pyramid edge): picks the least internal force
FORCE_WEIGHT = 1e-6


class ContactDynamics(Constraint):
    """The contact forces' columns and the rows of the module docstring for the robot's contacts.

    Args:
        robot: an underactuated robot.
        contacts: the contact tasks (``generators > 0``), in order.
    """

    name = "contacts"
    kind = "force"

    def __init__(self, robot, contacts: Sequence):
        self.robot = robot
        self.contacts = list(contacts)
        self.slacks = sum(c.generators for c in self.contacts)
        self.slack_weight = FORCE_WEIGHT
        self._contact_rows = [c.rows for c in self.contacts]
        self.rows = sum(self._contact_rows) + len(self.contacts)
        self._ub_off: list[tuple[int, int]] = []
        #: (n, nv) the contacts' force bases, stacked (lambda's generalised force is A^T lambda)
        self.A = np.zeros((self.slacks, robot.nv))

    def fill(self, state, ctx: QPContext, G, l, u) -> None:
        """Write the force bases (from the contacts' compute, which ran this tick) and the rows of
        the module docstring for the tick."""
        nv, s0, t = ctx.nv, ctx.slack, state.t
        A = self.A
        col = 0
        for c in self.contacts:
            A[col:col + c.generators] = c.A
            col += c.generators
        G[:] = 0.0
        r, col = 0, s0
        self._ub_off.clear()
        for c, rows in zip(self.contacts, self._contact_rows, strict=True):
            if c.weight(t) > 0:
                G[r:r + rows, :nv] = c.jacobian_rows(state)
                l[r:r + rows] = u[r:r + rows] = -c.drift(state)
            else:
                l[r:r + rows], u[r:r + rows] = -np.inf, np.inf
                self._ub_off.append((col, col + c.generators))
            r += rows
            col += c.generators
        col = s0
        for c in self.contacts:
            G[r, col:col + c.generators] = 1.0
            l[r], u[r] = c.normal_bounds(t)
            r += 1
            col += c.generators

    def bounds(self, state, lb, ub) -> None:
        """The forces of a contact switched off are 0."""
        for a, b in self._ub_off:
            ub[a:b] = 0.0
