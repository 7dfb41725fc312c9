"""Repulsion shapes h(c) and their potentials (eq. 14-17): exact integrals, saturation, continuity."""

import numba
import numpy as np
import pytest
from wbc.tasks import SkeletonAvoidance

import wbc
import wbc.kinematic
from wbc.collision import shapes as registry
from wbc.collision.repulsion import CustomShape, check_custom_shape

D_START = 0.30


@numba.njit
def quadratic(c, k, d_start, d1):
    """h = k (d_start - c)^2 (N), k in N/m^2: a user's compiled shape."""
    x = d_start - c
    return k * x * x, k * x * x * x / 3.0, 2.0 * k * x


QUADRATIC = registry.register("test_quadratic", quadratic, "N/m^2")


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


def test_the_registry_lists_every_shape_with_its_unit():
    assert registry.names()[:3] == ("linear", "hyperbolic", "exponential") and "test_quadratic" in registry.names()
    assert registry.names("velocity")[:2] == ("hyperbolic", "linear")
    assert [registry.get(n).unit for n in ("linear", "hyperbolic", "exponential")] == ["N/m", "N m", "N/m"]
    assert registry.get("linear", "velocity").unit == "m/s" and registry.get("linear").builtin
    assert not QUADRATIC.builtin and registry.at(QUADRATIC.code) is QUADRATIC
    with pytest.raises(ValueError, match=r"shape must be one of \['linear', 'hyperbolic', 'exponential'"):
        registry.get("cubic")
    with pytest.raises(ValueError, match=r"already registered"):
        registry.register("linear", quadratic, "N/m")
    with pytest.raises(ValueError, match=r"function must be compiled with numba.njit"):
        registry.register("python", quadratic.py_func, "N/m")
    with pytest.raises(ValueError, match=r"mode must be one of \['torque', 'velocity'\]"):
        registry.register("other", quadratic, "N/m", mode="position")
    with pytest.raises(ValueError, match=r"unit must be a non-empty string"):
        registry.register("other", quadratic, "")


def test_bisected_saturation_matches_the_closed_forms():
    for name, k in (("linear", 200.0), ("hyperbolic", 2.0), ("exponential", 200.0)):
        shape = registry.get(name)
        bisected = registry.Shape(name, "torque", shape.code, shape.function, shape.unit)
        for max_force in (10.0, 60.0, 400.0):
            assert bisected.saturation_clearance(k, D_START, 0.1, max_force) == pytest.approx(
                shape.saturation_clearance(k, D_START, 0.1, max_force), abs=1e-12)
    assert QUADRATIC.saturation_clearance(2000.0, D_START, 0.1, 1e9) == pytest.approx(D_START - np.sqrt(5e5))


def test_a_registered_shape_runs_in_the_kernel_as_its_python_twin(justin):
    """The compiled user shape inside the kernel gives the torque and potential of the same shape
    given as Python callables (CustomShape, evaluated before the kernel), saturation included."""
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.55
    q[justin.joint_index("right_arm_1")] -= 0.55
    k, max_force = 2000.0, 40.0
    c_sat = QUADRATIC.saturation_clearance(k, D_START, D_START / 3, max_force)
    assert c_sat == pytest.approx(D_START - np.sqrt(max_force / k), abs=1e-12)

    def h(c):
        return np.where(c >= c_sat, k * (D_START - c) ** 2, max_force)

    def U(c):
        return np.where(c >= c_sat, k * (D_START - c) ** 3 / 3,
                        k * (D_START - c_sat) ** 3 / 3 + max_force * (c_sat - c))

    def kappa(c):
        return 2 * k * (D_START - np.maximum(c, c_sat))

    compiled = SkeletonAvoidance(justin, D_START, "test_quadratic", stiffness=k, max_force=max_force)
    twin = SkeletonAvoidance(justin, D_START, CustomShape(h, U, kappa), max_force=max_force)
    assert compiled.shape == "test_quadratic"
    c = np.linspace(-0.05, 0.35, 41)
    for a, b in zip(compiled.shape_values(c), twin.shape_values(c), strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)
    state = wbc.State(justin)
    state.update(q, 0.1 * np.ones(justin.nv))
    tau_c, tau_t = np.zeros(justin.nv), np.zeros(justin.nv)
    U_c, U_t = compiled.compute(state, tau_c), twin.compute(state, tau_t)
    assert compiled.active.any() and np.abs(tau_c).max() > 1.0
    np.testing.assert_allclose(tau_c, tau_t, rtol=1e-12, atol=1e-10)
    assert U_c == pytest.approx(U_t, rel=1e-12) and compiled.potential(q) == pytest.approx(U_c, rel=1e-12)


def test_a_registered_shape_is_checked_at_its_pairs_parameters(justin):
    @numba.njit
    def wrong(c, k, d_start, d1):
        x = d_start - c
        return k * x, k * x * x, k  # U is twice the integral of h

    registry.register("test_wrong", wrong, "N/m")
    with pytest.raises(ValueError, match=r"shape 'test_wrong': U is not the integral of h"):
        SkeletonAvoidance(justin, D_START, "test_wrong")


def test_a_registered_velocity_shape_runs_in_the_summed_repulsion(justin):
    """A user's velocity shape, rate = speed ((d_start - c) / d_start)^2 (m/s), gives SkeletonRepulsion
    the velocity G^T (G G^T + lambda^2 I)^-1 rate of the selected pairs."""
    @numba.njit
    def squared(c, speed, d_start):
        return speed * ((d_start - c) / d_start) ** 2

    registry.register("test_squared", squared, "m/s", mode="velocity")
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.55
    q[justin.joint_index("right_arm_1")] -= 0.55
    rep = wbc.kinematic.SkeletonRepulsion(justin, d_start=0.3, speed=0.5, shape="test_squared")
    state = wbc.kinematic.KinematicState(justin)
    state.update(q)
    v = rep.velocity(state)
    sel = np.flatnonzero(rep.active)
    assert len(sel) and np.abs(v).max() > 0
    G, c = state.pairs.grad[sel], state.pairs.clearance[sel]
    rate = 0.5 * ((0.3 - c) / 0.3) ** 2 - state.obstacle_rate[sel]
    np.testing.assert_allclose(v, G.T @ np.linalg.solve(G @ G.T + 0.05 ** 2 * np.eye(len(sel)), rate), atol=1e-12)
