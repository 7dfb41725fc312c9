"""Closest points between segments (eq. 1-8): known cases, properties against an independent
search, agreement with coal, and the compiled kernel against the numpy reference."""

import coal
import numba
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from wbc.collision import kernels
from wbc.geometry import closest_points

# the kernel is compiled for compiled callers only (no CPython wrapper): the same code, callable here
closest_params = numba.njit(kernels.closest_params.py_func)


def reference_distance(a1, a2, b1, b2, iters=200):
    """min over s of the exact point-segment distance, by ternary search (the function is convex)."""
    a1, a2, b1, b2 = map(np.asarray, (a1, a2, b1, b2))
    db = b2 - b1
    bb = db @ db

    def f(s):
        p = a1 + s * (a2 - a1)
        t = 0.0 if bb == 0 else np.clip((p - b1) @ db / bb, 0.0, 1.0)
        return np.linalg.norm(p - b1 - t * db)

    lo, hi = 0.0, 1.0
    for _ in range(iters):
        m1, m2 = lo + (hi - lo) / 3, hi - (hi - lo) / 3
        if f(m1) <= f(m2):
            hi = m2
        else:
            lo = m1
    return min(f(0.5 * (lo + hi)), f(0.0), f(1.0))


def d_of(a1, a2, b1, b2):
    return float(closest_points(a1, a2, b1, b2)[4])


def test_paper_example_sqrt_0_2():
    pa, pb, sa, sb, d = closest_points([0, 0, 0], [2, 0, 0], [-1, 0, 0], [1, 1, 0])
    assert d == pytest.approx(np.sqrt(0.2), abs=1e-14)
    # the closest point of A is its start, because the common normal misses segment A
    np.testing.assert_allclose(pa, [0, 0, 0], atol=1e-14)
    np.testing.assert_allclose(pb, [-0.2, 0.4, 0], atol=1e-14)
    assert sa == 0.0 and sb == pytest.approx(0.4)


@pytest.mark.parametrize(
    "a1,a2,b1,b2,expected",
    [
        # parallel, overlapping: distance is the offset
        ([0, 0, 0], [2, 0, 0], [1, 1, 0], [3, 1, 0], 1.0),
        # anti-parallel, overlapping
        ([0, 0, 0], [2, 0, 0], [3, 1, 0], [1, 1, 0], 1.0),
        # parallel, not overlapping: end to end
        ([0, 0, 0], [1, 0, 0], [2, 1, 0], [3, 1, 0], np.sqrt(2.0)),
        # collinear, overlapping (d = 0) and disjoint
        ([0, 0, 0], [2, 0, 0], [1, 0, 0], [3, 0, 0], 0.0),
        ([0, 0, 0], [1, 0, 0], [3, 0, 0], [2, 0, 0], 1.0),
        # perpendicular (k = 0), common normal inside both
        ([-1, 0, 0], [1, 0, 0], [0, -1, 2], [0, 1, 2], 2.0),
        # perpendicular, common normal outside B
        ([-1, 0, 0], [1, 0, 0], [0, 1, 2], [0, 3, 2], np.sqrt(5.0)),
        # intersecting
        ([-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], 0.0),
        # T junction: end of B on A
        ([-1, 0, 0], [1, 0, 0], [0.3, 0, 0], [0.3, 2, 0], 0.0),
        # point against segment, point against point
        ([0, 1, 0], [0, 1, 0], [-1, 0, 0], [1, 0, 0], 1.0),
        ([0, 1, 0], [0, 1, 0], [3, 1, 0], [3, 1, 0], 3.0),
        ([0, 1, 0], [0, 1, 0], [2, 0, 0], [3, 0, 0], np.sqrt(5.0)),
    ],
)
def test_known_cases(a1, a2, b1, b2, expected):
    pa, pb, sa, sb, d = closest_points(a1, a2, b1, b2)
    assert d == pytest.approx(expected, abs=1e-12)
    assert np.linalg.norm(pa - pb) == pytest.approx(expected, abs=1e-12)
    assert 0.0 <= sa <= 1.0 and 0.0 <= sb <= 1.0


