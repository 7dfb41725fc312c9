"""Every bad input named: one table of bad inputs across the public entry points.

Each row is (id, call, expected error, regex): the call, given the module's shared objects, must
raise a ValueError (or its subclass wbc.SkeletonError) whose message matches the regex, which names
the offending argument or entry. A row whose expected error is None is a documented conversion or
acceptance: the call asserts the result itself. Nothing may crash (segfault, hang) or escape as
a bare KeyError, TypeError, ZeroDivisionError or IndexError: pytest.raises(ValueError) lets those
through, and they fail the row.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import coal
import numpy as np
import pinocchio as pin
import pytest
from primitive_robot import primitive_urdf
from wbc.tasks import CartesianImpedance, GravityCompensation, JointLimitAvoidance, JointPosture, SkeletonAvoidance

import wbc
from wbc import viz
from wbc.collision.repulsion import CustomShape
from wbc.model.fit import Capsule, enclosed_fraction, enclosing_capsule, fit_capsules, geometry_points, hull_volume
from wbc.model.generate import arm_chain, detect_arms, enclosure, preview, skeleton_from_urdf
from wbc.model.matrix import collision_matrix, pair_clearance, sample_pairs
from wbc.model.neutral import find_neutral
from wbc.model.skeleton import Pair, Segment, SkeletonError, build_skeleton
from wbc.model.spec import load_spec
from wbc.model.urdf import UrdfSource, example_robot_data, expand_lock, load_urdf, source_of
from wbc.model.urdf import geometry as urdf_geometry
from wbc.qp import QPSettings
from wbc.qp.constraints import Constraint, JointLimits, PairBarriers, TorqueBounds
from wbc.qp.solvers import DAQP, ProxQP, QPSolversBackend, make_solver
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

DATA = Path(__file__).parent / "data" / "two_arm"
URDF_TEXT = (DATA / "two_arm.urdf").read_text()
SPEC_TEXT = (DATA / "robot.toml").read_text()
NAN, INF = math.nan, math.inf
SE = SkeletonError
ARMS = {"left": {"joints": ["l1", "l2"], "tcp": "l_tcp"}, "right": {"joints": ["r1", "r2"], "tcp": "r_tcp"}}
NEUTRAL = {"l2": 0.3, "r2": -0.3}


@pytest.fixture(scope="module")
def c(justin, tmp_path_factory):
    """The shared objects of the rows: robots, controllers, a simulator log, a scratch folder."""
    two = wbc.robots.load_spec(DATA / "robot.toml")
    n = SimpleNamespace(justin=justin, two=two, tmp=tmp_path_factory.mktemp("bad_inputs"), files=0)
    n.segs = list(two.skeleton.segments)
    n.sum = justin_stack(justin)
    n.qp = justin_stack(justin, "qp")
    n.two_ctrl = wbc.Controller(two, [GravityCompensation(two), JointPosture(two), SkeletonAvoidance(two, 0.2)])
    n.log = wbc.Simulator(two, n.two_ctrl).run(0.004)
    n.q, n.v = justin.neutral(), np.zeros(justin.nv)
    # the bring-your-robot API: the primitive URDF (its wheel locked), a tiny one-arm URDF for the
    # generator (fitting it takes ~0.1 s), and a collision matrix sampled 20 times
    n.prim_urdf = primitive_urdf(n.tmp / "prim.urdf")
    n.tiny_urdf = n.tmp / "tiny.urdf"
    n.tiny_urdf.write_text(TINY_URDF)
    n.prim = load_spec(write(n, "robot.toml", PRIM_SPEC))
    n.prim_full = load_urdf(n.prim_urdf)[0]  # the wheel still in it
    n.prim_collision = n.prim.geometry("collision")
    n.sampled = sample_pairs(two, n.segs, 20)
    n.at_neutral = pair_clearance(two, n.segs, n.sampled.names, two.neutral())
    n.capsule = Capsule((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.1)
    n.points = np.random.default_rng(0).normal(size=(30, 3))
    return n


# ---------------------------------------------------------------- helpers of the rows

def robot(c, segments=None, **kw):
    """The two-arm robot built again with some arguments changed."""
    args = {"arms": ARMS, "neutral": NEUTRAL, "name": "two_arm"} | kw
    model = args.pop("model", c.two.model)
    return wbc.Robot(model, c.segs if segments is None else segments, **args)


def seg(k=0, **kw):
    """Segment k of the two-arm robot's spec (body, l_upper, l_fore, r_upper, r_fore) with fields changed."""
    base = [("body", "body", (0, 0, 0), (0, 0, 0.5), 0.1), ("l_upper", "l_upper", (0, 0, 0), (0, 0, 0.3), 0.05),
            ("l_fore", "l_fore", (0, 0, 0), (0, 0, 0.3), 0.05), ("r_upper", "r_upper", (0, 0, 0), (0, 0, 0.3), 0.05),
            ("r_fore", "r_fore", (0, 0, 0), (0, 0, 0.3), 0.05)][k]
    fields = dict(zip(("name", "frame", "a", "b", "radius"), base, strict=True)) | kw
    return Segment(**fields)


def with_seg(c, k, **kw):
    """The two-arm robot with segment k changed."""
    segs = list(c.segs)
    segs[k] = seg(k, **kw)
    return robot(c, segs)


def write(c, name: str, text: str) -> Path:
    c.files += 1
    path = c.tmp / f"{c.files}_{name}"
    path.write_text(text)
    return path


def urdf(c, old: str, new: str, count: int = 1) -> Path:
    """The two-arm URDF with old replaced by new (count times), written to the scratch folder."""
    assert URDF_TEXT.count(old) >= count, old
    return write(c, "two_arm.urdf", URDF_TEXT.replace(old, new, count))


def urdf_robot(c, old: str, new: str, count: int = 1):
    model, _, _ = load_urdf(urdf(c, old, new, count))
    return robot(c, model=model)


def spec(c, old: str | None = None, new: str = "", text: str | None = None, urdf_path: Path | None = None):
    """load_spec of the two-arm spec with old replaced by new (or appended when old is None)."""
    body = SPEC_TEXT if text is None else text
    if old is None:
        body = body + "\n" + new + "\n"
    else:
        assert old in body, old
        body = body.replace(old, new, 1)
    body = body.replace('urdf = "two_arm.urdf"', f'urdf = "{urdf_path or DATA / "two_arm.urdf"}"')
    return wbc.robots.load_spec(write(c, "robot.toml", body))


MASS = '<mass value="1"/><inertia ixx="0.008" iyy="0.008" izz="0.001" ixy="0" ixz="0" iyz="0"/>'
L1_JOINT = ('<joint name="l1" type="revolute">\n    <parent link="body"/><child link="l_upper"/>'
            '<origin xyz="0 0.25 0.5"/><axis xyz="0 0 1"/>\n'
            '    <limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>')
PAIRS_LINE = next(line for line in SPEC_TEXT.splitlines() if line.startswith("pairs = "))


def inertial(name: str) -> str:
    """The start of a link's inertial in the two-arm URDF, up to its mass."""
    return f'<link name="{name}">\n    <inertial><origin xyz="0 0 0.15"/>'
L2_LIMIT = '<axis xyz="0 1 0"/>\n    <limit lower="-2.5" upper="2.5" effort="20" velocity="2"/>'


def compute(ctrl, c, q=None, v=None, t=0.0, tau_ext=None, reset=True):
    if reset:
        ctrl.reset()
    return ctrl.compute(c.q if q is None else q, c.v if v is None else v, t, tau_ext)


def q_with(c, i, x):
    q = c.q.copy()
    q[i] = x
    return q


def impedance(c, **kw):
    return CartesianImpedance(c.justin, kw.pop("frame", "left_tcp"), **kw)


def posture(c, **kw):
    return JointPosture(c.justin, **kw)


def avoidance(c, **kw):
    return SkeletonAvoidance(c.justin, **kw)


def controller(c, tasks=None, **kw):
    return wbc.Controller(c.two, [GravityCompensation(c.two)] if tasks is None else tasks, **kw)


def sim(c, **kw):
    return wbc.Simulator(c.two, c.two_ctrl, **kw)


