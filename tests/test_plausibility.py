"""Plausibility at the boundary of the torque mode (issue 21, "Sensor glitches and absurd values"):
an implausible sample of q, v or tau_ext is held, flagged and counted and never reaches later
ticks; an External's implausible motion is held; constructors and specs refuse absurd values with
the accepted range. Each check comes with the counter-test that it can fail (the check turned off)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from inputs import DATA, SPEC_TEXT, URDF_TEXT, write
from wbc.tasks import SkeletonAvoidance

import wbc
from wbc.control.plausibility import TAU_EXT_RATIO, V_RATIO, Plausibility
from wbc.sim.scenarios import justin_stack

OFF = Plausibility(q_margin=math.inf, v_ratio=math.inf, tau_ext_ratio=math.inf)  # the checks turned off


@pytest.fixture(scope="module")
def tasks(justin):
    return justin_stack(justin).tasks


def ticks(ctrl, samples, tau_ext=None, dt=1e-3):
    """The torques (ticks, nv) of ctrl.compute over samples [(q, v)], from a reset."""
    ctrl.reset()
    return np.array([ctrl.compute(q, v, k * dt, tau_ext if tau_ext is None or np.ndim(tau_ext) == 1
                                  else tau_ext[k]) for k, (q, v) in enumerate(samples)])


def motion(robot, n=6):
    """n plausible samples: the neutral posture moving slowly."""
    v = 0.1 * robot.speed_limit * np.linspace(-1.0, 1.0, robot.nv)
    q0 = robot.neutral()
    return [(q0 + k * 1e-3 * v, v.copy()) for k in range(n)]


def test_v_glitch_is_held_and_does_not_reach_the_next_tick(justin, tasks):
    """One sample of 1e155 rad/s on one joint: that tick uses the last plausible v, the next tick's
    torque equals the torque without the glitch; flagged and counted."""
    ctrl = wbc.Controller(justin, tasks)
    clean = motion(justin)
    ref = ticks(ctrl, clean)
    glitch = [(q, v.copy()) for q, v in clean]
    glitch[2][1][justin.joint_index("left_arm_3")] = 1e155
    tau = ticks(ctrl, glitch[:3])
    d = ctrl.diagnostics
    assert d.implausible == ("v",) and "v implausible at ['left_arm_3']" in d.fallback
    assert ctrl.implausible_count == {"q": 0, "v": 1, "tau_ext": 0}
    np.testing.assert_array_equal(ctrl.state.v, clean[1][1])  # the held sample: the last plausible one
    assert np.all(np.abs(tau[2]) <= justin.torque_limit)
    rest = [ctrl.compute(q, v, k * 1e-3) for k, (q, v) in enumerate(glitch[3:], start=3)]
    np.testing.assert_array_equal(rest, ref[3:])
    assert ctrl.diagnostics.implausible == () and ctrl.diagnostics.fallback is None
    ctrl.plausibility = OFF  # counter-test: without the check the glitch is the torque
    assert np.max(np.abs(ticks(ctrl, glitch)[2] - ref[2])) > 1.0


def test_v_glitch_with_a_told_delay_and_filter_does_not_raise(justin, tasks):
    """With a told delay the glitch raised "q must be finite" at its tick and for 333 later ticks
    (the prediction integrated it); held, the run goes on, and after the delay the torque is the
    clean run's again to 1e-9 without the filter."""
    clean = motion(justin, 12)
    glitch = [(q, v.copy()) for q, v in clean]
    glitch[4][1][justin.joint_index("left_arm_3")] = 1e155
    for cutoff in (None, 50.0):
        ctrl = wbc.Controller(justin, tasks, delay=3e-3, velocity_cutoff=cutoff)
        ref = ticks(ctrl, clean)
        tau = ticks(ctrl, glitch)
        assert np.all(np.isfinite(tau)) and ctrl.implausible_count["v"] == 1
        assert np.all(np.isfinite(ctrl._v_filtered)) if cutoff else True
        if cutoff is None:  # the prediction holds the glitch tick's torque for delay / period ticks
            np.testing.assert_allclose(tau[9:], ref[9:], atol=1e-9)
        ctrl.plausibility = OFF
        with pytest.raises(ValueError, match="q must be finite"):
            ticks(ctrl, glitch)


