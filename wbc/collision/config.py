"""The per-pair configuration of one controller: computed once, handed to the State and the QP.

Every skeleton pair has one activation distance ``d_start`` (m of clearance): the avoidance acts
on it below that clearance (eq. 16-19), and the QP's barrier row for it switches on there. The
same number decides which pairs need collision-point Jacobians (eq. 9) at a tick, the
``jacobian_cutoff``. Both are computed here, in one place, from the avoidance tasks'
:attr:`wbc.tasks.Task.pair_d_start`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["PairConfig"]


@dataclass(frozen=True)
class PairConfig:
    """Per pair (P,), in the order of ``robot.skeleton.pairs``.

    Attributes:
        d_start: the clearance (m) below which the pair is avoided: the largest d_start that any
            avoidance task gives it; 0 without avoidance (the QP's barrier then acts only at
            contact).
        jacobian_cutoff: the clearance (m) below which the State computes the pair's
            collision-point Jacobians: d_start, or inf for every pair without avoidance (so the QP
            rows and scripts can read any pair's Jacobian).
    """

    d_start: np.ndarray
    jacobian_cutoff: np.ndarray

    def __post_init__(self) -> None:
        for name in ("d_start", "jacobian_cutoff"):
            a = np.array(getattr(self, name), dtype=float)
            a.flags.writeable = False
            object.__setattr__(self, name, a)

    @property
    def pairs(self) -> int:
        """P, the number of pairs."""
        return self.d_start.shape[0]

    @classmethod
    def from_distances(cls, pairs: int, d_starts: Sequence[float | np.ndarray]) -> PairConfig:
        """The configuration for ``pairs`` pairs from each avoidance task's d_start (a number or
        (pairs,) m); an empty sequence means no avoidance (see the attributes)."""
        if not d_starts:
            return cls(np.zeros(pairs), np.full(pairs, np.inf))
        d = np.full(pairs, -np.inf)
        for ds in d_starts:
            d = np.maximum(d, ds)
        return cls(d, d.copy())
