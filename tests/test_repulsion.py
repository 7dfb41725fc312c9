"""Repulsion shapes h(c) and their potentials (eq. 14-17): exact integrals, saturation, continuity."""

import numpy as np
import pytest
from wbc.tasks import SkeletonAvoidance

from wbc.collision.repulsion import CustomShape, check_custom_shape

D_START = 0.30


def shapes(justin):
    return {
        "linear": SkeletonAvoidance(justin, D_START, "linear", stiffness=200.0, max_force=1e9),
        "linear_sat": SkeletonAvoidance(justin, D_START, "linear", stiffness=200.0, max_force=30.0),
        "hyperbolic": SkeletonAvoidance(justin, D_START, "hyperbolic", stiffness=2.0, max_force=150.0),
        "exponential": SkeletonAvoidance(justin, D_START, "exponential", stiffness=200.0, d1=0.1, max_force=400.0),
    }


def integral(f, a, b, n=20001):
    x = np.linspace(a, b, n)
    y = f(x)
    return float(np.sum((y[1:] + y[:-1]) * np.diff(x)) / 2)


@pytest.mark.parametrize("name", ["linear", "linear_sat", "hyperbolic", "exponential"])
def test_potential_is_the_integral_of_h(justin, name):
    sca = shapes(justin)[name]

    def h(c):
        return sca.shape_values(c)[0]

    for c in (-0.05, 0.0, 0.01, 0.05, 0.1, 0.2, 0.29):
        U = sca.shape_values(np.array([c]))[1][0]
        assert U == pytest.approx(integral(h, c, D_START + 0.05), rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("name", ["linear", "linear_sat", "hyperbolic", "exponential"])
def test_h_is_continuous_nonnegative_and_saturated(justin, name):
    sca = shapes(justin)[name]
    c = np.linspace(-0.1, 0.4, 50001)
    h, U, kappa = sca.shape_values(c)
    assert np.all(h >= 0) and np.all(h <= sca.max_force + 1e-12)
    assert np.all(h[c >= D_START] == 0) and np.all(U[c >= D_START] == 0)
    assert np.max(np.abs(np.diff(h))) < 0.05 * sca.max_force if name != "linear" else True
    assert np.all(np.diff(U) <= 1e-12)  # U decreases with clearance
    assert np.all(np.isfinite(h)) and np.all(np.isfinite(U)) and np.all(kappa >= 0)


def test_linear_is_eq_16_17(justin):
    sca = shapes(justin)["linear"]
    h, U, kappa = sca.shape_values(np.array([0.1]))
    assert h[0] == pytest.approx(200.0 * 0.2) and U[0] == pytest.approx(0.5 * 200.0 * 0.2**2)
    assert kappa[0] == pytest.approx(200.0)


def test_hyperbolic_grows_until_saturation(justin):
    sca = shapes(justin)["hyperbolic"]
    h = sca.shape_values(np.array([0.2, 0.1, 0.05, 0.02, 0.001, -0.01]))[0]
    np.testing.assert_allclose(h[:2], [2.0 * (1 / 0.2 - 1 / 0.3), 2.0 * (1 / 0.1 - 1 / 0.3)])
    assert np.all(np.diff(h) >= 0) and h[-1] == 150.0 and h[-2] == 150.0


def test_exponential_joins_linear_smoothly_at_d1(justin):
    sca = shapes(justin)["exponential"]
    eps = 1e-7
    h = sca.shape_values(np.array([0.1 - eps, 0.1, 0.1 + eps]))[0]
    assert h[1] == pytest.approx(200.0 * 0.2)
    assert (h[0] - h[1]) / eps == pytest.approx((h[1] - h[2]) / eps, rel=1e-4)  # C1 at d1


def test_custom_shape_is_checked(justin):
    good = CustomShape(lambda c: 50.0 * (D_START - c) ** 2, lambda c: 50.0 * (D_START - c) ** 3 / 3)
    check_custom_shape(good, D_START)
    sca = SkeletonAvoidance(justin, D_START, shape=(good.h, good.potential))
    h, U, kappa = sca.shape_values(np.array([0.1, 0.4]))
    assert h[0] == pytest.approx(50 * 0.04) and h[1] == 0 and kappa[0] == pytest.approx(100 * 0.2, rel=1e-5)
    with pytest.raises(ValueError, match="potential is not the integral of h"):
        SkeletonAvoidance(justin, D_START, shape=(good.h, lambda c: 50.0 * (D_START - c) ** 2))
    with pytest.raises(ValueError, match="must vanish at c = d_start"):
        SkeletonAvoidance(justin, D_START, shape=(lambda c: 1.0 + 0 * c, lambda c: D_START - c))
    with pytest.raises(ValueError, match=">= 0"):
        SkeletonAvoidance(justin, D_START, shape=(lambda c: c - D_START, lambda c: -0.5 * (c - D_START) ** 2))
