"""The fault-injection harness (wbc.sim.faults) and what the controller does against each fault:
delay (told to the controller: damping bound and prediction), velocity noise (the filter), a biased
torque estimate (bounded QP work), weak drives, lost commands; and the Log's decimation."""

import numpy as np
import pytest

import wbc
from wbc.sim.faults import Faults, Sensors
from wbc.sim.report import limit_use
from wbc.sim.scenarios import HumanPush, justin_stack


def pushes():
    """Experiment 2's pushes (both hands towards the mid-plane, 100 N), 3 s long."""
    return [HumanPush(f"{arm}_tcp", target=[0.55, y, 1.12], stiffness=400.0, max_force=100.0, start=0.3,
                      duration=2.5, damping=10.0) for arm, y in (("left", -0.10), ("right", 0.10))]


def controller(robot, mode="sum", **kw):
    """justin_stack's tasks in a controller with the given options (delay, velocity_cutoff, ...)."""
    return wbc.Controller(robot, justin_stack(robot, mode).tasks, mode=mode, **kw)


def run(robot, ctrl, faults, duration=3.0):
    return wbc.Simulator(robot, ctrl, faults=faults).run(duration, disturbance=pushes(),
                                                          record=("q", "v", "tau", "clearance"))


# --- the harness itself --------------------------------------------------------------------------


def test_delay_hands_the_controller_the_old_measurement(justin):
    """With delay = 3 ticks the controller sees the plant's state of 3 ticks before (the first
    measurement during the first ticks), t included."""
    sensors = Sensors(justin, Faults(delay=0.003), 1e-3)
    assert sensors.ticks == 3
    qs = [justin.neutral() + 0.01 * k for k in range(6)]
    seen = [sensors.measure(k * 1e-3, q, np.zeros(justin.nv), np.zeros(justin.nv)) for k, q in enumerate(qs)]
    for k, (t, q, _, _) in enumerate(seen):
        j = max(k - 3, 0)
        assert t == pytest.approx(j * 1e-3)
        np.testing.assert_array_equal(q, qs[j])


def test_noise_and_bias_have_the_stated_statistics(justin):
    """q, v noise with the stated standard deviations, tau_ext = true + bias + noise; reproducible
    from the seed."""
    f = Faults(q_noise=1e-3, v_noise=0.02, tau_ext_bias=10.0, tau_ext_noise=5.0, seed=7)
    sensors = Sensors(justin, f, 1e-3)
    q0, v0, e0 = justin.neutral(), np.zeros(justin.nv), np.ones(justin.nv)
    samples = [sensors.measure(0.0, q0, v0, e0) for _ in range(4000)]
    dq = np.array([justin.difference(q0, s[1]) for s in samples])
    dv = np.array([s[2] for s in samples])
    de = np.array([s[3] for s in samples]) - e0
    assert np.std(dq) == pytest.approx(1e-3, rel=0.05)
    assert np.std(dv) == pytest.approx(0.02, rel=0.05)
    assert np.mean(de) == pytest.approx(10.0, abs=0.1) and np.std(de) == pytest.approx(5.0, rel=0.05)
    again = Sensors(justin, f, 1e-3).measure(0.0, q0, v0, e0)
    np.testing.assert_array_equal(again[2], samples[0][2])


def test_weak_drives_and_lost_commands(justin):
    """drive_limit = 0.3: the applied torque never exceeds 0.3 of the effort limits and the ticks
    where the drives clipped are counted; drop = 0.2: about a fifth of the commands are lost and the
    drives hold the last torque (the applied torque repeats)."""
    ctrl = controller(justin)
    log = wbc.Simulator(justin, ctrl, faults=Faults(drive_limit=0.3, drop=0.2, seed=2)).run(
        1.0, disturbance=pushes())
    assert np.all(np.abs(log.tau) <= 0.3 * justin.effort_limit * (1 + 1e-12))
    assert log.peaks.saturated > 0
    assert 150 < log.peaks.dropped < 250
    repeats = np.all(log.tau[1:] == log.tau[:-1], axis=1).sum()
    assert repeats >= log.peaks.dropped
    assert log.min_clearance > 0


def test_faults_are_checked():
    for kw, msg in [({"delay": -1e-3}, "Faults.delay"), ({"v_noise": float("nan")}, "Faults.v_noise"),
                    ({"drive_limit": 0.0}, r"Faults.drive_limit must be in \(0, 1\]"),
                    ({"drop": 1.0}, r"Faults.drop must be in \[0, 1\)"), ({"seed": -1}, "Faults.seed"),
                    ({"tau_ext_bias": [[1.0]]}, "Faults.tau_ext_bias")]:
        with pytest.raises(ValueError, match=msg):
            Faults(**kw)


