"""Bad inputs of wbc.Robot, Segment, Skeleton and State (and a Robot from a URDF source).

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from inputs import (
    ARMS,
    DATA,
    INF,
    L1_JOINT,
    L2_LIMIT,
    LOCK,
    MASS,
    NAN,
    SE,
    Table,
    check_row,
    inertial,
    robot,
    seg,
    urdf,
    urdf_robot,
    with_seg,
)
from wbc.tasks import GravityCompensation, JointPosture, SkeletonAvoidance

import wbc
from wbc.model.skeleton import Pair, build_skeleton
from wbc.model.urdf import UrdfSource, load_urdf, source_of

rows = Table()


# ---------------------------------------------------------------- Robot(...) and Segment

def _overlap_excluded(c):
    """Overlapping capsules are accepted once their pairs are excluded."""
    r = robot(c, [*c.segs[:4], seg(4, radius=0.3)], exclude=[("l_fore", "r_fore"), ("r_fore", "body"),
                                                             ("l_upper", "r_fore")])
    assert r.nv == 4 and all("r_fore" not in (p.a, p.b) for p in r.skeleton.pairs)


def _zero_pairs_end_to_end(c):
    """A skeleton without pairs is accepted and works in both modes and in the Simulator."""
    r = robot(c, pairs=[])
    assert r.skeleton.pairs == []
    for mode in ("sum", "qp"):
        ctrl = wbc.Controller(r, [GravityCompensation(r), SkeletonAvoidance(r, 0.2), JointPosture(r)], mode=mode)
        log = wbc.Simulator(r, ctrl).run(0.003)
        assert np.all(np.isfinite(log.tau)) and log.min_clearance == np.inf
    one = wbc.Robot(c.two.model, c.segs[:1])  # one segment: no pair at all
    assert len(one.skeleton.pairs) == 0 and wbc.State(one).min_pair == -1


def _merged_massless_link(c):
    """Fixed links with zero mass are merged into their parents: accepted."""
    model, _, _ = load_urdf(urdf(c, '<link name="l_tcp"/>', '<link name="l_tcp"><inertial><mass value="0"/>'
                                 '<inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>'))
    assert robot(c, model=model).nv == 4


def _no_limit_is_inf(c):
    """A continuous joint without <limit> gets pinocchio's inf: no speed or torque limit, accepted."""
    model, _, _ = load_urdf(urdf(c, L1_JOINT, L1_JOINT.split("\n    <limit")[0].replace("revolute", "continuous")))
    r = robot(c, model=model, neutral={"l2": 0.3})
    assert r.nq == 5 and np.isfinite(r.torque_limit).sum() == 3