def test_parallel_overlap_returns_middle_of_overlap():
    pa, pb, sa, sb, d = closest_points([0, 0, 0], [2, 0, 0], [1, 1, 0], [3, 1, 0])
    np.testing.assert_allclose(pa, [1.5, 0, 0], atol=1e-14)
    np.testing.assert_allclose(pb, [1.5, 1, 0], atol=1e-14)


def test_independent_clamping_is_wrong_but_we_are_not():
    # Clamping the line-line parameters one by one gives pa = (0, 0, 0), pb = (0, 0.5, 0) here:
    # distance 0.5, while the true distance is sqrt(0.2) = 0.447.
    a1, a2, b1, b2 = np.array([0, 0, 0.0]), np.array([2, 0, 0.0]), np.array([-1, 0, 0.0]), np.array([1, 1, 0.0])
    assert d_of(a1, a2, b1, b2) < 0.45


def test_near_parallel_is_continuous():
    """Turn B through parallel to A: the distance changes smoothly (no jump at the parallel case)."""
    angles = np.concatenate([-np.logspace(-2, -16, 60), [0.0], np.logspace(-16, -2, 60)])
    b1 = np.array([0.5, 0.3, 0.1])
    ds = []
    for th in angles:
        u = np.array([np.cos(th), np.sin(th), 0.0])
        ds.append(d_of([0, 0, 0], [1, 0, 0], b1 - 0.2 * u, b1 + 0.7 * u))
        assert ds[-1] == pytest.approx(reference_distance([0, 0, 0], [1, 0, 0], b1 - 0.2 * u, b1 + 0.7 * u),
                                       abs=1e-12)
    # Lipschitz: turning B by dth moves its points by at most 0.7 dth
    assert np.all(np.abs(np.diff(ds)) <= 0.7 * np.abs(np.diff(angles)) + 1e-15)
    assert ds[60] == pytest.approx(np.hypot(0.3, 0.1), abs=1e-15)


def test_far_from_origin_keeps_precision():
    off = np.array([1e6, -2e6, 3e6])
    d = d_of(off + [0, 0, 0], off + [2, 0, 0], off + [-1, 0, 0], off + [1, 1, 0])
    assert d == pytest.approx(np.sqrt(0.2), abs=1e-9)


def test_vectorised_over_leading_axes():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(4, 5, 4, 3))
    pa, pb, sa, sb, d = closest_points(P[..., 0, :], P[..., 1, :], P[..., 2, :], P[..., 3, :])
    assert pa.shape == (4, 5, 3) and d.shape == (4, 5) and sa.shape == (4, 5)
    for i in range(4):
        for j in range(5):
            assert d[i, j] == pytest.approx(d_of(*P[i, j]), abs=1e-15)


def test_bad_shape_is_rejected():
    with pytest.raises(ValueError, match=r"shape \(\.\.\., 3\)"):
        closest_points([0, 0], [1, 0], [0, 1], [1, 1])


coord = st.floats(-2.0, 2.0, allow_nan=False, width=64)
point = st.tuples(coord, coord, coord).map(np.array)


@st.composite
def segment_pairs(draw):
    a1, a2, b1, b2 = draw(point), draw(point), draw(point), draw(point)
    kind = draw(st.sampled_from(["free", "parallel", "point_a", "point_both", "touching", "coplanar"]))
    if kind == "parallel":
        scale = draw(st.floats(-2.0, 2.0))
        b2 = b1 + scale * (a2 - a1)
    elif kind == "point_a":
        a2 = a1.copy()
    elif kind == "point_both":
        a2, b2 = a1.copy(), b1.copy()
    elif kind == "touching":
        s = draw(st.floats(0.0, 1.0))
        b1 = a1 + s * (a2 - a1)
    elif kind == "coplanar":
        a1[2] = a2[2] = b1[2] = b2[2] = 0.0
    return a1, a2, b1, b2


