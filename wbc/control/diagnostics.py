"""What one control tick did: the :class:`Diagnostics` record."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from wbc.qp import QPInfo

_NO_FORCES = np.zeros(0)
_NO_FORCES.flags.writeable = False


@dataclass(slots=True, kw_only=True)
class Diagnostics:
    """What one tick did (its arrays are this record's own); built by keyword.

    Attributes:
        t: time (s).
        mode: the mode that produced tau.
        tau: the commanded torque, N m: (na,), one per drive (``robot.actuated_v``; nv on a
            robot that actuates every joint).
        torques: (tasks, nv) each task's torque, rows in the order of task_names.
        task_names: the tasks' names.
        potentials: (tasks,) each task's potential (J).
        active_mask: (pairs,) the pairs the first avoidance task acted on (clearance < its d_start;
            its ``active``); all False without one.
        min_clearance: smallest clearance over all pairs (m), and min_pair its names.
        T: kinetic energy (J).
        avoidance: row indices of the avoidance tasks (the tasks that declare a pair_d_start).
        pair_names: names of all pairs.
        fallback: None, or why tau is not what the mode computed.
        qp: the QP's :class:`wbc.qp.QPInfo` when the QP was solved this tick.
        blend: weight of the current mode while a mode switch is being blended (1 otherwise).
        saturation: alpha, the scale of the unprotected tasks' torque that kept the sum mode's
            torque within the drives' limits (1: not saturated; :mod:`wbc.control.saturation`).
        clipped: the protected tasks' torque alone exceeded a limit and was clipped.
        implausible: the arguments ("q", "v", "tau_ext") whose sample had an implausible entry
            this tick, held (:mod:`wbc.control.plausibility`; the fallback says which entries).
        contact_forces: (generators,) the contacts' pyramid forces (N) the torque was computed
            with, the controller's contacts in order (empty without contacts).
        base_residual: the part of the tasks' base wrench the contacts could not give (N, N m;
            the sum mode's distribution, :mod:`wbc.control.balance`; 0 on a fixed base, and in
            qp mode, whose base rows are equalities, unless it fell back to the distribution).
    Derived: U_c, the total repulsion potential U_c,tot (J); V = T + sum of the potentials, the
    storage function (paper II-D); task_torques, active, active_names.
    """

    t: float
    mode: str
    tau: np.ndarray
    torques: np.ndarray
    task_names: list[str]
    potentials: np.ndarray
    active_mask: np.ndarray
    min_clearance: float
    min_pair: tuple[str, str]
    T: float
    avoidance: list[int]
    pair_names: list[tuple[str, str]] = field(repr=False, default_factory=list)
    fallback: str | None = None
    qp: QPInfo | None = None
    blend: float = 1.0
    saturation: float = 1.0
    clipped: bool = False
    implausible: tuple[str, ...] = ()
    contact_forces: np.ndarray = field(default_factory=lambda: _NO_FORCES)
    base_residual: float = 0.0

    @property
    def U_c(self) -> float:
        """U_c,tot (J)."""
        return float(sum(self.potentials[k] for k in self.avoidance))

    @property
    def V(self) -> float:
        """The storage function V = T + U + U_c,tot (J)."""
        return self.T + float(self.potentials.sum())

    @property
    def task_torques(self) -> dict[str, np.ndarray]:
        """{task name: its torque (nv,)}."""
        return dict(zip(self.task_names, self.torques, strict=True))

    @property
    def active(self) -> np.ndarray:
        """Indices of the active pairs."""
        return np.flatnonzero(self.active_mask)

    @property
    def active_names(self) -> list[tuple[str, str]]:
        """Segment names of the active pairs."""
        return [self.pair_names[i] for i in self.active]