rows("Robot",
     ("model None", lambda c: wbc.Robot(None, c.segs), ValueError, r"model must be a pinocchio\.Model"),
     ("model a string", lambda c: wbc.Robot("two_arm", c.segs), ValueError, r"model must be a pinocchio\.Model"),
     ("model without joints", lambda c: wbc.Robot(pin.Model(), c.segs), ValueError, r"model: has no moving joints"),
     ("name 5", lambda c: robot(c, name=5), ValueError, r"name must be a non-empty string"),
     ("name empty", lambda c: robot(c, name=""), ValueError, r"name must be a non-empty string"),
     ("urdf_path missing", lambda c: robot(c, urdf_path="/nowhere.urdf"), ValueError, r"urdf_path: no such file"),
     ("urdf_path 5", lambda c: robot(c, urdf_path=5), ValueError, r"urdf_path: no such file"),
     # segments
     ("segments empty", lambda c: robot(c, []), SE, r"skeleton has no segments"),
     ("segments 5", lambda c: robot(c, 5), SE, r"segments must be a list of wbc\.Segment"),
     ("segments one Segment", lambda c: robot(c, seg(0)), SE, r"segments must be a list of wbc\.Segment"),
     ("segment a tuple", lambda c: robot(c, [("body", "body", (0, 0, 0), (0, 0, 1), 0.1)]), SE,
      r"segments\[0\] must be a wbc\.Segment"),
     ("segment frame unknown", lambda c: with_seg(c, 1, frame="nowhere"), SE,
      r"segment 1 \('l_upper'\): unknown frame 'nowhere'"),
     ("segment frame 5", lambda c: with_seg(c, 1, frame=5), SE, r"segment 1 \('l_upper'\): unknown frame 5"),
     ("segment name empty", lambda c: with_seg(c, 1, name=""), SE, r"segment 1: name must be a non-empty string"),
     ("segment name 5", lambda c: with_seg(c, 1, name=5), SE, r"segment 1: name must be a non-empty string"),
     ("segment name duplicate", lambda c: with_seg(c, 1, name="body"), SE,
      r"segment 1 \('body'\): duplicate segment name"),
     ("segment a of two", lambda c: with_seg(c, 2, a=(0, 0)), SE, r"segment 2 \('l_fore'\) endpoint a: expected three"),
     ("segment a a string", lambda c: with_seg(c, 2, a="abc"), SE, r"segment 2 \('l_fore'\) endpoint a"),
     ("segment a NaN", lambda c: with_seg(c, 2, a=(NAN, 0, 0)), SE, r"segment 2 \('l_fore'\) endpoint a"),
     ("segment a inf", lambda c: with_seg(c, 2, a=(0, INF, 0)), SE, r"segment 2 \('l_fore'\) endpoint a"),
     ("segment a bools", lambda c: with_seg(c, 2, a=(True, False, False)), SE, r"segment 2 \('l_fore'\) endpoint a"),
     ("segment b None", lambda c: with_seg(c, 2, b=None), SE, r"segment 2 \('l_fore'\) endpoint b"),
     ("segment b strings", lambda c: with_seg(c, 2, b=("0", "0", "1")), SE, r"segment 2 \('l_fore'\) endpoint b"),
     ("segment b 2-D", lambda c: with_seg(c, 2, b=[[0, 0, 0.3]]), SE, r"segment 2 \('l_fore'\) endpoint b"),
     ("segment radius 0", lambda c: with_seg(c, 3, radius=0.0), SE, r"segment 3 \('r_upper'\): radius must be > 0"),
     ("segment radius -0.1", lambda c: with_seg(c, 3, radius=-0.1), SE, r"segment 3 \('r_upper'\): radius"),
     ("segment radius NaN", lambda c: with_seg(c, 3, radius=NAN), SE, r"segment 3 \('r_upper'\): radius"),
     ("segment radius inf", lambda c: with_seg(c, 3, radius=INF), SE, r"segment 3 \('r_upper'\): radius"),
     ("segment radius True", lambda c: with_seg(c, 3, radius=True),
      SE, r"segment 3 \('r_upper'\): radius .*not a bool"),
     ("segment radius '0.1'", lambda c: with_seg(c, 3, radius="0.1"), SE, r"segment 3 \('r_upper'\): radius"),
     ("segment radius None", lambda c: with_seg(c, 3, radius=None), SE, r"segment 3 \('r_upper'\): radius"),
     ("segment radius array", lambda c: with_seg(c, 3, radius=np.array([0.1])), SE, r"segment 3 \('r_upper'\): radius"),
     ("segment allow_point 'yes'", lambda c: with_seg(c, 4, allow_point="yes"), SE,
      r"segment 4 \('r_fore'\): allow_point must be True or False"),
     ("segment zero length", lambda c: with_seg(c, 4, b=(0, 0, 0)), SE, r"segment 4 \('r_fore'\): zero-length segment"),
     # pairs and exclude
     ("pair unknown segment", lambda c: robot(c, pairs=[("l_fore", "ghost")]), SE,
      r"pair 0 \('l_fore', 'ghost'\): unknown segment 'ghost'"),
     ("pair with itself", lambda c: robot(c, pairs=[("l_fore", "l_fore")]), SE,
      r"pair 0 \('l_fore', 'l_fore'\): a segment cannot be paired with itself"),
     ("pair listed twice", lambda c: robot(c, pairs=[("l_fore", "r_fore"), ("r_fore", "l_fore")]), SE,
      r"pairs: the same pair is listed twice"),
     ("pair of parent and child", lambda c: robot(c, pairs=[("l_fore", "r_fore"), ("l_upper", "l_fore")]), SE,
      r"pair 1 \('l_upper', 'l_fore'\): chain neighbours"),
     ("pair of chest and upper arm (Justin)",
      lambda c: wbc.Robot(c.justin.model, c.justin.skeleton.segments, pairs=[Pair("left_hand", "right_hand"),
                                                                            Pair("chest", "left_upper")]), SE,
      r"pair 1 \('chest', 'left_upper'\): chain neighbours \(on a body and its parent body\)"),
     ("pair on one body", lambda c: robot(c, [*c.segs, seg(2, name="l_fore2", a=(0, 0.0, 0.1))],
                                          pairs=[("l_fore", "l_fore2")]), SE,
      r"pair 0 \('l_fore', 'l_fore2'\): chain neighbours \(on the same body\)"),
     ("pair of three names", lambda c: robot(c, pairs=[("l_fore", "r_fore", "body")]), SE,
      r"pair 0: expected a Pair or two segment names"),
     ("pair a string", lambda c: robot(c, pairs=["l_fore"]), SE, r"pair 0: expected a Pair or two segment names"),
     ("pair of numbers", lambda c: robot(c, pairs=[(1, 2)]), SE, r"pair 0: segment names must be strings"),
     ("pairs a string", lambda c: robot(c, pairs="l_fore"), SE, r"pairs must be a list of pairs"),
     ("pairs 5", lambda c: robot(c, pairs=5), SE, r"pairs must be a list of pairs"),
     ("exclude unknown segment", lambda c: robot(c, exclude=[("l_fore", "x")]), SE,
      r"excluded pair \('l_fore', 'x'\): unknown segment 'x'"),
     ("exclude 5", lambda c: robot(c, exclude=5), SE, r"exclude must be a list of pairs"),
     ("exclude one name", lambda c: robot(c, exclude=[("l_fore",)]), SE, r"excluded pair: expected a Pair"),
     ("capsules overlap at neutral", lambda c: with_seg(c, 4, radius=0.3), SE,
      r"pair \('body', 'r_fore'\): the capsules overlap at the neutral posture \(clearance -0\.009 m\).*exclude"),
     ("capsules overlap at a given neutral",
      lambda c: robot(c, neutral={"l1": 1.5708, "l2": -1.5, "r1": -1.5708, "r2": -1.5}), SE,
      r"pair \('l_fore', 'r_fore'\): the capsules overlap .*exclude=\[\('l_fore', 'r_fore'\)\]"),
     ("overlapping pair excluded: accepted", _overlap_excluded, None, None),
     ("zero pairs: works end to end", _zero_pairs_end_to_end, None, None),
     # coupling
     ("coupling unknown joint", lambda c: robot(c, coupling={"knee": {"l1": 1.0}}), ValueError,
      r"coupling: unknown joint 'knee'"),
     ("coupling term unknown", lambda c: robot(c, coupling={"r2": {"elbow": 1.0}}, neutral={"l2": 0.3}), ValueError,
      r"coupling of 'r2': 'elbow' must be an independent 1-DoF joint"),
     ("coupling term coupled", lambda c: robot(c, coupling={"r2": {"l2": 1.0}, "l2": {"l1": 1.0}}, neutral={}),
      ValueError, r"coupling of 'r2': 'l2' must be an independent"),
     ("coupling coefficient 'x'", lambda c: robot(c, coupling={"r2": {"l2": "x"}}, neutral={}), ValueError,
      r"coupling of 'r2': coefficient of 'l2' must be a finite number"),
     ("coupling coefficient NaN", lambda c: robot(c, coupling={"r2": {"l2": NAN}}, neutral={}), ValueError,
      r"coupling of 'r2': coefficient of 'l2'"),
     ("coupling coefficient True", lambda c: robot(c, coupling={"r2": {"l2": True}}, neutral={}), ValueError,
      r"coupling of 'r2': coefficient of 'l2'"),
     ("coupling a list", lambda c: robot(c, coupling=[("r2", "l2")]), ValueError, r"coupling must be a mapping"),
     ("coupling terms a number", lambda c: robot(c, coupling={"r2": 1.0}, neutral={}), ValueError,
      r"coupling of 'r2' must be a mapping"),
     ("coupling key 5", lambda c: robot(c, coupling={5: {"l2": 1.0}}), ValueError, r"coupling: keys must be names"),
     ("coupling_offset not coupled", lambda c: robot(c, coupling_offset={"l2": 0.1}), ValueError,
      r"coupling_offset: 'l2' is not a coupled joint"),
     ("coupling_offset NaN", lambda c: robot(c, coupling={"r2": {"l2": 1.0}}, coupling_offset={"r2": NAN}, neutral={}),
      ValueError, r"coupling_offset of 'r2' must be a finite number"),
     ("coupling_offset a string",
      lambda c: robot(c, coupling={"r2": {"l2": 1.0}}, coupling_offset={"r2": "0.1"}, neutral={}), ValueError,
      r"coupling_offset of 'r2'"),
     # arms
     ("arms entry without tcp", lambda c: robot(c, arms={"left": {"joints": ["l1"]}}), ValueError,
      r"arms\['left'\]: missing keys \['tcp'\]"),
     ("arms entry without joints", lambda c: robot(c, arms={"left": {"tcp": "l_tcp"}}), ValueError,
      r"arms\['left'\]: missing keys \['joints'\]"),
     ("arms entry with unknown key", lambda c: robot(c, arms={"left": {"joints": ["l1"], "tcp": "l_tcp", "tpc": 1}}),
      ValueError, r"arms\['left'\]: .*unknown keys \['tpc'\]"),
     ("arms unknown joint", lambda c: robot(c, arms={"left": {"joints": ["l1", "l9"], "tcp": "l_tcp"}}), ValueError,
      r"arms\['left'\]: unknown or coupled joint 'l9'"),
     ("arms coupled joint", lambda c: robot(c, coupling={"r2": {"l2": 1.0}}, neutral={},
                                            arms={"right": {"joints": ["r1", "r2"], "tcp": "r_tcp"}}),
      ValueError, r"arms\['right'\]: unknown or coupled joint 'r2'"),
     ("arms joints a string", lambda c: robot(c, arms={"left": {"joints": "l1", "tcp": "l_tcp"}}), ValueError,
      r"arms\['left'\]: joints must be a non-empty list of joint names"),
     ("arms joints empty", lambda c: robot(c, arms={"left": {"joints": [], "tcp": "l_tcp"}}), ValueError,
      r"arms\['left'\]: joints must be a non-empty list"),
     ("arms joints numbers", lambda c: robot(c, arms={"left": {"joints": [0, 1], "tcp": "l_tcp"}}), ValueError,
      r"arms\['left'\]: joints must be a non-empty list of joint names"),
     ("arms joint twice", lambda c: robot(c, arms={"left": {"joints": ["l1", "l1"], "tcp": "l_tcp"}}), ValueError,
      r"arms\['left'\]: joints lists a joint twice"),
     ("arms tcp unknown", lambda c: robot(c, arms={"left": {"joints": ["l1"], "tcp": "l_hand"}}), ValueError,
      r"arms\['left'\]: tcp must be a frame of the model, got 'l_hand'"),
     ("arms tcp 5", lambda c: robot(c, arms={"left": {"joints": ["l1"], "tcp": 5}}), ValueError,
      r"arms\['left'\]: tcp must be a frame"),
     ("arms entry a list", lambda c: robot(c, arms={"left": ["l1", "l2"]}),
      ValueError, r"arms\['left'\] must be a mapping"),
     ("arms a list", lambda c: robot(c, arms=["left"]), ValueError, r"arms must be a mapping"),
     ("arms name 5", lambda c: robot(c, arms={5: ARMS["left"]}), ValueError, r"arms: keys must be names"),
     # neutral
     ("neutral unknown joint", lambda c: robot(c, neutral={"l9": 0.1}), ValueError,
      r"neutral: 'l9' must be an independent 1-DoF joint"),
     ("neutral coupled joint", lambda c: robot(c, coupling={"r2": {"l2": 1.0}}, neutral={"r2": 0.1},
                                               arms={"left": ARMS["left"]}), ValueError,
      r"neutral: 'r2' must be an independent 1-DoF joint"),
     ("neutral above the limit", lambda c: robot(c, neutral={"l2": 3.0}), ValueError,
      r"neutral of 'l2': 3\.0 is outside the joint's limits \[-2\.5, 2\.5\]"),
     ("neutral below the limit", lambda c: robot(c, neutral={"r1": -2.6}),
      ValueError, r"neutral of 'r1': -2\.6 is outside"),
     ("neutral NaN", lambda c: robot(c, neutral={"l2": NAN}), ValueError, r"neutral of 'l2' must be a finite number"),
     ("neutral a string", lambda c: robot(c, neutral={"l2": "0.3"}), ValueError, r"neutral of 'l2' must be a finite"),
     ("neutral True", lambda c: robot(c, neutral={"l2": True}), ValueError, r"neutral of 'l2' must be a finite"),
     ("neutral a list", lambda c: robot(c, neutral=[0.1, 0.2]), ValueError, r"neutral must be a mapping"),
     # the model's dynamics and limits (URDF fixtures)
     ("link of mass 0",
      lambda c: urdf_robot(c, inertial("l_fore") + '<mass value="1"/>', inertial("l_fore") + '<mass value="0"/>'),
      ValueError,
      r"link 'l_fore' \(moved by joint 'l2'\): mass 0\.0 kg must be > 0"),
     ("link without inertial", lambda c: urdf_robot(c, inertial("r_fore") + MASS + '</inertial>\n  </link>',
                                                    '<link name="r_fore"/>'),
      ValueError, r"link 'r_fore' \(moved by joint 'r2'\): mass 0\.0 kg must be > 0"),
     ("inertia not positive semi-definite",
      lambda c: urdf_robot(c, MASS, MASS.replace('ixx="0.008"', 'ixx="-0.5"')), ValueError,
      r"link 'l_upper' \(moved by joint 'l1'\): rotational inertia .* is not positive semi-definite"),
     ("mass matrix singular (point mass on the axis)",
      lambda c: urdf_robot(c, inertial("r_fore") + MASS, '<link name="r_fore">\n    <inertial><origin xyz="0 0 0"/>'
                           '<mass value="1"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'),
      ValueError, r"mass matrix at the neutral posture is not positive definite .* along joint 'r2'"),
     ("velocity limit 0", lambda c: urdf_robot(c, L2_LIMIT, L2_LIMIT.replace('velocity="2"', 'velocity="0"')),
      ValueError, r"joint 'l2': velocity limit \[0\.0\] .* must be > 0: give the joint's real limit"),
     ("effort limit 0", lambda c: urdf_robot(c, L2_LIMIT, L2_LIMIT.replace('effort="20"', 'effort="0"')),
      ValueError, r"joint 'l2': effort limit \[0\.0\] .* must be > 0"),
     ("velocity limit negative", lambda c: urdf_robot(c, L2_LIMIT, L2_LIMIT.replace('velocity="2"', 'velocity="-1"')),
      ValueError, r"joint 'l2': velocity limit \[-1\.0\]"),
     ("position limits reversed", lambda c: urdf_robot(c, L2_LIMIT, L2_LIMIT.replace('upper="2.5"', 'upper="-3"')),
      ValueError, r"joint 'l2': position limits must be finite with lower < upper"),
     ("massless fixed link merged: accepted", _merged_massless_link, None, None),
     ("joint without limit: inf, accepted", _no_limit_is_inf, None, None),
     )


