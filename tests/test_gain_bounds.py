"""The gain bounds the control loop puts on every task (State.loop_rates, wbc.control.loop;
docs/theory.md, "Delay, noise and the damping bound"), each checked against an independent
computation: numpy linear algebra on state.M, central finite differences of a task's torque along
q, the shapes' own values, and scipy for the docs' phase-margin table."""

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from fd import jacobian
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation
from wbc.tasks import CartesianImpedance, GravityCompensation, JointPosture, SkeletonAvoidance

import wbc
from wbc.control.loop import DAMPING_SHARE, DELAY_MARGIN, STIFFNESS_MARGIN, loop_rates
from wbc.sim.scenarios import justin_stack

THEORY = Path(__file__).resolve().parent.parent / "docs" / "theory.md"
FRAME = "left_tcp"


def fresh_state(robot, q, stiffness_rate=np.inf, frame=None):
    """A State of its own at q, at rest, with max_stiffness_rate set (no damping bound)."""
    st = wbc.State(robot)
    if frame is not None:
        st.track(frame)
    st.max_stiffness_rate = stiffness_rate
    st.update(q, np.zeros(robot.nv))
    return st


def between(values, what):
    """A rate strictly inside the sorted values' largest gap around their middle: the cap then binds
    where value > rate and not elsewhere, each side at least 1 % away (no tie decides the test)."""
    x = np.unique(np.asarray(values))
    mid = x.size // 2
    gaps = [(x[i + 1] / x[i], i) for i in range(max(mid - 2, 0), min(mid + 2, x.size - 1))]
    ratio, i = max(gaps)
    assert ratio > 1.05, f"no gap in the {what} to put a binding rate into: {x}"
    return float(np.sqrt(x[i] * x[i + 1]))


def close_configuration(justin):
    """Both upper arms turned in: the forearms and hands within 0.30 m of the abdomen, chest and
    each other (11 active pairs at d_start 0.30 m)."""
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.55
    q[justin.joint_index("right_arm_1")] -= 0.55
    return q


# --- posture: K_i <= s / (M^-1)_ii ----------------------------------------------------------------


def test_posture_keeps_its_stiffness_under_a_stiffness_bound(justin):
    """At q = q_ref and v = 0, the stiffness matrix -d tau / d q (central differences) is diagonal
    with entries K_i, even where K_i > s / (M^-1)_ii: springs the user tunes per joint keep their
    potential, so the stack stays passive (only the repulsion's spring is capped)."""
    q = justin.neutral()
    q[justin.joint_index("left_arm_4")] += 0.4
    K = np.linspace(20.0, 80.0, justin.nv)
    task = JointPosture(justin, q_ref=q, stiffness=K)
    minv = np.diag(np.linalg.inv(fresh_state(justin, q).M))
    s = between(K * minv, "rates K_i (M^-1)_ii")  # binds where K_i (M^-1)_ii > s
    expected = K
    binds = K > s / minv
    assert 0 < binds.sum() < justin.nv
    st = fresh_state(justin, q, s)

    def torque(qq):
        st.update(qq, np.zeros(justin.nv))
        return task.torque(st)

    stiffness = -jacobian(torque, justin, q)
    np.testing.assert_allclose(np.diag(stiffness), expected, rtol=1e-5)
    off = stiffness - np.diag(np.diag(stiffness))
    assert np.abs(off).max() <= 1e-5 * expected.max()


def test_posture_potential_is_the_uncapped_one(justin):
    """Away from q_ref, with a stiffness bound below some K_i (M^-1)_ii: U = 1/2 sum K_i e_i^2
    and tau = -K e."""
    q_ref = justin.neutral()
    e = np.random.default_rng(7).uniform(-0.1, 0.1, justin.nv)
    q = justin.integrate(q_ref, e)
    K = np.full(justin.nv, 50.0)
    task = JointPosture(justin, q_ref=q_ref, stiffness=K)
    minv = np.diag(np.linalg.inv(fresh_state(justin, q).M))
    s = between(K * minv, "rates K_i (M^-1)_ii")
    assert np.any(K > s / minv)
    k = K
    st = fresh_state(justin, q, s)
    out = np.zeros(justin.nv)
    U = task.compute(st, out)
    np.testing.assert_allclose(out, -k * e, rtol=1e-9, atol=1e-12)
    assert U == pytest.approx(0.5 * np.sum(k * e**2), rel=1e-9)