def test_a_1e3_glitch_costs_one_tick(justin, tasks):
    """A 1e3 rad/s sample (17 ticks of wrong torque before) changes only its own tick."""
    ctrl = wbc.Controller(justin, tasks)
    clean = motion(justin, 8)
    ref = ticks(ctrl, clean)
    glitch = [(q, v.copy()) for q, v in clean]
    glitch[2][1][12] = 1e3
    tau = ticks(ctrl, glitch)
    np.testing.assert_array_equal(tau[3:], ref[3:])


@pytest.mark.parametrize("which, value, entry", [
    ("q", 1e10, "left_arm_1"), ("q", -9.0, "left_arm_1"), ("v", 1e300, "torso_2"), ("v", -1e3, "torso_2")])
def test_implausible_q_and_v_are_held_at_the_first_tick(justin, tasks, which, value, entry):
    """At the first tick of a run nothing plausible came yet: q is held at the neutral posture, v
    at zero; only the implausible entry is held."""
    ctrl = wbc.Controller(justin, tasks)
    q, v = justin.neutral() + 0.01, np.full(justin.nv, 0.05)
    x = q if which == "q" else v
    i = justin.joint_index(entry)
    x[i] += value
    ctrl.reset()
    ctrl.compute(q, v, 0.0)
    expect = (justin.neutral() if which == "q" else np.zeros(justin.nv))[i]
    got = ctrl.state.q if which == "q" else ctrl.state.v
    assert got[i] == expect
    others = np.arange(justin.nv) != i
    np.testing.assert_array_equal(got[others], x[others])
    assert ctrl.diagnostics.implausible == (which,) and entry in ctrl.diagnostics.fallback
    assert ctrl.implausible_count[which] == 1


def test_q_within_the_margin_is_taken(justin, tasks):
    """q up to the margin beyond a limit is a real sample (a joint stop's give), not a glitch."""
    ctrl = wbc.Controller(justin, tasks)
    i = justin.joint_index("left_arm_6")
    q = justin.neutral()
    q[i] = justin.upper[i] + 1.09  # within max(1, 50 % of its range of 2.181 rad)
    ctrl.reset()
    ctrl.compute(q, np.zeros(justin.nv), 0.0)
    assert ctrl.state.q[i] == q[i] and ctrl.diagnostics.implausible == ()
    q[i] = justin.upper[i] + 1.10
    ctrl.compute(q, np.zeros(justin.nv), 1e-3)
    assert ctrl.state.q[i] == justin.upper[i] + 1.09 and ctrl.diagnostics.implausible == ("q",)


def test_tau_ext_glitch_is_held_in_qp_mode(justin, tasks):
    """tau_ext of 1e300 N m: the QP predicts with the last plausible estimate; counted."""
    ctrl = wbc.Controller(justin, tasks, mode="qp")
    samples = motion(justin, 4)
    ext = np.tile(np.linspace(-1.0, 1.0, justin.nv), (4, 1))
    ref = ticks(ctrl, samples, ext)
    bad = ext.copy()
    bad[2, 5] = 1e300
    bad[2, 6] = -(TAU_EXT_RATIO + 1.0) * justin.torque_limit[6]
    tau = ticks(ctrl, samples[:3], bad)
    assert ctrl.diagnostics.implausible == ("tau_ext",) and ctrl.implausible_count["tau_ext"] == 1
    assert "tau_ext implausible at ['left_arm_3', 'left_arm_4']" in ctrl.diagnostics.fallback
    np.testing.assert_allclose(tau[2], ticks(ctrl, samples[:3], np.array([ext[0], ext[1], ext[1]]))[2], atol=1e-9)
    assert np.all(np.isfinite(ref))
    ctrl.plausibility = OFF
    ticks(ctrl, samples[:3], bad)
    assert ctrl.diagnostics.implausible == ()


