"""A repulsion shape for the velocity mode: a clearance rate that eases in quadratically (docs/extending.md)."""

import numba

from wbc.collision import shapes


@numba.njit(cache=True)
def eased(c, speed, d_start):  # pragma: no cover - compiled
    """speed ((d_start - c) / d_start)^2 (m/s): zero with zero slope at d_start, speed at contact."""
    x = (d_start - c) / d_start
    return speed * x * x


EASED = shapes.register("eased", eased, unit="m/s", mode="velocity")