# --- delay ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_five_ms_delay_is_held_when_the_controller_is_told(justin, mode):
    """5 ms between measurement and torque: untold, the wrists oscillate far past their speed
    limits (sum mode); told (Controller(delay=5e-3)), the controller predicts over the delay and
    bounds its damping, and the run stays within 1.2x the speed limits (measured 1.13x in sum mode:
    the damping bound of 5 ms told plus the 3 ms margin lets the pushed arm overshoot a little),
    contact free. A wrong guess (told 3 ms, 7 ms) is held too."""
    faults = Faults(delay=0.005)
    told = run(justin, controller(justin, mode, delay=0.005), faults)
    use = limit_use(told, justin)
    assert use["speed"] <= 1.2 and use["beyond"] == 0.0 and told.min_clearance > 0.1
    for guess in (0.003, 0.007):
        assert limit_use(run(justin, controller(justin, mode, delay=guess), faults), justin)["speed"] <= 1.2
    if mode == "sum":  # untold, without the oscillation watch (which saves it: test below)
        untold = run(justin, controller(justin, mode, oscillation_watch=False), faults)
        assert limit_use(untold, justin)["speed"] > 5.0


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_three_ms_the_controller_is_not_told_are_held_by_default(justin, mode):
    """The default delay_margin (3 ms) in the gain bounds holds an untold 3 ms: the hands pushed
    together at 100 N stay within 1.5x the speed limits, contact free; with delay_margin=0 (the
    gains of an exactly known loop) the sum mode's wrists go unstable (measured 140x)."""
    faults = Faults(delay=0.003)
    log = run(justin, controller(justin, mode), faults)
    assert limit_use(log, justin)["speed"] <= 1.5 and log.min_clearance > 0.1
    if mode == "sum":
        bare = run(justin, controller(justin, mode, delay_margin=0.0), faults)
        assert limit_use(bare, justin)["speed"] > 5.0


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_a_noisy_estimate_with_a_told_delay_keeps_the_robot_still(justin, mode):
    """Told 2 ms, at rest, tau_ext with 1 N m of zero-mean noise: <= 1.0x the speed limits (measured
    5.4x in sum mode and 7.6x in qp mode before the prediction low-passed tau_ext)."""
    rest = wbc.Simulator(justin, controller(justin, mode, delay=2e-3),
                         faults=Faults(delay=2e-3, tau_ext_noise=1.0, seed=1)).run(2.0, record=("v",))
    assert limit_use(rest, justin)["speed"] <= 1.0


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_a_biased_noisy_estimate_with_a_told_delay_keeps_the_speed_limits(justin, mode):
    """Told 2 ms, tau_ext with a 2 N m bias on every joint and 1 N m of noise, under the 100 N
    push: <= 1.5x the speed limits, contact free (measured 3.2x in sum mode and 31x in qp mode with
    the filters alone; the observer of the estimate's error takes the bias out)."""
    ctrl = controller(justin, mode, delay=2e-3)
    log = run(justin, ctrl, Faults(delay=2e-3, tau_ext_bias=2.0, tau_ext_noise=1.0, seed=1))
    assert limit_use(log, justin)["speed"] <= 1.5 and log.min_clearance > 0.1
    np.testing.assert_allclose(ctrl.estimate_error.value, -2.0, atol=0.5)  # the bias, observed


def test_the_estimate_error_is_the_bias_of_a_still_robot(justin):
    """EstimateError on a robot held still by gravity compensation: the residual M dv / T - (tau +
    tau_ext - h) is -bias exactly, and the low-pass reaches 1 - exp(-2 pi f_c k T) of it after k
    ticks (independently: the measured motion is zero, the applied torque is g)."""
    from wbc.control.observer import EstimateError

    st = wbc.State(justin)
    q, v = justin.neutral(), np.zeros(justin.nv)
    st.update(q, v)
    bias = np.linspace(-1.0, 2.0, justin.nv)
    obs = EstimateError(justin.nv, 1e-3, 2.0)
    obs.update(st.M, st.nle, v, None, bias)  # the first measurement: nothing to compare with
    for _ in range(100):
        est = obs.update(st.M, st.nle, v, st.g, bias)
    np.testing.assert_allclose(est, -bias * (1.0 - np.exp(-2 * np.pi * 2.0 * 100 * 1e-3)), rtol=1e-9)
    obs.reset()
    assert not obs.value.any()


