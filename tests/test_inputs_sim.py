"""Bad inputs of wbc.Simulator, Faults, HumanPush, the experiments and the scenario builders.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import numpy as np
import pytest
from inputs import ARMS, INF, NAN, Table, check_row, robot, run, sim

import wbc
from wbc.sim.faults import Faults
from wbc.sim.scenarios import (
    HumanPush,
    arm_push,
    arm_stack,
    experiment1,
    experiment2,
    justin_stack,
    master_slave,
    resistible_force,
)

rows = Table()


# ---------------------------------------------------------------- Simulator, run, Faults

def _disturbance_nan(c):
    run(c, disturbance=lambda t, st: np.full(4, NAN))


rows("Simulator",
     ("dt 0", lambda c: sim(c, dt=0.0), ValueError, r"dt must be finite and > 0"),
     ("dt -1e-3", lambda c: sim(c, dt=-1e-3), ValueError, r"dt must be finite and > 0"),
     ("dt NaN", lambda c: sim(c, dt=NAN), ValueError, r"dt must be finite and > 0"),
     ("dt a string", lambda c: sim(c, dt="1e-3"), ValueError, r"dt must be a number > 0"),
     ("dt True", lambda c: sim(c, dt=True), ValueError, r"dt must be a number > 0"),
     ("faults 5", lambda c: sim(c, faults=5), ValueError, r"faults must be a wbc\.sim\.faults\.Faults or None"),
     ("faults a dict", lambda c: sim(c, faults={"delay": 0.01}), ValueError, r"faults must be a wbc\.sim\.faults"),
     ("controller None", lambda c: wbc.Simulator(c.two, None), ValueError, r"controller"),
     ("controller of another robot", lambda c: wbc.Simulator(c.justin, c.two_ctrl), ValueError, r"robot"),
     )

rows("Simulator.run",
     ("duration 0", lambda c: run(c, 0.0), ValueError, r"duration must be finite and > 0"),
     ("duration -1", lambda c: run(c, -1.0), ValueError, r"duration must be finite and > 0"),
     ("duration NaN", lambda c: run(c, NAN), ValueError, r"duration must be finite and > 0"),
     ("duration inf", lambda c: run(c, INF), ValueError, r"duration must be finite and > 0"),
     ("duration a string", lambda c: run(c, "1"), ValueError, r"duration must be a number > 0"),
     ("q0 short", lambda c: run(c, q0=np.zeros(3)), ValueError, r"q0 must have shape \(4,\)"),
     ("q0 NaN", lambda c: run(c, q0=np.full(4, NAN)), ValueError, r"q0 must be finite"),
     ("q0 strings", lambda c: run(c, q0=["0"] * 4), ValueError, r"q0 must be an array of 4 numbers"),
     ("v0 long", lambda c: run(c, v0=np.zeros(5)), ValueError, r"v0 must have shape \(4,\)"),
     ("v0 inf", lambda c: run(c, v0=np.full(4, INF)), ValueError, r"v0 must be finite"),
     ("disturbance 5", lambda c: run(c, disturbance=5), ValueError, r"disturbance"),
     ("disturbance list with a number", lambda c: run(c, disturbance=[lambda t, s: np.zeros(4), 5]), ValueError,
      r"disturbance\[1\] must be callable"),
     ("disturbance returns 3 values", lambda c: run(c, disturbance=lambda t, st: np.zeros(3)), ValueError,
      r"disturbance"),
     ("disturbance returns NaN", _disturbance_nan, ValueError, r"disturbance"),
     ("record unknown field", lambda c: run(c, record=["q", "accel"]),
      ValueError, r"record: unknown fields \['accel'\]"),
     ("record a bogus string", lambda c: run(c, record="everything"), ValueError, r"record: unknown fields"),
     ("record 5", lambda c: run(c, record=5), ValueError, r"record"),
     ("every 0", lambda c: run(c, every=0), ValueError, r"every must be an integer >= 1"),
     ("every 1.5", lambda c: run(c, every=1.5), ValueError, r"every must be an integer >= 1"),
     ("every True", lambda c: run(c, every=True), ValueError, r"every must be an integer >= 1"),
     ("every -1", lambda c: run(c, every=-1), ValueError, r"every must be an integer >= 1"),
     ("tau_ext_bias of the wrong length", lambda c: run(c, sim_kw={"faults": Faults(tau_ext_bias=(1.0, 2.0))}),
      ValueError, r"Faults\.tau_ext_bias must be a number or \(4,\) N m"),
     )

rows("Faults",
     ("delay -1", lambda c: Faults(delay=-1.0), ValueError, r"Faults\.delay must be finite and >= 0"),
     ("delay NaN", lambda c: Faults(delay=NAN), ValueError, r"Faults\.delay must be finite"),
     ("delay a string", lambda c: Faults(delay="0.01"), ValueError, r"Faults\.delay must be a number"),
     ("delay True", lambda c: Faults(delay=True), ValueError, r"Faults\.delay must be a number"),
     ("q_noise -1", lambda c: Faults(q_noise=-1.0), ValueError, r"Faults\.q_noise must be finite and >= 0"),
     ("q_noise of two", lambda c: Faults(q_noise=[0.1, 0.2]), ValueError, r"Faults\.q_noise must be a single number"),
     ("v_noise inf", lambda c: Faults(v_noise=INF), ValueError, r"Faults\.v_noise must be finite"),
     ("tau_ext_noise -1", lambda c: Faults(tau_ext_noise=-1.0), ValueError, r"Faults\.tau_ext_noise must be finite"),
     ("tau_ext_bias a string", lambda c: Faults(tau_ext_bias="x"), ValueError, r"Faults\.tau_ext_bias must be"),
     ("tau_ext_bias NaN", lambda c: Faults(tau_ext_bias=NAN), ValueError, r"Faults\.tau_ext_bias must be finite"),
     ("tau_ext_bias 2-D", lambda c: Faults(tau_ext_bias=[[1.0]]), ValueError, r"Faults\.tau_ext_bias must be finite"),
     ("drive_limit 0", lambda c: Faults(drive_limit=0.0), ValueError, r"Faults\.drive_limit must be in \(0, 1\]"),
     ("drive_limit 1.5", lambda c: Faults(drive_limit=1.5), ValueError, r"Faults\.drive_limit must be in \(0, 1\]"),
     ("drop 1", lambda c: Faults(drop=1.0), ValueError, r"Faults\.drop must be in \[0, 1\)"),
     ("drop -0.1", lambda c: Faults(drop=-0.1), ValueError, r"Faults\.drop must be finite and >= 0"),
     ("seed -1", lambda c: Faults(seed=-1), ValueError, r"Faults\.seed must be an integer >= 0"),
     ("seed 1.5", lambda c: Faults(seed=1.5), ValueError, r"Faults\.seed must be an integer >= 0"),
     ("seed True", lambda c: Faults(seed=True), ValueError, r"Faults\.seed must be an integer >= 0"),
     )


# ---------------------------------------------------------------- HumanPush and the experiments

def push(**kw):
    return HumanPush(kw.pop("frame", "l_tcp"), kw.pop("target", (0.3, 0.0, 1.0)), **kw)


rows("HumanPush",
     ("frame 5", lambda c: push(frame=5), ValueError, r"frame must be a non-empty string"),
     ("frame unknown: named at the first tick",
      lambda c: run(c, disturbance=push(frame="hand", start=1.0)), ValueError,
      r"frame 'hand' of 'push_hand' is not a frame of robot 'two_arm'"),
     ("target of two", lambda c: push(target=(1.0, 2.0)), ValueError, r"target \(m\) must be 3 finite numbers"),
     ("target NaN", lambda c: push(target=(NAN, 0.0, 0.0)), ValueError, r"target \(m\) must be 3 finite numbers"),
     ("target a string", lambda c: push(target="abc"), ValueError, r"target \(m\) must be 3 finite numbers"),
     ("stiffness 0", lambda c: push(stiffness=0.0), ValueError, r"stiffness must be finite and > 0"),
     ("max_force -1", lambda c: push(max_force=-1.0), ValueError, r"max_force must be finite and > 0"),
     ("start -1", lambda c: push(start=-1.0), ValueError, r"start must be finite and >= 0"),
     ("duration 0", lambda c: push(duration=0.0), ValueError, r"duration must be finite and > 0"),
     ("damping NaN", lambda c: push(damping=NAN), ValueError, r"damping must be finite and >= 0"),
     ("ramp -0.1", lambda c: push(ramp=-0.1), ValueError, r"ramp must be finite and >= 0"),
     ("name 5", lambda c: push(name=5), ValueError, r"name must be a non-empty string"),
     )

rows("experiments",
     ("experiment1 mode bogus", lambda c: experiment1("lqr"), ValueError, r"mode must be one of"),
     ("experiment1 duration 0", lambda c: experiment1(duration=0.0), ValueError, r"duration must be finite and > 0"),
     ("experiment1 robot 5", lambda c: experiment1(duration=0.01, robot=5), ValueError, r"robot must be a wbc\.Robot"),
     ("experiment1 faults 5", lambda c: experiment1(duration=0.01, robot=c.justin, faults=5), ValueError,
      r"faults must be a wbc\.sim\.faults\.Faults"),
     ("experiment2 duration NaN", lambda c: experiment2(duration=NAN), ValueError, r"duration must be finite"),
     ("experiment2 robot without left/right arms",
      lambda c: experiment2(duration=0.01, robot=robot(c, arms={"one": ARMS["left"]})), ValueError,
      r"robot: the experiments need arms 'left' and 'right'"),
     ("master_slave master bogus", lambda c: master_slave("middle", robot=c.justin), ValueError,
      r"master must be one of \('left', 'right'\)"),
     ("master_slave duration -1", lambda c: master_slave(duration=-1.0), ValueError, r"duration must be finite"),
     ("justin_stack tcp_stiffness of one", lambda c: justin_stack(c.justin, tcp_stiffness=(400.0,)), ValueError,
      r"tcp_stiffness must be two stiffnesses"),
     ("justin_stack avoidance 5", lambda c: justin_stack(c.justin, avoidance=5), ValueError,
      r"avoidance must be a dict"),
     ("justin_stack mode bogus", lambda c: justin_stack(c.justin, mode="lqr"), ValueError, r"mode must be one of"),
     )


# ---------------------------------------------------------------- arm_stack, arm_push, resistible_force, preview_html

rows("arm_stack",
     ("robot None", lambda c: arm_stack(None), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("mode bogus", lambda c: arm_stack(c.two, "lqr"), ValueError, r"mode must be one of \('sum', 'qp'\), got 'lqr'"),
     ("mode None", lambda c: arm_stack(c.two, None), ValueError, r"mode must be one of"),
     ("d_start 0", lambda c: arm_stack(c.two, d_start=0.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start -1", lambda c: arm_stack(c.two, d_start=-1.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start NaN", lambda c: arm_stack(c.two, d_start=NAN), ValueError, r"d_start must be finite and > 0"),
     ("d_start a string", lambda c: arm_stack(c.two, d_start="0.3"), ValueError, r"d_start must be a number > 0"),
     ("d_start True", lambda c: arm_stack(c.two, d_start=True), ValueError, r"d_start must be a number > 0"),
     ("tcp_stiffness a list", lambda c: arm_stack(c.two, tcp_stiffness=[400.0, 400.0]), ValueError,
      r"tcp_stiffness must be a dict \{arm: stiffness N/m\} or None, got \[400\.0, 400\.0\]"),
     ("tcp_stiffness a number", lambda c: arm_stack(c.two, tcp_stiffness=400.0), ValueError,
      r"tcp_stiffness must be a dict"),
     ("tcp_stiffness unknown arm", lambda c: arm_stack(c.two, tcp_stiffness={"middle": 400.0}), ValueError,
      r"tcp_stiffness: unknown arms \['middle'\]; robot 'two_arm' has \['left', 'right'\]"),
     ("tcp_stiffness -1", lambda c: arm_stack(c.two, tcp_stiffness={"left": -1.0}), ValueError, r"tcp_stiffness"),
     ("tcp_stiffness NaN", lambda c: arm_stack(c.two, tcp_stiffness={"left": NAN}), ValueError, r"tcp_stiffness"),
     ("tcp_stiffness a string", lambda c: arm_stack(c.two, tcp_stiffness={"left": "400"}), ValueError,
      r"tcp_stiffness"),
     ("avoidance a list", lambda c: arm_stack(c.two, avoidance=[("stiffness", 1.0)]), ValueError,
      r"avoidance must be a dict of SkeletonAvoidance arguments or None"),
     ("avoidance stiffness -1", lambda c: arm_stack(c.two, avoidance={"stiffness": -1.0}), ValueError,
      r"stiffness must be finite and > 0"),
     ("avoidance master unknown", lambda c: arm_stack(c.two, avoidance={"master": "middle"}), ValueError,
      r"master must be one of \['left', 'right'\]"),
     ("avoidance unknown argument", lambda c: arm_stack(c.two, avoidance={"stifness": 100.0}), ValueError,
      r"avoidance.*'stifness'"),
     ("avoidance d_start", lambda c: arm_stack(c.two, avoidance={"d_start": 0.2}), ValueError, r"avoidance.*d_start"),
     ("master_levels a string", lambda c: arm_stack(c.two, master_levels="no"), ValueError,
      r"master_levels must be True or False"),
     )


def _arm_push_progress(c):
    arm_push(c.two, duration=1.3, progress="no")


rows("arm_push",
     ("robot None", lambda c: arm_push(None), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("robot without arms", lambda c: arm_push(robot(c, arms={}), duration=2.0), ValueError,
      r"robot 'two_arm' has no arms; arm_push drags an arm's TCP"),
     ("mode bogus", lambda c: arm_push(c.two, "lqr"), ValueError, r"mode must be one of \('sum', 'qp'\)"),
     ("duration 0", lambda c: arm_push(c.two, duration=0.0), ValueError, r"duration must be finite and > 0, got 0\.0"),
     ("duration -1", lambda c: arm_push(c.two, duration=-1.0), ValueError, r"duration must be finite and > 0"),
     ("duration NaN", lambda c: arm_push(c.two, duration=NAN), ValueError, r"duration must be finite and > 0"),
     ("duration inf", lambda c: arm_push(c.two, duration=INF), ValueError, r"duration must be finite and > 0"),
     ("duration a string", lambda c: arm_push(c.two, duration="7"), ValueError, r"duration must be a number > 0"),
     ("duration True", lambda c: arm_push(c.two, duration=True), ValueError, r"duration must be a number > 0"),
     ("duration 1.0 (too short for the two pushes)", lambda c: arm_push(c.two, duration=1.0), ValueError,
      r"duration .*got 1\.0\b"),
     ("max_force 0", lambda c: arm_push(c.two, duration=2.0, max_force=0.0), ValueError,
      r"max_force must be finite and > 0"),
     ("max_force -1", lambda c: arm_push(c.two, duration=2.0, max_force=-1.0), ValueError,
      r"max_force must be finite and > 0"),
     ("max_force NaN", lambda c: arm_push(c.two, duration=2.0, max_force=NAN), ValueError,
      r"max_force must be finite and > 0"),
     ("max_force inf", lambda c: arm_push(c.two, duration=2.0, max_force=INF), ValueError,
      r"max_force must be finite and > 0"),
     ("max_force a string", lambda c: arm_push(c.two, duration=2.0, max_force="40"), ValueError,
      r"max_force must be a number > 0"),
     ("max_force True", lambda c: arm_push(c.two, duration=2.0, max_force=True), ValueError,
      r"max_force must be a number > 0"),
     ("faults 5", lambda c: arm_push(c.two, duration=2.0, faults=5), ValueError,
      r"faults must be a wbc\.sim\.faults\.Faults or None, got 5"),
     ("faults a dict", lambda c: arm_push(c.two, duration=2.0, faults={"delay": 0.01}), ValueError,
      r"faults must be a wbc\.sim\.faults\.Faults"),
     ("engine bogus", lambda c: arm_push(c.two, duration=2.0, engine="bullet"), ValueError,
      r"engine must be one of \('own', 'mujoco'\), got 'bullet'"),
     ("engine None", lambda c: arm_push(c.two, duration=2.0, engine=None), ValueError, r"engine must be one of"),
     ("engine 5", lambda c: arm_push(c.two, duration=2.0, engine=5), ValueError, r"engine must be one of"),
     ("progress a string", _arm_push_progress, ValueError, r"progress must be"),
     )

rows("resistible_force",
     ("robot None", lambda c: resistible_force(None, "left", c.two.neutral()), ValueError,
      r"robot must be a wbc\.Robot"),
     ("arm unknown", lambda c: resistible_force(c.two, "middle", c.two.neutral()), ValueError,
      r"arm must be one of .*'left', 'right'"),
     ("arm 5", lambda c: resistible_force(c.two, 5, c.two.neutral()), ValueError, r"arm must be one of"),
     ("q short", lambda c: resistible_force(c.two, "left", np.zeros(3)), ValueError, r"q must have shape \(4,\)"),
     ("q NaN", lambda c: resistible_force(c.two, "left", np.full(4, NAN)), ValueError, r"q must be finite"),
     ("q strings", lambda c: resistible_force(c.two, "left", ["0"] * 4), ValueError, r"q must be an array of 4"),
     ("q None", lambda c: resistible_force(c.two, "left", None), ValueError, r"q must have shape \(4,\)"),
     ("share 0", lambda c: resistible_force(c.two, "left", c.two.neutral(), 0.0), ValueError,
      r"share must be in \(0, 1\]"),
     ("share -0.5", lambda c: resistible_force(c.two, "left", c.two.neutral(), -0.5), ValueError,
      r"share must be in \(0, 1\]"),
     ("share 1.5 (over the torque limit)", lambda c: resistible_force(c.two, "left", c.two.neutral(), 1.5), ValueError,
      r"share must be in \(0, 1\]"),
     ("share NaN", lambda c: resistible_force(c.two, "left", c.two.neutral(), NAN), ValueError, r"share must be"),
     ("share a string", lambda c: resistible_force(c.two, "left", c.two.neutral(), "0.5"), ValueError,
      r"share must be"),
     ("share True", lambda c: resistible_force(c.two, "left", c.two.neutral(), True), ValueError, r"share must be"),
     ("cap 0", lambda c: resistible_force(c.two, "left", c.two.neutral(), 0.5, 0.0), ValueError,
      r"cap must be finite and > 0"),
     ("cap -1", lambda c: resistible_force(c.two, "left", c.two.neutral(), 0.5, -1.0), ValueError,
      r"cap must be finite and > 0"),
     ("cap NaN", lambda c: resistible_force(c.two, "left", c.two.neutral(), 0.5, NAN), ValueError,
      r"cap must be finite and > 0"),
     ("cap a string", lambda c: resistible_force(c.two, "left", c.two.neutral(), 0.5, "50"), ValueError,
      r"cap must be a number"),
     ("cap True", lambda c: resistible_force(c.two, "left", c.two.neutral(), 0.5, True), ValueError,
      r"cap must be a number"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
