"""Bad inputs of the torque tasks of wbc.tasks.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest
from inputs import INF, NAN, Table, avoidance, check_row, impedance, in_place, posture, q_with
from wbc.tasks import CartesianImpedance, GravityCompensation, JointLimitAvoidance, JointPosture, SkeletonAvoidance

import wbc
from wbc.collision.repulsion import CustomShape

rows = Table()


# ---------------------------------------------------------------- tasks

def _target_callable_bad(c):
    task = impedance(c, target=lambda t: np.eye(4))
    st = wbc.State(c.justin)
    task.torque(st)


def _target_callable_nan(c):
    task = impedance(c, target=lambda t: pin.SE3(np.eye(3), np.array([NAN, 0.0, 0.0])))
    task.target_at(0.5)


def _posture_int_q_ref(c):
    task = posture(c, q_ref=np.zeros(c.justin.nq, dtype=int), joints=3)
    assert task.q_ref.dtype == float and list(task.joints) == [3]


def _impedance_gain_set(c):
    task = impedance(c)
    task.Kp = (100, 200, 300)
    task.Kr = 5
    assert np.array_equal(task.Kp, [100.0, 200.0, 300.0]) and np.array_equal(task.Kr, [5.0, 5.0, 5.0])
    assert not task.Kp.flags.writeable


def _other_robot(c, make):
    """A task built for the two-arm robot computed on Justin's state."""
    st = wbc.State(c.justin)
    make(c.two).torque(st)


rows("CartesianImpedance",
     ("robot None", lambda c: CartesianImpedance(None, "left_tcp"), ValueError, r"robot must be a wbc\.Robot"),
     ("frame unknown", lambda c: impedance(c, frame="left_hand"), ValueError, r"unknown frame 'left_hand'"),
     ("frame 5", lambda c: impedance(c, frame=5), ValueError, r"unknown frame 5"),
     ("frame None", lambda c: impedance(c, frame=None), ValueError, r"unknown frame None"),
     ("target a matrix", lambda c: impedance(c, target=np.eye(4)), ValueError, r"target must be a pinocchio\.SE3"),
     ("target a string", lambda c: impedance(c, target="home"), ValueError, r"target must be a pinocchio\.SE3"),
     ("target NaN", lambda c: impedance(c, target=pin.SE3(np.eye(3), np.array([0, NAN, 1.0]))), ValueError,
      r"target must have a finite translation \(m\) and rotation"),
     ("target rotation not orthonormal", lambda c: impedance(c, target=pin.SE3(2 * np.eye(3), np.zeros(3))), ValueError,
      r"target.rotation must be a rotation matrix"),
     ("target rotation a reflection", lambda c: impedance(c, target=pin.SE3(-np.eye(3), np.zeros(3))), ValueError,
      r"target.rotation must be a rotation matrix \(R\^T R = I within 1e-6, det R = \+1\)"),
     ("target callable returns a matrix", _target_callable_bad, ValueError,
      r"target of 'impedance_left_tcp': the callable returned ndarray"),
     ("target callable returns NaN", _target_callable_nan, ValueError,
      r"target of 'impedance_left_tcp' at t = 0\.5 must have a finite translation"),
     ("set_target 5", lambda c: impedance(c).set_target(5), ValueError, r"target must be a pinocchio\.SE3"),
     ("stiffness -1", lambda c: impedance(c, stiffness=-1.0), ValueError, r"stiffness must be finite and >= 0"),
     ("stiffness NaN", lambda c: impedance(c, stiffness=NAN), ValueError, r"stiffness must be finite"),
     ("stiffness a string", lambda c: impedance(c, stiffness="500"), ValueError, r"stiffness must be a number"),
     ("stiffness True", lambda c: impedance(c, stiffness=True), ValueError, r"stiffness must be a number"),
     ("stiffness of 2", lambda c: impedance(c, stiffness=(1.0, 2.0)),
      ValueError, r"stiffness must be a number or have"),
     ("stiffness of 4", lambda c: impedance(c, stiffness=(1.0, 2.0, 3.0, 4.0)), ValueError,
      r"stiffness must be a number or have shape \(3,\)"),
     ("stiffness 3x3", lambda c: impedance(c, stiffness=np.eye(3)), ValueError, r"stiffness must be a number or have"),
     ("stiffness of 6 and rotational", lambda c: impedance(c, stiffness=[1.0] * 6, rotational_stiffness=1.0),
      ValueError, r"stiffness has 6 values: rotational_stiffness must then be None"),
     ("rotational_stiffness -1", lambda c: impedance(c, rotational_stiffness=-1.0), ValueError,
      r"rotational_stiffness must be finite and >= 0"),
     ("rotational_stiffness of 2", lambda c: impedance(c, rotational_stiffness=(1.0, 2.0)), ValueError,
      r"rotational_stiffness must be a number or have shape"),
     ("damping_ratio -1", lambda c: impedance(c, damping_ratio=-1.0),
      ValueError, r"damping_ratio must be finite and >= 0"),
     ("damping_ratio NaN", lambda c: impedance(c, damping_ratio=NAN), ValueError, r"damping_ratio must be finite"),
     ("damping_ratio a list", lambda c: impedance(c, damping_ratio=[0.7]), ValueError,
      r"damping_ratio must be a single number"),
     ("damping_ratio True", lambda c: impedance(c, damping_ratio=True), ValueError, r"damping_ratio must be a number"),
     ("name 5", lambda c: impedance(c, name=5), ValueError, r"name must be a non-empty string"),
     ("set Kp -1", lambda c: setattr(impedance(c), "Kp", -1.0), ValueError, r"Kp must be finite and >= 0"),
     ("set Kp NaN", lambda c: setattr(impedance(c), "Kp", [NAN, 1.0, 1.0]), ValueError, r"Kp must be finite"),
     ("set Kr of 2", lambda c: setattr(impedance(c), "Kr", (1.0, 2.0)), ValueError, r"Kr must be a number or have"),
     ("set damping_ratio -1", lambda c: setattr(impedance(c), "damping_ratio", -1), ValueError,
      r"damping_ratio must be finite and >= 0"),
     ("Kp[0] = NaN in place", lambda c: in_place(impedance(c), "Kp"), ValueError, r"read-only"),
     ("Kr[0] = NaN in place", lambda c: in_place(impedance(c), "Kr"), ValueError, r"read-only"),
     ("Kp *= 2 in place", lambda c: impedance(c).Kp.__imul__(2.0), ValueError, r"read-only"),
     ("gains set from numbers and tuples", _impedance_gain_set, None, None),
     ("computed on another robot", lambda c: _other_robot(c, lambda r: CartesianImpedance(r, "l_tcp")), ValueError,
      r"task 'impedance_l_tcp' was built for robot 'two_arm' .* robot 'justin'"),
     )

