"""wbc.tasks.JointLimitAvoidance: the torque is minus the gradient of its potential, the shapes and
their saturation against the documented formulas, zero far from the limits, the damping terms only
dissipate and match their formulas, signs, named errors, joints without limits (mobile_arm.urdf),
and in simulation a posture task driven past a limit is held inside it."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fd import gradient
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from wbc.tasks import GravityCompensation, JointLimitAvoidance, JointPosture
from wbc.tasks.joint_limits import DEFAULT_RATE

import wbc
from wbc.model.urdf import mimic_coupling
from wbc.sim.report import limit_use

SHAPES = ("linear", "hyperbolic", "exponential")
BAND = 0.2
URDF = Path(__file__).parent / "data" / "mobile_arm.urdf"
FD_EPS = 1e-6


@pytest.fixture(scope="module")
def mobile_arm():
    """tests/data/mobile_arm.urdf with a planar base and its mimic finger (as in test_parity.py)."""
    model = pin.buildModelFromUrdf(str(URDF), pin.JointModelPlanar())
    coupling, offset = mimic_coupling(URDF)
    segments = [wbc.Segment("base", "base", (-0.1, 0.0, 0.1), (0.3, 0.0, 0.1), 0.12),
                wbc.Segment("mast", "mast", (0.0, 0.0, 0.0), (0.0, 0.0, 0.6), 0.05),
                wbc.Segment("upper", "upper", (0.0, 0.0, 0.0), (0.3, 0.0, 0.0), 0.04),
                wbc.Segment("fore", "fore", (0.0, 0.0, 0.0), (0.25, 0.0, 0.0), 0.035)]
    return wbc.Robot(model, segments, coupling=coupling, coupling_offset=offset,
                     arms={"arm": {"joints": ["pitch", "elbow"], "tcp": "tcp"}}, urdf_path=URDF, name="mobile_arm")


# ---------------------------------------------------------------- numpy references of the documented formulas


def smoothstep(x):
    """0 below 0, 1 above 1, x^2 (3 - 2x) in between."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def raw_shape(shape, c, k, band):
    """(h, -dh/dc) of the unsaturated shape at clearance c < band (wbc.collision.repulsion's docstring)."""
    d1 = band / 3.0
    L = band - d1
    if shape == "linear" or (shape == "exponential" and c >= d1):
        return k * (band - c), k
    if shape == "hyperbolic":
        return k * (1.0 / c - 1.0 / band), k / c**2
    e = np.exp((d1 - c) / L)
    return k * L * e, k * e


def saturation_gap(shape, k, band, tmax):
    """The gap below which the raw shape would exceed tmax, by bisection on h(c) = tmax."""
    if tmax == 0.0:
        return band
    lo = 1e-12 if shape == "hyperbolic" else band - 1.0
    while shape != "hyperbolic" and raw_shape(shape, lo, k, band)[0] <= tmax:
        lo -= 2.0 * (band - lo)
    hi = band
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if raw_shape(shape, mid, k, band)[0] > tmax:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def h_ref(shape, c, k, band, tmax):
    """The saturated repulsion h(c) (N m): 0 at and beyond the band, tmax below the saturation gap."""
    if c >= band or k == 0.0:
        return 0.0
    if c <= saturation_gap(shape, k, band, tmax):
        return tmax
    return raw_shape(shape, c, k, band)[0]


def kappa_ref(shape, c, k, band, tmax):
    """-dh/dc of the raw shape, held at the saturation gap when saturated; 0 beyond the band."""
    if c >= band or k == 0.0:
        return 0.0
    return raw_shape(shape, max(c, saturation_gap(shape, k, band, tmax)), k, band)[1]


def U_ref(shape, c, k, band, tmax):
    """U(c) = int_c^band h by numerical quadrature."""
    if c >= band or k == 0.0:
        return 0.0
    kinks = [x for x in (saturation_gap(shape, k, band, tmax), band / 3.0) if c < x < band]
    return quad(lambda x: h_ref(shape, x, k, band, tmax), c, band, points=kinks or None, limit=200,
                epsabs=1e-11, epsrel=1e-11)[0]


