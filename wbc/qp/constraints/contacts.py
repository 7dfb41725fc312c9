"""The floating base's dynamics in the torque QP: contact forces as variables, the unactuated
coordinates' balance, the contacts held, and the drives' torque limits (docs/theory.md, "QP mode
on a floating base").

On a robot with unactuated coordinates (``robot.na < robot.nv``) the torque QP's joint columns are
the generalised force u (nv,) that acts on the robot, drives and contacts together:
u = S_a^T tau_a + A^T lambda, lambda >= 0 the contacts' pyramid forces
(:class:`wbc.tasks.Contact`), which are this constraint's own columns (costing eps/2 lambda^2,
which picks the least internal force). Its rows, over (qdd, lambda) with M qdd = u - h_eff
(h_eff = h - tau_ext, the QP's):

- the unactuated coordinates: u_b = A_b^T lambda, i.e. M_b qdd - A_b^T lambda = -h_eff,b;
- each active contact holds its frame: J_c qdd = -(dJ_c v + k_v J_c v) (6 rows a sole, 3 a point);
- each contact's total normal force within its bounds (``normal_bounds``: [w f_min, f_max], w f_ramp
  while it switches, w its weight; off: lambda = 0);
- the drives' limits, |tau_a| = |u_a - A_a^T lambda| <= tau_max (the QP's box on u is then open).

The summed tasks' u0 then becomes the nearest u (metric M^-1) the contacts and the drives can
produce, with the skeleton's barriers and the joint limits on the same qdd.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from wbc.qp.constraints.base import Constraint, QPContext

#: the cost of the contact forces (1/N^2 per pyramid edge): picks the least internal force
FORCE_WEIGHT = 1e-6


@numba.njit(cache=True, error_model="numpy")
def dynamics_rows(M, h, A, base, act, nv, s0, limit, G, l, u, top):  # pragma: no cover - compiled
    """The base rows (0 to nb - 1) and the drives' rows (top to top + na - 1) of the module
    docstring into G, l, u: M (nv, nv), h (nv,) h_eff, A (n, nv) the contacts' stacked force basis
    whose columns start at s0, base (nb,) and act (na,) the unactuated and actuated coordinates,
    limit (na,) the drives' limits (N m)."""
    nb, na, n = base.shape[0], act.shape[0], A.shape[0]
    for r in range(nb):
        i = base[r]
        for j in range(nv):
            G[r, j] = M[i, j]
        for k in range(n):
            G[r, s0 + k] = -A[k, i]
        l[r] = -h[i]
        u[r] = -h[i]
    for r in range(na):
        i = act[r]
        for j in range(nv):
            G[top + r, j] = M[i, j]
        for k in range(n):
            G[top + r, s0 + k] = -A[k, i]
        l[top + r] = -limit[r] - h[i]
        u[top + r] = limit[r] - h[i]


class ContactDynamics(Constraint):
    """The rows of the module docstring for the robot's contacts.

    Args:
        robot: an underactuated robot.
        contacts: the contact tasks (``generators > 0``), in order.
        h_eff: the QP's (nv,) h - tau_ext array, written by its assembly before this fills.
        torque_limit: (nv,) the drives' limits (N m); the actuated coordinates' are used.
    """

    name = "contacts"
    kind = "force"

    def __init__(self, robot, contacts: Sequence, h_eff: np.ndarray, torque_limit: np.ndarray):
        self.robot = robot
        self.contacts = list(contacts)
        self.base = np.flatnonzero(~robot.actuated_mask)
        self.act = robot.actuated_v
        self.slacks = sum(c.generators for c in self.contacts)
        self.slack_weight = FORCE_WEIGHT
        self._h_eff = h_eff
        self._limit = np.asarray(torque_limit, dtype=float)[self.act]
        nb, na = self.base.size, self.act.size
        self._contact_rows = [c.rows for c in self.contacts]
        self.rows = nb + sum(self._contact_rows) + len(self.contacts) + na
        self._ub_off: list[tuple[int, int]] = []
        self._A = np.zeros((self.slacks, robot.nv))  # the contacts' force bases, stacked
        self._top = self.rows - na  # the drives' rows

    def fill(self, state, ctx: QPContext, G, l, u) -> None:
        """Write the rows of the module docstring for the tick (the contacts' force bases come from
        their compute, which ran this tick)."""
        nv, s0, t = ctx.nv, ctx.slack, state.t
        A = self._A
        col = 0
        for c in self.contacts:
            A[col:col + c.generators] = c.A
            col += c.generators
        r = self.base.size
        G[r:self._top] = 0.0  # the contact and force rows (the others are written whole below)
        dynamics_rows(state.M, self._h_eff, A, self.base, self.act, nv, s0, self._limit, G, l, u, self._top)
        col = s0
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