def run(c, duration=0.002, sim_kw=None, **kw):
    return sim(c, **(sim_kw or {})).run(duration, **kw)


def in_place(obj, attr: str):
    """Write NaN into the array a property returned; a read-only view raises ValueError at once."""
    a = getattr(obj, attr)
    a[0] = NAN


class Rows(Constraint):
    """A user constraint with no rows (for the duplicate-name row)."""

    name = "joint_limits"


ROWS: dict[str, list] = {}
PARAM = type(pytest.param(None))


def rows(entry: str, *table):
    """Register the rows of one entry point: (id, call, error, regex), or a pytest.param(call, error,
    regex, id="<entry>:<id>", marks=pytest.mark.xfail(strict=True, reason=...)) for a bad input that is
    accepted or refused without naming it (the reason says what happens instead)."""
    out = ROWS.setdefault(entry, [])
    for row in table:
        if isinstance(row, PARAM):
            assert row.id.startswith(f"{entry}:") and row.marks, row
            out.append(row)
            continue
        rid, call, err, match = row
        out.append(pytest.param(call, err, match, id=f"{entry}:{rid}"))


# ---------------------------------------------------------------- QPSettings

POSITIVE = ("k1", "k2", "band", "slack_weight", "kq1", "kq2", "T_v", "q_band", "a_relax_q", "budget")
NONNEGATIVE = ("margin", "a_relax", "relaxed_above")
for field in POSITIVE:
    rows("QPSettings", *[(f"{field}={value!r}", (lambda c, f=field, x=value: QPSettings(**{f: x})), ValueError,
                          rf"QPSettings\.{field} must be") for value in (NAN, INF, -1.0, 0, "1", True, None)])
for field in NONNEGATIVE:
    rows("QPSettings", *[(f"{field}={value!r}", (lambda c, f=field, x=value: QPSettings(**{f: x})), ValueError,
                          rf"QPSettings\.{field} must be") for value in (NAN, -INF, -0.5, "0.1", False)])


def _qps_convert(c):
    s = QPSettings(k1=np.float64(3), joint_rows=np.int64(2), margin=0)
    assert type(s.k1) is float and s.k1 == 3.0 and type(s.joint_rows) is int and s.margin == 0.0
    assert QPSettings(joint_rows=0).joint_rows == 0


def _qps_set_later(c):
    s = QPSettings()
    s.slack_weight = -1.0


rows("QPSettings",
     ("joint_rows=-1 (heap corruption)", lambda c: QPSettings(joint_rows=-1), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows=1.5", lambda c: QPSettings(joint_rows=1.5), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows=True", lambda c: QPSettings(joint_rows=True), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows='3'", lambda c: QPSettings(joint_rows="3"), ValueError, r"QPSettings\.joint_rows"),
     ("joint_rows=nan", lambda c: QPSettings(joint_rows=NAN), ValueError, r"QPSettings\.joint_rows"),
     ("slack_weight<0 set after construction", _qps_set_later, ValueError, r"QPSettings\.slack_weight"),
     ("unknown field set", lambda c: setattr(QPSettings(), "k3", 1.0), ValueError, r"QPSettings has no field 'k3'"),
     ("numpy numbers converted", _qps_convert, None, None),
     ("controller qp_settings a dict", lambda c: controller(c, qp_settings={"k1": 1.0}), ValueError,
      r"qp_settings\) must be a wbc\.qp\.QPSettings"))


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
      r"robot\.toml: joint 'l1': velocity limit \[0\.0\]"),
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
      r"robot\.toml: segment 0 \('body'\): radius must be > 0"),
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
      r"target must be finite"),
     ("target rotation not orthonormal", lambda c: impedance(c, target=pin.SE3(2 * np.eye(3), np.zeros(3))), ValueError,
      r"target: the rotation must be orthonormal"),
     ("target rotation a reflection", lambda c: impedance(c, target=pin.SE3(-np.eye(3), np.zeros(3))), ValueError,
      r"target: the rotation must be orthonormal with determinant 1"),
     ("target callable returns a matrix", _target_callable_bad, ValueError,
      r"target of 'impedance_left_tcp': the callable returned ndarray"),
     ("target callable returns NaN", _target_callable_nan, ValueError,
      r"target of 'impedance_left_tcp' at t = 0\.5 must be finite"),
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
     ("shape bogus", lambda c: avoidance(c, shape="quadratic"), ValueError, r"shape must be one of"),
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


# ---------------------------------------------------------------- Controller(...), compute, mode

def _tau_ext_nan_fallback(c):
    """tau_ext NaN in QP mode: documented fallback, ignored for the tick and reported."""
    tau = compute(c.qp, c, tau_ext=np.full(17, NAN))
    assert np.all(np.isfinite(tau)) and "tau_ext not finite" in c.qp.diagnostics.fallback


def _converted_inputs(c):
    """Lists, ints, float32 and read-only arrays are converted; the torque is the float input's."""
    ref = compute(c.sum, c)
    q = c.q.copy()
    q.flags.writeable = False
    for qq, vv in ((list(c.q), [0] * 17), (q, np.zeros(17, dtype=int)), (c.q.astype(np.float32), c.v)):
        np.testing.assert_allclose(compute(c.sum, c, qq, vv), ref, rtol=1e-5, atol=1e-4)
    assert compute(c.sum, c, t=np.float32(1.0)).shape == (17,)


def _t_backwards(c):
    compute(c.sum, c, t=1.0)
    compute(c.sum, c, t=0.5, reset=False)


