"""The bad-input tables' shared part: the objects the rows call (fixture ``row_objects``), the
helpers of the rows, and the table mechanics (:class:`Table`, :func:`check_row`). The tables
themselves sit in tests/test_inputs_<module>.py, one per module under test.

Each row is (id, call, expected error, regex): the call, given the shared objects, must raise a
ValueError (or its subclass wbc.SkeletonError) whose message matches the regex, which names the
offending argument or entry. A row whose expected error is None is a documented conversion or
acceptance: the call asserts the result itself. Nothing may crash (segfault, hang) or escape as a
bare KeyError, TypeError, ZeroDivisionError or IndexError: pytest.raises(ValueError) lets those
through, and they fail the row.
"""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from primitive_robot import primitive_urdf
from wbc.robots import load_spec
from wbc.tasks import CartesianImpedance, GravityCompensation, JointPosture, SkeletonAvoidance

import wbc
from wbc.model.fit import Capsule
from wbc.model.matrix import pair_clearance, sample_pairs
from wbc.model.skeleton import Segment, SkeletonError
from wbc.model.urdf import load_urdf
from wbc.qp.constraints import Constraint
from wbc.sim.scenarios import (
    justin_stack,
)

DATA = Path(__file__).parent / "data" / "two_arm"
URDF_TEXT = (DATA / "two_arm.urdf").read_text()
SPEC_TEXT = (DATA / "robot.toml").read_text()
NAN, INF = math.nan, math.inf
SE = SkeletonError
ARMS = {"left": {"joints": ["l1", "l2"], "tcp": "l_tcp"}, "right": {"joints": ["r1", "r2"], "tcp": "r_tcp"}}
NEUTRAL = {"l2": 0.3, "r2": -0.3}


@pytest.fixture(scope="session")
def row_objects(justin, tmp_path_factory):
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


PARAM = type(pytest.param(None))


class Table:
    """The rows of one test module, by entry point: ``rows = Table()``, then ``rows(entry, *table)``."""

    def __init__(self):
        self.entries: dict[str, list] = {}

    def __call__(self, entry: str, *table) -> None:
        """Register the rows of one entry point: (id, call, error, regex), or a pytest.param(call, error,
        regex, id="<entry>:<id>", marks=pytest.mark.xfail(strict=True, reason=...)) for a bad input that is
        accepted or refused without naming it (the reason says what happens instead)."""
        out = self.entries.setdefault(entry, [])
        for row in table:
            if isinstance(row, PARAM):
                assert row.id.startswith(f"{entry}:") and row.marks, row
                out.append(row)
                continue
            rid, call, err, match = row
            out.append(pytest.param(call, err, match, id=f"{entry}:{rid}"))

    @property
    def params(self) -> list:
        """Every row, as pytest params (for ``@pytest.mark.parametrize("call, error, match", rows.params)``)."""
        return [p for table in self.entries.values() for p in table]


def _run_row(c, call, error, match):
    if error is None:
        call(c)  # a documented conversion: the call asserts its result
        return
    with pytest.raises(error, match=match):
        call(c)


def check_row(request, c, call, error, match) -> None:
    """Run one row against the shared objects c."""
    if request.node.get_closest_marker("xfail") is None:
        _run_row(c, call, error, match)
        return
    try:
        _run_row(c, call, error, match)
    except (Exception, pytest.fail.Exception) as exc:
        # a known gap, its reason in the row: fail with one line, not the traceback pytest would
        # otherwise format from the table's module for each of these rows (~70 ms each)
        pytest.fail(" ".join(f"{type(exc).__name__}: {exc}".split())[:1000], pytrace=False)