def test_the_damping_bound_follows_period_and_delay(justin):
    """max_damping_rate = pi / (4 DAMPING_SHARE (period + delay + filter lag + delay_margin)) and
    max_stiffness_rate = (STIFFNESS_MARGIN / (period + filter lag + delay_margin))^2, so that the
    terms along one direction keep their phase margin in the delayed loop (docs/theory.md, "Delay")."""
    from wbc.control.loop import DAMPING_SHARE, DELAY_MARGIN, STIFFNESS_MARGIN

    tasks = justin_stack(justin).tasks
    st = wbc.Controller(justin, tasks).state
    assert st.max_damping_rate == pytest.approx(np.pi / (4 * DAMPING_SHARE * (1e-3 + DELAY_MARGIN)))
    assert st.max_stiffness_rate == pytest.approx((STIFFNESS_MARGIN / (1e-3 + DELAY_MARGIN)) ** 2)
    c = wbc.Controller(justin, tasks, period=2e-3, delay=3e-3, velocity_cutoff=50.0, delay_margin=0.0)
    lag = 1 / (2 * np.pi * 50.0)
    assert c.state.max_damping_rate == pytest.approx(np.pi / (4 * DAMPING_SHARE * (5e-3 + lag)))
    assert c.state.max_stiffness_rate == pytest.approx((STIFFNESS_MARGIN / (2e-3 + lag)) ** 2)
    with pytest.raises(ValueError, match="delay_margin"):
        wbc.Controller(justin, tasks, delay_margin=-1e-3)


def test_the_impedance_damping_is_capped_by_the_rate(justin):
    """With a rate bound r, no Cartesian axis of an impedance damps faster than r: the joint-space
    damping matrix B = -d tau / d v (finite differences) has every axis rate (J_i B^... ) at most r,
    checked as the largest eigenvalue of M^-1 B of one axis alone."""
    from wbc.tasks import CartesianImpedance

    st = wbc.State(justin)
    q = justin.neutral()
    imp = CartesianImpedance(justin, "left_tcp", stiffness=[4000.0, 0.0, 0.0], rotational_stiffness=0.0,
                             damping_ratio=1.0)
    st.track("left_tcp")

    def rate(r):
        st.max_damping_rate = r
        B = np.zeros((justin.nv, justin.nv))
        for j in range(justin.nv):
            v = np.zeros(justin.nv)
            v[j] = 1e-6
            st.update(q, v)
            B[:, j] = -imp.torque(st) / 1e-6
        st.update(q, np.zeros(justin.nv))
        return np.linalg.eigvals(np.linalg.solve(st.M, B)).real.max()

    free = rate(np.inf)
    assert free > 50.0
    assert rate(0.5 * free) == pytest.approx(0.5 * free, rel=1e-4)
    assert rate(2.0 * free) == pytest.approx(free, rel=1e-4)


# --- noise ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_velocity_noise_with_the_filter_keeps_the_torque_steady(justin, mode):
    """0.01 rad/s of velocity noise (an encoder differentiated at 1 kHz): unfiltered, the torque
    jumps by more than 4 N m per tick (p99.9); with the 50 Hz filter, p99.9 <= 5 N m and below
    half the unfiltered figure, the run contact free."""
    faults = Faults(v_noise=0.01, seed=3)
    raw = run(justin, controller(justin, mode), faults)
    filt = run(justin, controller(justin, mode, velocity_cutoff=50.0), faults)
    p_raw = np.percentile(np.abs(np.diff(raw.tau, axis=0)), 99.9)
    p_filt = np.percentile(np.abs(np.diff(filt.tau, axis=0)), 99.9)
    assert p_raw > 4.0
    assert p_filt <= 5.0 and p_filt < 0.5 * p_raw
    # 1.03x in sum mode: the filter's 3.2 ms lag and the 3 ms margin lower the damping bound
    assert filt.min_clearance > 0.1 and limit_use(filt, justin)["speed"] <= 1.1


def test_the_filter_is_a_first_order_low_pass(justin):
    """A step in v reaches 1 - exp(-2 pi f_c k T) of its height after k ticks."""
    ctrl = wbc.Controller(justin, [wbc.tasks.GravityCompensation(justin)], velocity_cutoff=20.0)
    q, v = justin.neutral(), np.zeros(justin.nv)
    ctrl.compute(q, v, 0.0)
    v[3] = 1.0
    for k in range(1, 6):
        ctrl.compute(q, v, k * 1e-3)
        assert ctrl.state.v[3] == pytest.approx(1.0 - np.exp(-2 * np.pi * 20.0 * k * 1e-3), rel=1e-12)