rows("Controller",
     ("robot None", lambda c: wbc.Controller(None, []), ValueError, r"robot must be a wbc\.Robot"),
     ("tasks one task, not a list", lambda c: wbc.Controller(c.two, GravityCompensation(c.two)), ValueError, r"tasks"),
     ("tasks an object", lambda c: controller(c, [object()]), ValueError, r"tasks\[0\] must be a wbc\.tasks\.Task"),
     ("tasks duplicate names", lambda c: controller(c, [GravityCompensation(c.two), GravityCompensation(c.two)]),
      ValueError, r"tasks must have distinct names"),
     ("task of another robot", lambda c: controller(c, [JointPosture(c.justin)]), ValueError,
      r"task 'posture' .*robot"),
     ("mode bogus", lambda c: controller(c, mode="lqr"), ValueError, r"mode must be one of \('sum', 'qp'\)"),
     ("mode None", lambda c: controller(c, mode=None), ValueError, r"mode must be one of"),
     ("mode a list", lambda c: controller(c, mode=["sum"]), ValueError, r"mode must be one of"),
     ("levels 5", lambda c: controller(c, levels=5), ValueError, r"levels"),
     ("levels a string", lambda c: controller(c, levels="gravity"),
      ValueError, r"levels\[0\] must be a non-empty list"),
     ("levels with an empty level", lambda c: controller(c, levels=[["gravity"], []]), ValueError,
      r"levels\[1\] must be a non-empty list"),
     ("levels unknown task", lambda c: controller(c, levels=[["gravity", "posture"]]), ValueError,
      r"levels\[0\]: 'posture' is not one of the controller's tasks"),
     ("levels missing task", lambda c: controller(c, [GravityCompensation(c.two), JointPosture(c.two)],
                                                  levels=[["gravity"]]), ValueError,
      r"levels: .*missing \['posture'\]"),
     ("levels task twice", lambda c: controller(c, levels=[["gravity"], ["gravity"]]), ValueError,
      r"levels: task 'gravity' is in more than one level"),
     ("master without levels", lambda c: controller(c, [SkeletonAvoidance(c.two, master="left")]), ValueError,
      r"task 'skeleton' names a master or slaves: give the controller its priority levels"),
     ("backend bogus", lambda c: controller(c, backend="fcl"),
      ValueError, r"backend must be one of \('analytic', 'coal'\)"),
     ("backend 5", lambda c: controller(c, backend=5), ValueError, r"backend must be one of"),
     ("qp_solver bogus", lambda c: controller(c, qp_solver="gurobi"), ValueError, r"solver must be one of"),
     ("qp_solver 5", lambda c: controller(c, qp_solver=5), ValueError, r"solver must be one of"),
     ("qp_solver a class", lambda c: controller(c, qp_solver=ProxQP), ValueError, r"solver must be one of"),
     ("blend_time -1", lambda c: controller(c, blend_time=-1.0), ValueError, r"blend_time must be finite and >= 0"),
     ("blend_time NaN", lambda c: controller(c, blend_time=NAN), ValueError, r"blend_time must be finite"),
     ("blend_time a string", lambda c: controller(c, blend_time="0.2"), ValueError, r"blend_time must be a number"),
     ("blend_time True", lambda c: controller(c, blend_time=True), ValueError, r"blend_time must be a number"),
     ("blend_time of two", lambda c: controller(c, blend_time=[0.1, 0.2]), ValueError, r"blend_time"),
     ("period 0", lambda c: controller(c, period=0.0), ValueError, r"period must be finite and > 0"),
     ("period -1e-3", lambda c: controller(c, period=-1e-3), ValueError, r"period must be finite and > 0"),
     ("period NaN", lambda c: controller(c, period=NAN), ValueError, r"period must be finite and > 0"),
     ("period True", lambda c: controller(c, period=True), ValueError, r"period must be a number > 0"),
     ("period a string", lambda c: controller(c, period="1e-3"), ValueError, r"period must be a number > 0"),
     ("delay -1", lambda c: controller(c, delay=-1.0), ValueError, r"delay must be finite and >= 0"),
     ("delay inf", lambda c: controller(c, delay=INF), ValueError, r"delay must be finite and >= 0"),
     ("delay of two", lambda c: controller(c, delay=[0.0, 0.1]), ValueError, r"delay"),
     ("velocity_cutoff 0", lambda c: controller(c, velocity_cutoff=0.0), ValueError, r"velocity_cutoff must be finite"),
     ("velocity_cutoff -5", lambda c: controller(c, velocity_cutoff=-5.0), ValueError, r"velocity_cutoff must be"),
     ("velocity_cutoff a string", lambda c: controller(c, velocity_cutoff="50"),
      ValueError, r"velocity_cutoff must be"),
     ("torque_limit wrong length", lambda c: controller(c, torque_limit=np.ones(3)), ValueError,
      r"torque_limit must be None, False or \(4,\) limits > 0"),
     ("torque_limit 0", lambda c: controller(c, torque_limit=np.zeros(4)), ValueError, r"torque_limit must be"),
     ("torque_limit negative", lambda c: controller(c, torque_limit=-np.ones(4)), ValueError, r"torque_limit must be"),
     ("torque_limit NaN", lambda c: controller(c, torque_limit=np.full(4, NAN)), ValueError, r"torque_limit must be"),
     ("torque_limit strings", lambda c: controller(c, torque_limit=["a"] * 4), ValueError, r"torque_limit must be"),
     ("torque_limit True", lambda c: controller(c, torque_limit=True), ValueError, r"torque_limit must be"),
     ("constraints an object", lambda c: controller(c, constraints=[object()]), ValueError,
      r"constraints\[0\] must be a wbc\.qp\.constraints\.Constraint"),
     ("constraints with a duplicate name", lambda c: controller(c, constraints=[Rows()]), ValueError,
      r"constraints must have distinct names"),
     ("constraints 5", lambda c: controller(c, constraints=5), ValueError, r"constraints"),
     ("set mode bogus", lambda c: setattr(c.sum, "mode", "bogus"), ValueError, r"mode must be one of \('sum', 'qp'\)"),
     ("set mode None", lambda c: setattr(c.sum, "mode", None), ValueError, r"mode must be one of"),
     ("set torque_limit -1", lambda c: setattr(controller(c), "torque_limit", -1.0),
      ValueError, r"torque_limit must be"),
     ("torque_limit[0] = NaN in place", lambda c: in_place(controller(c), "torque_limit"), ValueError,
      r"read-only"),
     )

rows("Controller.compute",
     ("q short", lambda c: compute(c.sum, c, q=np.zeros(16)), ValueError, r"q must have shape \(17,\)"),
     ("q long", lambda c: compute(c.sum, c, q=np.zeros(18)), ValueError, r"q must have shape \(17,\)"),
     ("q NaN", lambda c: compute(c.sum, c, q=q_with(c, 3, NAN)), ValueError, r"q must be finite"),
     ("q inf", lambda c: compute(c.sum, c, q=q_with(c, 3, -INF)), ValueError, r"q must be finite"),
     ("q strings", lambda c: compute(c.sum, c, q=["0.1"] * 17), ValueError, r"q must be an array of 17 numbers"),
     ("q 2-D", lambda c: compute(c.sum, c, q=np.zeros((1, 17))), ValueError, r"q must have shape \(17,\)"),
     ("q None", lambda c: c.sum.compute(None, c.v), ValueError, r"q must have shape \(17,\)"),
     ("q of Nones", lambda c: compute(c.sum, c, q=[None] * 17), ValueError, r"q must be finite"),
     ("q a number", lambda c: compute(c.sum, c, q=0.0), ValueError, r"q must have shape \(17,\)"),
     ("q bools", lambda c: compute(c.sum, c, q=np.zeros(17, dtype=bool)), ValueError, r"q must be an array of 17"),
     ("v short", lambda c: compute(c.sum, c, v=np.zeros(3)), ValueError, r"v must have shape \(17,\)"),
     ("v NaN", lambda c: compute(c.sum, c, v=np.full(17, NAN)), ValueError, r"v must be finite"),
     ("v inf", lambda c: compute(c.sum, c, v=np.full(17, INF)), ValueError, r"v must be finite"),
     ("v strings", lambda c: compute(c.sum, c, v="0" * 17), ValueError, r"v must be an array of 17 numbers"),
     ("v dict", lambda c: compute(c.sum, c, v={"a": 1}), ValueError, r"v must (be an array|have shape)"),
     ("t NaN", lambda c: compute(c.sum, c, t=NAN), ValueError, r"t must be a finite number"),
     ("t inf", lambda c: compute(c.sum, c, t=INF), ValueError, r"t must be a finite number"),
     ("t a string", lambda c: compute(c.sum, c, t="0"), ValueError, r"t must be a finite number"),
     ("t None", lambda c: compute(c.sum, c, t=None), ValueError, r"t must be a finite number"),
     ("t True", lambda c: compute(c.sum, c, t=True), ValueError, r"t must be a finite number"),
     ("t a list", lambda c: compute(c.sum, c, t=[0.0]), ValueError, r"t must be a finite number"),
     ("t going backwards", _t_backwards, ValueError, r"t must not go backwards.*ctrl\.reset\(\)"),
     ("tau_ext short (qp)", lambda c: compute(c.qp, c, tau_ext=np.zeros(16)),
      ValueError, r"tau_ext must be 17 numbers"),
     ("tau_ext strings (qp)", lambda c: compute(c.qp, c, tau_ext=["a"] * 17),
      ValueError, r"tau_ext must be 17 numbers"),
     ("tau_ext 2-D (qp)", lambda c: compute(c.qp, c, tau_ext=np.zeros((17, 2))), ValueError, r"tau_ext must be 17"),
     ("tau_ext NaN (qp): documented fallback", _tau_ext_nan_fallback, None, None),
     ("tau_ext a number (qp)", lambda c: compute(c.qp, c, tau_ext=5.0), ValueError, r"tau_ext must be 17 numbers"),
     ("tau_ext short (sum)", lambda c: compute(c.sum, c, tau_ext=np.zeros(3)), ValueError, r"tau_ext must be 17"),
     ("lists, ints, float32, read-only converted", _converted_inputs, None, None),
     )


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


# ---------------------------------------------------------------- solvers and constraints

