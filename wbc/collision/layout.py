"""The first index of the pair evaluator's grouped arrays, by name.

:class:`wbc.collision.pairs.PairEvaluator` keeps its per-pair arrays grouped by shape, so that a
compiled kernel takes few arguments (numba unboxes each array argument apart). Kernels read a
group's member through these constants, e.g. ``scalars[CLEARANCE]``; numba folds a module-level
integer into the compiled code, so a named read costs what ``scalars[3]`` costs.

- ``pair_index`` (2, P), ``local_ends`` and ``ends`` (2, segments, 3), ``jacobians`` (2, P, 3, nv)
  and the avoidance's ``forces`` (2, P, 3): ``[SIDE_A]``, ``[SIDE_B]``, segment a's then b's
  (for ``local_ends`` and ``ends``: a segment's end a, then its end b).
- ``points`` (3, P, 3): the witness points ``[PA]``, ``[PB]`` (m, world) and the unit ``[NORMAL]``
  from pb to pa.
- ``scalars`` (4, P): ``[SA]``, ``[SB]`` the witness points' normalised positions along their
  segments, ``[DISTANCE]`` d (m, eq. 8) and ``[CLEARANCE]`` d - d0 (m).
"""

from __future__ import annotations

__all__ = ["CLEARANCE", "DISTANCE", "NORMAL", "PA", "PB", "SA", "SB", "SIDE_A", "SIDE_B"]

SIDE_A, SIDE_B = 0, 1
PA, PB, NORMAL = 0, 1, 2
SA, SB, DISTANCE, CLEARANCE = 0, 1, 2, 3
