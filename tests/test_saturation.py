"""Torque saturation, safety first (wbc.control.saturation.saturate and the Controller's
torque_limit): only the unprotected tasks' torque is scaled, by the largest alpha in [0, 1] that
keeps every joint within its limit; the protected part is clipped only where it alone exceeds."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from wbc.tasks import GravityCompensation, Task

import wbc
from wbc.control.saturation import saturate

GRID = np.linspace(0.0, 1.0, 100_001)


@st.composite
def saturation_inputs(draw, max_rows=5):
    """(rows (K, nv), protected (K,), limit (nv,)): nv 1..8, entries in [-50, 50] N m, limits in [0.5, 50]."""
    nv = draw(st.integers(1, 8))
    K = draw(st.integers(1, max_rows))
    entry = st.floats(-50.0, 50.0, allow_nan=False, allow_infinity=False)
    rows = np.array(draw(st.lists(st.lists(entry, min_size=nv, max_size=nv), min_size=K, max_size=K)), dtype=float)
    protected = np.array(draw(st.lists(st.booleans(), min_size=K, max_size=K)), dtype=np.bool_)
    limit = np.array(draw(st.lists(st.floats(0.5, 50.0), min_size=nv, max_size=nv)), dtype=float)
    return rows, protected, limit


def split(rows, protected):
    """(tau, tau_p, tau_r): the sum of all rows, of the protected rows and the rest, in numpy."""
    tau = rows.sum(axis=0)
    p = rows[protected].sum(axis=0)
    return tau, p, tau - p


def brute_force_alpha(p, r, limit):
    """The largest alpha in [0, 1] with |p + alpha r| <= limit on every joint where some alpha in
    [0, 1] achieves it: a dense grid (1e-5) for the joints and the last feasible point, then a
    bisection to the boundary. None if no alpha satisfies all those joints at once."""
    ok = np.abs(p + GRID[:, None] * r) <= limit
    achievable = ok.any(axis=0)

    def feasible(a):
        return bool(np.all(np.abs(p[achievable] + a * r[achievable]) <= limit[achievable]))

    on_grid = np.flatnonzero(ok[:, achievable].all(axis=1))
    if on_grid.size == 0:
        return None
    k = on_grid.max()
    if k == GRID.size - 1:
        return 1.0
    lo, hi = GRID[k], GRID[k + 1]
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo


def run(rows, protected, limit):
    """saturate on tau = the rows' sum: (out, alpha, clipped)."""
    out = np.full(rows.shape[1], np.nan)
    alpha, clipped = saturate(rows.sum(axis=0), rows, protected, limit, out)
    return out, alpha, clipped


# ---------------------------------------------------------------- the kernel against numpy


@settings(max_examples=50, deadline=None)
@given(saturation_inputs())
def test_saturate_matches_a_brute_force_reference(inputs):
    """out = clip(tau_p + alpha (tau - tau_p)) with alpha the brute-force largest feasible scale,
    |out| <= limit always, clipped iff the protected part alone exceeds a limit at that alpha.
    Joints where the protected part alone exceeds its limit and the rest pushes the same way (or
    not at all) are turned into the opposite case here; test_protected_excess_does_not_silence_the_rest
    has them."""
    rows, protected, limit = inputs
    tau, p, r = split(rows, protected)
    for j in np.flatnonzero((np.abs(p) > limit) & (p * r > 0)):
        rows[~protected, j] *= -1.0
    tau, p, r = split(rows, protected)
    assume(not np.any((np.abs(p) > limit) & (r == 0.0)))

    out, alpha, clipped = run(rows, protected, limit)
    assert np.all(np.abs(out) <= limit)
    assert 0.0 <= alpha <= 1.0
    ref = brute_force_alpha(p, r, limit)
    scale = max(1.0, np.abs(rows).sum())
    if ref is None:  # the joints that scaling can satisfy cannot be satisfied together: something is clipped
        assert clipped
        np.testing.assert_allclose(out, np.clip(p + alpha * r, -limit, limit), rtol=0, atol=1e-12 * scale)
        return
    # at a joint where tau_p sits on its limit, rounding admits alpha up to ~ulp(limit) / |r|
    over = (np.abs(tau) > limit) & (np.abs(r) > 0)
    rounding = np.max(4 * np.finfo(float).eps * np.maximum(np.abs(p), limit)[over] / np.abs(r[over]), initial=0.0)
    assert alpha == pytest.approx(ref, abs=1e-9 + rounding)
    np.testing.assert_allclose(out, np.clip(p + ref * r, -limit, limit), rtol=0, atol=1e-8 * scale)
    excess = np.abs(p + ref * r) - limit
    ref_clipped = bool(np.any(excess > 1e-9 * limit))
    assert not ref_clipped or np.all(np.abs(p[excess > 1e-9 * limit]) > limit[excess > 1e-9 * limit])
    if ref_clipped:
        assert clipped
    else:  # at most a rounding-level excess (test_clipped_flag_ignores_rounding has that case)
        assert not clipped or np.any(np.abs(p + alpha * r) > limit)