rows("solvers",
     ("ProxQP eps_abs 0", lambda c: ProxQP(eps_abs=0.0), ValueError, r"eps_abs must be finite and > 0"),
     ("ProxQP eps_abs NaN", lambda c: ProxQP(eps_abs=NAN), ValueError, r"eps_abs must be finite and > 0"),
     ("ProxQP eps_abs a string", lambda c: ProxQP(eps_abs="1e-7"), ValueError, r"eps_abs must be a number > 0"),
     ("ProxQP max_iter 0", lambda c: ProxQP(max_iter=0), ValueError, r"max_iter must be an integer >= 1"),
     ("ProxQP max_iter 1.5", lambda c: ProxQP(max_iter=1.5), ValueError, r"max_iter must be an integer >= 1"),
     ("ProxQP max_iter True", lambda c: ProxQP(max_iter=True), ValueError, r"max_iter must be an integer >= 1"),
     ("ProxQP max_iter_in -1", lambda c: ProxQP(max_iter_in=-1), ValueError, r"max_iter_in must be an integer >= 1"),
     ("DAQP iter_limit 0", lambda c: DAQP(iter_limit=0), ValueError, r"iter_limit must be an integer >= 1"),
     ("DAQP time_limit 0", lambda c: DAQP(time_limit=0.0), ValueError, r"time_limit must be finite and > 0"),
     ("DAQP time_limit a string", lambda c: DAQP(time_limit="1ms"), ValueError, r"time_limit must be a number > 0"),
     ("DAQP primal_tol -1", lambda c: DAQP(primal_tol=-1.0), ValueError, r"primal_tol must be finite and > 0"),
     ("DAQP primal_tol NaN", lambda c: DAQP(primal_tol=NAN), ValueError, r"primal_tol must be finite and > 0"),
     ("make_solver bogus", lambda c: make_solver("cplex"), ValueError, r"solver must be one of"),
     ("make_solver None", lambda c: make_solver(None), ValueError, r"solver must be one of"),
     ("make_solver a list", lambda c: make_solver(["proxqp"]), ValueError, r"solver must be one of"),
     ("make_solver qpsolvers bogus", lambda c: make_solver("qpsolvers:cplex"), ValueError, r"solver must be one of"),
     ("QPSolversBackend bogus", lambda c: QPSolversBackend("cplex"), ValueError, r"solver must be one of"),
     ("QPSolversBackend 5", lambda c: QPSolversBackend(5), ValueError, r"solver must be one of"),
     )


def _torque_bounds_view(c):
    tb = TorqueBounds(c.two)
    tb.limit = [1, 2, 3, 4]
    assert tb.limit.dtype == float and not tb.limit.flags.writeable
    assert np.array_equal(TorqueBounds(c.two, limit=np.full(4, INF)).limit, np.full(4, INF))


rows("constraints",
     ("TorqueBounds limit wrong length", lambda c: TorqueBounds(c.two, limit=np.ones(3)), ValueError,
      r"limit must be \(4,\) torques > 0 N m"),
     ("TorqueBounds limit 0", lambda c: TorqueBounds(c.two, limit=np.zeros(4)), ValueError, r"limit must be \(4,\)"),
     ("TorqueBounds limit negative", lambda c: TorqueBounds(c.two, limit=-np.ones(4)), ValueError, r"limit must be"),
     ("TorqueBounds limit NaN", lambda c: TorqueBounds(c.two, limit=np.full(4, NAN)), ValueError, r"limit must be"),
     ("TorqueBounds limit strings", lambda c: TorqueBounds(c.two, limit=["a"] * 4), ValueError, r"limit must be"),
     ("TorqueBounds limit a number", lambda c: TorqueBounds(c.two, limit=5.0), ValueError, r"limit must be \(4,\)"),
     ("TorqueBounds set limit wrong length", lambda c: setattr(TorqueBounds(c.two), "limit", np.ones(2)), ValueError,
      r"limit must be \(4,\)"),
     ("TorqueBounds limit[0] = NaN in place", lambda c: in_place(TorqueBounds(c.two), "limit"), ValueError,
      r"read-only"),
     ("TorqueBounds limits converted", _torque_bounds_view, None, None),
     ("JointLimits K -1", lambda c: JointLimits(c.two, K=-1), ValueError, r"K \(QPSettings\.joint_rows\) must be"),
     ("JointLimits K 2.0", lambda c: JointLimits(c.two, K=2.0), ValueError, r"K \(QPSettings\.joint_rows\) must be"),
     ("JointLimits T_v 0", lambda c: JointLimits(c.two, T_v=0.0), ValueError, r"T_v must be finite and > 0"),
     ("JointLimits kq1 NaN", lambda c: JointLimits(c.two, kq1=NAN), ValueError, r"kq1 must be finite and > 0"),
     ("PairBarriers d_start NaN", lambda c: PairBarriers(c.two, NAN), ValueError, r"d_start must be finite and >= 0"),
     ("PairBarriers d_start a string", lambda c: PairBarriers(c.two, "0.3"), ValueError, r"d_start must be a number"),
     ("PairBarriers margin -1", lambda c: PairBarriers(c.two, 0.3, margin=-1.0), ValueError, r"margin must be finite"),
     ("PairBarriers a_relax NaN", lambda c: PairBarriers(c.two, 0.3, a_relax=NAN), ValueError, r"a_relax must be"),
     ("PairBarriers band 0", lambda c: PairBarriers(c.two, 0.3, band=0.0), ValueError, r"band must be finite and > 0"),
     )


# ---------------------------------------------------------------- viz

rows("viz",
     ("clearance_level d_start a string", lambda c: viz.clearance_level(0.1, "0.3"), ValueError, r"d_start"),
     ("SceneBuilder d_start a string", lambda c: viz.SceneBuilder(c.two, d_start="x"), ValueError, r"d_start"),
     ("replay_html fps 0", lambda c: viz.replay_html(c.log, c.two, fps=0.0), ValueError, r"fps"),
     ("replay_html fps NaN", lambda c: viz.replay_html(c.log, c.two, fps=NAN), ValueError, r"fps"),
     ("snapshot_html tick out of range", lambda c: viz.snapshot_html(c.log, c.two, 99), ValueError, r"\bi\b"),
     ("replay_html robot None", lambda c: viz.replay_html(c.log, None), ValueError, r"robot"),
     )


# ---------------------------------------------------------------- bring your robot: URDF loading

TINY_URDF = """<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"><inertial><mass value="5"/><inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/>
    </inertial><collision><origin xyz="0 0 0.2"/><geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </collision></link>
  <link name="upper"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="fore"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="hand"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="0.005" iyy="0.005" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.03" length="0.2"/></geometry>
    </collision></link>
  <joint name="wrist" type="revolute"><parent link="fore"/><child link="hand"/><origin xyz="0.25 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="50" velocity="2"/></joint>
  <link name="tcp"/>
  <joint name="tcp_joint" type="fixed"><parent link="hand"/><child link="tcp"/><origin xyz="0.28 0 0"/></joint>
</robot>
"""
TINY_ARM = {"joints": ["shoulder", "elbow", "wrist"], "tcp": "tcp"}
LOCK = {"wheel_joint": 0.0}
PRIM_URDF_LINE = 'urdf = "prim.urdf"'
PRIM_LOCK = "[lock]\nwheel_joint = 0.0\n"
PRIM_SPEC = f"""name = "prim"
{PRIM_URDF_LINE}

{PRIM_LOCK}
[[segments]]
name = "torso"
frame = "torso"
a = [0.0, 0.0, 0.0]
b = [0.0, 0.0, 0.5]
radius = 0.1
"""


def tiago(c):
    """Tiago from example-robot-data (its meshes are package:// URIs), loaded on first use."""
    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    if not hasattr(c, "tiago"):
        c.tiago = wbc.robots.load("tiago")
    return c.tiago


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


# ---------------------------------------------------------------- load_spec: urdf tables, package_dirs, lock, base,
# unbounded, effort, d_start (a spec of the primitive URDF)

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
      r"robot\.toml: effort\.torso_yaw must be a torque or force limit > 0 \(N m or N\), got 0"),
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
      r"robot\.toml: d_start must be a number > 0 \(m\), got '0\.1'"),
     ("d_start true", lambda c: prim_spec(c, top="d_start = true"), SE,
      r"robot\.toml: d_start must be a number > 0 .*got True"),
     ("d_start nan", lambda c: prim_spec(c, top="d_start = nan"), SE, r"robot\.toml: d_start must be a number > 0"),
     ("d_start inf", lambda c: prim_spec(c, top="d_start = inf"), SE, r"robot\.toml: d_start must be a finite number"),
     ("d_start an array", lambda c: prim_spec(c, top="d_start = [0.1]"), SE,
      r"robot\.toml: d_start must be a number > 0"),
     )


