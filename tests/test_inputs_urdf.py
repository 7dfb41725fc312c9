"""Bad inputs of wbc.model.urdf: URDF sources, loading, locking and geometry.

Every bad input named; the rows' rules and helpers: tests/inputs.py."""

from __future__ import annotations

import numpy as np
import pytest
from inputs import INF, LOCK, NAN, Table, check_row, write

import wbc
from wbc.model.urdf import example_robot_data, expand_lock, load_urdf, source_of
from wbc.model.urdf import geometry as urdf_geometry

rows = Table()


# ---------------------------------------------------------------- bring your robot: URDF loading

def tiago(c):
    """Tiago from example-robot-data (its meshes are package:// URIs), loaded on first use."""
    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    if not hasattr(c, "tiago"):
        c.tiago = wbc.robots.load("tiago")
    return c.tiago


def _source_of_converts(c):
    src = source_of(str(c.prim_urdf), [str(c.tmp)], LOCK, "planar")
    assert src.path == c.prim_urdf.resolve() and src.package_dirs[0] == c.tmp.resolve() and src.base == "planar"
    assert src.lock == LOCK and src.lock is not LOCK


def _expand_lock_globs(c):
    out = expand_lock(c.prim_full, {"left_*": 0.1, "wheel_joint": 1})
    assert len(out) == 6 and out["left_elbow"] == 0.1 and out["wheel_joint"] == 1.0


def _expand_lock_numpy(c):
    out = expand_lock(c.prim_full, {"wheel_joint": np.float32(0.5), "torso_yaw": np.int64(1)})
    assert out == {"wheel_joint": 0.5, "torso_yaw": 1.0} and all(type(v) is float for v in out.values())


