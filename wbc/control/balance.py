"""Sum mode on a floating base: the tasks' base wrench distributed to the contacts (docs/theory.md,
"Balance").

The summed tasks give a generalised force tau_d (nv,) (eq. 21, with gravity, the centre-of-mass
and trunk compliances of the balance tasks, the impedances, posture and the skeleton's
repulsion). The drives act on the actuated coordinates only; on the unactuated ones (a free
base's six) the only forces are the contacts'. The contact forces are chosen so that they give the
tasks' base wrench,

    min_lambda 1/2 |A_b^T lambda - tau_d,b|^2_W + eps/2 |lambda|^2,  lambda >= 0,
    w_c f_min,c <= sum_{j in c} lambda_j <= f_max,c (w_c f_ramp,c while it switches; every contact c),

lambda the contacts' pyramid forces (:class:`wbc.tasks.Contact`), A their generalised force basis,
b the unactuated coordinates, w_c the contact's weight; on a free base the residual is weighed at
the centre of mass, W = T^T diag(1, 1, 1, w_m, w_m, w_m) T with T taking the base wrench to the
force and the moment about the centre of mass and w_m = MOMENT_WEIGHT, so that a base wrench the
contacts cannot give yields its moment about the centre of mass before its force (the trunk
turns, the centre of mass is held: a hip strategy); the drives then give the rest,
tau_a = tau_d,a - A_a^T lambda. When the base wrench lies in the contacts' cones the whole tau_d
acts (up to eps), and with the feet held by the ground (J_c v = 0) the closed loop is the one the
tasks' potentials make passive: d/dt (T + V) = -v^T D v + (J_c v)^T (f - f*) = -v^T D v (Henze,
Ott and Roa's passivity-based balancing; docs/theory.md). When it does not (the centre of mass
outside the support polygon, a push beyond friction), the base wrench's least-squares residual is
reported (``residual``, N and N m).

The QP has fixed dimensions, is built once, and is solved by DAQP warm-started from the last
active set; if it fails the last tick's forces are used (a fallback, reported).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from wbc.model.robot import Robot
from wbc.qp.solvers import make_solver
from wbc.qp.solvers.rescue import attempt

#: the forces' regulariser eps, relative to the base rows' weight 1: it picks the least internal force
REGULARISER = 1e-6
#: the weight (1/m^2) of the moment about the centre of mass against the force in a free base's
#: residual. Measured on G1 full, 10 s of 20 pushes up to 60 N in sum mode: 0.3 stood with the soles
#: slipping 8 mm (9 mm on armature 0.01 kg m^2); 1.0 (no preference) and 0.03 fell, 0.1 slipped 5 cm
MOMENT_WEIGHT = 0.3


class Balance:
    """The contact force distribution of one controller (module docstring).

    Args:
        robot: the robot (underactuated: ``robot.na < robot.nv``).
        contacts: the controller's contact tasks (``generators > 0``), in order.
    """

    def __init__(self, robot: Robot, contacts: Sequence):
        self.robot = robot
        self.contacts = list(contacts)
        self.base = np.flatnonzero(~robot.actuated_mask)  #: the unactuated coordinates (indices into v)
        self.spans = []  #: each contact's columns in lambda
        n = 0
        for c in self.contacts:
            self.spans.append(slice(n, n + c.generators))
            n += c.generators
        self.n = n
        self.A = np.zeros((n, robot.nv))  #: the stacked force basis (n, nv)
        self.H, self.g = np.zeros((n, n)), np.zeros(n)
        self.C = np.zeros((len(self.contacts), n))
        for k, sl in enumerate(self.spans):
            self.C[k, sl] = 1.0
        self.l, self.u = np.zeros(len(self.contacts)), np.zeros(len(self.contacts))
        self.lb, self.ub = np.zeros(n), np.full(n, np.inf)
        self.lam = np.zeros(n)  #: the last forces (n,), N per pyramid edge
        self.residual = 0.0  #: the last base wrench's residual |A_b^T lambda - tau_d,b| (N, N m)
        self._solver = make_solver("daqp")
        #: (unactuated,) the weight of each row of the residual: on a free base at the centre of mass
        #: (force 1, moment MOMENT_WEIGHT, 1/m^2; module docstring), else of each coordinate's (1)
        self.row_weights = np.ones(self.base.size)
        self._centroidal = (robot.model.joints[1].shortname() == "JointModelFreeFlyer"
                            and self.base.tolist() == list(range(6)))
        if self._centroidal:
            self.row_weights[3:6] = MOMENT_WEIGHT
            self._T = np.eye(6)
        self._eye = REGULARISER * np.eye(n)

    def stack(self, state) -> np.ndarray:
        """The contacts' force bases (each contact's ``update`` ran in its compute this tick) stacked
        into A (n, nv)."""
        for c, sl in zip(self.contacts, self.spans, strict=True):
            self.A[sl] = c.A
        return self.A

    def weights(self, t: float) -> None:
        """Each contact's normal-force bounds at t into l, u; a contact switched off gets no force."""
        for k, (c, sl) in enumerate(zip(self.contacts, self.spans, strict=True)):
            self.l[k], self.u[k] = c.normal_bounds(t)
            self.ub[sl] = np.inf if self.u[k] > 0 else 0.0

    def distribute(self, state, tau_d: np.ndarray, t: float) -> tuple[np.ndarray, str | None]:
        """tau_a (na,) N m, the drives' torques that with the contact forces give tau_d (nv,), and
        None or the fallback taken (the last tick's forces, when DAQP did not solve)."""
        robot = self.robot
        if self.n == 0:
            self.residual = float(np.linalg.norm(tau_d[self.base]))
            return tau_d[robot.actuated_v], None
        A = self.stack(state)
        self.weights(t)
        Ab = A[:, self.base]
        tb = tau_d[self.base]
        if self._centroidal:  # the residual at the centre of mass: force, and moment about it
            T = self._T
            com = pin.centerOfMass(self.robot.model, state.data, False)  # on the tick's kinematics
            X = state.placements[1]  # the base's rotation (columns) and position
            rc = X[:9].reshape(3, 3) @ (com - X[9:])  # R^T (c - p): the base frame's
            T[3, 1], T[3, 2], T[4, 0], T[4, 2], T[5, 0], T[5, 1] = rc[2], -rc[1], -rc[2], rc[0], rc[1], -rc[0]
            W = T.T @ (self.row_weights[:, None] * T)
            AW = Ab @ W
            np.dot(AW, Ab.T, out=self.H)
            self.H += self._eye
            np.dot(AW, -tb, out=self.g)
        else:
            W = self.row_weights
            np.dot(Ab * W, Ab.T, out=self.H)
            self.H += self._eye
            np.dot(Ab, -W * tb, out=self.g)
        res = attempt(self._solver, "balance", self.H, self.g, self.C, self.l, self.u, self.lb, self.ub)
        fallback = None
        if res.x is None:
            fallback = f"contact forces not solved ({res.status}): the last tick's used"
        else:
            np.clip(res.x, self.lb, self.ub, out=self.lam)  # DAQP's answer meets them to its tolerance
        self.residual = float(np.linalg.norm(Ab.T @ self.lam - tb))
        return tau_d[robot.actuated_v] - self.lam @ A[:, robot.actuated_v], fallback

    def force(self, lam: np.ndarray | None = None) -> np.ndarray:
        """The contacts' generalised force A^T lambda (nv,) of lam (n,) (default: the last forces)."""
        return (self.lam if lam is None else lam) @ self.A