# ---------------------------------------------------------------- Robot methods, Skeleton, State

def _read_only_q(c):
    q = c.justin.neutral()
    q.flags.writeable = False
    out = c.justin.check_configuration(q)
    assert out.flags.writeable and out is not q


rows("Robot methods",
     ("joint_index 5", lambda c: c.two.joint_index(5), ValueError, r"unknown or coupled joint 5"),
     ("joint_index a list", lambda c: c.two.joint_index(["l1"]), ValueError, r"unknown or coupled joint \['l1'\]"),
     ("joint_dofs unknown", lambda c: c.two.joint_dofs("knee"), ValueError, r"unknown or coupled joint 'knee'"),
     ("frame_id 5", lambda c: c.two.frame_id(5), ValueError, r"unknown frame 5"),
     ("frame_id unknown", lambda c: c.two.frame_id("hand"), ValueError, r"unknown frame 'hand'"),
     ("check_configuration strings", lambda c: c.two.check_configuration(["0"] * 4), ValueError,
      r"q must be an array of 4 numbers"),
     ("check_configuration bools", lambda c: c.two.check_configuration([True] * 4), ValueError,
      r"q must be an array of 4 numbers"),
     ("check_velocity ragged", lambda c: c.two.check_velocity([[0.0], [0.0, 1.0]]), ValueError, r"v must be an array"),
     ("check_velocity NaN", lambda c: c.two.check_velocity([0, 0, NAN, 0]), ValueError, r"v must be finite"),
     ("random_configuration rng 5", lambda c: c.two.random_configuration(5), ValueError,
      r"rng must be a numpy\.random\.Generator"),
     ("read-only q converted", _read_only_q, None, None),
     )