def effective_inertia(st):
    """m_i = 1 / (M^-1)_ii from numpy's inverse of the State's mass matrix."""
    return 1.0 / np.diag(np.linalg.inv(st.M))


def potential(task, st, q):
    """The task's potential (J) at q, at rest."""
    st.update(q, np.zeros(task.robot.nv), 0.0)
    return task.compute(st, np.zeros(task.robot.nv))


def fd_torque(task, st, q, eps=FD_EPS):
    """-dU/dv_j by central differences along each velocity coordinate (robot.integrate)."""
    return -gradient(lambda x: potential(task, st, x), task.robot, q, eps)


def inside_configuration(robot, rng, margin=1.05 * BAND):
    """A configuration with every limited coordinate farther than `margin` from both limits."""
    q = robot.random_configuration(rng)
    idx, lo, hi = robot.q_index_of_v, robot.lower_v, robot.upper_v
    for i in np.flatnonzero(robot.limited):
        q[idx[i]] = rng.uniform(lo[i] + margin, hi[i] - margin)
    return q


# ---------------------------------------------------------------- the potential and the shapes


@settings(max_examples=50, deadline=None)
@given(shape=st.sampled_from(SHAPES), joint=st.integers(0, 16), side=st.sampled_from(["upper", "lower"]),
       gap=st.floats(-0.05, 0.999 * BAND), stiffness=st.one_of(st.none(), st.floats(1.0, 3000.0)),
       seed=st.integers(0, 2**16))