def test_a_lasting_implausible_entry_is_taken_after_max_held_ticks(justin, tasks):
    """A speed beyond the bound that lasts is no glitch (a loop gone unstable): held for
    max_held_ticks ticks in a row, then taken as measured, flagged and counted every tick."""
    ctrl = wbc.Controller(justin, tasks, plausibility=Plausibility(max_held_ticks=3))
    i = justin.joint_index("right_arm_7")
    fast = np.zeros(justin.nv)
    fast[i] = (V_RATIO + 2.0) * justin.speed_limit[i]
    ctrl.reset()
    seen = []
    for k in range(5):
        ctrl.compute(justin.neutral(), fast, k * 1e-3)
        seen.append(ctrl.state.v[i])
    assert seen == [0.0, 0.0, 0.0, fast[i], fast[i]]
    assert "for more than 3 ticks in a row: taken as measured" in ctrl.diagnostics.fallback
    assert ctrl.diagnostics.implausible == ("v",) and ctrl.implausible_count["v"] == 5
    ctrl.compute(justin.neutral(), np.zeros(justin.nv), 5e-3)  # plausible again: the run restarts
    ctrl.compute(justin.neutral(), fast, 6e-3)
    assert ctrl.state.v[i] == 0.0


def test_wrong_shapes_still_raise_naming_the_argument(justin, tasks):
    ctrl = wbc.Controller(justin, tasks)
    with pytest.raises(ValueError, match=r"v must have shape \(17,\)"):
        ctrl.compute(justin.neutral(), np.zeros(3), 0.0)
    with pytest.raises(ValueError, match=r"q must be finite"):
        ctrl.compute(np.full(justin.nq, np.nan), np.zeros(justin.nv), 0.0)
    with pytest.raises(ValueError, match=r"tau_ext must be 17 numbers"):
        ctrl.compute(justin.neutral(), np.zeros(justin.nv), 0.0, ["a"] * 17)


def test_counts_and_held_samples_restart_with_reset(justin, tasks):
    ctrl = wbc.Controller(justin, tasks)
    q = justin.neutral()
    q[0] = 1e10
    ctrl.compute(q, np.zeros(justin.nv), 0.0)
    assert ctrl.implausible_count["q"] == 1
    ctrl.reset()
    assert ctrl.implausible_count == {"q": 0, "v": 0, "tau_ext": 0}