rows("Skeleton",
     ("index unknown", lambda c: c.two.skeleton.index("ghost"), SE, r"unknown segment 'ghost'"),
     ("build_skeleton segments 5", lambda c: build_skeleton(c.two.model, 5), SE, r"segments must be a list"),
     ("build_skeleton pair neighbours", lambda c: build_skeleton(c.two.model, c.segs, pairs=[("r_fore", "r_upper")]),
      SE, r"pair 0 \('r_fore', 'r_upper'\): chain neighbours"),
     ("build_skeleton exclude a Pair", lambda c: build_skeleton(c.two.model, c.segs, exclude=Pair("body", "l_fore")),
      SE, r"exclude must be a list of pairs"),
     )

rows("State",
     ("backend bogus", lambda c: wbc.State(c.two, "bogus"), ValueError, r"backend must be one of"),
     ("update q short", lambda c: wbc.State(c.two).update(np.zeros(3), np.zeros(4)), ValueError,
      r"q must have shape \(4,\)"),
     ("update v NaN", lambda c: wbc.State(c.two).update(np.zeros(4), np.full(4, NAN)), ValueError, r"v must be finite"),
     ("max_damping_rate 0", lambda c: setattr(wbc.State(c.two), "max_damping_rate", 0.0), ValueError,
      r"max_damping_rate must be > 0"),
     ("robot None", lambda c: wbc.State(None), ValueError, r"robot"),
     )