# ---------------------------------------------------------------- wbc.model.matrix and wbc.model.neutral

def sampled_with(c, clearance):
    """The sampled pairs of the two-arm robot with other clearances."""
    return type(c.sampled)(c.sampled.names, clearance, c.sampled.adjacent)


rows("sample_pairs",
     ("robot None", lambda c: sample_pairs(None, c.segs, 20), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("robot a pinocchio Model", lambda c: sample_pairs(c.two.model, c.segs, 20), ValueError,
      r"robot must be a wbc\.Robot"),
     ("segments empty", lambda c: sample_pairs(c.two, [], 20), SE, r"skeleton has no segments"),
     ("segments 5", lambda c: sample_pairs(c.two, 5, 20), SE, r"segments must be a list of wbc\.Segment"),
     ("segments one Segment", lambda c: sample_pairs(c.two, c.segs[0], 20), SE,
      r"segments must be a list of wbc\.Segment"),
     ("segments of tuples", lambda c: sample_pairs(c.two, [("body", "body", (0, 0, 0), (0, 0, 0.5), 0.1)], 20), SE,
      r"segments\[0\] must be a wbc\.Segment"),
     ("segment frame unknown", lambda c: sample_pairs(c.two, [*c.segs, seg(4, name="x", frame="hand")], 20), SE,
      r"segment 5 \('x'\): unknown frame 'hand'"),
     ("segments of another robot", lambda c: sample_pairs(c.two, list(c.justin.skeleton.segments), 20), SE,
      r"segment 0 \('abdomen'\): unknown frame 'torso_3_link'"),
     ("samples 0", lambda c: sample_pairs(c.two, c.segs, 0), ValueError, r"samples must be an integer >= 1, got 0"),
     ("samples -1", lambda c: sample_pairs(c.two, c.segs, -1), ValueError, r"samples must be an integer >= 1"),
     ("samples 1.5", lambda c: sample_pairs(c.two, c.segs, 1.5), ValueError, r"samples must be an integer >= 1"),
     ("samples '20'", lambda c: sample_pairs(c.two, c.segs, "20"), ValueError, r"samples must be an integer >= 1"),
     ("samples True", lambda c: sample_pairs(c.two, c.segs, True), ValueError, r"samples must be an integer >= 1"),
     ("samples NaN", lambda c: sample_pairs(c.two, c.segs, NAN), ValueError, r"samples must be an integer >= 1"),
     ("samples inf", lambda c: sample_pairs(c.two, c.segs, INF), ValueError, r"samples must be an integer >= 1"),
     ("seed -1", lambda c: sample_pairs(c.two, c.segs, 20, -1), ValueError, r"seed must be an integer >= 0, got -1"),
     ("seed 1.5", lambda c: sample_pairs(c.two, c.segs, 20, 1.5), ValueError, r"seed must be an integer >= 0"),
     ("seed '0'", lambda c: sample_pairs(c.two, c.segs, 20, "0"), ValueError, r"seed must be an integer >= 0"),
     ("seed True", lambda c: sample_pairs(c.two, c.segs, 20, True), ValueError, r"seed must be an integer >= 0"),
     ("seed None", lambda c: sample_pairs(c.two, c.segs, 20, None), ValueError, r"seed must be an integer >= 0"),
     ("seed a Generator", lambda c: sample_pairs(c.two, c.segs, 20, np.random.default_rng(0)), ValueError,
      r"seed must be an integer >= 0"),
     )

rows("pair_clearance",
     ("robot None", lambda c: pair_clearance(None, c.segs, c.sampled.names, c.two.neutral()), ValueError,
      r"robot must be a wbc\.Robot"),
     ("segments empty", lambda c: pair_clearance(c.two, [], c.sampled.names, c.two.neutral()), SE,
      r"skeleton has no segments"),
     ("segments 5", lambda c: pair_clearance(c.two, 5, c.sampled.names, c.two.neutral()), SE,
      r"segments must be a list of wbc\.Segment"),
     ("names unknown segment", lambda c: pair_clearance(c.two, c.segs, [("body", "ghost")], c.two.neutral()),
      ValueError, r"unknown segment 'ghost'"),
     ("names of numbers", lambda c: pair_clearance(c.two, c.segs, [(1, 2)], c.two.neutral()), ValueError,
      r"names.*segment names"),
     ("names of three", lambda c: pair_clearance(c.two, c.segs, [("body", "l_fore", "r_fore")], c.two.neutral()),
      ValueError, r"names\[0\].*two segment names"),
     ("names a string", lambda c: pair_clearance(c.two, c.segs, "body", c.two.neutral()), ValueError,
      r"names must be a list of pairs"),
     ("names 5", lambda c: pair_clearance(c.two, c.segs, 5, c.two.neutral()), ValueError,
      r"names must be a list of pairs"),
     ("names a segment with itself", lambda c: pair_clearance(c.two, c.segs, [("body", "body")], c.two.neutral()),
      ValueError, r"itself"),
     ("q short", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.zeros(3)), ValueError,
      r"q must have shape \(4,\)"),
     ("q NaN", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.full(4, NAN)), ValueError,
      r"q must be finite"),
     ("q inf", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.full(4, INF)), ValueError,
      r"q must be finite"),
     ("q strings", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, ["0"] * 4), ValueError,
      r"q must be an array of 4 numbers"),
     ("q None", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, None), ValueError,
      r"q must have shape \(4,\)"),
     ("q 2-D", lambda c: pair_clearance(c.two, c.segs, c.sampled.names, np.zeros((1, 4))), ValueError,
      r"q must have shape \(4,\)"),
     )

rows("collision_matrix",
     ("sampled None", lambda c: collision_matrix(None, c.at_neutral, 0.1), ValueError, r"sampled must be"),
     ("sampled the clearance array", lambda c: collision_matrix(c.sampled.clearance, c.at_neutral, 0.1), ValueError,
      r"sampled must be"),
     ("neutral short", lambda c: collision_matrix(c.sampled, c.at_neutral[:2], 0.1), ValueError,
      r"neutral must be one clearance per sampled pair \(6,\), got \(2,\)"),
     ("neutral 2-D", lambda c: collision_matrix(c.sampled, c.at_neutral[None], 0.1), ValueError,
      r"neutral must be one clearance per sampled pair \(6,\), got \(1, 6\)"),
     ("neutral a number", lambda c: collision_matrix(c.sampled, 0.1, 0.1), ValueError,
      r"neutral must be one clearance per sampled pair \(6,\), got \(\)"),
     ("neutral None", lambda c: collision_matrix(c.sampled, None, 0.1), ValueError,
      r"neutral must be one clearance per sampled pair"),
     ("neutral NaN", lambda c: collision_matrix(c.sampled, np.full(6, NAN), 0.1), ValueError,
      r"neutral must be finite"),
     ("neutral strings", lambda c: collision_matrix(c.sampled, ["a"] * 6, 0.1), ValueError, r"neutral must be"),
     ("neutral bools", lambda c: collision_matrix(c.sampled, np.ones(6, dtype=bool), 0.1), ValueError,
      r"neutral must be"),
     ("sampled clearance NaN",
      lambda c: collision_matrix(sampled_with(c, np.full_like(c.sampled.clearance, NAN)), c.at_neutral, 0.1),
      ValueError, r"sampled\.clearance must be finite"),
     ("d_start 0", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.0), ValueError,
      r"d_start must be finite and > 0, got 0\.0"),
     ("d_start -1", lambda c: collision_matrix(c.sampled, c.at_neutral, -1.0), ValueError,
      r"d_start must be finite and > 0"),
     ("d_start NaN", lambda c: collision_matrix(c.sampled, c.at_neutral, NAN), ValueError,
      r"d_start must be finite and > 0"),
     ("d_start inf", lambda c: collision_matrix(c.sampled, c.at_neutral, INF), ValueError,
      r"d_start must be finite and > 0"),
     ("d_start a string", lambda c: collision_matrix(c.sampled, c.at_neutral, "0.1"), ValueError,
      r"d_start must be a number > 0"),
     ("d_start True", lambda c: collision_matrix(c.sampled, c.at_neutral, True), ValueError,
      r"d_start must be a number > 0"),
     ("d_start None", lambda c: collision_matrix(c.sampled, c.at_neutral, None), ValueError,
      r"d_start must be finite and > 0"),
     ("always 0", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, 0.0), ValueError,
      r"always must be finite and > 0"),
     ("always 1.5", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, 1.5), ValueError,
      r"always must be a fraction in \(0, 1\], got 1\.5"),
     ("always 95 (a percentage)", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, 95), ValueError,
      r"always must be a fraction in \(0, 1\]"),
     ("always NaN", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, NAN), ValueError,
      r"always must be finite and > 0"),
     ("always a string", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, "0.95"), ValueError,
      r"always must be a number > 0"),
     ("always True", lambda c: collision_matrix(c.sampled, c.at_neutral, 0.1, True), ValueError,
      r"always must be a number > 0"),
     )