# --- Cartesian impedance: its stiffness whatever the bound ----------------------------------------


def impedance_setup(justin):
    q = justin.neutral()
    st = fresh_state(justin, q, frame=FRAME)
    fs = st.frame(FRAME)
    R, p, J = fs.R.copy(), fs.p.copy(), fs.J.copy()
    m = 1.0 / np.diag(J @ np.linalg.inv(st.M) @ J.T)  # the inertia along each world axis, numpy
    return q, R, p, J, m


@pytest.mark.parametrize("axis", [0, 1, 2], ids=["x", "y", "z"])
@pytest.mark.parametrize("binding", [True, False], ids=["capped", "free"])
def test_impedance_translational_stiffness_is_not_capped(justin, axis, binding):
    """Target displaced by d along one world axis, rotation equal, v = 0, a stiffness bound s m_axis
    below or above K (m_axis = 1 / (J M^-1 J^T)_axis,axis from numpy): U = 1/2 K d^2 and tau =
    J^T (K d e_axis, 0), the impedance keeps its potential (passivity)."""
    q, R, p, J, m = impedance_setup(justin)
    K, d = 400.0, 0.02
    s = K / (m[axis] * (2.0 if binding else 0.5))  # s m_axis = K / 2 or 2 K
    assert (s * m[axis] < K) == binding
    k = K
    target = p.copy()
    target[axis] += d
    task = CartesianImpedance(justin, FRAME, target=pin.SE3(R, target), stiffness=K, rotational_stiffness=0.0)
    st = fresh_state(justin, q, s, frame=FRAME)
    out = np.zeros(justin.nv)
    U = task.compute(st, out)
    assert U == pytest.approx(0.5 * k * d**2, rel=1e-9)
    wrench = np.zeros(6)
    wrench[axis] = k * d  # f = -k (p - p_d), p - p_d = -d e_axis
    np.testing.assert_allclose(out, J.T @ wrench, rtol=1e-9, atol=1e-12 * np.abs(J.T @ wrench).max())


@pytest.mark.parametrize("axis", [0, 1, 2], ids=["x", "y", "z"])
@pytest.mark.parametrize("binding", [True, False], ids=["capped", "free"])
def test_impedance_rotational_stiffness_is_not_capped(justin, axis, binding):
    """Target turned by theta about one of the frame's axes, position equal, v = 0, isotropic K_r,
    a stiffness bound below or above K_r / m_i: U = 1/2 K_r theta^2 and tau = J^T (0, -K_r theta R
    e_axis) (scipy's rotation vector)."""
    q, R, p, J, m = impedance_setup(justin)
    m_rot = np.sort(m[3:])
    assert m_rot[1] > 4.0 * m_rot[0]  # the axes differ enough for 'the smallest' to be tested
    Kr, theta = 4.0, 0.3
    if binding:  # between the lightest and the second lightest axis: only the lightest's m caps it
        s = Kr / np.sqrt(m_rot[0] * m_rot[1])
        assert s * m_rot[0] < Kr < s * m_rot[1]
    else:
        s = 2.0 * Kr / m_rot[0]
    k = Kr
    Rd = R @ Rotation.from_rotvec(-theta * np.eye(3)[axis]).as_matrix()
    task = CartesianImpedance(justin, FRAME, target=pin.SE3(Rd, p), stiffness=0.0, rotational_stiffness=Kr)
    st = fresh_state(justin, q, s, frame=FRAME)
    out = np.zeros(justin.nv)
    U = task.compute(st, out)
    e = Rotation.from_matrix(Rd.T @ R).as_rotvec()
    np.testing.assert_allclose(e, theta * np.eye(3)[axis], atol=1e-12)
    assert U == pytest.approx(0.5 * k * theta**2, rel=1e-9)
    wrench = np.concatenate([np.zeros(3), -k * (R @ e)])
    ref = J.T @ wrench
    np.testing.assert_allclose(out, ref, rtol=1e-8, atol=1e-10 * np.abs(ref).max())


# --- repulsion: kappa <= s m_rel of the pair ------------------------------------------------------