def test_torque_is_minus_the_potential_gradient(justin, state, shape, joint, side, gap, stiffness, seed):
    """Without damping, tau = -dU/dq (central differences of the returned potential) at a joint
    `gap` inside its band (saturated region and beyond the limit included); tau, the (upper, lower)
    repulsions h and U match the documented shapes (h capped at max_torque, U = int h by quadrature)."""
    r = justin
    task = JointLimitAvoidance(r, shape=shape, stiffness=stiffness, damping_ratio=0.0, speed_gain=0.0)
    q = r.random_configuration(np.random.default_rng(seed))
    q[joint] = r.upper_v[joint] - gap if side == "upper" else r.lower_v[joint] + gap
    state.update(q, np.zeros(r.nv), 0.0)
    tau = np.full(r.nv, np.nan)
    U = task.compute(state, tau)
    h = task.h.copy()
    k, tmax = task.stiffness, task.max_torque
    assert tau[joint] != 0.0
    # where h has a kink (the saturation gap) the central difference is off by up to k eps / 2
    np.testing.assert_allclose(tau, fd_torque(task, state, q), rtol=0, atol=1e-4 + 0.5 * k.max() * FD_EPS)

    gu, gl = r.upper_v - q, q - r.lower_v
    hu = np.array([h_ref(shape, gu[i], k[i], BAND, tmax[i]) for i in range(r.nv)])
    hl = np.array([h_ref(shape, gl[i], k[i], BAND, tmax[i]) for i in range(r.nv)])
    np.testing.assert_allclose(h, [hu, hl], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(tau, hl - hu, rtol=1e-9, atol=1e-9)
    assert np.all(np.abs(tau) <= tmax * (1 + 1e-12))
    Uq = sum(U_ref(shape, g[i], k[i], BAND, tmax[i]) for g in (gu, gl) for i in range(r.nv))
    assert U == pytest.approx(Uq, rel=1e-7, abs=1e-9)


@settings(max_examples=50, deadline=None)
@given(shape=st.sampled_from(SHAPES), seed=st.integers(0, 2**16), speed=st.floats(0.0, 0.69))
def test_zero_far_from_the_limits_and_below_speed_on(justin, state, shape, seed, speed):
    """Every joint farther than band from its limits and |v| < speed_on vmax: zero torque, zero
    potential, no repulsion (default gains)."""
    rng = np.random.default_rng(seed)
    q = inside_configuration(justin, rng)
    v = speed * justin.speed_limit * rng.uniform(-1.0, 1.0, justin.nv)
    task = JointLimitAvoidance(justin, shape=shape)
    assert task.speed_on == 0.7
    state.update(q, v, 0.0)
    out = np.full(justin.nv, np.nan)
    assert task.compute(state, out) == 0.0
    np.testing.assert_array_equal(out, np.zeros(justin.nv))
    np.testing.assert_array_equal(task.h, np.zeros((2, justin.nv)))


def test_zero_at_neutral_with_small_velocity(justin, state):
    """Justin's neutral posture (every joint outside the band) with |v| = 0.7 vmax: nothing."""
    gap = np.minimum(justin.upper_v - justin.neutral(), justin.neutral() - justin.lower_v)
    assert gap.min() > BAND
    v = 0.7 * justin.speed_limit * np.where(np.arange(justin.nv) % 2, 1.0, -1.0)
    for shape in SHAPES:
        state.update(justin.neutral(), v, 0.0)
        out = np.full(justin.nv, np.nan)
        assert JointLimitAvoidance(justin, shape=shape).compute(state, out) == 0.0
        np.testing.assert_array_equal(out, np.zeros(justin.nv))


# ---------------------------------------------------------------- damping


@settings(max_examples=50, deadline=None)
@given(shape=st.sampled_from(SHAPES), seed=st.integers(0, 2**16), zeta=st.floats(0.0, 3.0),
       speed_on=st.floats(0.0, 0.95), gamma=st.floats(1.0, 100.0), near=st.integers(0, 16),
       gap=st.floats(-0.05, BAND), fast=st.integers(0, 16))
def test_damping_only_dissipates(justin, state, shape, seed, zeta, speed_on, gamma, near, gap, fast):
    """(tau(v) - tau(0)) v_i <= 0 on every joint at random states (one joint inside its band, one
    beyond its speed limit), and < 0 in total."""
    rng = np.random.default_rng(seed)
    r = justin
    q = r.random_configuration(rng)
    q[near] = r.upper_v[near] - gap if rng.random() < 0.5 else r.lower_v[near] + gap
    v = r.speed_limit * rng.uniform(-1.3, 1.3, r.nv)
    v[fast] = 1.2 * r.speed_limit[fast] * rng.choice([-1.0, 1.0])
    task = JointLimitAvoidance(r, shape=shape, damping_ratio=zeta, speed_on=speed_on, speed_gain=gamma)
    state.update(q, v, 0.0)
    tau_v = task.torque(state)
    state.update(q, np.zeros(r.nv), 0.0)
    tau_0 = task.torque(state)
    power = (tau_v - tau_0) * v
    assert np.all(power <= 0.0), power
    assert power.sum() < 0.0


@pytest.mark.parametrize("speed_on, gamma", [(0.8, 50.0), (0.0, 20.0), (0.5, 100.0)])
def test_speed_damping_formula(justin, state, speed_on, gamma):
    """Far from the position limits tau_i = -b_i v_i with b_i = gamma m_i smoothstep((|v_i| / vmax_i
    - v_on) / (1 - v_on)) and m_i = 1 / (M^-1)_ii (numpy's inverse), at speeds below, inside and
    above the ramp."""
    r = justin
    rng = np.random.default_rng(7)
    q = inside_configuration(r, rng)
    ratio = np.resize([0.3, -0.85, 0.9, -0.95, 0.99, 1.0, -1.2, 1.5, 0.81], r.nv)
    v = ratio * r.speed_limit
    task = JointLimitAvoidance(r, speed_on=speed_on, speed_gain=gamma)
    state.update(q, v, 0.0)
    out = np.full(r.nv, np.nan)
    assert task.compute(state, out) == 0.0
    rate = getattr(state, "max_damping_rate", np.inf)
    b = min(gamma, rate) * effective_inertia(state) * smoothstep((np.abs(ratio) - speed_on) / (1 - speed_on))
    np.testing.assert_allclose(out, -b * v, rtol=1e-10, atol=1e-12)
    assert np.count_nonzero(out) >= 5  # the ramp and the full gain are exercised


@pytest.mark.parametrize("shape", SHAPES)
def test_band_damping_formula(justin, state, shape):
    """Inside the band, tau(v) - tau(0) = -c v_i with c = 2 zeta sqrt(kappa m_i) smoothstep((band -
    gap) / band), kappa = -dh/dgap (held at the saturation gap), m_i = 1 / (M^-1)_ii; speed
    damping off."""
    r = justin
    rng = np.random.default_rng(8)
    gaps = np.resize([0.19, 0.15, 0.11, 0.09, 0.05, 0.01, -0.02], r.nv)
    upper = np.arange(r.nv) % 2 == 0
    q = np.where(upper, r.upper_v - gaps, r.lower_v + gaps)
    v = 0.3 * r.speed_limit * rng.uniform(-1, 1, r.nv)
    task = JointLimitAvoidance(r, shape=shape, stiffness=400.0, damping_ratio=0.7, speed_gain=0.0)
    state.update(q, v, 0.0)
    tau_v = task.torque(state)
    m = effective_inertia(state)
    state.update(q, np.zeros(r.nv), 0.0)
    tau_0 = task.torque(state)
    kappa = np.array([kappa_ref(shape, gaps[i], 400.0, BAND, task.max_torque[i]) for i in range(r.nv)])
    rate = getattr(state, "max_damping_rate", np.inf)
    c = np.minimum(2 * 0.7 * np.sqrt(kappa * m), rate * m) * smoothstep((BAND - gaps) / BAND)
    assert np.all(c > 0)
    np.testing.assert_allclose(tau_v - tau_0, -c * v, rtol=1e-9, atol=1e-10)


# ---------------------------------------------------------------- signs


@pytest.mark.parametrize("shape", SHAPES)
def test_torque_pushes_away_from_the_nearer_limit(justin, state, shape):
    """At rest, a joint near (or past) its upper limit gets a negative torque, near its lower limit
    a positive one, and no other joint gets any (neutral elsewhere)."""
    task = JointLimitAvoidance(justin, shape=shape)
    for i in range(justin.nv):
        for gap in (0.19, 0.1, 0.03, 0.0, -0.1):
            for side, sign in (("upper", -1.0), ("lower", 1.0)):
                q = justin.neutral()
                q[i] = justin.upper_v[i] - gap if side == "upper" else justin.lower_v[i] + gap
                state.update(q, np.zeros(justin.nv), 0.0)
                tau = task.torque(state)
                assert np.sign(tau[i]) == sign, (justin.v_names[i], gap, side, tau[i])
                assert np.count_nonzero(tau) == 1


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize("kw, message", [
    (dict(band=0.0), "band must be finite and > 0"),
    (dict(band=-0.1), "band must be finite and > 0"),
    (dict(band=float("nan")), "band must be finite and > 0"),
    (dict(shape="cubic"), "shape must be one of"),
    (dict(stiffness=-1.0), "stiffness must be finite and >= 0"),
    (dict(stiffness=float("nan")), "stiffness must be finite and >= 0"),
    (dict(stiffness=np.full(17, -2.0)), "stiffness must be finite and >= 0"),
    pytest.param(dict(stiffness=np.ones(3)), r"stiffness must be a number or have shape \(17,\)"),
    pytest.param(dict(stiffness="stiff"), "stiffness must be a number or an array of numbers"),
    (dict(max_torque=-5.0), "max_torque must be finite and >= 0"),
    (dict(max_torque=float("nan")), "max_torque must be finite and >= 0"),
    (dict(max_torque=np.ones(16)), r"max_torque must be a number or have shape \(17,\)"),
    (dict(speed_on=1.0), r"speed_on must be in \[0, 1\)"),
    (dict(speed_on=1.5), r"speed_on must be in \[0, 1\)"),
    (dict(speed_on=-0.1), "speed_on must be finite and >= 0"),
    (dict(speed_on=float("nan")), "speed_on must be finite and >= 0"),
    (dict(speed_gain=-1.0), "speed_gain must be finite and >= 0"),
    (dict(damping_ratio=-0.5), "damping_ratio must be finite and >= 0"),
])
def test_bad_arguments_are_named(justin, kw, message):
    """A ValueError naming the argument."""
    with pytest.raises(ValueError, match=rf"^{message}"):
        JointLimitAvoidance(justin, **kw)


@pytest.mark.parametrize("name, value, message", [
    ("speed_on", 1.0, r"speed_on must be in \[0, 1\)"),
    ("speed_on", -0.2, "speed_on must be finite and >= 0"),
    ("speed_on", float("nan"), "speed_on must be finite and >= 0"),
    ("speed_gain", -3.0, "speed_gain must be finite and >= 0"),
    ("speed_gain", [1.0, 2.0], "speed_gain must be a single number"),
    ("damping_ratio", float("inf"), "damping_ratio must be finite and >= 0"),
    ("stiffness", -1.0, "stiffness must be finite and >= 0"),
    ("stiffness", float("nan"), "stiffness must be finite and >= 0"),
    ("max_torque", -1.0, "max_torque must be finite and >= 0"),
    ("max_torque", float("nan"), "max_torque must be finite and >= 0"),
])
def test_bad_attributes_are_named_and_leave_the_task_unchanged(justin, state, name, value, message):
    """Setting a gain after construction is validated the same way; a refused value changes
    nothing (the torque near a limit stays the same)."""
    task = JointLimitAvoidance(justin)
    q = justin.neutral()
    q[4] = justin.upper_v[4] - 0.12
    v = 0.9 * justin.speed_limit
    state.update(q, v, 0.0)
    before, old = task.torque(state), np.copy(getattr(task, name))
    with pytest.raises(ValueError, match=rf"^{message}"):
        setattr(task, name, value)
    np.testing.assert_array_equal(getattr(task, name), old)
    np.testing.assert_array_equal(task.torque(state), before)


def test_band_and_shape_are_fixed(justin):
    """band and shape cannot be set after construction."""
    task = JointLimitAvoidance(justin)
    with pytest.raises(AttributeError):
        task.band = 0.5


def test_gains_set_after_construction_take_effect(justin, state):
    """Changing max_torque with the default stiffness rescales k = max_torque / (0.5 band), and a
    given stiffness replaces it."""
    task = JointLimitAvoidance(justin)
    task.max_torque = 10.0
    np.testing.assert_array_equal(task.stiffness, np.full(justin.nv, 10.0 / (0.5 * BAND)))
    q = justin.neutral()
    q[4] = justin.upper_v[4] - 0.15
    state.update(q, np.zeros(justin.nv), 0.0)
    assert task.torque(state)[4] == pytest.approx(-100.0 * 0.05, rel=1e-12)
    task.stiffness = 40.0
    assert task.torque(state)[4] == pytest.approx(-40.0 * 0.05, rel=1e-12)


# ---------------------------------------------------------------- joints without limits


def test_unlimited_coordinates_get_no_position_torque(mobile_arm):
    """On mobile_arm.urdf the planar base and the continuous yaw have no position limits: no
    repulsion and no torque on them at rest, wherever they are, even with a stiffness and max_torque
    given for every coordinate; the lift (prismatic) and the revolute joints match -dU/dq."""
    r = mobile_arm
    free = [i for i, n in enumerate(r.v_names) if n.startswith(("root_joint", "yaw"))]
    assert len(free) == 4 and not r.limited[free].any()
    assert np.all(np.isinf(r.upper_v[free])) and np.all(np.isinf(r.lower_v[free]))
    st_ = wbc.State(r)
    rng = np.random.default_rng(3)
    for kw in ({}, dict(stiffness=500.0, max_torque=20.0)):
        task = JointLimitAvoidance(r, damping_ratio=0.0, speed_gain=0.0, **kw)
        for _ in range(10):
            q = r.random_configuration(rng)
            lift = r.q_index_of_v[r.joint_index("lift")]
            q[lift] = rng.choice([0.03, 0.47])  # inside the lift's band
            st_.update(q, np.zeros(r.nv), 0.0)
            tau = task.torque(st_)
            np.testing.assert_array_equal(tau[free], 0.0)
            np.testing.assert_array_equal(task.h[:, free], 0.0)
            assert tau[r.joint_index("lift")] != 0.0
            np.testing.assert_allclose(tau, fd_torque(task, st_, q), rtol=0, atol=1e-4)


def test_baxter_fingers_narrower_than_the_band(baxter):
    """Baxter's finger joints (range 0.021 m < band) get a quarter of their range as their band, so
    that near either limit only that limit repels: tau = -dU/dq there and elsewhere at random
    configurations, finite, within max_torque."""
    from wbc.tasks.joint_limits import BAND_SHARE

    r = baxter
    fingers = [i for i, n in enumerate(r.v_names) if "finger" in n]
    span = r.upper_v[fingers] - r.lower_v[fingers]
    assert fingers and np.all(span < BAND)
    st_ = wbc.State(r)
    rng = np.random.default_rng(6)
    for shape in SHAPES:
        task = JointLimitAvoidance(r, shape=shape, damping_ratio=0.0, speed_gain=0.0)
        np.testing.assert_allclose(task.bands[fingers], BAND_SHARE * span)
        for _ in range(3):
            q = r.random_configuration(rng)
            st_.update(q, np.zeros(r.nv), 0.0)
            tau = task.torque(st_)
            assert not np.any((task.h[0, fingers] > 0.0) & (task.h[1, fingers] > 0.0))  # never both
            assert np.all(np.abs(tau) <= task.max_torque)
            np.testing.assert_allclose(tau, fd_torque(task, st_, q), rtol=0, atol=1e-4)


def test_continuous_joint_gets_speed_damping_only(mobile_arm):
    """The yaw (continuous, speed limit 2 rad/s) beyond its speed limit gets -gamma m v, and the
    task's torque is finite at random fast states on this robot."""
    r = mobile_arm
    st_ = wbc.State(r)
    task = JointLimitAvoidance(r)
    yaw = r.joint_index("yaw")
    q = inside_configuration(r, np.random.default_rng(4), margin=0.21)
    v = np.zeros(r.nv)
    v[yaw] = 1.5 * r.speed_limit[yaw]
    st_.update(q, v, 0.0)
    tau = task.torque(st_)
    assert task.speed_gain is None and st_.max_damping_rate == np.inf  # the default: a 1 kHz loop's rate
    expected = np.zeros(r.nv)
    expected[yaw] = -DEFAULT_RATE * effective_inertia(st_)[yaw] * v[yaw]
    np.testing.assert_allclose(tau, expected, rtol=1e-10, atol=1e-12)
    rng = np.random.default_rng(5)
    for _ in range(20):
        st_.update(r.random_configuration(rng), rng.normal(size=r.nv) * 5.0, 0.0)
        out = np.full(r.nv, np.nan)
        assert np.isfinite(task.compute(st_, out))
        assert np.all(np.isfinite(out))


def test_simulation_on_the_mobile_arm(mobile_arm):
    """A short run with gravity, a posture driving the elbow past its limit and the limits task:
    finite, and the elbow stays inside."""
    r = mobile_arm
    elbow = r.joint_index("elbow")
    q_ref = r.neutral()
    q_ref[r.q_index_of_v[elbow]] = r.upper_v[elbow] + 0.5
    ctrl = wbc.Controller(r, [GravityCompensation(r), JointPosture(r, q_ref, stiffness=20.0, joints=["elbow"]),
                              JointLimitAvoidance(r)])
    log = wbc.Simulator(r, ctrl).run(2.0)
    assert np.all(np.isfinite(log.q)) and np.all(np.isfinite(log.tau))
    assert log.q[:, r.q_index_of_v[elbow]].max() > r.upper_v[elbow] - BAND  # it did reach the band
    assert limit_use(log, r)["beyond"] == 0.0


# ---------------------------------------------------------------- in simulation


@pytest.mark.parametrize("side", ["upper", "lower"])
def test_posture_past_a_limit_is_held_inside(justin, side):
    """A posture target 0.5 rad past torso_1's limit (stiffness 200 on it, 20 elsewhere), from 0.3 rad
    inside the limit: with the limits task the joint stays inside for 2 s (limit_use: beyond 0);
    without it, the joint goes past."""
    r = justin
    i = r.joint_index("torso_1")
    sign = 1.0 if side == "upper" else -1.0
    limit = r.upper_v[i] if side == "upper" else r.lower_v[i]
    q0, q_ref = r.neutral(), r.neutral()
    q0[i], q_ref[i] = limit - sign * 0.3, limit + sign * 0.5
    stiffness = np.where(np.arange(r.nv) == i, 200.0, 20.0)
    peak = {}
    for with_limits in (True, False):
        tasks = [GravityCompensation(r), JointPosture(r, q_ref, stiffness=stiffness)]
        if with_limits:
            tasks.append(JointLimitAvoidance(r))
        log = wbc.Simulator(r, wbc.Controller(r, tasks)).run(2.0, q0=q0)
        peak[with_limits] = (sign * (log.q[:, i] - limit)).max()
        if with_limits:
            use = limit_use(log, r)
            assert use["beyond"] == 0.0, use
    assert peak[True] < 0.0
    assert peak[False] > 0.4


def test_experiment1_stays_below_the_speed_limits(justin):
    """Experiment 1 (sum mode, joint limits in the stack): peak |v| / vmax <= 1, no joint past a
    position limit."""
    log = wbc.scenarios.experiment1(mode="sum", robot=justin)
    use = limit_use(log, justin)
    assert use["speed"] <= 1.0, use
    assert use["beyond"] == 0.0, use


def test_a_short_range_gets_a_share_of_it_as_its_band():
    """A coordinate whose range is shorter than band / BAND_SHARE gets BAND_SHARE of it as its band:
    PR2's 0.31 m torso lift 0.0775 m, the other joints the 0.2 given. At PR2's neutral (0.107 m
    below the upper limit) the limit no longer pushes the torso down (it gave -4655 N with a 0.2 m
    band); within the band it repels, and the stiffness saturates half-way into it."""
    from wbc.tasks.joint_limits import BAND_SHARE

    pr2 = wbc.robots.load("pr2")
    task = JointLimitAvoidance(pr2)
    i = pr2.v_names.index("torso_lift_joint")
    span = pr2.upper_v[i] - pr2.lower_v[i]
    assert task.bands[i] == pytest.approx(BAND_SHARE * span) and task.bands[i] < task.band
    others = [k for k in range(pr2.nv) if k != i and np.isfinite(pr2.upper_v[k] - pr2.lower_v[k])]
    assert all(task.bands[k] == task.band for k in others if pr2.upper_v[k] - pr2.lower_v[k] >= task.band / BAND_SHARE)
    assert task.stiffness[i] == pytest.approx(task.max_torque[i] / (0.5 * task.bands[i]))
    st = wbc.State(pr2)
    q = pr2.neutral()
    st.update(q, np.zeros(pr2.nv))
    assert task.torque(st)[i] == 0.0
    q[pr2.q_index_of_v[i]] = pr2.upper_v[i] - 0.5 * task.bands[i]
    st.update(q, np.zeros(pr2.nv))
    assert task.torque(st)[i] < 0.0
