"""wbc.so3.log3 and jlog3 against pinocchio's log3, Jlog3 and Jexp3 (our jlog3 takes w = log3(R))."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.so3 import jlog3, log3

N = 2000


def unit_vectors(rng, n):
    a = rng.normal(size=(n, 3))
    return a / np.linalg.norm(a, axis=1, keepdims=True)


def uniform_rotations(rng, n):
    """Uniformly distributed rotation matrices from unit quaternions, built with numpy only."""
    qs = rng.normal(size=(n, 4))
    qs /= np.linalg.norm(qs, axis=1, keepdims=True)
    out = []
    for w, x, y, z in qs:
        out.append(np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                             [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                             [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]))
    return out


def near_pi_cases(rng, n):
    """(axis, angle, R) with angle = pi - delta, delta log-uniform in [1e-8, 1e-2]."""
    axes = unit_vectors(rng, n)
    angles = np.pi - 10.0 ** rng.uniform(-8, -2, n)
    return [(a, th, pin.exp3(th * a)) for a, th in zip(axes, angles, strict=True)]


def half_turns(rng, n):
    """(axis, R) for rotations by exactly pi: R = 2 a a^T - I."""
    return [(a, 2.0 * np.outer(a, a) - np.eye(3)) for a in unit_vectors(rng, n)]


# ---------------------------------------------------------------- log3


def test_log3_of_identity_is_zero():
    np.testing.assert_array_equal(log3(np.eye(3)), np.zeros(3))


def test_log3_matches_pinocchio_at_random_rotations():
    rng = np.random.default_rng(0)
    checked = 0
    for R in uniform_rotations(rng, N):
        wp = pin.log3(R)
        if np.linalg.norm(wp) > np.pi - 1e-2:  # near pi: see the tests below
            continue
        np.testing.assert_allclose(log3(R), wp, rtol=0, atol=1e-9)
        checked += 1
    assert checked > 0.98 * N


def test_log3_inverts_exp3():
    """log3(exp3(w)) = w for |w| < pi - 1e-2, w sampled uniformly in the ball of radius pi - 1e-2."""
    rng = np.random.default_rng(1)
    axes = unit_vectors(rng, N)
    angles = (np.pi - 1e-2) * rng.uniform(0, 1, N) ** (1 / 3)
    for a, th in zip(axes, angles, strict=True):
        np.testing.assert_allclose(log3(pin.exp3(th * a)), th * a, rtol=0, atol=1e-9)


@pytest.mark.parametrize("lo, hi", [(1e-9, 1e-5), (1e-5, 1e-3)], ids=["tiny", "series-switch"])
def test_log3_small_angles(lo, hi):
    """Relative accuracy 1e-9 for tiny angles (an absolute 1e-9 would accept w = 0), on both sides
    of the series switch at 1e-4 rad."""
    rng = np.random.default_rng(2)
    axes = unit_vectors(rng, N)
    angles = 10.0 ** rng.uniform(np.log10(lo), np.log10(hi), N)
    for a, th in zip(axes, angles, strict=True):
        R = pin.exp3(th * a)
        w = log3(R)
        assert np.linalg.norm(w - pin.log3(R)) <= 1e-9 * th
        assert np.linalg.norm(w - th * a) <= 1e-9 * th


def test_log3_near_pi_recovers_the_rotation():
    """For pi - 1e-2 <= angle < pi the logarithm is unique: w = angle * axis (as pinocchio's), exp3(w) = R.
    Needs the angle from atan2(|v|, cos): arccos of the trace alone loses half the digits here."""
    rng = np.random.default_rng(3)
    for a, th, R in near_pi_cases(rng, N):
        w = log3(R)
        assert w @ a > 0  # the sign of the axis
        assert abs(np.linalg.norm(w) - th) < 1e-9
        np.testing.assert_allclose(w, th * a, rtol=0, atol=1e-9)
        np.testing.assert_allclose(w, pin.log3(R), rtol=0, atol=1e-9)
        np.testing.assert_allclose(pin.exp3(w), R, rtol=0, atol=1e-9)


def test_log3_of_half_turns():
    """Exactly pi about random axes: |w| = pi, w = +-pi a (both are logarithms), exp3(w) = R."""
    rng = np.random.default_rng(4)
    for a, R in half_turns(rng, N):
        w = log3(R)
        assert abs(np.linalg.norm(w) - np.pi) < 1e-9
        np.testing.assert_allclose(np.cross(w, a), np.zeros(3), rtol=0, atol=1e-9)
        np.testing.assert_allclose(pin.exp3(w), R, rtol=0, atol=1e-9)


# ---------------------------------------------------------------- jlog3


def ball_samples(rng, n, radius):
    return unit_vectors(rng, n) * (radius * rng.uniform(0, 1, n) ** (1 / 3))[:, None]


def test_jlog3_matches_pinocchio_jlog3():
    """jlog3(w) = pin.Jlog3(exp3(w)) for |w| <= pi - 1e-2 and for tiny angles. Tolerance 1e-8:
    pinocchio's own Jlog3 is off by up to ~2e-9 for 1e-4 < |w| < 1e-3 (its series switch; the
    series test below shows ours is right there)."""
    rng = np.random.default_rng(6)
    ws = list(ball_samples(rng, N, np.pi - 1e-2))
    ws += list(unit_vectors(rng, 200) * 10.0 ** rng.uniform(-9, -3, 200)[:, None])
    for w in ws:
        np.testing.assert_allclose(jlog3(w), pin.Jlog3(pin.exp3(w)), rtol=0, atol=1e-8)


def test_jlog3_small_angles_match_the_series():
    """I + [w]/2 + b [w]^2 with b = 1/12 + t^2/720 + t^4/30240 (exact to ~1e-20 for t < 1e-2)."""
    rng = np.random.default_rng(10)
    for w in unit_vectors(rng, N) * 10.0 ** rng.uniform(-9, -2, N)[:, None]:
        t2 = w @ w
        b = 1 / 12 + t2 / 720 + t2 * t2 / 30240
        K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        np.testing.assert_allclose(jlog3(w), np.eye(3) + K / 2 + b * (K @ K), rtol=0, atol=1e-13)


def test_jlog3_is_the_inverse_of_jexp3():
    """Jlog3 = Jexp3^-1 at the same w, everywhere in the ball |w| <= pi (near pi and at pi too),
    where pinocchio's Jlog3(R) could pick the other logarithm."""
    rng = np.random.default_rng(7)
    ws = list(ball_samples(rng, N, np.pi))
    ws += [th * a for a, th, _ in near_pi_cases(rng, 300)]
    ws += [np.pi * a for a in unit_vectors(rng, 100)]
    ws += list(unit_vectors(rng, 100) * 10.0 ** rng.uniform(-9, -3, 100)[:, None])
    for w in ws:
        np.testing.assert_allclose(jlog3(w), np.linalg.inv(pin.Jexp3(w)), rtol=0, atol=1e-10)


def test_jlog3_of_log3_matches_pinocchio_at_random_rotations():
    """The composition the impedance task uses: jlog3(log3(R)) = pin.Jlog3(R)."""
    rng = np.random.default_rng(8)
    for R in uniform_rotations(rng, N):
        if np.linalg.norm(pin.log3(R)) > np.pi - 1e-2:
            continue
        np.testing.assert_allclose(jlog3(log3(R)), pin.Jlog3(R), rtol=0, atol=1e-9)


def test_jlog3_is_the_right_jacobian_of_the_logarithm():
    """d log3(R exp3(d)) / dd at d = 0 by central differences of pinocchio's log3."""
    rng = np.random.default_rng(9)
    eps = 1e-6
    for w in ball_samples(rng, 50, np.pi - 0.1):
        R = pin.exp3(w)
        fd = np.column_stack([(pin.log3(R @ pin.exp3(eps * e)) - pin.log3(R @ pin.exp3(-eps * e))) / (2 * eps)
                              for e in np.eye(3)])
        np.testing.assert_allclose(jlog3(w), fd, rtol=0, atol=1e-7)