@settings(max_examples=50, deadline=None)
@given(saturation_inputs(), st.floats(1.0, 3.0))
def test_within_limits_is_untouched(inputs, margin):
    """|tau| <= limit on every joint: out is tau exactly, alpha 1, not clipped."""
    rows, protected, limit = inputs
    tau = rows.sum(axis=0)
    limit = np.maximum(limit, margin * np.abs(tau))
    limit[0] = max(abs(tau[0]), 1e-3)  # one joint exactly at its limit
    out, alpha, clipped = run(rows, protected, limit)
    np.testing.assert_array_equal(out, tau)
    assert alpha == 1.0 and clipped is False


@settings(max_examples=50, deadline=None)
@given(saturation_inputs(), st.floats(1.01, 100.0))
def test_only_the_unprotected_part_is_scaled(inputs, factor):
    """Protected part within its limits: out - tau_p = alpha (tau - tau_p) (the rest keeps its
    direction), some joint ends at its limit when alpha < 1, and not clipped beyond rounding."""
    rows, protected, limit = inputs
    tau, p, r = split(rows, protected)
    limit = np.maximum(limit, factor * np.abs(p) + 1e-3)
    out, alpha, clipped = run(rows, protected, limit)
    scale = max(1.0, np.abs(rows).sum())
    np.testing.assert_allclose(out - p, alpha * r, rtol=0, atol=1e-12 * scale)
    if alpha < 1.0:
        assert np.max(np.abs(out) / limit) == pytest.approx(1.0, abs=1e-12)
    assert not clipped or np.any(np.abs(p + alpha * r) > limit)


@pytest.mark.parametrize("rows, limit, alpha, out, clipped", [
    # the rest pulls the protected excess back but not far enough: alpha 1, clipped
    ([[2.0, 0.0], [-0.5, 3.0]], [1.0, 1.0], 1.0 / 3.0, [1.0, 1.0], True),
    ([[2.0], [-0.5]], [1.0], 1.0, [1.0], True),
    # the rest overshoots the other way: the alpha that lands on -limit, not clipped
    ([[2.0], [-4.0]], [1.0], 0.75, [-1.0], False),
    # the protected part within, the rest scaled on the tighter joint
    ([[0.5, -0.5], [2.0, -1.0]], [1.0, 2.0], 0.25, [1.0, -0.75], False),
])
def test_hand_computed_cases(rows, limit, alpha, out, clipped):
    """A few cases computed by hand (row 0 protected, row 1 not)."""
    rows, limit = np.array(rows), np.array(limit)
    got, a, c = run(rows, np.array([True, False]), limit)
    assert a == pytest.approx(alpha, rel=1e-14)
    np.testing.assert_allclose(got, out, rtol=1e-14)
    assert c is clipped


@pytest.mark.parametrize("rows", [[[2.0, 0.0], [1.0, 0.5]], [[2.0, 0.0], [0.0, 0.5]]], ids=["same_sign", "zero_rest"])
def test_protected_excess_does_not_silence_the_rest(rows):
    """Joint 0's protected torque alone exceeds its limit (scaling cannot help there, it is clipped);
    joint 1's unprotected torque is within its limit and is kept: alpha 1, out (1, 0.5), clipped."""
    out, alpha, clipped = run(np.array(rows), np.array([True, False]), np.array([1.0, 1.0]))
    assert clipped
    np.testing.assert_allclose(out, [1.0, 0.5])
    assert alpha == 1.0