def capped_reference(shape: str, k: float, d: float, c: np.ndarray, kappa_max: np.ndarray, max_force: float):
    """(h, U) of the linear or hyperbolic shape with its stiffness capped at kappa_max (closed
    form): unchanged above c* (where -dh/dc = kappa_max: d for linear k > kappa_max, sqrt(k /
    kappa_max) for hyperbolic), h(c*) + kappa_max (c* - c) below, h saturated at max_force; U the
    integral of that h from c to d, by quadrature."""

    def raw(x):
        if shape == "linear":
            return k * (d - x), 0.5 * k * (d - x) ** 2
        return k * (1 / x - 1 / d), k * (np.log(d / x) - (d - x) / d)

    def h_of(x, km):
        star = d if shape == "linear" and k > km else (min(d, np.sqrt(k / km)) if shape == "hyperbolic" else -np.inf)
        if x >= star:
            return min(raw(x)[0], max_force)
        return min((raw(star)[0] if star < d else 0.0) + km * (star - x), max_force)

    h = np.array([h_of(x, km) for x, km in zip(c, kappa_max, strict=True)])
    U = np.array([quad(lambda y, km=km: h_of(y, km), x, d, limit=200, points=[min(d, np.sqrt(k / km))])[0]
                  for x, km in zip(c, kappa_max, strict=True)])
    return h, U


@pytest.mark.parametrize("shape,stiffness", [("linear", 200.0), ("hyperbolic", 2.0)])
def test_repulsion_stiffness_is_capped_by_the_pair_relative_mass(justin, shape, stiffness):
    """At v = 0 (robot pairs: no damping), an active pair's stiffness is capped at
    kappa_max = s / rel_inv, rel_inv = g^T M^-1 g with g = n^T (J_a - J_b) from the State's
    PairResult and numpy's M^-1: h follows the shape down to where -dh/dc = kappa_max and a line of
    slope kappa_max below it (closed form, :func:`capped_reference`; for the linear shape that is
    h min(1, s / (k rel_inv))), U its integral (quadrature); s chosen so that some pairs are
    capped and others not; the torque is sum h g."""
    q = close_configuration(justin)
    task = SkeletonAvoidance(justin, d_start=0.30, shape=shape, stiffness=stiffness)
    free = fresh_state(justin, q)
    tau_free = task.torque(free)
    h_free, U_free = task.h.copy(), task.compute(free, np.zeros(justin.nv))
    P = free.pairs
    active = np.flatnonzero(P.clearance < 0.30)
    assert active.size >= 4 and np.array_equal(np.flatnonzero(task.active), active)
    Minv = np.linalg.inv(free.M)
    g = np.einsum("pi,pij->pj", P.normal[active], P.Ja[active] - P.Jb[active])
    rel_inv = np.einsum("pi,ij,pj->p", g, Minv, g)
    c = P.clearance[active]
    eps = 1e-7
    h0, U0, _ = task.pair_values(P.clearance)
    kappa = -(task.pair_values(P.clearance + eps)[0] - task.pair_values(P.clearance - eps)[0])[active] / (2 * eps)
    if shape == "linear":
        np.testing.assert_allclose(h0[active], stiffness * (0.30 - c), rtol=1e-12)
        np.testing.assert_allclose(kappa, stiffness, rtol=1e-6)
    np.testing.assert_allclose(h_free[active], h0[active], rtol=1e-12)
    np.testing.assert_allclose(tau_free, g.T @ h0[active], rtol=1e-9, atol=1e-9 * np.abs(tau_free).max())
    s = between(kappa * rel_inv, "pair rates kappa rel_inv")
    capped_pairs = kappa * rel_inv > s
    assert np.any(capped_pairs) and np.any(~capped_pairs)

    h_ref, U_ref = capped_reference(shape, stiffness, 0.30, c, s / rel_inv, task.max_force)
    if shape == "linear":
        np.testing.assert_allclose(h_ref, np.minimum(1.0, s / (kappa * rel_inv)) * h0[active], rtol=1e-9)
    np.testing.assert_allclose(h_ref[~capped_pairs], h0[active][~capped_pairs], rtol=1e-9)
    capped = fresh_state(justin, q, s)
    out = np.zeros(justin.nv)
    U = task.compute(capped, out)
    np.testing.assert_allclose(task.h[active], h_ref, rtol=1e-6)
    ref = g.T @ h_ref
    np.testing.assert_allclose(out, ref, rtol=1e-6, atol=1e-6 * np.abs(ref).max())
    assert U == pytest.approx(np.sum(U_ref), rel=1e-6)
    assert U < U_free and np.linalg.norm(out) < np.linalg.norm(tau_free)