rows("source_of",
     ("urdf 5", lambda c: source_of(5), ValueError, r"urdf must be a path to a URDF file, got 5"),
     ("urdf None", lambda c: source_of(None), ValueError, r"urdf must be a path to a URDF file, got None"),
     ("urdf missing", lambda c: source_of(c.tmp / "none.urdf"), ValueError, r"urdf: no such file '.*none\.urdf'"),
     ("urdf a folder", lambda c: source_of(c.tmp), ValueError, r"urdf: no such file"),
     ("package_dirs a string", lambda c: source_of(c.prim_urdf, str(c.tmp)), ValueError,
      r"package_dirs must be a list of folders, got '"),
     ("package_dirs a Path", lambda c: source_of(c.prim_urdf, c.tmp), ValueError,
      r"package_dirs must be a list of folders, got \w*Path\("),
     ("package_dirs 5", lambda c: source_of(c.prim_urdf, 5), ValueError, r"package_dirs must be a list of folders"),
     ("package_dirs a set", lambda c: source_of(c.prim_urdf, {str(c.tmp)}), ValueError,
      r"package_dirs must be a list of folders"),
     ("package_dirs a missing folder", lambda c: source_of(c.prim_urdf, [c.tmp / "nowhere"]), ValueError,
      r"package_dirs: no such folder .*nowhere"),
     ("package_dirs [5]", lambda c: source_of(c.prim_urdf, [5]), ValueError, r"package_dirs: no such folder 5"),
     ("package_dirs a file", lambda c: source_of(c.prim_urdf, [c.prim_urdf]), ValueError,
      r"package_dirs: no such folder .*prim\.urdf"),
     ("lock a list", lambda c: source_of(c.prim_urdf, lock=["wheel_joint"]), ValueError,
      r"lock must be a mapping \{joint name or pattern: value\}, got \['wheel_joint'\]"),
     ("lock a string", lambda c: source_of(c.prim_urdf, lock="wheel_joint"), ValueError, r"lock must be a mapping"),
     ("lock value NaN", lambda c: source_of(c.prim_urdf, lock={"wheel_joint": NAN}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("base bogus", lambda c: source_of(c.prim_urdf, base="floating"), ValueError,
      r"base must be one of \['fixed', 'planar', 'free'\], got 'floating'"),
     ("base None", lambda c: source_of(c.prim_urdf, base=None), ValueError, r"base must be one of .*, got None"),
     ("base True", lambda c: source_of(c.prim_urdf, base=True), ValueError, r"base must be one of .*, got True"),
     ("base a list", lambda c: source_of(c.prim_urdf, base=["fixed"]), ValueError, r"base must be one of"),
     ("strings, lists and a lock converted", _source_of_converts, None, None),
     )

rows("load_urdf",
     ("urdf 5", lambda c: load_urdf(5), ValueError, r"urdf must be a path to a URDF file, got 5"),
     ("urdf missing", lambda c: load_urdf(c.tmp / "none.urdf"), ValueError, r"urdf: no such file"),
     ("urdf not XML", lambda c: load_urdf(write(c, "bad.urdf", "<robot name='x'><link")), ValueError,
      r"urdf '.*bad\.urdf': not a readable URDF \(XML\) file"),
     ("urdf XML but not a robot", lambda c: load_urdf(write(c, "bad.urdf", "<robot name='x'><foo/></robot>")),
      ValueError, r"urdf '.*bad\.urdf': pinocchio cannot build a model from it"),
     ("package_dirs a string", lambda c: load_urdf(c.prim_urdf, str(c.tmp), LOCK), ValueError,
      r"package_dirs must be a list of folders"),
     ("package_dirs a missing folder", lambda c: load_urdf(c.prim_urdf, [c.tmp / "nowhere"], LOCK), ValueError,
      r"package_dirs: no such folder"),
     ("lock a list", lambda c: load_urdf(c.prim_urdf, lock=[("wheel_joint", 0.0)]), ValueError,
      r"lock must be a mapping"),
     ("lock unknown joint", lambda c: load_urdf(c.prim_urdf, lock={"knee": 0.0}), ValueError,
      r"lock: 'knee' matches no joint of the URDF; its joints are \['torso_yaw', "),
     ("lock pattern matching nothing", lambda c: load_urdf(c.prim_urdf, lock={"*knee*": 0.0}), ValueError,
      r"lock: '\*knee\*' matches no joint of the URDF"),
     ("lock a fixed joint", lambda c: load_urdf(c.prim_urdf, lock={"left_tcp_joint": 0.0}), ValueError,
      r"lock: 'left_tcp_joint' matches no joint of the URDF"),
     ("lock key 5", lambda c: load_urdf(c.prim_urdf, lock={5: 0.0}), ValueError,
      r"lock: keys must be joint names or patterns, got 5"),
     ("lock NaN", lambda c: load_urdf(c.prim_urdf, lock={"wheel_joint": NAN}), ValueError,
      r"lock\.wheel_joint must be a finite number \(rad or m\), got nan"),
     ("lock inf", lambda c: load_urdf(c.prim_urdf, lock={"wheel_joint": INF}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("lock a string", lambda c: load_urdf(c.prim_urdf, lock={"wheel_joint": "0"}), ValueError,
      r"lock\.wheel_joint must be a finite number .*got '0'"),
     ("lock True", lambda c: load_urdf(c.prim_urdf, lock={"wheel_joint": True}), ValueError,
      r"lock\.wheel_joint must be a finite number .*got True"),
     ("lock None", lambda c: load_urdf(c.prim_urdf, lock={"wheel_joint": None}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("lock a list value", lambda c: load_urdf(c.prim_urdf, lock={"wheel_joint": [0.0]}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("lock outside the limits", lambda c: load_urdf(c.prim_urdf, lock={"wheel_joint": 0.0, "torso_yaw": 2.0}),
      ValueError, r"lock\.torso_yaw: 2\.0 is outside the joint's limits \[-1\.5, 1\.5\]"),
     ("lock the planar base", lambda c: load_urdf(c.prim_urdf, lock={"root_joint": 0.0}, base="planar"), ValueError,
      r"lock: joint 'root_joint' \(JointModelPlanar\) has 3 degrees of freedom; only 1-DoF joints can be locked"),
     ("base bogus", lambda c: load_urdf(c.prim_urdf, base="floating"), ValueError, r"base must be one of"),
     ("base True", lambda c: load_urdf(c.prim_urdf, base=True), ValueError, r"base must be one of"),
     )

rows("expand_lock",
     ("model None", lambda c: expand_lock(None, LOCK), ValueError, r"model must be a pinocchio\.Model"),
     ("model a wbc.Robot", lambda c: expand_lock(c.prim, LOCK), ValueError, r"model must be a pinocchio\.Model"),
     ("lock a list", lambda c: expand_lock(c.prim_full, ["wheel_joint"]), ValueError, r"lock must be a mapping"),
     ("lock None", lambda c: expand_lock(c.prim_full, None), ValueError, r"lock must be a mapping"),
     ("unknown joint", lambda c: expand_lock(c.prim_full, {"knee": 0.0}), ValueError,
      r"lock: 'knee' matches no joint of the URDF"),
     ("key 5", lambda c: expand_lock(c.prim_full, {5: 0.0}), ValueError, r"lock: keys must be joint names"),
     ("NaN", lambda c: expand_lock(c.prim_full, {"wheel_joint": NAN}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("-inf", lambda c: expand_lock(c.prim_full, {"wheel_joint": -INF}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("a string", lambda c: expand_lock(c.prim_full, {"wheel_joint": "0"}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("True", lambda c: expand_lock(c.prim_full, {"wheel_joint": True}), ValueError,
      r"lock\.wheel_joint must be a finite number"),
     ("what names the entry", lambda c: expand_lock(c.prim_full, {"knee": 0.0}, "spec lock"), ValueError,
      r"spec lock: 'knee' matches no joint"),
     ("globs expanded, ints converted", _expand_lock_globs, None, None),
     ("numpy numbers accepted", _expand_lock_numpy, None, None),
     )

rows("urdf.geometry",
     ("model None", lambda c: urdf_geometry(None, c.prim_urdf), ValueError, r"model must be a pinocchio\.Model"),
     ("model of another URDF", lambda c: urdf_geometry(c.two.model, c.prim_urdf), ValueError,
      r"model .*(not built from|does not match)"),
     ("urdf 5", lambda c: urdf_geometry(c.prim.model, 5), ValueError, r"urdf '5': its visual shapes cannot be loaded"),
     ("urdf missing", lambda c: urdf_geometry(c.prim.model, c.tmp / "none.urdf"), ValueError,
      r"urdf '.*none\.urdf': its visual shapes cannot be loaded"),
     ("kind bogus", lambda c: urdf_geometry(c.prim.model, c.prim_urdf, "inertial"), ValueError,
      r"kind must be one of \['visual', 'collision'\], got 'inertial'"),
     ("kind None", lambda c: urdf_geometry(c.prim.model, c.prim_urdf, None), ValueError, r"kind must be one of"),
     ("kind a list", lambda c: urdf_geometry(c.prim.model, c.prim_urdf, ["visual"]), ValueError,
      r"kind must be one of"),
     ("meshes not found without package_dirs",
      lambda c: urdf_geometry(tiago(c).model, tiago(c).source.path, "visual", []), ValueError,
      r"its visual shapes cannot be loaded \(Mesh package://example-robot-data/.* could not be found.*package_dirs"),
     ("package_dirs a string", lambda c: urdf_geometry(c.prim.model, c.prim_urdf, "visual", str(c.tmp)), ValueError,
      r"package_dirs must be a list of folders"),
     ("package_dirs 5", lambda c: urdf_geometry(c.prim.model, c.prim_urdf, "visual", 5), ValueError,
      r"package_dirs must be a list of folders"),
     ("package_dirs a missing folder",
      lambda c: urdf_geometry(c.prim.model, c.prim_urdf, "visual", [c.tmp / "nowhere"]), ValueError,
      r"package_dirs: no such folder"),
     )


@pytest.mark.parametrize("call, error, match", rows.params)
def test_bad_input(request, row_objects, call, error, match):
    check_row(request, row_objects, call, error, match)
