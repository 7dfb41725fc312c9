"""A repulsion shape for the torque mode: h = k (d_start - c)^2, registered once (docs/extending.md)."""

import numba

from wbc.collision import shapes


@numba.njit(cache=True)
def quadratic(c, k, d_start, d1):  # pragma: no cover - compiled
    """h = k (d_start - c)^2 (N), U = k (d_start - c)^3 / 3 (J), kappa = -dh/dc = 2 k (d_start - c) (N/m);
    k in N/m^2 (eq. 14: U is the integral of h from c to d_start)."""
    x = d_start - c
    return k * x * x, k * x * x * x / 3.0, 2.0 * k * x


QUADRATIC = shapes.register("quadratic", quadratic, unit="N/m^2")
