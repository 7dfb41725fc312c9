"""Bad inputs of wbc.robots.load and load_spec (robot.toml).

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import pytest
from inputs import (
    DATA,
    LOCK,
    MASS,
    PAIRS_LINE,
    PRIM_LOCK,
    PRIM_SPEC,
    PRIM_URDF_LINE,
    SE,
    SPEC_TEXT,
    Table,
    check_row,
    spec,
    urdf,
    write,
)
from wbc.robots import load_spec

import wbc

rows = Table()


# ---------------------------------------------------------------- wbc.robots.load, load_spec and TOML

def _spec_without_pairs(c):
    assert spec(c, PAIRS_LINE, "pairs = []").skeleton.pairs == []


def _spec_loads(c):
    r = spec(c, None, "")
    assert r.name == "two_arm" and len(r.skeleton.pairs) == 4 and r.arms["left"].tcp == "l_tcp"


rows("robots.load",
     ("unknown name", lambda c: wbc.robots.load("atlas"), ValueError, r"unknown robot 'atlas'; available robots are"),
     ("name 5", lambda c: wbc.robots.load(5), ValueError, r"unknown robot 5"),
     ("name None", lambda c: wbc.robots.load(None), ValueError, r"unknown robot None"),
     ("name empty", lambda c: wbc.robots.load(""), ValueError, r"unknown robot ''"),
     )

rows("load_spec",
     ("the fixture loads", _spec_loads, None, None),
     ("no such file", lambda c: wbc.robots.load_spec(c.tmp / "none.toml"), SE, r"none\.toml: no such spec file"),
     ("a folder", lambda c: wbc.robots.load_spec(DATA), SE, r"two_arm: no such spec file"),
     ("path 5", lambda c: wbc.robots.load_spec(5), SE, r"path must be a str or a path"),
     ("not TOML", lambda c: spec(c, text="name = \n[[["), SE, r"robot\.toml: not valid TOML"),
     ("unknown key", lambda c: spec(c, 'name = "two_arm"', 'name = "two_arm"\nradius = 1'), SE,
      r"robot\.toml: unknown keys \['radius'\]"),
     ("urdf missing", lambda c: spec(c, 'urdf = "two_arm.urdf"', ""), SE, r"robot\.toml: missing key 'urdf'"),
     ("urdf a number", lambda c: spec(c, 'urdf = "two_arm.urdf"', "urdf = 5"), SE, r"robot\.toml: urdf must be a path"),
     ("urdf no such file", lambda c: spec(c, 'urdf = "two_arm.urdf"', 'urdf = "gone.urdf"'), SE,
      r"robot\.toml: urdf 'gone\.urdf': no such file"),
     ("urdf not XML", lambda c: spec(c, urdf_path=write(c, "bad.urdf", "<robot name='x'><link")), SE,
      r"robot\.toml: urdf .*bad\.urdf.*not a readable URDF"),
     ("urdf link of mass 0", lambda c: spec(c, urdf_path=urdf(c, MASS, '<mass value="0"/>', 4)), SE,
      r"robot\.toml: link 'l_upper' \(moved by joint 'l1'\): mass 0\.0 kg"),
     ("urdf velocity 0", lambda c: spec(c, urdf_path=urdf(c, 'velocity="2"', 'velocity="0"', 4)), SE,
      r"robot\.toml: joint 'l1': velocity limit 0 \(rad/s or m/s\) must be > 0, at most 1000: .*\[speed\] table"),
     ("urdf mimic multiplier text", lambda c: spec(c, urdf_path=urdf(c, '<parent link="r_upper"/>', '<parent link='
                                                                    '"r_upper"/><mimic joint="l2" multiplier="two"/>')),
      SE, r"joint 'r2': <mimic multiplier> must be a finite number"),
     ("name a number", lambda c: spec(c, 'name = "two_arm"', "name = 3"), SE, r"robot\.toml: name must be a non-empty"),
     ("coupling not a table", lambda c: spec(c, "[coupling]\n", 'coupling = "r2"\n'), SE,
      r"robot\.toml: coupling must be a table"),
     ("coupling entry not a table", lambda c: spec(c, "[coupling]\n", "[coupling]\nr2 = 1.0\n"), SE,
      r"robot\.toml: coupling\.r2 must be a table"),
     ("coupling coefficient true", lambda c: spec(c, "[coupling]\n", "[coupling]\nr2 = { l2 = true }\n"), SE,
      r"robot\.toml: coupling\.r2 must be a table \{joint = coefficient\} of numbers"),
     ("coupling unknown joint", lambda c: spec(c, "[coupling]\n", "[coupling]\nknee = { l2 = 1.0 }\n"), SE,
      r"robot\.toml: coupling: unknown joint 'knee'"),
     ("arms without tcp", lambda c: spec(c, 'tcp = "l_tcp"\n', ""), SE,
      r"robot\.toml: arms\.left: missing keys \['tcp'\]"),
     ("arms without joints", lambda c: spec(c, 'joints = ["r1", "r2"]\n', ""), SE,
      r"robot\.toml: arms\.right: missing keys \['joints'\]"),
     ("arms unknown key", lambda c: spec(c, 'tcp = "l_tcp"\n', 'tcp = "l_tcp"\nhand = "x"\n'), SE,
      r"robot\.toml: arms\.left: .*unknown keys \['hand'\]"),
     ("arms joints a string", lambda c: spec(c, 'joints = ["l1", "l2"]', 'joints = "l1"'), SE,
      r"robot\.toml: arms\.left\.joints must be a non-empty list"),
     ("arms tcp a number", lambda c: spec(c, 'tcp = "l_tcp"', "tcp = 1"), SE,
      r"robot\.toml: arms\.left\.tcp must be a frame name"),
     ("arms unknown joint", lambda c: spec(c, 'joints = ["l1", "l2"]', 'joints = ["l1", "l3"]'), SE,
      r"robot\.toml: arms\['left'\]: unknown or coupled joint 'l3'"),
     ("arms unknown tcp", lambda c: spec(c, 'tcp = "l_tcp"', 'tcp = "l_hand"'), SE,
      r"robot\.toml: arms\['left'\]: tcp must be a frame of the model"),
     ("arms entry not a table", lambda c: spec(c, "[arms.right]\n", "[arms]\nright = 1\n[arms.x]\n"), SE,
      r"robot\.toml: arms\.right must be a table"),
     ("neutral a string", lambda c: spec(c, "l2 = 0.3", 'l2 = "0.3"'),
      SE, r"robot\.toml: neutral\.l2 must be a number"),
     ("neutral true", lambda c: spec(c, "l2 = 0.3", "l2 = true"), SE, r"robot\.toml: neutral\.l2 must be a number"),
     ("neutral outside limits", lambda c: spec(c, "l2 = 0.3", "l2 = 7.0"), SE,
      r"robot\.toml: neutral of 'l2': 7\.0 is outside the joint's limits"),
     ("neutral unknown joint", lambda c: spec(c, "l2 = 0.3", "l7 = 0.3"), SE, r"robot\.toml: neutral: 'l7' must be"),
     ("neutral not a table", lambda c: spec(c, text=SPEC_TEXT.replace("[neutral]\nl2 = 0.3\nr2 = -0.3\n", "").replace(
         'name = "two_arm"', 'name = "two_arm"\nneutral = 0.3')), SE,
      r"robot\.toml: neutral must be a table"),
     ("segments not an array", lambda c: spec(c, text=SPEC_TEXT.split("[[segments]]")[0].replace(
         'name = "two_arm"', 'name = "two_arm"\nsegments = 3')), SE,
      r"robot\.toml: segments must be an array of tables"),
     ("segment not a table", lambda c: spec(c, text=SPEC_TEXT.split("[[segments]]")[0].replace(
         'name = "two_arm"', 'name = "two_arm"\nsegments = [1]')), SE, r"robot\.toml: segments\[0\] must be a table"),
     ("segment unknown key", lambda c: spec(c, "radius = 0.1", "radius = 0.1\ncolour = 1"), SE,
      r"robot\.toml: segments\[0\] \('body'\): unknown keys \['colour'\]"),
     ("segment without radius", lambda c: spec(c, "radius = 0.1\n", ""), SE,
      r"robot\.toml: segments\[0\] \('body'\): .*missing keys \['radius'\]"),
     ("segment radius true (was a 1 m capsule)", lambda c: spec(c, "radius = 0.1", "radius = true"), SE,
      r"robot\.toml: segments\[0\] \('body'\): radius must be a number > 0"),
     ("segment radius 0", lambda c: spec(c, "radius = 0.1", "radius = 0"), SE,
      r"robot\.toml: segments\[0\] \('body'\): radius must be a number > 0"),
     ("segment radius a string", lambda c: spec(c, "radius = 0.1", 'radius = "0.1"'), SE,
      r"segments\[0\] \('body'\): radius"),
     ("segment radius nan", lambda c: spec(c, "radius = 0.1", "radius = nan"), SE,
      r"segments\[0\] \('body'\): radius must be a number > 0"),
     ("segment radius inf", lambda c: spec(c, "radius = 0.1", "radius = inf"), SE,
      r"robot\.toml: segments\[0\] \('body'\): radius must be a number > 0 \(m\), at most 2, got inf"),
     ("segment b of two numbers", lambda c: spec(c, "b = [0.0, 0.0, 0.5]", "b = [0.0, 0.5]"), SE,
      r"robot\.toml: segments\[0\] \('body'\): b must be three numbers"),
     ("segment b strings", lambda c: spec(c, "b = [0.0, 0.0, 0.5]", 'b = ["0", "0", "0.5"]'), SE,
      r"segments\[0\] \('body'\): b must be three numbers"),
     ("segment name a number", lambda c: spec(c, 'name = "body"', "name = 1"), SE,
      r"robot\.toml: segments\[0\] \(1\): name must be a non-empty string"),
     ("segment frame unknown", lambda c: spec(c, 'frame = "body"', 'frame = "torso"'), SE,
      r"robot\.toml: segment 0 \('body'\): unknown frame 'torso'"),
     ("segment allow_point 1", lambda c: spec(c, "allow_point = false", "allow_point = 1"), SE,
      r"segments\[4\] \('r_fore'\): allow_point must be true or false"),
     ("segment of zero length without allow_point", lambda c: spec(c, "b = [0.0, 0.0, 0.5]", "b = [0.0, 0.0, 0.0]"),
      SE, r"robot\.toml: segments\[0\] \('body'\): zero-length segment \(a == b\); add `allow_point = true` to the "
          r"entry for a sphere"),
     ("pairs not a list", lambda c: spec(c, PAIRS_LINE, 'pairs = "all"'), SE, r"robot\.toml: pairs must be a list"),
     ("pairs empty: no pairs, accepted", _spec_without_pairs, None, None),
     ("pairs entry of three", lambda c: spec(c, '["l_fore", "r_fore"]', '["l_fore", "r_fore", "body"]'), SE,
      r"robot\.toml: pairs\[0\] must be two segment names"),
     ("pairs unknown segment", lambda c: spec(c, '["l_fore", "r_fore"]', '["l_fore", "hand"]'), SE,
      r"robot\.toml: pair 0 \('l_fore', 'hand'\): unknown segment 'hand'"),
     ("pairs chain neighbours", lambda c: spec(c, '["l_fore", "r_fore"]', '["l_fore", "l_upper"]'), SE,
      r"robot\.toml: pair 0 \('l_fore', 'l_upper'\): chain neighbours"),
     ("exclude entry a string", lambda c: spec(c, 'exclude = [["l_fore", "r_upper"]]', 'exclude = ["l_fore"]'), SE,
      r"robot\.toml: exclude\[0\] must be two segment names"),
     ("exclude not a list", lambda c: spec(c, 'exclude = [["l_fore", "r_upper"]]', 'exclude = 1'), SE,
      r"robot\.toml: exclude must be a list"),
     ("overlapping capsules", lambda c: spec(c, "radius = 0.1", "radius = 0.4"), SE,
      r"robot\.toml: pair \('l_fore', 'body'\): the capsules overlap at the neutral posture"),
     )


# ---------------------------------------------------------------- bring your robot: URDF loading

def prim_spec(c, old: str | None = None, new: str = "", top: str = ""):
    """load_spec of a spec of the primitive URDF (its wheel locked, one segment) with old replaced by
    new and top inserted after the urdf line (a top-level key, or a table that ends at [lock])."""
    body = PRIM_SPEC
    if old is not None:
        assert old in body, old
        body = body.replace(old, new, 1)
    if top:
        body = body.replace(PRIM_URDF_LINE, PRIM_URDF_LINE + "\n" + top, 1)
    return load_spec(write(c, "robot.toml", body))


# ---------------------------------------------------------------- load_spec: urdf tables, package_dirs, lock, base,

def _prim_spec_loads(c):
    r = prim_spec(c, top='base = "planar"\nd_start = 0.12\n[effort]\ntorso_yaw = 30')
    assert r.name == "prim" and r.d_start == 0.12 and r.source.base == "planar" and r.source.lock == LOCK
    assert r.effort_limit[r.joint_index("torso_yaw")] == 30.0
    assert prim_spec(c, PRIM_LOCK, "", top='unbounded = ["wheel_joint"]').nq == 13  # the wheel as (cos, sin)


U = PRIM_URDF_LINE
rows("load_spec",
     ("primitive spec loads with the new keys", _prim_spec_loads, None, None),
     ("urdf package not installed", lambda c: prim_spec(c, U, 'urdf = { package = "no-such-pkg", path = "x.urdf" }'),
      SE, r"robot\.toml: urdf: package 'no-such-pkg' is not installed \(no share/no-such-pkg folder\)"),
     ("urdf package without path", lambda c: prim_spec(c, U, 'urdf = { package = "example-robot-data" }'), SE,
      r"robot\.toml: urdf must be a path \(a string\) or \{package = name, path = path\}, got \{'package'"),
     ("urdf package 5", lambda c: prim_spec(c, U, 'urdf = { package = 5, path = "x.urdf" }'), SE,
      r"robot\.toml: urdf must be a path \(a string\) or \{package = name, path = path\}"),
     ("urdf package with an unknown key",
      lambda c: prim_spec(c, U, 'urdf = { package = "example-robot-data", path = "x.urdf", rev = 1 }'), SE,
      r"robot\.toml: urdf must be a path \(a string\) or \{package = name, path = path\}"),
     ("urdf package file missing",
      lambda c: prim_spec(c, U, 'urdf = { package = "example-robot-data", path = "robots/none.urdf" }'), SE,
      r"robot\.toml: urdf.*(robots/none\.urdf.*: no such file|is not installed)"),
     ("urdf empty", lambda c: prim_spec(c, U, 'urdf = ""'), SE, r"robot\.toml: urdf must be a path .*got ''"),
     ("urdf a list", lambda c: prim_spec(c, U, 'urdf = ["prim.urdf"]'), SE, r"robot\.toml: urdf must be a path"),
     ("urdf a folder", lambda c: prim_spec(c, U, 'urdf = "."'), SE, r"robot\.toml: urdf '\.': no such file"),
     ("package_dirs a string", lambda c: prim_spec(c, top='package_dirs = "."'), SE,
      r"robot\.toml: package_dirs must be a list of folders, got '\.'"),
     ("package_dirs a table", lambda c: prim_spec(c, top='package_dirs = { a = "." }'), SE,
      r"robot\.toml: package_dirs must be a list of folders"),
     ("package_dirs missing folder", lambda c: prim_spec(c, top='package_dirs = ["nowhere"]'), SE,
      r"robot\.toml: package_dirs\[0\]: no such folder '.*nowhere'"),
     ("package_dirs a file", lambda c: prim_spec(c, top='package_dirs = ["prim.urdf"]'), SE,
      r"robot\.toml: package_dirs\[0\]: no such folder"),
     ("package_dirs [5]", lambda c: prim_spec(c, top="package_dirs = [5]"), SE,
      r"robot\.toml: package_dirs\[0\] must be a path \(a string\) or \{package = name, path = path\}, got 5"),
     ("package_dirs [true]", lambda c: prim_spec(c, top='package_dirs = [".", true]'), SE,
      r"robot\.toml: package_dirs\[1\] must be a path"),
     ("package_dirs package not installed",
      lambda c: prim_spec(c, top='package_dirs = [{ package = "no-such-pkg", path = "" }]'), SE,
      r"robot\.toml: package_dirs\[0\]: package 'no-such-pkg' is not installed"),
     ("lock 5", lambda c: prim_spec(c, PRIM_LOCK, "", top="lock = 5"), SE, r"robot\.toml: lock must be a table, got 5"),
     ("lock a list", lambda c: prim_spec(c, PRIM_LOCK, "", top='lock = ["wheel_joint"]'), SE,
      r"robot\.toml: lock must be a table"),
     ("lock a string value", lambda c: prim_spec(c, "wheel_joint = 0.0", 'wheel_joint = "0"'), SE,
      r"robot\.toml: lock\.wheel_joint must be a finite number \(rad or m\), got '0'"),
     ("lock true", lambda c: prim_spec(c, "wheel_joint = 0.0", "wheel_joint = true"), SE,
      r"robot\.toml: lock\.wheel_joint must be a finite number .*got True"),
     ("lock nan", lambda c: prim_spec(c, "wheel_joint = 0.0", "wheel_joint = nan"), SE,
      r"robot\.toml: lock\.wheel_joint must be a finite number .*got nan"),
     ("lock inf", lambda c: prim_spec(c, "wheel_joint = 0.0", "wheel_joint = inf"), SE,
      r"robot\.toml: lock\.wheel_joint must be a finite number"),
     ("lock an array value", lambda c: prim_spec(c, "wheel_joint = 0.0", "wheel_joint = [0.0]"), SE,
      r"robot\.toml: lock\.wheel_joint must be a finite number"),
     ("lock unknown joint", lambda c: prim_spec(c, "wheel_joint = 0.0", "knee = 0.0"), SE,
      r"robot\.toml: lock: 'knee' matches no joint of the URDF; its joints are"),
     ("lock pattern matching nothing", lambda c: prim_spec(c, "wheel_joint = 0.0", '"*knee*" = 0.0'), SE,
      r"robot\.toml: lock: '\*knee\*' matches no joint"),
     ("lock outside the limits", lambda c: prim_spec(c, "wheel_joint = 0.0", "wheel_joint = 0.0\ntorso_yaw = 2.0"),
      SE, r"robot\.toml: lock\.torso_yaw: 2\.0 is outside the joint's limits"),
     ("lock the planar base", lambda c: prim_spec(c, "wheel_joint = 0.0", "wheel_joint = 0.0\nroot_joint = 0.0",
                                                 top='base = "planar"'), SE,
      r"robot\.toml: lock: joint 'root_joint' \(JointModelPlanar\) has 3 degrees of freedom"),
     ("continuous joint neither locked nor unbounded", lambda c: prim_spec(c, PRIM_LOCK, ""), SE,
      r"robot\.toml: joint 'wheel_joint' is continuous: lock it with `lock = \{wheel_joint = 0\.0\}`, or list it in "
      r"`unbounded"),
     ("base bogus", lambda c: prim_spec(c, top='base = "floating"'), SE,
      r"robot\.toml: base must be one of \['fixed', 'planar', 'free'\] \(a mobile base is 'planar'\), got 'floating'"),
     ("base 5", lambda c: prim_spec(c, top="base = 5"), SE, r"robot\.toml: base must be one of .*got 5"),
     ("base true", lambda c: prim_spec(c, top="base = true"), SE, r"robot\.toml: base must be one of .*got True"),
     ("base an array", lambda c: prim_spec(c, top='base = ["fixed"]'), SE, r"robot\.toml: base must be one of"),
     ("unbounded a string", lambda c: prim_spec(c, PRIM_LOCK, "", top='unbounded = "wheel_joint"'), SE,
      r"robot\.toml: unbounded must be a list of continuous joint names, got 'wheel_joint'"),
     ("unbounded [5]", lambda c: prim_spec(c, PRIM_LOCK, "", top="unbounded = [5]"), SE,
      r"robot\.toml: unbounded must be a list of continuous joint names, got \[5\]"),
     ("unbounded a table", lambda c: prim_spec(c, PRIM_LOCK, "", top="unbounded = { wheel_joint = true }"), SE,
      r"robot\.toml: unbounded must be a list"),
     ("unbounded a revolute joint", lambda c: prim_spec(c, top='unbounded = ["torso_yaw"]'), SE,
      r"robot\.toml: unbounded: 'torso_yaw' is not a continuous joint of the model; they are \[\]"),
     ("unbounded unknown joint", lambda c: prim_spec(c, PRIM_LOCK, "", top='unbounded = ["wheel_joint", "knee"]'), SE,
      r"robot\.toml: unbounded: 'knee' is not a continuous joint of the model; they are \['wheel_joint'\]"),
     ("unbounded a locked joint", lambda c: prim_spec(c, top='unbounded = ["wheel_joint"]'), SE,
      r"robot\.toml: unbounded: 'wheel_joint' is not a continuous joint of the model"),
     ("effort 5", lambda c: prim_spec(c, top="effort = 5"), SE, r"robot\.toml: effort must be a table, got 5"),
     ("effort 0", lambda c: prim_spec(c, top="[effort]\ntorso_yaw = 0"), SE,
      r"robot\.toml: effort\.torso_yaw must be a torque or force limit > 0 \(N m or N\), at most 100000, got 0"),
     ("effort -1", lambda c: prim_spec(c, top="[effort]\ntorso_yaw = -1.0"), SE,
      r"robot\.toml: effort\.torso_yaw must be a torque or force limit > 0"),
     ("effort nan", lambda c: prim_spec(c, top="[effort]\ntorso_yaw = nan"), SE,
      r"robot\.toml: effort\.torso_yaw must be a torque or force limit > 0 .*got nan"),
     ("effort a string", lambda c: prim_spec(c, top='[effort]\ntorso_yaw = "10"'), SE,
      r"robot\.toml: effort\.torso_yaw must be a torque or force limit > 0 .*got '10'"),
     ("effort true", lambda c: prim_spec(c, top="[effort]\ntorso_yaw = true"), SE,
      r"robot\.toml: effort\.torso_yaw must be a torque or force limit > 0 .*got True"),
     ("effort a table", lambda c: prim_spec(c, top="[effort]\ntorso_yaw = { max = 1 }"), SE,
      r"robot\.toml: effort\.torso_yaw must be a torque or force limit"),
     ("effort unknown joint", lambda c: prim_spec(c, top="[effort]\nknee = 10.0"), SE,
      r"robot\.toml: effort: 'knee' is not a 1-DoF joint of the model"),
     ("effort a locked joint", lambda c: prim_spec(c, top="[effort]\nwheel_joint = 10.0"), SE,
      r"robot\.toml: effort: 'wheel_joint' is not a 1-DoF joint of the model"),
     ("effort a fixed joint", lambda c: prim_spec(c, top="[effort]\nleft_tcp_joint = 10.0"), SE,
      r"robot\.toml: effort: 'left_tcp_joint' is not a 1-DoF joint"),
     ("effort a pattern", lambda c: prim_spec(c, top='[effort]\n"left_*" = 10.0'), SE,
      r"robot\.toml: effort: 'left_\*' is not a 1-DoF joint"),
     ("d_start 0", lambda c: prim_spec(c, top="d_start = 0"), SE, r"robot\.toml: d_start must be a number > 0 \(m\)"),
     ("d_start -0.1", lambda c: prim_spec(c, top="d_start = -0.1"), SE, r"robot\.toml: d_start must be a number > 0"),
     ("d_start a string", lambda c: prim_spec(c, top='d_start = "0.1"'), SE,
      r"robot\.toml: d_start must be a number > 0 \(m\), at most 2, got '0\.1'"),
     ("d_start true", lambda c: prim_spec(c, top="d_start = true"), SE,
      r"robot\.toml: d_start must be a number > 0 .*got True"),
     ("d_start nan", lambda c: prim_spec(c, top="d_start = nan"), SE, r"robot\.toml: d_start must be a number > 0"),
     ("d_start inf", lambda c: prim_spec(c, top="d_start = inf"), SE,
      r"robot\.toml: d_start must be a number > 0 \(m\), at most 2, got inf"),
     ("d_start an array", lambda c: prim_spec(c, top="d_start = [0.1]"), SE,
      r"robot\.toml: d_start must be a number > 0"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