# --- the external-torque estimate (qp) -----------------------------------------------------------


def test_a_biased_estimate_keeps_the_qp_bounded(justin):
    """A constant 10 N m bias and 5 N m noise on tau_ext in qp mode, with the hands pushed together
    (the joint rows then need a large slack, on which ProxQP alone needs thousands of iterations):
    every solve stays within the iteration caps, none falls back or gives up a barrier, and the run
    stays contact free."""
    ctrl = controller(justin, "qp")
    infos = []

    def probe(t, state):
        infos.append(ctrl.diagnostics.qp)
        return np.zeros(justin.nv)

    log = wbc.Simulator(justin, ctrl, faults=Faults(tau_ext_bias=10.0, tau_ext_noise=5.0, seed=5)).run(
        3.0, disturbance=[*pushes(), probe], record=("clearance",))
    solved = [i for i in infos if i is not None and i.status != "unconstrained"]
    assert len(solved) > 100
    # bounded work: ProxQP's cap, then DAQP's on the problems where ProxQP stopped at it
    assert max(i.iterations for i in solved) <= ctrl.qp.solver.max_iterations + ctrl.qp.rescue.max_iterations
    assert not any(i.fallback for i in solved)  # every solve answered: no barrier lost to a fallback
    assert max(i.slack for i in solved) < 3.0  # measured 2.0 m/s^2: the biased prediction costs a little
    assert log.min_clearance > 0


# --- the log -------------------------------------------------------------------------------------


def test_the_log_keeps_chosen_fields_every_kth_tick(justin):
    """record and every: only the chosen fields are kept, one row in `every` ticks, and the peaks
    are over every tick (the same as a full log's)."""
    full = wbc.Simulator(justin, controller(justin)).run(1.0, disturbance=pushes())
    thin = wbc.Simulator(justin, controller(justin)).run(1.0, disturbance=pushes(), record=("q",), every=10)
    assert thin.q.shape == (100, justin.nq) and thin.v is None and thin.clearance is None and not thin.task_torques
    np.testing.assert_array_equal(thin.q, full.q[::10])
    np.testing.assert_array_equal(thin.t, full.t[::10])
    assert thin.min_clearance == full.min_clearance == full.clearance.min()
    np.testing.assert_array_equal(thin.peaks.speed, full.peaks.speed)
    assert thin.nbytes < 0.05 * full.nbytes
    with pytest.raises(ValueError, match="record: unknown fields"):
        wbc.Simulator(justin, controller(justin)).run(0.01, record=("q", "qq"))
    with pytest.raises(ValueError, match="every must be an integer >= 1"):
        wbc.Simulator(justin, controller(justin)).run(0.01, every=0)


def test_a_nan_estimate_in_the_prediction_is_a_recorded_fallback(justin):
    """With a told delay, a NaN tau_ext is left out of the prediction (taken as zero) and the
    diagnostics say so; the torque stays finite."""
    ctrl = controller(justin, delay=0.003)
    q, v = justin.neutral(), np.zeros(justin.nv)
    for k in range(4):
        ctrl.compute(q, v, k * 1e-3, np.zeros(justin.nv))
    tau = ctrl.compute(q, v, 4e-3, np.full(justin.nv, np.nan))
    assert np.all(np.isfinite(tau))
    assert "tau_ext not finite" in ctrl.diagnostics.fallback


def test_the_plant_moves_correctly_through_lost_commands(justin):
    """With lost commands the plant still integrates its own current state: replaying the logged
    torques through a State of our own gives the logged motion (a stale State on a lost tick would
    not)."""
    q0 = justin.neutral()
    q0[[3, 10]] += 0.4
    tasks = [wbc.tasks.GravityCompensation(justin), wbc.tasks.JointPosture(justin, stiffness=80.0)]
    ctrl = wbc.Controller(justin, tasks)
    log = wbc.Simulator(justin, ctrl, faults=Faults(drop=0.3, seed=4)).run(0.2, q0=q0, record=("q", "v", "tau"))
    assert log.peaks.dropped > 30
    st, q, v = wbc.State(justin), q0.copy(), np.zeros(justin.nv)
    for k in range(len(log.t)):
        np.testing.assert_allclose(log.q[k], q, rtol=0, atol=1e-12)
        st.update(q, v)
        v = v + 1e-3 * st.solve(log.tau[k] - st.nle)
        q = justin.integrate(q, 1e-3 * v)