rows("JointPosture",
     ("robot None", lambda c: JointPosture(None), ValueError, r"robot must be a wbc\.Robot"),
     ("q_ref short", lambda c: posture(c, q_ref=np.zeros(5)), ValueError, r"q_ref must have shape \(17,\)"),
     ("q_ref NaN", lambda c: posture(c, q_ref=np.full(17, NAN)), ValueError, r"q_ref must be finite"),
     ("q_ref inf", lambda c: posture(c, q_ref=q_with(c, 0, INF)), ValueError, r"q_ref must be finite"),
     ("q_ref strings", lambda c: posture(c, q_ref=["0"] * 17), ValueError, r"q_ref must be an array of 17 numbers"),
     ("q_ref 2-D", lambda c: posture(c, q_ref=np.zeros((17, 1))), ValueError, r"q_ref must have shape \(17,\)"),
     ("q_ref a number", lambda c: posture(c, q_ref=0.0), ValueError, r"q_ref must have shape \(17,\)"),
     ("joints unknown name", lambda c: posture(c, joints=["left_arm_1", "left_knee"]), ValueError,
      r"unknown or coupled joint 'left_knee'"),
     ("joints coupled", lambda c: posture(c, joints=["torso_4"]), ValueError, r"unknown or coupled joint 'torso_4'"),
     ("joints index 17", lambda c: posture(c, joints=[17]),
      ValueError, r"joints must be distinct joint names or indices"),
     ("joints index -1", lambda c: posture(c, joints=[-1]), ValueError, r"joints must be distinct"),
     ("joints duplicate", lambda c: posture(c, joints=[2, "torso_3"]), ValueError, r"joints must be distinct"),
     ("joints empty", lambda c: posture(c, joints=[]), ValueError, r"joints must be distinct joint names or indices"),
     ("joints bools", lambda c: posture(c, joints=[True]), ValueError, r"joints must be joint names or integer"),
     ("joints floats", lambda c: posture(c, joints=[1.5]), ValueError, r"joints must be joint names or integer"),
     ("joints a float", lambda c: posture(c, joints=1.5), ValueError, r"joints must be a list of joint names"),
     ("joints a dict", lambda c: posture(c, joints={"torso_1": 1}),
      ValueError, r"joints must be a list of joint names"),
     ("stiffness -1", lambda c: posture(c, stiffness=-1.0), ValueError, r"stiffness must be finite and >= 0"),
     ("stiffness wrong length", lambda c: posture(c, stiffness=np.ones(3)), ValueError,
      r"stiffness must be a number or have shape \(17,\)"),
     ("stiffness NaN", lambda c: posture(c, stiffness=NAN), ValueError, r"stiffness must be finite"),
     ("damping -1", lambda c: posture(c, damping=-1.0), ValueError, r"damping must be finite and >= 0"),
     ("damping wrong length", lambda c: posture(c, joints=[0, 1], damping=[1.0] * 3), ValueError,
      r"damping must be a number or have shape \(2,\)"),
     ("damping a string", lambda c: posture(c, damping="critical"), ValueError, r"damping must be a number"),
     ("name None", lambda c: posture(c, name=None), ValueError, r"name must be a non-empty string"),
     ("set q_ref NaN", lambda c: setattr(posture(c), "q_ref", np.full(17, NAN)), ValueError, r"q_ref must be finite"),
     ("set stiffness of 2", lambda c: setattr(posture(c), "stiffness", [1.0, 2.0]), ValueError, r"stiffness must be"),
     ("q_ref[0] = NaN in place", lambda c: in_place(posture(c), "q_ref"), ValueError, r"read-only"),
     ("stiffness[0] = NaN in place", lambda c: in_place(posture(c), "stiffness"), ValueError, r"read-only"),
     ("damping[0] = NaN in place", lambda c: in_place(posture(c, damping=1.0), "damping"), ValueError,
      r"read-only"),
     ("int q_ref and one index converted", _posture_int_q_ref, None, None),
     ("computed on another robot", lambda c: _other_robot(c, JointPosture), ValueError,
      r"task 'posture' was built for robot 'two_arm'"),
     )


