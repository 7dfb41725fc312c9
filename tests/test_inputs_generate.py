"""Bad inputs of wbc.model.generate: skeletons from a URDF.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import pytest
from inputs import DATA, INF, NAN, TINY_URDF, Table, check_row, write

import wbc
from wbc.model.generate import arm_chain, detect_arms, enclosure, skeleton_from_urdf

rows = Table()


# ---------------------------------------------------------------- bring your robot: URDF loading
TINY_ARM = {"joints": ["shoulder", "elbow", "wrist"], "tcp": "tcp"}


# ---------------------------------------------------------------- wbc.model.generate

def skel(c, **kw):
    """skeleton_from_urdf of the tiny one-arm URDF, 20 samples, with arguments changed."""
    return skeleton_from_urdf(kw.pop("urdf", c.tiny_urdf), **({"samples": 20} | kw))


rows("skeleton_from_urdf",
     ("urdf 5", lambda c: skel(c, urdf=5), ValueError, r"urdf must be a path to a URDF file, got 5"),
     ("urdf 5 (wbc.skeleton_from_urdf)", lambda c: wbc.skeleton_from_urdf(5), ValueError,
      r"urdf must be a path to a URDF file, got 5"),
     ("urdf None", lambda c: skel(c, urdf=None), ValueError, r"urdf must be a path to a URDF file, got None"),
     ("urdf missing", lambda c: skel(c, urdf=c.tmp / "none.urdf"), ValueError, r"urdf: no such file"),
     ("urdf not XML", lambda c: skel(c, urdf=write(c, "bad.urdf", "<robot name='x'><link")), ValueError,
      r"urdf '.*bad\.urdf': not a readable URDF \(XML\) file"),
     ("urdf without shapes", lambda c: skel(c, urdf=DATA / "two_arm.urdf"), ValueError,
      r"urdf '.*two_arm\.urdf': no link has a collision or visual shape to fit capsules to"),
     ("package_dirs a string", lambda c: skel(c, package_dirs=str(c.tmp)), ValueError,
      r"package_dirs must be a list of folders"),
     ("package_dirs a missing folder", lambda c: skel(c, package_dirs=[c.tmp / "nowhere"]), ValueError,
      r"package_dirs: no such folder"),
     ("lock a list", lambda c: skel(c, lock=["wrist"]), ValueError, r"lock must be a mapping"),
     ("lock unknown joint", lambda c: skel(c, lock={"knee": 0.0}), ValueError,
      r"lock: 'knee' matches no joint of the URDF; its joints are \['shoulder', 'elbow', 'wrist'\]"),
     ("lock NaN", lambda c: skel(c, lock={"wrist": NAN}), ValueError, r"lock\.wrist must be a finite number"),
     ("lock a string", lambda c: skel(c, lock={"wrist": "0"}), ValueError, r"lock\.wrist must be a finite number"),
     ("lock outside the limits", lambda c: skel(c, lock={"wrist": 3.0}), ValueError,
      r"lock\.wrist: 3\.0 is outside the joint's limits \[-2\.0, 2\.0\]"),
     ("base bogus", lambda c: skel(c, base="floating"), ValueError,
      r"base must be one of \['fixed', 'planar', 'free'\]"),
     ("base None", lambda c: skel(c, base=None), ValueError, r"base must be one of"),
     ("d_start 0", lambda c: skel(c, d_start=0.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start -0.1", lambda c: skel(c, d_start=-0.1), ValueError, r"d_start must be finite and > 0"),
     ("d_start NaN", lambda c: skel(c, d_start=NAN), ValueError, r"d_start must be finite and > 0"),
     ("d_start a string", lambda c: skel(c, d_start="0.1"), ValueError, r"d_start must be a number > 0"),
     ("d_start True", lambda c: skel(c, d_start=True), ValueError, r"d_start must be a number > 0"),
     ("samples 0", lambda c: skel(c, samples=0), ValueError, r"samples must be an integer >= 1, got 0"),
     ("samples 1.5", lambda c: skel(c, samples=1.5), ValueError, r"samples must be an integer >= 1"),
     ("samples '20'", lambda c: skel(c, samples="20"), ValueError, r"samples must be an integer >= 1"),
     ("samples True", lambda c: skel(c, samples=True), ValueError, r"samples must be an integer >= 1"),
     ("merge_below -1", lambda c: skel(c, merge_below=-1.0), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below NaN", lambda c: skel(c, merge_below=NAN), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below a string", lambda c: skel(c, merge_below="0.03"), ValueError, r"merge_below must be a number"),
     ("split_above 0", lambda c: skel(c, split_above=0.0), ValueError, r"split_above must be finite and > 0"),
     ("split_above a string", lambda c: skel(c, split_above="2.5"), ValueError, r"split_above must be a number > 0"),
     ("split_above True", lambda c: skel(c, split_above=True), ValueError, r"split_above must be a number > 0"),
     # checked after the fitting (~0.1 s each on the tiny URDF)
     ("seed -1", lambda c: skel(c, seed=-1), ValueError, r"seed must be an integer >= 0, got -1"),
     ("seed a string", lambda c: skel(c, seed="0"), ValueError, r"seed must be an integer >= 0"),
     ("arms a list", lambda c: skel(c, arms=["arm"]), ValueError, r"arms must be a mapping"),
     ("arms entry a list", lambda c: skel(c, arms={"arm": ["shoulder", "elbow"]}), ValueError,
      r"arms\['arm'\] must be a mapping"),
     ("arms unknown joint", lambda c: skel(c, arms={"arm": TINY_ARM | {"joints": ["shoulder", "knee"]}}), ValueError,
      r"arms\['arm'\]: unknown or coupled joint 'knee'"),
     ("arms unknown tcp", lambda c: skel(c, arms={"arm": TINY_ARM | {"tcp": "hand_tip"}}), ValueError,
      r"arms\['arm'\]: tcp must be a frame of the model, got 'hand_tip'"),
     ("arms name 5", lambda c: skel(c, arms={5: TINY_ARM}), ValueError, r"arms: keys must be names"),
     ("targets a list", lambda c: skel(c, targets=[0.3, 0.0, 1.0]), ValueError, r"targets must be a mapping"),
     ("targets unknown frame", lambda c: skel(c, targets={"hand_tip": (0.3, 0.0, 0.5)}), ValueError,
      r"targets: unknown frames \['hand_tip'\]"),
     ("targets NaN", lambda c: skel(c, targets={"tcp": (NAN, 0.0, 0.5)}), ValueError,
      r"targets\['tcp'\] \(m\) must be 3 finite numbers"),
     ("targets of two", lambda c: skel(c, targets={"tcp": (0.3, 0.0)}), ValueError,
      r"targets\['tcp'\] \(m\) must be 3 finite numbers"),
     ("margin -0.01", lambda c: skel(c, margin=-0.01), ValueError, r"margin must be finite and >= 0"),
     ("margin a string", lambda c: skel(c, margin="0.02"), ValueError, r"margin must be a number"),
     ("name 5", lambda c: skel(c, name=5), ValueError, r"name must be a non-empty string, got 5"),
     ("name empty", lambda c: skel(c, name=""), ValueError, r"name must be a non-empty string, got ''"),
     ("allow_no_pairs 1", lambda c: skel(c, allow_no_pairs=1), ValueError, r"allow_no_pairs must be True or False"),
     ("no pair left (the arm's links have no shape)", lambda c: skel(c), ValueError,
      r"the skeleton has no pair to check: 2 segments .* pass allow_no_pairs=True \(--allow-no-pairs\)"),
     ("a capsule of 23 m", lambda c: skel(c, urdf=write(c, "big.urdf", TINY_URDF.replace(
         '<cylinder radius="0.05" length="0.4"/>', '<box size="30 30 30"/>'))), ValueError,
      r"segment 'base' .*capsule radius 23\.2 m is outside the accepted range \[0, 10\] m"),
     ("a mesh scaled by 1e30", lambda c: skel(c, urdf=write(c, "scaled.urdf", TINY_URDF.replace(
         '<cylinder radius="0.05" length="0.4"/>', '<mesh filename="cube.stl" scale="1e30 1e30 1e30"/>'))),
      ValueError, r"link 'base': its collision mesh 'cube\.stl' has scale '1e30 1e30 1e30'; a scale is 3 numbers whose "
                  r"magnitudes are in \[1e-06, 1000\]"),
     )

rows("detect_arms",
     ("model None", lambda c: detect_arms(None), ValueError, r"model must be a pinocchio\.Model"),
     ("model a wbc.Robot", lambda c: detect_arms(c.prim), ValueError, r"model must be a pinocchio\.Model"),
     )

rows("arm_chain",
     ("model None", lambda c: arm_chain(None, "left_tcp"), ValueError, r"model must be a pinocchio\.Model"),
     ("frame unknown", lambda c: arm_chain(c.prim.model, "hand_tip"), ValueError, r"unknown frame 'hand_tip'"),
     ("frame 5", lambda c: arm_chain(c.prim.model, 5), ValueError, r"unknown frame 5"),
     )

rows("enclosure",
     ("robot None", lambda c: enclosure(None), ValueError, r"robot must be a wbc\.Robot"),
     ("configurations -1", lambda c: enclosure(c.prim, -1), ValueError, r"configurations must be an integer >= 0"),
     ("configurations 1.5", lambda c: enclosure(c.prim, 1.5), ValueError, r"configurations must be an integer >= 0"),
     ("configurations '4'", lambda c: enclosure(c.prim, "4"), ValueError, r"configurations must be an integer >= 0"),
     ("configurations True", lambda c: enclosure(c.prim, True), ValueError, r"configurations must be an integer"),
     ("seed -1", lambda c: enclosure(c.prim, 1, -1), ValueError, r"seed must be an integer >= 0"),
     ("seed 1.5", lambda c: enclosure(c.prim, 1, 1.5), ValueError, r"seed must be an integer >= 0"),
     ("seed a string", lambda c: enclosure(c.prim, 1, "0"), ValueError, r"seed must be an integer >= 0"),
     ("seed True", lambda c: enclosure(c.prim, 1, True), ValueError, r"seed must be an integer >= 0"),
     ("tol -1", lambda c: enclosure(c.prim, 1, 0, -1.0), ValueError, r"tol must be finite and >= 0"),
     ("tol NaN", lambda c: enclosure(c.prim, 1, 0, NAN), ValueError, r"tol must be finite and >= 0"),
     ("tol inf", lambda c: enclosure(c.prim, 1, 0, INF), ValueError, r"tol must be finite and >= 0"),
     ("tol a string", lambda c: enclosure(c.prim, 1, 0, "1e-6"), ValueError, r"tol must be a number"),
     ("tol True", lambda c: enclosure(c.prim, 1, 0, True), ValueError, r"tol must be a number"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