def test_repulsion_in_the_experiments_stack_is_capped_likewise(justin):
    """The SkeletonAvoidance of justin_stack, at the close configuration and v = 0: with the
    controller's own bound s = 1e4, no pair is capped (kappa rel_inv <= ~1e3); with s = 50 each
    pair's force is its free force times min(1, s / (kappa rel_inv)), kappa its stiffness."""
    ctrl = justin_stack(justin)
    task = next(t for t in ctrl.tasks if isinstance(t, SkeletonAvoidance))
    assert task.shape == "linear"
    q = close_configuration(justin)
    free = fresh_state(justin, q)
    task.torque(free)
    fa_free, active = task.fa.copy(), task.active.copy()
    P = free.pairs
    g = np.einsum("pi,pij->pj", P.normal[active], P.Ja[active] - P.Jb[active])
    rel_inv = np.einsum("pi,ij,pj->p", g, np.linalg.inv(free.M), g)
    kappa = task.stiffness
    assert np.all(kappa * rel_inv < ctrl.state.max_stiffness_rate)
    own = fresh_state(justin, q, ctrl.state.max_stiffness_rate)
    task.torque(own)
    np.testing.assert_allclose(task.fa, fa_free, rtol=1e-12, atol=1e-15)
    s = 50.0
    task.torque(fresh_state(justin, q, s))
    scale = np.minimum(1.0, s / (kappa * rel_inv))
    assert np.any(scale < 1.0)
    np.testing.assert_allclose(task.fa[active], scale[:, None] * fa_free[active], rtol=1e-6, atol=1e-12)


# --- the docs' phase-margin table -----------------------------------------------------------------


def phase_margin(a: float, w: float) -> float:
    """Degrees: pi + arg L(j W) at |L(j W)| = 1, L(s) = (a s + w^2) e^-s / s^2 (the phase taken
    continuously: -pi of the double integrator, -W of the delay, atan2(a W, w^2) of the PD)."""
    W = brentq(lambda x: np.hypot(a * x, w * w) / x**2 - 1.0, 1e-9, 100.0, xtol=1e-14)
    L = (a * 1j * W + w * w) * np.exp(-1j * W) / (1j * W) ** 2
    assert abs(abs(L) - 1.0) < 1e-9
    pm = np.arctan2(a * W, w * w) - W
    assert np.angle(L) == pytest.approx(np.angle(np.exp(1j * (pm - np.pi))), abs=1e-9)  # = pi + arg L
    return float(np.degrees(pm))


def docs_table() -> list[tuple[float, float, float]]:
    """(w, a, margin) of every cell of the table in docs/theory.md's delay section."""
    text = THEORY.read_text(encoding="utf-8")
    section = text.split("## Delay, noise and the damping bound", 1)[1].split("\n## ", 1)[0]
    lines = [ln.strip() for ln in section.splitlines()]
    start = next(i for i, ln in enumerate(lines) if ln.startswith("| w = "))
    cells = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[start:] if ln.startswith("|")]
    header, rows = cells[0], cells[2:]

    def number(x: str) -> float:
        x = x.replace("−", "-").replace(" ", "")
        m = re.fullmatch(r"(-?)π/(\d+)", x)
        return (-1 if m.group(1) else 1) * np.pi / int(m.group(2)) if m else float(x)

    a_values = [number(h.split("=", 1)[1]) for h in header[1:]]
    table = [(number(r[0]), a, number(v)) for r in rows for a, v in zip(a_values, r[1:], strict=True)]
    assert len(table) >= 12 and len(a_values) >= 3
    return table


def test_the_docs_phase_margin_table_is_recomputed():
    """Every cell of the table, parsed from docs/theory.md, within 0.1 degree of brentq's margin."""
    table = docs_table()
    wrong = [(w, round(a, 4), pm, round(phase_margin(a, w), 2)) for w, a, pm in table
             if abs(phase_margin(a, w) - pm) > 0.1]
    assert not wrong, f"(w, a, docs, computed) off by more than 0.1 degree: {wrong}"