def test_clipped_flag_ignores_rounding():
    """tau_p = -0.7 is within the limit 1: the scaling alone meets the limit, nothing protected is
    clipped (alpha = 1.7 / 2.6)."""
    out, alpha, clipped = run(np.array([[-0.7], [2.6]]), np.array([True, False]), np.array([1.0]))
    assert alpha == pytest.approx(1.7 / 2.6, rel=1e-14)
    assert out[0] == 1.0
    assert not clipped


# ---------------------------------------------------------------- in the Controller


class Huge(Task):
    """A user task writing a fixed, huge torque."""

    def __init__(self, torque, name="huge"):
        self.value = np.asarray(torque, dtype=float)
        self.name = name

    def compute(self, state, out):
        out[:] = self.value
        return 0.0


class Shield(Huge):
    """A user task declared protected (class attribute)."""

    protected = True


def largest_scale(p, r, limit):
    """max alpha with |p_j + alpha r_j| <= limit_j for every j, when |p| <= limit (per joint in numpy)."""
    with np.errstate(divide="ignore"):
        a = np.where(r != 0.0, (np.sign(r) * limit - p) / r, np.inf)
    return float(min(1.0, a.min()))


@pytest.fixture(scope="module")
def gravity(justin):
    st_ = wbc.State(justin)
    st_.update(justin.neutral(), np.zeros(justin.nv), 0.0)
    assert np.all(np.abs(st_.g) < 0.9 * justin.effort_limit)
    return st_.g.copy()


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_controller_scales_a_huge_task_and_keeps_gravity(justin, gravity, seed):
    """Gravity plus a task writing ~1e4 N m per joint: the torque stays within the effort limits,
    diagnostics.saturation < 1, out - g is the huge torque scaled by the largest feasible alpha
    (numpy), gravity is kept, nothing protected is clipped."""
    rng = np.random.default_rng(seed)
    T = 1e4 * rng.choice([-1.0, 1.0], justin.nv) * rng.uniform(0.5, 1.0, justin.nv)
    if seed == 0:
        T = np.full(justin.nv, 1e4)
    ctrl = wbc.Controller(justin, [GravityCompensation(justin), Huge(T)])
    np.testing.assert_array_equal(ctrl.torque_limit, justin.effort_limit)
    tau = ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    d = ctrl.diagnostics
    assert np.all(np.abs(tau) <= justin.effort_limit)
    alpha = largest_scale(gravity, T, justin.effort_limit)
    assert 0.0 < d.saturation < 1.0
    assert d.saturation == pytest.approx(alpha, rel=1e-12)
    np.testing.assert_allclose(tau - gravity, alpha * T, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(d.task_torques["gravity"], gravity, rtol=0, atol=1e-12)
    assert np.max(np.abs(tau) / justin.effort_limit) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(d.tau, tau)


def test_without_torque_limit_the_raw_sum_comes_out(justin, gravity):
    """torque_limit=False: tau = g + T unscaled, saturation 1, not clipped."""
    T = np.full(justin.nv, 1e4)
    ctrl = wbc.Controller(justin, [GravityCompensation(justin), Huge(T)], torque_limit=False)
    assert ctrl.torque_limit is None
    tau = ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    np.testing.assert_allclose(tau, gravity + T, rtol=1e-15)
    assert ctrl.diagnostics.saturation == 1.0 and ctrl.diagnostics.clipped is False


def test_given_torque_limit_is_used(justin, gravity):
    """An explicit (nv,) torque_limit replaces the effort limits, and setting it between ticks
    takes effect."""
    T = np.full(justin.nv, 1e4)
    lim = np.full(justin.nv, 400.0)
    ctrl = wbc.Controller(justin, [GravityCompensation(justin), Huge(T)], torque_limit=lim)
    tau = ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    alpha = largest_scale(gravity, T, lim)
    np.testing.assert_allclose(tau, gravity + alpha * T, rtol=1e-10, atol=1e-9)
    ctrl.torque_limit = 2 * lim
    tau = ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    np.testing.assert_allclose(tau, gravity + largest_scale(gravity, T, 2 * lim) * T, rtol=1e-10, atol=1e-9)
    ctrl.torque_limit = False
    np.testing.assert_allclose(ctrl.compute(justin.neutral(), np.zeros(justin.nv)), gravity + T, rtol=1e-15)
    ctrl.torque_limit = None
    np.testing.assert_array_equal(ctrl.torque_limit, justin.torque_limit)


BAD_LIMITS = {"short": np.ones(16), "long": np.ones(18), "column": np.ones((17, 1)), "zeros": np.zeros(17),
              "one_zero": np.where(np.arange(17) == 3, 0.0, 1.0), "negative": -np.ones(17),
              "nan": np.full(17, np.nan), "one_nan": np.where(np.arange(17) == 5, np.nan, 1.0), "text": "high",
              "scalar": 100.0, "true": True}


@pytest.mark.parametrize("bad", sorted(BAD_LIMITS))
def test_bad_torque_limit_is_named(justin, bad):
    """A wrong shape, zeros, negatives or NaN: a ValueError naming torque_limit, at construction and
    when set; a refused value keeps the old limits."""
    tasks = [GravityCompensation(justin)]
    with pytest.raises(ValueError, match=r"^torque_limit must be None, False or \(17,\) limits > 0"):
        wbc.Controller(justin, tasks, torque_limit=BAD_LIMITS[bad])
    ctrl = wbc.Controller(justin, tasks)
    with pytest.raises(ValueError, match=r"^torque_limit must be None, False or \(17,\) limits > 0"):
        ctrl.torque_limit = BAD_LIMITS[bad]
    np.testing.assert_array_equal(ctrl.torque_limit, justin.torque_limit)


def test_protected_user_task_is_kept_whole(justin, gravity):
    """A user task with the class attribute protected = True is not scaled: out = g + P + alpha T,
    alpha from g + P as the protected part; the same task unprotected is scaled with T."""
    assert Shield.protected and not Huge.protected
    lim = justin.effort_limit
    P = 0.4 * (lim - np.abs(gravity)) * np.where(np.arange(justin.nv) % 3, 1.0, -1.0)
    T = np.full(justin.nv, 1e4)
    q, v = justin.neutral(), np.zeros(justin.nv)

    ctrl = wbc.Controller(justin, [GravityCompensation(justin), Shield(P, "shield"), Huge(T)])
    tau = ctrl.compute(q, v)
    alpha = largest_scale(gravity + P, T, lim)
    assert 0.0 < alpha < 1.0 and ctrl.diagnostics.saturation == pytest.approx(alpha, rel=1e-12)
    np.testing.assert_allclose(tau, gravity + P + alpha * T, rtol=1e-10, atol=1e-9)
    assert not ctrl.diagnostics.clipped

    ctrl = wbc.Controller(justin, [GravityCompensation(justin), Huge(P, "unshielded"), Huge(T)])
    tau = ctrl.compute(q, v)
    alpha = largest_scale(gravity, P + T, lim)
    np.testing.assert_allclose(tau, gravity + alpha * (P + T), rtol=1e-10, atol=1e-9)


def test_protected_part_beyond_the_limit_is_clipped_and_flagged(justin, gravity):
    """A protected user task that alone exceeds a joint's limit, pulled back by the rest but not
    enough: that joint is clipped to its limit and diagnostics.clipped is set."""
    lim = justin.effort_limit
    P = np.zeros(justin.nv)
    P[4] = 1.5 * lim[4] - gravity[4]
    T = np.zeros(justin.nv)
    T[4] = -0.2 * lim[4]
    ctrl = wbc.Controller(justin, [GravityCompensation(justin), Shield(P, "shield"), Huge(T)])
    tau = ctrl.compute(justin.neutral(), np.zeros(justin.nv))
    assert ctrl.diagnostics.clipped
    assert tau[4] == lim[4]
    np.testing.assert_allclose(np.delete(tau, 4), np.delete(gravity, 4), rtol=0, atol=1e-12)