def neutral_of(c, **kw):
    """find_neutral on the two-arm robot, its segments, the pair of forearms, 5 steps, with arguments changed."""
    return find_neutral(c.two, **({"segments": c.segs, "pairs": [("l_fore", "r_fore")], "iterations": 5} | kw))


rows("find_neutral",
     ("robot None", lambda c: find_neutral(None), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("robot a pinocchio Model", lambda c: find_neutral(c.two.model), ValueError, r"robot must be a wbc\.Robot"),
     ("segments 5", lambda c: neutral_of(c, segments=5), SE, r"segments must be a list of wbc\.Segment"),
     ("segments one Segment", lambda c: neutral_of(c, segments=c.segs[0]), SE,
      r"segments must be a list of wbc\.Segment"),
     ("segment frame unknown", lambda c: neutral_of(c, segments=[seg(0, frame="hand")], pairs=[]), SE,
      r"segment 0 \('body'\): unknown frame 'hand'"),
     ("pairs without segments", lambda c: neutral_of(c, segments=[]), ValueError, r"pairs"),
     ("pairs unknown segment", lambda c: neutral_of(c, pairs=[("l_fore", "ghost")]), SE,
      r"pair 0 \('l_fore', 'ghost'\): unknown segment 'ghost'"),
     ("pairs chain neighbours", lambda c: neutral_of(c, pairs=[("l_fore", "l_upper")]), SE,
      r"pair 0 \('l_fore', 'l_upper'\): chain neighbours"),
     ("pairs a string", lambda c: neutral_of(c, pairs="l_fore"), SE, r"pairs must be a list of pairs"),
     ("pairs 5", lambda c: neutral_of(c, pairs=5), SE, r"pairs must be a list of pairs"),
     ("pairs of three", lambda c: neutral_of(c, pairs=[("l_fore", "r_fore", "body")]), SE,
      r"pair 0: expected a Pair or two segment names"),
     ("targets a list", lambda c: neutral_of(c, targets=[0.3, 0.0, 1.0]), ValueError, r"targets must be a mapping"),
     ("targets a string", lambda c: neutral_of(c, targets="l_tcp"), ValueError, r"targets must be a mapping"),
     ("targets unknown frame", lambda c: neutral_of(c, targets={"hand": (0.3, 0.0, 1.0)}), ValueError,
      r"targets: unknown frames \['hand'\]; frames are \['universe', 'body', "),
     ("targets frame 5", lambda c: neutral_of(c, targets={5: (0.3, 0.0, 1.0)}), ValueError,
      r"targets: unknown frames \[5\]"),
     ("targets of two", lambda c: neutral_of(c, targets={"l_tcp": (0.3, 0.0)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers, got \(0\.3, 0\.0\)"),
     ("targets NaN", lambda c: neutral_of(c, targets={"l_tcp": (NAN, 0.0, 1.0)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets inf", lambda c: neutral_of(c, targets={"l_tcp": (0.3, INF, 1.0)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets strings", lambda c: neutral_of(c, targets={"l_tcp": ("0", "0", "1")}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets bools", lambda c: neutral_of(c, targets={"l_tcp": (True, False, True)}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets a number", lambda c: neutral_of(c, targets={"l_tcp": 1.0}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("targets 2-D", lambda c: neutral_of(c, targets={"l_tcp": [[0.3, 0.0, 1.0]]}), ValueError,
      r"targets\['l_tcp'\] \(m\) must be 3 finite numbers"),
     ("margin -0.01", lambda c: neutral_of(c, margin=-0.01), ValueError, r"margin must be finite and >= 0"),
     ("margin NaN", lambda c: neutral_of(c, margin=NAN), ValueError, r"margin must be finite and >= 0"),
     ("margin inf", lambda c: neutral_of(c, margin=INF), ValueError, r"margin must be finite and >= 0"),
     ("margin a string", lambda c: neutral_of(c, margin="0.02"), ValueError, r"margin must be a number"),
     ("margin True", lambda c: neutral_of(c, margin=True), ValueError, r"margin must be a number"),
     ("margin of two", lambda c: neutral_of(c, margin=[0.02, 0.03]), ValueError, r"margin must be a single number"),
     ("limit_margin 0.5", lambda c: neutral_of(c, limit_margin=0.5), ValueError,
      r"limit_margin must be a fraction of the range in \[0, 0\.5\), got 0\.5"),
     ("limit_margin 1.5", lambda c: neutral_of(c, limit_margin=1.5), ValueError,
      r"limit_margin must be a fraction of the range in \[0, 0\.5\)"),
     ("limit_margin -0.1", lambda c: neutral_of(c, limit_margin=-0.1), ValueError,
      r"limit_margin must be finite and >= 0"),
     ("limit_margin NaN", lambda c: neutral_of(c, limit_margin=NAN), ValueError, r"limit_margin must be finite"),
     ("limit_margin a string", lambda c: neutral_of(c, limit_margin="0.05"), ValueError,
      r"limit_margin must be a number"),
     ("limit_margin True", lambda c: neutral_of(c, limit_margin=True), ValueError, r"limit_margin must be a number"),
     ("iterations -1", lambda c: neutral_of(c, iterations=-1), ValueError, r"iterations must be an integer >= 0"),
     ("iterations 1.5", lambda c: neutral_of(c, iterations=1.5), ValueError, r"iterations must be an integer >= 0"),
     ("iterations '5'", lambda c: neutral_of(c, iterations="5"), ValueError, r"iterations must be an integer >= 0"),
     ("iterations True", lambda c: neutral_of(c, iterations=True), ValueError, r"iterations must be an integer"),
     ("iterations NaN", lambda c: neutral_of(c, iterations=NAN), ValueError, r"iterations must be an integer"),
     ("iterations inf", lambda c: neutral_of(c, iterations=INF), ValueError, r"iterations must be an integer"),
     ("damping -1", lambda c: neutral_of(c, damping=-1.0), ValueError, r"damping must be finite and >= 0"),
     ("damping NaN", lambda c: neutral_of(c, damping=NAN), ValueError, r"damping must be finite and >= 0"),
     ("damping inf", lambda c: neutral_of(c, damping=INF), ValueError, r"damping must be finite and >= 0"),
     ("damping a string", lambda c: neutral_of(c, damping="0.05"), ValueError, r"damping must be a number"),
     ("damping True", lambda c: neutral_of(c, damping=True), ValueError, r"damping must be a number"),
     ("damping a list of one", lambda c: neutral_of(c, damping=[0.05]), ValueError, r"damping must be a single number"),
     ("damping 0 with fewer task rows than joints",
      lambda c: neutral_of(c, damping=0.0, pairs=[], targets={"l_tcp": (0.3, 0.0, 1.0)}), ValueError, r"damping"),
     )


# ---------------------------------------------------------------- wbc.model.fit

rows("Capsule",
     ("a of two", lambda c: Capsule((0, 0), (0, 0, 1), 0.1), ValueError,
      r"Capsule a must be 3 finite numbers, got \(0, 0\)"),
     ("a NaN", lambda c: Capsule((NAN, 0, 0), (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a inf", lambda c: Capsule((0, INF, 0), (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a a string", lambda c: Capsule("abc", (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a None", lambda c: Capsule(None, (0, 0, 1), 0.1), ValueError, r"Capsule a must be 3 finite numbers"),
     ("a strings", lambda c: Capsule(("0", "0", "0"), (0, 0, 1), 0.1), ValueError,
      r"Capsule a must be 3 finite numbers"),
     ("a bools", lambda c: Capsule((True, False, False), (0, 0, 1), 0.1), ValueError,
      r"Capsule a must be 3 finite numbers"),
     ("b 2-D", lambda c: Capsule((0, 0, 0), [[0, 0, 1]], 0.1), ValueError, r"Capsule b must be 3 finite numbers"),
     ("b of four", lambda c: Capsule((0, 0, 0), (0, 0, 1, 0), 0.1), ValueError, r"Capsule b must be 3 finite"),
     ("radius -0.1", lambda c: Capsule((0, 0, 0), (0, 0, 1), -0.1), ValueError,
      r"Capsule radius must be finite and >= 0"),
     ("radius NaN", lambda c: Capsule((0, 0, 0), (0, 0, 1), NAN), ValueError, r"Capsule radius must be finite"),
     ("radius inf", lambda c: Capsule((0, 0, 0), (0, 0, 1), INF), ValueError, r"Capsule radius must be finite"),
     ("radius a string", lambda c: Capsule((0, 0, 0), (0, 0, 1), "0.1"), ValueError, r"Capsule radius must be a"),
     ("radius True", lambda c: Capsule((0, 0, 0), (0, 0, 1), True), ValueError, r"Capsule radius must be a"),
     ("radius a list", lambda c: Capsule((0, 0, 0), (0, 0, 1), [0.1]), ValueError,
      r"Capsule radius must be a single number"),
     ("radius None", lambda c: Capsule((0, 0, 0), (0, 0, 1), None), ValueError, r"Capsule radius must be"),
     )

POINTS_MSG = r"points must be a finite array of shape \(n, 3\), n >= 1"
for fn_name, fn in (("enclosing_capsule", lambda p: enclosing_capsule(p, 20)), ("hull_volume", hull_volume),
                    ("enclosed_fraction", lambda p: enclosed_fraction(p, Capsule((0, 0, 0), (0, 0, 1), 0.1)))):
    rows(fn_name,
         ("points empty", lambda c, f=fn: f(np.zeros((0, 3))), ValueError, POINTS_MSG + r", got shape \(0, 3\)"),
         ("points (n, 2)", lambda c, f=fn: f(np.zeros((5, 2))), ValueError, POINTS_MSG + r", got shape \(5, 2\)"),
         ("points one point (3,)", lambda c, f=fn: f([0.0, 0.0, 0.0]), ValueError, POINTS_MSG),
         ("points 3-D", lambda c, f=fn: f(np.zeros((2, 5, 3))), ValueError, POINTS_MSG),
         ("points NaN", lambda c, f=fn: f(np.full((5, 3), NAN)), ValueError, POINTS_MSG),
         ("points inf", lambda c, f=fn: f(np.array([[INF, 0.0, 0.0], [0.0, 0.0, 0.0]])), ValueError, POINTS_MSG),
         ("points a string", lambda c, f=fn: f("abc"), ValueError, POINTS_MSG),
         ("points None", lambda c, f=fn: f(None), ValueError, POINTS_MSG),
         ("points ragged", lambda c, f=fn: f([[0, 0, 0], [1, 1]]), ValueError, POINTS_MSG),
         ("points a dict", lambda c, f=fn: f({"a": 1}), ValueError, POINTS_MSG),
         ("points bools", lambda c, f=fn: f(np.ones((5, 3), dtype=bool)), ValueError, POINTS_MSG),
         ("points numeric strings", lambda c, f=fn: f([["0", "0", "0"], ["1", "0", "0"]]), ValueError, POINTS_MSG),
         )

rows("enclosing_capsule",
     ("directions 0", lambda c: enclosing_capsule(c.points, 0), ValueError, r"directions must be an integer >= 1"),
     ("directions -1", lambda c: enclosing_capsule(c.points, -1), ValueError, r"directions must be an integer >= 1"),
     ("directions 1.5", lambda c: enclosing_capsule(c.points, 1.5), ValueError, r"directions must be an integer"),
     ("directions '200'", lambda c: enclosing_capsule(c.points, "200"), ValueError, r"directions must be an integer"),
     ("directions True", lambda c: enclosing_capsule(c.points, True), ValueError, r"directions must be an integer"),
     ("directions NaN", lambda c: enclosing_capsule(c.points, NAN), ValueError, r"directions must be an integer"),
     )

rows("enclosed_fraction",
     ("capsule a tuple", lambda c: enclosed_fraction(c.points, ((0, 0, 0), (0, 0, 1), 0.1)), ValueError,
      r"capsule must be a wbc\.model\.fit\.Capsule, got \(\(0, 0, 0\)"),
     ("capsule None", lambda c: enclosed_fraction(c.points, None), ValueError, r"capsule must be a wbc\.model\.fit"),
     ("capsule a coal Capsule", lambda c: enclosed_fraction(c.points, coal.Capsule(0.1, 1.0)), ValueError,
      r"capsule must be a wbc\.model\.fit\.Capsule"),
     ("tol -1e-6", lambda c: enclosed_fraction(c.points, c.capsule, -1e-6), ValueError, r"tol must be finite and >= 0"),
     ("tol NaN", lambda c: enclosed_fraction(c.points, c.capsule, NAN), ValueError, r"tol must be finite and >= 0"),
     ("tol inf", lambda c: enclosed_fraction(c.points, c.capsule, INF), ValueError, r"tol must be finite and >= 0"),
     ("tol a string", lambda c: enclosed_fraction(c.points, c.capsule, "1e-6"), ValueError, r"tol must be a number"),
     ("tol True", lambda c: enclosed_fraction(c.points, c.capsule, True), ValueError, r"tol must be a number"),
     ("tol a list", lambda c: enclosed_fraction(c.points, c.capsule, [1e-6]), ValueError,
      r"tol must be a single number"),
     )

GEOM_MSG = r"geom must be a coal mesh \(BVHModel\*, Convex\) or a Box, Sphere, Ellipsoid, Capsule, Cylinder or Cone"
BOX = coal.Box(0.1, 0.2, 0.3)
rows("geometry_points",
     ("geom None", lambda c: geometry_points(None), ValueError, GEOM_MSG + r", got NoneType"),
     ("geom a string", lambda c: geometry_points("box"), ValueError, GEOM_MSG + r", got str"),
     ("geom an array of points", lambda c: geometry_points(c.points), ValueError, GEOM_MSG + r", got ndarray"),
     ("geom a GeometryObject (not its .geometry)",
      lambda c: geometry_points(c.prim_collision.geometryObjects[0]), ValueError, GEOM_MSG + r", got GeometryObject"),
     ("geom a Plane", lambda c: geometry_points(coal.Plane(np.array([0.0, 0.0, 1.0]), 0.0)), ValueError,
      GEOM_MSG + r", got Plane"),
     ("geom a mesh without vertices", lambda c: geometry_points(coal.BVHModelOBBRSS()), ValueError,
      r"geom: a mesh without vertices"),
     ("mesh_scale 0", lambda c: geometry_points(BOX, (0, 1, 1)), ValueError,
      r"mesh_scale must be 3 finite numbers > 0, got \(0, 1, 1\)"),
     ("mesh_scale -1", lambda c: geometry_points(BOX, (-1, 1, 1)), ValueError,
      r"mesh_scale must be 3 finite numbers > 0"),
     ("mesh_scale NaN", lambda c: geometry_points(BOX, (NAN, 1, 1)), ValueError, r"mesh_scale must be 3 finite"),
     ("mesh_scale inf", lambda c: geometry_points(BOX, (1, INF, 1)), ValueError, r"mesh_scale must be 3 finite"),
     ("mesh_scale of two", lambda c: geometry_points(BOX, (1, 1)), ValueError, r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale a number", lambda c: geometry_points(BOX, 2.0), ValueError, r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale a string", lambda c: geometry_points(BOX, "111"), ValueError, r"mesh_scale must be 3 finite"),
     ("mesh_scale None", lambda c: geometry_points(BOX, None), ValueError, r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale strings", lambda c: geometry_points(BOX, ("1", "1", "1")), ValueError,
      r"mesh_scale must be 3 finite numbers"),
     ("mesh_scale bools", lambda c: geometry_points(BOX, (True, True, True)), ValueError,
      r"mesh_scale must be 3 finite"),
     )


def fit(c, **kw):
    """fit_capsules of the primitive robot's collision shapes with arguments changed."""
    return fit_capsules(kw.pop("model", c.prim.model), kw.pop("collision", c.prim_collision), **kw)


rows("fit_capsules",
     ("model None", lambda c: fit(c, model=None), ValueError, r"model must be a pinocchio\.Model, got None"),
     ("model a wbc.Robot", lambda c: fit(c, model=c.prim), ValueError, r"model must be a pinocchio\.Model"),
     ("collision None", lambda c: fit(c, collision=None), ValueError,
      r"collision must be a pinocchio\.GeometryModel, got None"),
     ("collision a list", lambda c: fit(c, collision=[]), ValueError, r"collision must be a pinocchio\.GeometryModel"),
     ("collision a string", lambda c: fit(c, collision="collision"), ValueError, r"collision must be a pinocchio"),
     ("visual a string", lambda c: fit(c, visual="visual"), ValueError,
      r"visual must be a pinocchio\.GeometryModel or None, got 'visual'"),
     ("visual a list", lambda c: fit(c, visual=[]), ValueError, r"visual must be a pinocchio\.GeometryModel or None"),
     ("collision of another model", lambda c: fit(c, model=c.two.model), ValueError,
      r"collision: geometry object '.*': its parentFrame '.*' is on joint '.*', its parentJoint is"),
     ("merge_below -0.01", lambda c: fit(c, merge_below=-0.01), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below NaN", lambda c: fit(c, merge_below=NAN), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below inf", lambda c: fit(c, merge_below=INF), ValueError, r"merge_below must be finite and >= 0"),
     ("merge_below a string", lambda c: fit(c, merge_below="0.03"), ValueError, r"merge_below must be a number"),
     ("merge_below True", lambda c: fit(c, merge_below=True), ValueError, r"merge_below must be a number"),
     ("merge_below a list", lambda c: fit(c, merge_below=[0.03]), ValueError, r"merge_below must be a single number"),
     ("split_above 0", lambda c: fit(c, split_above=0.0), ValueError, r"split_above must be finite and > 0"),
     ("split_above -1", lambda c: fit(c, split_above=-1.0), ValueError, r"split_above must be finite and > 0"),
     ("split_above NaN", lambda c: fit(c, split_above=NAN), ValueError, r"split_above must be finite and > 0"),
     ("split_above -inf", lambda c: fit(c, split_above=-INF), ValueError, r"split_above must be finite and > 0"),
     ("split_above a string", lambda c: fit(c, split_above="2.5"), ValueError, r"split_above must be a number > 0"),
     ("split_above True", lambda c: fit(c, split_above=True), ValueError, r"split_above must be a number > 0"),
     ("max_split 0", lambda c: fit(c, max_split=0), ValueError, r"max_split must be an integer >= 1, got 0"),
     ("max_split 1.5", lambda c: fit(c, max_split=1.5), ValueError, r"max_split must be an integer >= 1"),
     ("max_split '3'", lambda c: fit(c, max_split="3"), ValueError, r"max_split must be an integer >= 1"),
     ("max_split True", lambda c: fit(c, max_split=True), ValueError, r"max_split must be an integer >= 1"),
     ("max_split NaN", lambda c: fit(c, max_split=NAN), ValueError, r"max_split must be an integer >= 1"),
     ("directions 0", lambda c: fit(c, directions=0), ValueError, r"directions must be an integer >= 1, got 0"),
     ("directions -5", lambda c: fit(c, directions=-5), ValueError, r"directions must be an integer >= 1"),
     ("directions 1.5", lambda c: fit(c, directions=1.5), ValueError, r"directions must be an integer >= 1"),
     ("directions '200'", lambda c: fit(c, directions="200"), ValueError, r"directions must be an integer >= 1"),
     ("directions True", lambda c: fit(c, directions=True), ValueError, r"directions must be an integer >= 1"),
     )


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

rows("preview",
     ("robot None", lambda c: preview(None), ValueError, r"robot must be a wbc\.Robot"),
     ("path a folder", lambda c: preview(c.two, c.tmp), ValueError, r"path"),
     ("path 5", lambda c: preview(c.two, 5), ValueError, r"path must be"),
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

rows("preview_html",
     ("robot None", lambda c: viz.preview_html(None), ValueError, r"robot must be a wbc\.Robot, got None"),
     ("robot a pinocchio Model", lambda c: viz.preview_html(c.two.model), ValueError, r"robot must be a wbc\.Robot"),
     ("q short", lambda c: viz.preview_html(c.two, np.zeros(3)), ValueError,
      r"q must have shape \(4,\) for robot 'two_arm', got \(3,\)"),
     ("q NaN", lambda c: viz.preview_html(c.two, np.full(4, NAN)), ValueError, r"q must be finite"),
     ("q inf", lambda c: viz.preview_html(c.two, np.full(4, INF)), ValueError, r"q must be finite"),
     ("q strings", lambda c: viz.preview_html(c.two, ["0"] * 4), ValueError, r"q must be an array of 4 numbers"),
     ("q bools", lambda c: viz.preview_html(c.two, [True] * 4), ValueError, r"q must be an array of 4 numbers"),
     ("q 2-D", lambda c: viz.preview_html(c.two, np.zeros((1, 4))), ValueError, r"q must have shape \(4,\)"),
     ("d_start 0", lambda c: viz.preview_html(c.two, None, None, 0.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start -1", lambda c: viz.preview_html(c.two, None, None, -1.0), ValueError, r"d_start must be finite and > 0"),
     ("d_start NaN", lambda c: viz.preview_html(c.two, None, None, NAN), ValueError, r"d_start must be finite and > 0"),
     ("d_start inf", lambda c: viz.preview_html(c.two, None, None, INF), ValueError, r"d_start must be finite and > 0"),
     ("d_start a string", lambda c: viz.preview_html(c.two, None, None, "0.3"), ValueError,
      r"d_start must be a number > 0"),
     ("d_start True", lambda c: viz.preview_html(c.two, None, None, True), ValueError, r"d_start must be a number > 0"),
     ("path a folder", lambda c: viz.preview_html(c.two, None, c.tmp), ValueError, r"path"),
     ("path in a missing folder", lambda c: viz.preview_html(c.two, None, c.tmp / "nowhere" / "page.html"), ValueError,
      r"path"),
     ("path 5", lambda c: viz.preview_html(c.two, None, 5), ValueError, r"path must be"),
     )


ALL = [p for table in ROWS.values() for p in table]


def _check_row(c, call, error, match):
    if error is None:
        call(c)  # a documented conversion: the call asserts its result
        return
    with pytest.raises(error, match=match):
        call(c)


@pytest.mark.parametrize("call, error, match", ALL)
def test_bad_input(request, c, call, error, match):
    if request.node.get_closest_marker("xfail") is None:
        _check_row(c, call, error, match)
        return
    try:
        _check_row(c, call, error, match)
    except (Exception, pytest.fail.Exception) as exc:
        # a known gap, its reason in the row: fail with one line, not the traceback pytest would
        # otherwise format from this long module for each of these rows (~70 ms each)
        pytest.fail(" ".join(f"{type(exc).__name__}: {exc}".split())[:1000], pytrace=False)


def test_the_table_is_large_and_ids_are_distinct():
    ids = [p.id for p in ALL]
    assert len(ids) == len(set(ids))
    assert len(ALL) >= 250, {entry: len(table) for entry, table in ROWS.items()}


def test_read_only_views_do_not_stop_the_gains_from_acting(c):
    """The read-only properties are views of what the kernels read: setting a gain changes the torque."""
    st = wbc.State(c.justin)
    q = c.q.copy()
    q[0] += 0.1
    st.update(q, c.v)
    task = posture(c, stiffness=1.0, damping=0.0)
    before = task.torque(st).copy()
    task.stiffness = 3.0
    np.testing.assert_allclose(task.torque(st), 3.0 * before)
    assert re.search("read-only", JointPosture.stiffness.__doc__)