def test_a_damper_alone_keeps_pi_2_minus_a():
    """The docs' w = 0 case: a delayed damper crosses 1 at W = a, margin pi/2 - a (45 degrees at
    a = pi/4, the sum of DAMPING_SHARE terms each at the damping bound's a = pi / (4 n))."""
    assert phase_margin(np.pi / 4, 0.0) == pytest.approx(45.0, abs=1e-6)
    each = np.pi / (4 * DAMPING_SHARE)  # one term at the damping bound
    assert phase_margin(DAMPING_SHARE * each, 0.0) == pytest.approx(45.0, abs=1e-6)
    for a in (0.2, 0.5, 1.2):
        assert phase_margin(a, 0.0) == pytest.approx(np.degrees(np.pi / 2 - a), abs=1e-6)


def test_stiffness_margin_keeps_30_degrees_near_a_0_6():
    """The docs' reading of the table: w = STIFFNESS_MARGIN = 0.4 keeps about 30 degrees with its
    damping near a = 0.6 (30.5 at 0.6, >= 29.5 over 0.55 ... 0.8)."""
    assert STIFFNESS_MARGIN == 0.4
    assert phase_margin(0.6, STIFFNESS_MARGIN) == pytest.approx(30.5, abs=0.05)
    assert min(phase_margin(a, STIFFNESS_MARGIN) for a in np.linspace(0.55, 0.75, 5)) >= 29.5


# --- loop_rates and the controller's state --------------------------------------------------------


@pytest.mark.parametrize("period,delay,lag,margin", [
    (1e-3, 0.0, 0.0, 3e-3),
    (2e-3, 5e-3, 1.0 / (2 * np.pi * 50.0), 0.0),
    (5e-4, 1e-3, 0.0, 2e-3),
])
def test_loop_rates_formula(period, delay, lag, margin):
    """pi / (4 n (T + delay + lag + margin)) with n = 2 and (0.4 / (T + lag + margin))^2, the told
    delay left out of the stiffness bound (the values written out, not via the module's constants)."""
    r, s = loop_rates(period, delay, lag, margin)
    assert r == pytest.approx(np.pi / (8.0 * (period + delay + lag + margin)), rel=1e-12)
    assert s == pytest.approx((0.4 / (period + lag + margin)) ** 2, rel=1e-12)
    assert isinstance(r, float) and isinstance(s, float)
    if delay > 0:  # the told delay lowers the damping bound only
        r0, s0 = loop_rates(period, 0.0, lag, margin)
        assert r < r0 and s == s0


def test_loop_rates_at_1_khz_with_the_default_margin():
    """1 kHz, 3 ms untold: r = pi / 0.032 = 98.17 1/s, s = 100^2 = 1e4 1/s^2."""
    assert DAMPING_SHARE == 2.0 and DELAY_MARGIN == 3e-3
    r, s = loop_rates(1e-3, 0.0, 0.0, DELAY_MARGIN)
    assert r == pytest.approx(98.17477042, rel=1e-9) and s == pytest.approx(1e4, rel=1e-12)


@pytest.mark.parametrize("kwargs,tau_d,tau_f,tau_u", [
    ({}, 0.0, 0.0, 3e-3),
    ({"delay": 2e-3}, 2e-3, 0.0, 0.0),  # told a delay: no margin by default
    ({"period": 2e-3, "velocity_cutoff": 50.0}, 0.0, 1.0 / (2 * np.pi * 50.0), 3e-3),
    ({"delay": 1e-3, "delay_margin": 1e-3}, 1e-3, 0.0, 1e-3),
    ({"delay_margin": 0.0}, 0.0, 0.0, 0.0),
], ids=["default", "told", "filter", "told+margin", "no-margin"])
def test_the_controller_state_carries_the_loop_rates(justin, kwargs, tau_d, tau_f, tau_u):
    """Controller(...).state.max_damping_rate / max_stiffness_rate (and state.loop_rates, what the
    kernels read) are the rule's values for its period, told delay, filter lag and margin."""
    ctrl = wbc.Controller(justin, [GravityCompensation(justin), JointPosture(justin)], **kwargs)
    T = kwargs.get("period", 1e-3)
    r = np.pi / (8.0 * (T + tau_d + tau_f + tau_u))
    s = (0.4 / (T + tau_f + tau_u)) ** 2
    assert ctrl.state.max_damping_rate == pytest.approx(r, rel=1e-12)
    assert ctrl.state.max_stiffness_rate == pytest.approx(s, rel=1e-12)
    np.testing.assert_allclose(ctrl.state.loop_rates, [r, s], rtol=1e-12)