@pytest.mark.parametrize("kwargs, match", [
    ({"q_margin": -0.1}, r"q_margin must be a single number >= 0 \(inf: no check\)"),
    ({"q_margin": math.nan}, r"q_margin must be a single number >= 0"),
    ({"q_margin_fraction": -1.0}, r"q_margin_fraction must be a single number >= 0"),
    ({"v_ratio": 0.5}, r"v_ratio must be a single number >= 1"),
    ({"v_ratio": "3"}, r"v_ratio must be a number >= 1"),
    ({"tau_ext_ratio": True}, r"tau_ext_ratio must be a number >= 1"),
    ({"tau_ext_ratio": [3.0, 3.0]}, r"tau_ext_ratio must be a single number >= 1"),
    ({"max_held_ticks": -1}, r"max_held_ticks must be an integer >= 0"),
    ({"max_held_ticks": 2.5}, r"max_held_ticks must be an integer >= 0"),
])
def test_thresholds_are_validated(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Plausibility(**kwargs)


def test_plausibility_argument_is_validated(justin, tasks):
    with pytest.raises(ValueError, match=r"plausibility must be a wbc\.control\.plausibility\.Plausibility or None"):
        wbc.Controller(justin, tasks, plausibility={"v_ratio": 3.0})


def test_thresholds_are_settable(justin, tasks):
    """A tighter v_ratio holds what the default takes."""
    v = 2.0 * justin.speed_limit
    ctrl = wbc.Controller(justin, tasks)
    ctrl.compute(justin.neutral(), v, 0.0)
    assert ctrl.diagnostics.implausible == ()
    ctrl.plausibility = Plausibility(v_ratio=1.5, v_floor=0.0)
    ctrl.compute(justin.neutral(), v, 1e-3)
    assert ctrl.diagnostics.implausible == ("v",)
    assert "beyond max(1.5x the speed limits, 0)" in ctrl.diagnostics.fallback


def test_the_floor_takes_speeds_a_tiny_limit_would_hold(justin, tasks):
    """Below v_floor a speed is plausible whatever the joint's limit (PR2's torso lift: 0.013 m/s);
    above it, 3x the limit applies as before."""
    ctrl = wbc.Controller(justin, tasks, plausibility=Plausibility(v_ratio=1.0, v_floor=1.9))
    v = np.zeros(justin.nv)
    v[0] = 1.8  # above joint 0's speed limit (1.5 rad/s): held without the floor
    assert justin.speed_limit[0] < 1.8
    ctrl.compute(justin.neutral(), v, 0.0)
    assert ctrl.diagnostics.implausible == ()
    v[0] = 1.9 + 1e-6
    ctrl.compute(justin.neutral(), v, 1e-3)
    assert ctrl.diagnostics.implausible == ("v",)


# ---------------------------------------------------------------- External motion

def test_external_moving_at_1e6_m_s_is_held():
    """Given velocities beyond max_speed, or a jump from the last accepted sample: held, counted,
    the reason kept; a capsule that really moved is accepted once the jump is plausible."""
    ext = wbc.External("hand", (1, 0, 1), (1, 0, 1.2), 0.05)
    ext.set((1, 0, 1), (1, 0, 1.2), (1e6, 0, 0), (0, 0, 0))
    assert ext.held == 1 and "faster than max_speed = 20 m/s" in ext.fallback
    np.testing.assert_array_equal(ext.velocity, 0.0)
    ext.set((1, 0, 1), (1, 0, 1.2), t=0.0)
    ext.set((1e3, 0, 1), (1e3, 0, 1.2), t=1e-3)  # 1e6 m/s from the last sample
    assert ext.held == 2 and "moved faster" in ext.fallback
    np.testing.assert_array_equal(ext.a, (1, 0, 1))
    ext.set((1.01, 0, 1), (1.01, 0, 1.2), t=2e-3)  # 5 m/s: accepted
    assert ext.held == 2 and ext.fallback is None and ext.a[0] == 1.01
    ext.set((1.5, 0, 1), (1.5, 0, 1.2), t=3e-3)   # a real move of 0.49 m: held until ...
    assert ext.held == 3
    ext.set((1.5, 0, 1), (1.5, 0, 1.2), t=0.03)   # ... 0.49 m in 28 ms is plausible
    assert ext.held == 3 and ext.a[0] == 1.5
    fast = wbc.External("ball", (1, 0, 1), (1, 0, 1), 0.05, max_speed=1e7)  # the bound is the user's
    fast.set((1, 0, 1), (1, 0, 1), (1e6, 0, 0), (1e6, 0, 0))
    assert fast.held == 0


def test_external_non_finite_sample_is_flagged():
    ext = wbc.External("hand", (1, 0, 1), (1, 0, 1.2), 0.05)
    ext.set((np.nan, 0, 1), (1, 0, 1.2), t=0.0)
    assert ext.held == 1 and "not finite" in ext.fallback


# ---------------------------------------------------------------- absurd values refused

@pytest.mark.parametrize("kwargs, match", [
    ({"radius": 1e308}, r"radius must be finite and > 0, at most 2 \(m\), got 1e\+308"),
    ({"d_start": 1e300}, r"d_start must be finite and > 0, at most 2 \(m\), got 1e\+300"),
    ({"d_start": math.inf}, r"d_start must be finite and > 0, at most 2 \(m\)"),
    ({"max_speed": 0.0}, r"max_speed must be finite and > 0"),
])
def test_external_refuses_absurd_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        wbc.External(**({"name": "e", "a": (0, 0, 0), "b": (0, 0, 1), "radius": 0.1} | kwargs))
    wbc.External("e", (0, 0, 0), (0, 0, 1), 2.0, d_start=2.0)  # the bounds themselves are accepted


def test_avoidance_refuses_d_start_1e300(justin):
    with pytest.raises(ValueError, match=r"d_start must be finite and > 0, at most 2 \(m\), got 1e\+300"):
        SkeletonAvoidance(justin, d_start=1e300)


def spec(c, old, new):
    body = SPEC_TEXT.replace(old, new, 1) if old else SPEC_TEXT + "\n" + new + "\n"
    assert old is None or old in SPEC_TEXT
    body = body.replace('urdf = "two_arm.urdf"', f'urdf = "{DATA / "two_arm.urdf"}"')
    return wbc.robots.load_spec(write(c, "robot.toml", body))


@pytest.mark.parametrize("old, new, match", [
    (None, "[[world]]\nname = \"wall\"\na = [2.0, 0.0, 0.0]\nb = [2.0, 0.0, 1.0]\nradius = 0.1\nd_start = 1e300",
     r"world\[0\] \('wall'\): d_start must be a number > 0 \(m\), at most 2, got 1e\+300"),
    (None, "[[world]]\nname = \"wall\"\na = [2.0, 0.0, 0.0]\nb = [2.0, 0.0, 1.0]\nradius = 1e308",
     r"world\[0\] \('wall'\): radius must be a number > 0 \(m\), at most 2"),
    ('name = "two_arm"', 'name = "two_arm"\nd_start = 1e300', r"d_start must be a number > 0 \(m\), at most 2"),
    (None, "[effort]\nl1 = 1e308",
     r"effort\.l1 must be a torque or force limit > 0 \(N m or N\), at most 100000, got 1e\+308"),
    ("radius = 0.1", "radius = 1e308", r"segments\[0\] \('body'\): radius must be a number > 0 \(m\), at most 2"),
    ('joints = ["r1", "r2"]', 'joints = ["r1", "l2"]',
     r"arms\['right'\]: joints \['l2'\] belong to arm 'left' too"),
    ('tcp = "l_tcp"', 'tcp = "body"', r"arms\['left'\]: tcp 'body' is on link 'body', which none of the arm's joints"),
])
def test_spec_refuses_absurd_values(row_objects, old, new, match):
    with pytest.raises(wbc.SkeletonError, match=match):
        spec(row_objects, old, new)


def test_spec_refuses_absurd_urdf_limits(row_objects):
    """A URDF speed or effort limit beyond MAX_SPEED / MAX_EFFORT, read through a spec."""
    for old, new, match in (('velocity="2"', 'velocity="1e6"', r"velocity limit 1e\+06 \(rad/s or m/s\) must be > 0, "
                             r"at most 1000"),
                            ('effort="20"', 'effort="1e306"', r"effort limit 1e\+306 \(N m or N\) must be > 0, at most "
                             r"100000")):
        urdf = write(row_objects, "two_arm.urdf", URDF_TEXT.replace(old, new, 1))
        body = SPEC_TEXT.replace('urdf = "two_arm.urdf"', f'urdf = "{urdf}"')
        with pytest.raises(wbc.SkeletonError, match=r"joint 'l1': " + match):
            wbc.robots.load_spec(write(row_objects, "robot.toml", body))


def test_robot_refuses_shared_arm_joints_and_a_tcp_on_the_root(two_arm):
    segs = list(two_arm.skeleton.segments)
    arms = {"left": {"joints": ["l1", "l2"], "tcp": "l_tcp"}, "right": {"joints": ["r1", "l1"], "tcp": "r_tcp"}}
    with pytest.raises(ValueError, match=r"arms\['right'\]: joints \['l1'\] belong to arm 'left' too"):
        wbc.Robot(two_arm.model, segs, arms=arms, neutral={"l2": 0.3, "r2": -0.3})
    root = two_arm.model.frames[1].name  # a frame on the universe (the root link)
    arms = {"left": {"joints": ["l1", "l2"], "tcp": root}}
    with pytest.raises(ValueError, match=rf"arms\['left'\]: tcp '{root}' is on link .*none of the arm's joints"):
        wbc.Robot(two_arm.model, segs, arms=arms, neutral={"l2": 0.3, "r2": -0.3})