def _custom_raises(c):
    avoidance(c, shape=(lambda x: 1.0 / 0.0, lambda x: x))


rows("SkeletonAvoidance",
     ("robot None", lambda c: SkeletonAvoidance(None), ValueError, r"robot must be a wbc\.Robot"),
     ("d_start 0", lambda c: avoidance(c, d_start=0.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start -1", lambda c: avoidance(c, d_start=-1.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start NaN", lambda c: avoidance(c, d_start=NAN), ValueError, r"d_start must be finite and > 0"),
     ("d_start a string", lambda c: avoidance(c, d_start="0.3"), ValueError, r"d_start must be a number > 0"),
     ("shape bogus", lambda c: avoidance(c, shape="no_such_shape"), ValueError, r"shape must be one of"),
     ("shape 5", lambda c: avoidance(c, shape=5), ValueError, r"shape must be one of"),
     ("shape of numbers", lambda c: avoidance(c, shape=(1.0, 2.0)), ValueError, r"shape must be one of"),
     ("shape raises", _custom_raises, ValueError, r"shape: h or potential raised ZeroDivisionError"),
     ("shape not vanishing", lambda c: avoidance(c, shape=CustomShape(lambda x: 1.0 + 0 * x, lambda x: 1.0 - x)),
      ValueError, r"shape: h and potential must vanish at c = d_start"),
     ("shape not vectorised", lambda c: avoidance(c, shape=(lambda x: 1.0, lambda x: 1.0)), ValueError,
      r"shape: h and potential must be vectorised"),
     ("stiffness 0", lambda c: avoidance(c, stiffness=0.0), ValueError, r"stiffness must be finite and > 0"),
     ("stiffness -1", lambda c: avoidance(c, stiffness=-1.0), ValueError, r"stiffness must be finite and > 0"),
     ("stiffness True", lambda c: avoidance(c, stiffness=True), ValueError, r"stiffness must be a number > 0"),
     ("damping -1", lambda c: avoidance(c, damping=-1.0), ValueError, r"damping must be finite and >= 0"),
     ("damping a string", lambda c: avoidance(c, damping="critical"), ValueError, r"damping must be a number"),
     ("damping_ratio -1", lambda c: avoidance(c, damping_ratio=-1.0), ValueError, r"damping_ratio must be finite"),
     ("d1 0", lambda c: avoidance(c, shape="exponential", d1=0.0), ValueError, r"d1 must be finite and > 0"),
     ("d1 >= d_start", lambda c: avoidance(c, d_start=0.3, d1=0.3), ValueError, r"d1 must be < d_start = 0\.3"),
     ("max_force 0", lambda c: avoidance(c, max_force=0.0), ValueError, r"max_force must be finite and > 0"),
     ("max_force inf", lambda c: avoidance(c, max_force=INF), ValueError, r"max_force must be finite and > 0"),
     ("extra_damping 0.5", lambda c: avoidance(c, extra_damping=0.5), ValueError, r"extra_damping must be >= 1"),
     ("extra_damping_band 0", lambda c: avoidance(c, extra_damping_band=0.0), ValueError,
      r"extra_damping_band must be finite and > 0"),
     ("damping_ramp 0", lambda c: avoidance(c, damping_ramp=0.0), ValueError, r"damping_ramp must be finite and > 0"),
     ("master bogus", lambda c: avoidance(c, master="middle"),
      ValueError, r"master must be one of \['left', 'right'\]"),
     ("master a list", lambda c: avoidance(c, master=["left"]), ValueError, r"master must be one of"),
     ("slaves unknown", lambda c: avoidance(c, slaves=["tail"]), ValueError, r"slaves must be arms of"),
     ("slaves a string", lambda c: avoidance(c, slaves="left"), ValueError, r"slaves must be a list of arms"),
     ("slaves include the master", lambda c: avoidance(c, master="left", slaves=["left", "right"]), ValueError,
      r"slaves must be arms of .* other than the master"),
     ("slaves twice", lambda c: avoidance(c, slaves=["left", "left"]), ValueError, r"slaves lists an arm twice"),
     ("name ''", lambda c: avoidance(c, name=""), ValueError, r"name must be a non-empty string"),
     ("set stiffness NaN", lambda c: setattr(avoidance(c), "stiffness", NAN), ValueError, r"stiffness must be finite"),
     ("set damping -1", lambda c: setattr(avoidance(c), "damping", -1), ValueError, r"damping must be finite and >= 0"),
     ("set max_force -1", lambda c: setattr(avoidance(c), "max_force", -1.0), ValueError, r"max_force must be finite"),
     ("set extra_damping NaN", lambda c: setattr(avoidance(c), "extra_damping", NAN), ValueError,
      r"extra_damping must be finite"),
     ("evaluate q short", lambda c: avoidance(c).evaluate(np.zeros(3)), ValueError, r"q must have shape \(17,\)"),
     ("computed on another robot", lambda c: _other_robot(c, SkeletonAvoidance), ValueError,
      r"task 'skeleton' was built for robot 'two_arm'"),
     )

rows("GravityCompensation",
     ("robot None", lambda c: GravityCompensation(None), ValueError, r"robot must be a wbc\.Robot"),
     ("robot a string", lambda c: GravityCompensation("justin"), ValueError, r"robot must be a wbc\.Robot"),
     ("name 5", lambda c: GravityCompensation(c.two, name=5), ValueError, r"name must be a non-empty string"),
     ("computed on another robot", lambda c: _other_robot(c, GravityCompensation), ValueError,
      r"task 'gravity' was built for robot 'two_arm'"),
     )

rows("JointLimitAvoidance",
     ("band 0", lambda c: JointLimitAvoidance(c.two, band=0.0), ValueError, r"band must be finite and > 0"),
     ("shape bogus", lambda c: JointLimitAvoidance(c.two, shape="cubic"), ValueError, r"shape must be one of"),
     ("stiffness -1", lambda c: JointLimitAvoidance(c.two, stiffness=-1.0), ValueError, r"stiffness must be finite"),
     ("max_torque wrong length", lambda c: JointLimitAvoidance(c.two, max_torque=[1.0, 2.0]), ValueError,
      r"max_torque must be a number or have shape \(4,\)"),
     ("damping_ratio NaN", lambda c: JointLimitAvoidance(c.two, damping_ratio=NAN), ValueError, r"damping_ratio must"),
     ("speed_on 1", lambda c: JointLimitAvoidance(c.two, speed_on=1.0), ValueError, r"speed_on must be in \[0, 1\)"),
     ("speed_gain -1", lambda c: JointLimitAvoidance(c.two, speed_gain=-1.0), ValueError, r"speed_gain must be"),
     ("max_torque[0] = NaN in place", lambda c: in_place(JointLimitAvoidance(c.two), "max_torque"), ValueError,
      r"read-only"),
     ("stiffness[0] = NaN in place", lambda c: in_place(JointLimitAvoidance(c.two), "stiffness"), ValueError,
      r"read-only"),
     )


def test_read_only_views_do_not_stop_the_gains_from_acting(row_objects):
    """The read-only properties are views of what the kernels read: setting a gain changes the torque."""
    c = row_objects
    st = wbc.State(c.justin)
    q = c.q.copy()
    q[0] += 0.1
    st.update(q, c.v)
    task = posture(c, stiffness=1.0, damping=0.0)
    before = task.torque(st).copy()
    task.stiffness = 3.0
    np.testing.assert_allclose(task.torque(st), 3.0 * before)
    assert re.search("read-only", JointPosture.stiffness.__doc__)


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