# --- the oscillation watch -----------------------------------------------------------------------


def test_the_watch_finds_a_growing_fast_oscillation_and_nothing_a_task_or_noise_does():
    """OscillationWatch: a 60 Hz oscillation growing from 0.05x the speed limit with a time
    constant of 50 ms (a loop past its margin) is found before it reaches 0.5x; a steady 60 Hz
    one, a 2 Hz swing at the full speed limit, a constant acceleration of 50 v_max per second, one
    jerk (a step of acceleration of 500 v_max per second) and white noise of 0.01 rad/s are not
    (independently of the controller: sampled signals at 1 kHz)."""
    from wbc.control.oscillation import OscillationWatch

    vmax, T = np.array([2.0, 1.0]), 1e-3
    t = np.arange(2000) * T

    def first(signal):
        w = OscillationWatch(vmax, T)
        hits = [k for k, v in enumerate(signal) if w.update(np.ascontiguousarray(v)) >= 0]
        return hits[0] if hits else None

    envelope = np.minimum(0.05 * np.exp(t / 0.05), 3.0)
    growing = (envelope * np.sin(2 * np.pi * 60.0 * t))[:, None] * vmax
    k = first(growing)
    assert k is not None and envelope[k] < 0.5
    assert first(0.3 * vmax * np.sin(2 * np.pi * 60.0 * t)[:, None]) is None
    assert first(vmax * np.sin(2 * np.pi * 2.0 * t)[:, None]) is None
    assert first(np.outer(t, 50.0 * vmax)) is None
    assert first(np.outer(np.maximum(t - 0.5, 0.0), 500.0 * vmax)) is None
    assert first(0.01 * np.random.default_rng(0).standard_normal((2000, 2))) is None


def g1_hands_pushed(controller, faults):
    """G1, both TCPs pulled by a step of 28.6 N (what its drives resist, share 0.5) to 0.10 m past
    their mid-point from 0.5 s to 2.5 s; the log of 3 s."""
    import pinocchio as pin

    g1 = controller.robot
    data = g1.model.createData()
    pin.framesForwardKinematics(g1.model, data, g1.full(g1.neutral()))
    p = {a: data.oMf[g1.frame_id(g1.arms[a].tcp)].translation.copy() for a in ("left", "right")}
    mid = 0.5 * (p["left"] + p["right"])
    dist = [wbc.sim.scenarios.HumanPush(g1.arms[a].tcp, target=mid + 0.10 * (p[b] - mid) / np.linalg.norm(p[b] - mid),
                                        stiffness=400.0, max_force=28.6, start=0.5, duration=2.0, damping=10.0)
            for a, b in (("left", "right"), ("right", "left"))]
    return wbc.Simulator(g1, controller, faults=faults).run(3.0, disturbance=dist, record=("v", "clearance"))


def test_the_watch_lowers_the_gains_of_a_loop_slower_than_its_margin():
    """G1 with 3 ms nobody told, both hands pulled together by a step of force: the default margin
    alone leaves its wrists oscillating (measured 9.1x their speed limits in sum mode); the watch
    lowers the gain bounds (as for a loop 2^n times slower, said in a fallback) and the run stays
    within 2x (measured 1.6x), contact free. ``reset`` restores the bounds; with no delay the watch
    does not fire."""
    import wbc.sim.scenarios
    from wbc.control.oscillation import MAX_REDUCTIONS

    g1 = wbc.robots.load("g1")
    tasks = justin_stack(g1).tasks
    bare = g1_hands_pushed(wbc.Controller(g1, tasks, oscillation_watch=False), Faults(delay=3e-3))
    assert limit_use(bare, g1)["speed"] > 4.0
    ctrl = wbc.Controller(g1, tasks)
    log = g1_hands_pushed(ctrl, Faults(delay=3e-3))
    assert limit_use(log, g1)["speed"] <= 2.0 and log.min_clearance > 0.0
    assert 1 <= ctrl.gain_reductions <= MAX_REDUCTIONS and log.peaks.fallbacks >= ctrl.gain_reductions
    assert ctrl.state.max_damping_rate == pytest.approx(ctrl.loop_rates[0] / 2 ** ctrl.gain_reductions)
    ctrl.reset()
    assert ctrl.gain_reductions == 0 and ctrl.state.max_damping_rate == ctrl.loop_rates[0]
    g1_hands_pushed(ctrl, Faults())
    assert ctrl.gain_reductions == 0
