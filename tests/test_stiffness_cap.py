"""wbc.collision.repulsion.capped_value: a built-in shape with its stiffness -dh/dc capped at
kappa_max (the loop's bound on a pair's spring, docs/theory.md "Delay"). Checked against the
shape itself and finite differences: unchanged where the shape is no stiffer than kappa_max, the
slope never above kappa_max, h continuous and nonincreasing in the clearance, -dU/dc = h, h at
most max_force; and the cap does not weaken a barrier at contact (the old scaling by
kappa_max / kappa(c) took a hyperbolic shape's force to zero there)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wbc.collision import shapes
from wbc.collision.repulsion import capped_value, saturation_clearance, shape_values

BUILT_IN = ("linear", "hyperbolic", "exponential")


def curve(name, k, d_start, max_force, kappa_max, c):
    code = shapes.get(name).code
    d1 = d_start / 3
    c_sat = saturation_clearance(code, k, d_start, d1, max_force)
    out = np.array([capped_value(code, x, k, d_start, d1, max_force, c_sat, kappa_max) for x in c])
    free = np.array(shape_values(code, c, k, d_start, d1, max_force, c_sat)).T
    return out, free


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(BUILT_IN), k_exp=st.floats(-1.0, 3.0), d_start=st.floats(0.02, 0.5),
       force_exp=st.floats(1.0, 4.0), cap_exp=st.floats(1.0, 6.0))
def test_the_capped_shape_is_a_continuous_monotone_force_with_its_potential(name, k_exp, d_start, force_exp, cap_exp):
    k, max_force, kappa_max = 10.0**k_exp, 10.0**force_exp, 10.0**cap_exp
    c = np.linspace(-0.2 * d_start, 1.2 * d_start, 1401)
    out, free = curve(name, k, d_start, max_force, kappa_max, c)
    h, U, kappa = out.T
    assert np.all(np.isfinite(out))
    assert np.all(h[c >= d_start] == 0.0) and np.all(U[c >= d_start] == 0.0)
    assert np.all(h >= 0.0) and np.all(h <= max_force * (1 + 1e-12))
    assert np.all(np.diff(h) <= 1e-9 * max_force)  # nonincreasing in c
    dc = c[1] - c[0]
    # the slope at most kappa_max: continuous
    assert np.all(np.abs(np.diff(h)) <= kappa_max * dc * (1 + 1e-6) + 1e-9 * max_force)
    assert np.all(kappa <= kappa_max * (1 + 1e-9))
    assert np.all(h <= free[:, 0] * (1 + 1e-9) + 1e-12)  # never stronger than the shape
    inside = (c > 0.0) & (c < d_start)
    x = c[inside]
    eps = 1e-7 * d_start
    up, _ = curve(name, k, d_start, max_force, kappa_max, x + eps)
    down, _ = curve(name, k, d_start, max_force, kappa_max, x - eps)
    dU = -(up[:, 1] - down[:, 1]) / (2 * eps)
    np.testing.assert_allclose(dU, h[inside], rtol=1e-4, atol=1e-4 * max_force)  # atol: U's roundoff near d_start
    stiff_free = free[:, 2] <= kappa_max  # below c*, the shape itself is no stiffer: unchanged
    cstar = c[inside & ~stiff_free].max() if np.any(inside & ~stiff_free) else -np.inf
    same = inside & (c > cstar)
    np.testing.assert_allclose(out[same], free[same], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("kappa_max", [1e2, 1e3, 1e4])
def test_a_capped_barrier_still_grows_to_contact(kappa_max):
    """The hyperbolic barrier capped at kappa_max: its force at contact is h(c*) + kappa_max c*
    with c* = min(d_start, sqrt(k / kappa_max)) (closed form), the largest force a spring of that stiffness can
    build over the barrier; the old rule scaled h(c) by kappa_max / kappa(c) = kappa_max c^2 / k,
    which goes to 0 at contact."""
    k, d, max_force = 3.0, 0.1, 1e5
    star = min(d, np.sqrt(k / kappa_max))  # d: the whole barrier is stiffer than kappa_max
    h0 = curve("hyperbolic", k, d, max_force, kappa_max, np.array([0.0]))[0][0, 0]
    assert h0 == pytest.approx(k * (1 / star - 1 / d) + kappa_max * star, rel=1e-9)
    c = 1e-4
    old = k * (1 / c - 1 / d) * kappa_max * c * c / k
    assert old < 0.02 * h0