@settings(max_examples=400, deadline=None)
@given(segment_pairs())
def test_matches_independent_search(seg):
    a1, a2, b1, b2 = seg
    pa, pb, sa, sb, d = closest_points(a1, a2, b1, b2)
    assert d >= 0.0 and np.isfinite(d)
    assert 0.0 <= sa <= 1.0 and 0.0 <= sb <= 1.0
    np.testing.assert_allclose(pa, a1 + sa * (a2 - a1), atol=1e-12)
    np.testing.assert_allclose(pb, b1 + sb * (b2 - b1), atol=1e-12)
    assert np.linalg.norm(pa - pb) == pytest.approx(d, abs=1e-12)
    assert d == pytest.approx(reference_distance(a1, a2, b1, b2), abs=1e-9)


@settings(max_examples=300, deadline=None)
@given(segment_pairs())
def test_symmetric_under_swap_and_reversal(seg):
    a1, a2, b1, b2 = seg
    d = d_of(a1, a2, b1, b2)
    for args in ((b1, b2, a1, a2), (a2, a1, b1, b2), (a1, a2, b2, b1), (b2, b1, a2, a1)):
        assert d_of(*args) == pytest.approx(d, abs=1e-12)
    pa, pb, *_ = closest_points(a1, a2, b1, b2)
    qb, qa, *_ = closest_points(b1, b2, a1, a2)
    # witness points are unique unless the segments are parallel or degenerate; then only d is
    assume(np.linalg.norm(np.cross(a2 - a1, b2 - b1)) > 1e-6)
    np.testing.assert_allclose(qa, pa, atol=1e-9)
    np.testing.assert_allclose(qb, pb, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(segment_pairs())
def test_agrees_with_coal(seg):
    a1, a2, b1, b2 = seg
    r = 0.01
    for length in (np.linalg.norm(a2 - a1), np.linalg.norm(b2 - b1)):
        assume(length == 0.0 or length > 1e-4)  # coal rounds shorter capsules to spheres

    def capsule(p1, p2):
        axis = p2 - p1
        length = np.linalg.norm(axis)
        R = np.eye(3)
        if length > 1e-12:
            z = axis / length
            x = np.cross(z, [1.0, 0, 0]) if abs(z[0]) < 0.9 else np.cross(z, [0, 1.0, 0])
            x /= np.linalg.norm(x)
            R = np.column_stack([x, np.cross(z, x), z])
        return coal.Capsule(r, length), coal.Transform3s(R, 0.5 * (p1 + p2))

    ga, ta = capsule(a1, a2)
    gb, tb = capsule(b1, b2)
    res = coal.DistanceResult()
    coal.distance(ga, ta, gb, tb, coal.DistanceRequest(), res)
    d = d_of(a1, a2, b1, b2)
    assume(d > 2 * r + 1e-6)  # coal's signed distance inside penetration is not the segment distance
    assert res.min_distance + 2 * r == pytest.approx(d, abs=1e-9)


@settings(max_examples=300, deadline=None)
@given(segment_pairs())
def test_compiled_kernel_matches_numpy(seg):
    a1, a2, b1, b2 = seg
    pa, pb, sa, sb, d = closest_points(a1, a2, b1, b2)
    s, t = closest_params(a1, a2, b1, b2)
    ka, kb = a1 + s * (a2 - a1), b1 + t * (b2 - b1)
    assert np.linalg.norm(ka - kb) == pytest.approx(d, abs=1e-12)
    if np.linalg.norm(np.cross(a2 - a1, b2 - b1)) > 1e-6:
        assert s == pytest.approx(float(sa), abs=1e-9) and t == pytest.approx(float(sb), abs=1e-9)