# ---------------------------------------------------------------- wbc.Robot(source, d_start), robot.geometry

rows("Robot",
     ("source a string", lambda c: robot(c, source="two_arm.urdf"), ValueError,
      r"source must be a wbc\.model\.urdf\.UrdfSource or None, got 'two_arm\.urdf'"),
     ("source a Path", lambda c: robot(c, source=DATA / "two_arm.urdf"), ValueError,
      r"source must be a wbc\.model\.urdf\.UrdfSource or None"),
     ("source a dict", lambda c: robot(c, source={"path": DATA / "two_arm.urdf"}), ValueError,
      r"source must be a wbc\.model\.urdf\.UrdfSource"),
     ("source.path missing", lambda c: robot(c, source=UrdfSource(c.tmp / "none.urdf")), ValueError,
      r"source(\.path)?: no such file"),
     ("source.base bogus", lambda c: robot(c, source=UrdfSource(DATA / "two_arm.urdf", base="floating")), ValueError,
      r"source\.base must be one of"),
     ("source of another URDF than the model's", lambda c: robot(c, source=source_of(c.prim_urdf, lock=LOCK)),
      ValueError, r"source"),
     ("source and a different urdf_path",
      lambda c: robot(c, source=source_of(DATA / "two_arm.urdf"), urdf_path=c.prim_urdf), ValueError, r"urdf_path"),
     ("d_start 0", lambda c: robot(c, d_start=0.0), ValueError, r"d_start must be > 0 \(m\) or None, got 0\.0"),
     ("d_start -0.1", lambda c: robot(c, d_start=-0.1), ValueError, r"d_start must be > 0 \(m\) or None"),
     ("d_start NaN", lambda c: robot(c, d_start=NAN), ValueError, r"d_start must be a finite number, got nan"),
     ("d_start inf", lambda c: robot(c, d_start=INF), ValueError, r"d_start must be a finite number, got inf"),
     ("d_start a string", lambda c: robot(c, d_start="0.1"), ValueError, r"d_start must be a finite number"),
     ("d_start True", lambda c: robot(c, d_start=True), ValueError, r"d_start must be a finite number, got True"),
     ("d_start a list", lambda c: robot(c, d_start=[0.1]), ValueError, r"d_start must be a finite number"),
     )

rows("Robot.geometry",
     ("kind bogus", lambda c: c.prim.geometry("inertial"), ValueError,
      r"kind must be 'visual' or 'collision', got 'inertial'"),
     ("kind None", lambda c: c.prim.geometry(None), ValueError, r"kind must be 'visual' or 'collision', got None"),
     ("kind 5", lambda c: c.prim.geometry(5), ValueError, r"kind must be 'visual' or 'collision', got 5"),
     ("kind a list", lambda c: c.prim.geometry(["visual"]), ValueError, r"kind must be 'visual' or 'collision'"),
     ("kind 'Visual'", lambda c: c.prim.geometry("Visual"), ValueError, r"kind must be 'visual' or 'collision'"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
