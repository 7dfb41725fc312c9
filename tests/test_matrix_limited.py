"""The opt-in "limited" rule of the sampled collision matrix (wbc.model.matrix, ``wbc skeleton
--limited``) against independent recomputations: joints apart from a hand-written walk of the tree
to the common ancestor, the rule's criterion re-derived pair by pair from the same samples (the
primitive robot generated afresh, the shipped G1 on a fresh seed), an exhaustive search over the
joints between each excluded pair (a grid then L-BFGS-B, within the limits: they cannot touch),
the rule at its thresholds on hand-made clearances, the flag off giving the matrix without the
rule, the command line and the comments, and the SRDF export (MoveIt's "Never")."""

from __future__ import annotations

import re
import tomllib
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from primitive_robot import primitive_urdf
from scipy.optimize import minimize
from wbc.robots import load_spec

import wbc
from wbc import cli
from wbc.geometry import closest_points
from wbc.model import export
from wbc.model.generate import skeleton_from_urdf
from wbc.model.matrix import (
    LIMITED_JOINTS,
    LIMITED_MARGIN,
    NEVER_MARGIN,
    REASONS,
    TOUCH,
    PairSamples,
    collision_matrix,
    explain,
    joints_apart,
    pair_clearance,
    sample_pairs,
)
from wbc.model.urdf import example_robot_data


def need_robot_data():
    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")


# --- independent recomputations ------------------------------------------------------------------

def path_joints(model: pin.Model, a: int, b: int) -> list[int]:
    """The joints between joint a and joint b: each side's walk up to their lowest common ancestor."""
    up_a, up_b = [a], [b]
    while up_a[-1] > 0:
        up_a.append(model.parents[up_a[-1]])
    while up_b[-1] > 0:
        up_b.append(model.parents[up_b[-1]])
    common = next(j for j in up_a if j in up_b)
    return up_a[:up_a.index(common)] + up_b[:up_b.index(common)]


def segment_joint(robot, name: str) -> int:
    s = next(s for s in robot.skeleton.segments if s.name == name)
    return robot.model.frames[robot.model.getFrameId(s.frame)].parentJoint


def brute_rule(robot, sampled: PairSamples, neutral: np.ndarray, d_start: float) -> set[frozenset[str]]:
    """The pairs the limited rule should exclude: kept by the other rules, at most LIMITED_JOINTS
    joints between them (counted here by degrees of freedom along the walked path), and clearance
    >= LIMITED_MARGIN in every sample and at neutral."""
    kept, _ = collision_matrix(sampled, neutral, d_start)
    kept = {frozenset(p) for p in kept}
    out = set()
    for k, (a, b) in enumerate(sampled.names):
        path = path_joints(robot.model, segment_joint(robot, a), segment_joint(robot, b))
        dofs = sum(robot.model.joints[j].nv for j in path)
        low = min(float(np.min(sampled.clearance[:, k])), float(neutral[k]))
        if frozenset((a, b)) in kept and dofs <= LIMITED_JOINTS and low >= LIMITED_MARGIN:
            out.add(frozenset((a, b)))
    return out


def exhaustive_min(robot, a: str, b: str, grid: int = 41) -> float:
    """The smallest clearance (m) of segments a and b over the joints between them within their
    limits (every other joint at neutral: it moves both alike), from a grid and L-BFGS-B from its
    five best points; the capsules from pinocchio's frame placements (data.oMf)."""
    model = robot.model
    data = model.createData()
    seg = {s.name: s for s in robot.skeleton.segments}
    path = path_joints(model, segment_joint(robot, a), segment_joint(robot, b))
    assert all(model.joints[j].nq == model.joints[j].nv == 1 for j in path)
    idx = [model.joints[j].idx_q for j in path]
    lo, hi = model.lowerPositionLimit[idx], model.upperPositionLimit[idx]
    q0 = robot.full(robot.neutral())

    def clearance(x):
        q = q0.copy()
        q[idx] = x
        pin.framesForwardKinematics(model, data, q)
        ends = []
        for s in (seg[a], seg[b]):
            M = data.oMf[model.getFrameId(s.frame)]
            ends += [M.act(np.asarray(s.a, dtype=float))[None], M.act(np.asarray(s.b, dtype=float))[None]]
        return float(closest_points(*ends)[4][0] - seg[a].radius - seg[b].radius)

    axes = np.meshgrid(*[np.linspace(lo_k, hi_k, grid) for lo_k, hi_k in zip(lo, hi, strict=True)], indexing="ij")
    points = np.stack([x.ravel() for x in axes], axis=1)
    values = np.array([clearance(x) for x in points])
    best = float(values.min())
    for k in np.argsort(values)[:5]:
        best = min(best, float(minimize(clearance, points[k], method="L-BFGS-B",
                                        bounds=list(zip(lo, hi, strict=True))).fun))
    return best


# --- joints apart ----------------------------------------------------------------------------------

def test_joints_apart_counts_the_joints_between_two_bodies(tmp_path):
    model = wbc.model.urdf.load_urdf(primitive_urdf(tmp_path / "p.urdf"), lock={"wheel_joint": 0.0})[0]
    j = {model.names[k]: k for k in range(model.njoints)}
    assert joints_apart(model, j["torso_yaw"], j["torso_yaw"]) == 0
    assert joints_apart(model, 0, j["torso_yaw"]) == 1                       # the fixed base and the torso
    assert joints_apart(model, j["torso_yaw"], j["left_shoulder_yaw"]) == 2  # a grandchild
    assert joints_apart(model, j["left_shoulder_pitch"], j["right_shoulder_pitch"]) == 2  # two children of one
    assert joints_apart(model, j["left_elbow"], j["right_shoulder_yaw"]) == 5
    for a in range(model.njoints):
        for b in range(model.njoints):
            assert joints_apart(model, a, b) == joints_apart(model, b, a) == len(path_joints(model, a, b))
    for bad in (-1, model.njoints, 1.0, True, "torso_yaw"):
        with pytest.raises(ValueError, match="a must be a joint index"):
            joints_apart(model, bad, 0)


# --- the rule against a brute-force recomputation ------------------------------------------------

@pytest.fixture(scope="module")
def primitive(tmp_path_factory):
    urdf = primitive_urdf(tmp_path_factory.mktemp("prim") / "prim.urdf")
    on = skeleton_from_urdf(urdf, lock={"wheel_joint": 0.0}, samples=300, seed=3, limited=True)
    off = skeleton_from_urdf(urdf, lock={"wheel_joint": 0.0}, samples=300, seed=3)
    return urdf, on, off


def _rule_matches_brute_force(robot, samples: int, seed: int):
    segments = robot.skeleton.segments
    sampled = sample_pairs(robot, segments, samples, seed)
    neutral = pair_clearance(robot, segments, sampled.names, robot.neutral())
    expected = brute_rule(robot, sampled, neutral, 0.10)
    kept, excluded = collision_matrix(sampled, neutral, 0.10, limited=True)
    limited = {frozenset((e.a, e.b)): e for e in excluded if e.reason == "limited"}
    assert set(limited) == expected
    by_name = {frozenset(p): k for k, p in enumerate(sampled.names)}
    for key, e in limited.items():
        col = sampled.clearance[:, by_name[key]]
        assert e.apart == len(path_joints(robot.model, segment_joint(robot, e.a), segment_joint(robot, e.b)))
        assert 1 <= e.apart <= LIMITED_JOINTS and e.contacts == 0 and e.samples == samples
        assert e.min_clearance == min(col.min(), neutral[by_name[key]]) and e.min_clearance >= LIMITED_MARGIN
    # every pair kept within LIMITED_JOINTS comes closer than the margin somewhere
    for a, b in kept:
        k = by_name[frozenset((a, b))]
        if len(path_joints(robot.model, segment_joint(robot, a), segment_joint(robot, b))) <= LIMITED_JOINTS:
            assert min(sampled.clearance[:, k].min(), neutral[k]) < LIMITED_MARGIN
    # the flag off: the same matrix with the limited pairs kept, every other reason unchanged
    kept_off, excluded_off = collision_matrix(sampled, neutral, 0.10)
    assert repr(collision_matrix(sampled, neutral, 0.10, limited=False)) == repr((kept_off, excluded_off))
    assert sorted(kept_off) == sorted(kept + [(e.a, e.b) for e in limited.values()])
    same = [e for e in excluded if e.reason != "limited"]
    assert [(e.a, e.b, e.reason, e.contacts) for e in same] == [(e.a, e.b, e.reason, e.contacts) for e in excluded_off]
    return limited


def test_the_rule_is_its_criterion_on_the_primitive_robot(primitive):
    _, on, _ = primitive
    limited = _rule_matches_brute_force(on.robot, 300, 5)
    assert {frozenset(("left_shoulder", "left_fore")), frozenset(("right_shoulder", "right_fore"))} <= set(limited)


def test_the_rule_is_its_criterion_on_g1():
    need_robot_data()
    limited = _rule_matches_brute_force(wbc.robots.load("g1"), 300, 11)
    assert frozenset(("pelvis", "waist_roll_link")) in limited
    assert frozenset(("left_shoulder_pitch_link", "left_shoulder_yaw_link")) in limited


def test_what_the_rule_drops_cannot_touch_within_the_limits(primitive):
    """An exhaustive search over the joints between each excluded pair finds them apart: the
    samples' smallest clearance is at most a few mm above the true one, well within the margin."""
    _, on, _ = primitive
    for e in (e for e in on.exclusions if e.reason == "limited"):
        true = exhaustive_min(on.robot, e.a, e.b)
        assert 0.0 < true <= e.min_clearance + 1e-9 and e.min_clearance - true < LIMITED_MARGIN, (e, true)


@pytest.mark.parametrize("name", ["g1_full", "talos_full"])
def test_the_shipped_full_bodies_drop_only_pairs_their_limits_keep_apart(name):
    """The shipped full bodies are generated with --limited: every limited pair is at most
    LIMITED_JOINTS joints apart (so never of the two arms, nor an arm and a leg), its comment's
    clearance is at least the margin, and an exhaustive search over the joints between a sample of
    them (the closest ones) finds them apart; no pair of the two arms is limited."""
    need_robot_data()
    robot = wbc.robots.load(name)
    text = (wbc.robots.HERE / name / "robot.toml").read_text()
    assert re.match(r"# Generated by `wbc skeleton \S+ --base free .*--limited -o robots/", text)
    rows = re.findall(r'\["([^"]+)", "([^"]+)"\],\s+# limited: (\d) joints apart, clearance >= ([\d.]+) m in all '
                      r"2000 samples \(their joints' limits keep them apart\)", text)
    assert len(rows) >= 10
    arm_of = {j: arm for arm, spec in robot.arms.items() for j in spec.joints}
    for a, b, apart, low in rows:
        ja, jb = segment_joint(robot, a), segment_joint(robot, b)
        assert int(apart) == joints_apart(robot.model, ja, jb) == len(path_joints(robot.model, ja, jb)) <= 2
        assert float(low) >= LIMITED_MARGIN
        arms = {arm_of.get(robot.model.names[j]) for j in (ja, jb)} - {None}
        assert len(arms) <= 1, (a, b)  # never the two arms
        legs = [any(w in robot.model.names[j] for w in ("hip", "knee", "ankle", "leg")) for j in (ja, jb)]
        assert not (arms and any(legs)), (a, b)  # never an arm and a leg
    for a, b, _, _ in sorted(rows, key=lambda r: float(r[3]))[:3]:
        assert exhaustive_min(robot, a, b, grid=31) > 0.01


# --- thresholds on hand-made clearances ------------------------------------------------------------

def test_the_rule_at_its_thresholds():
    d = 0.10
    cols = {("at", "margin"): ([0.05] * 9 + [LIMITED_MARGIN], 2),
            ("below", "margin"): ([0.05] * 9 + [np.nextafter(LIMITED_MARGIN, 0.0)], 2),
            ("three", "apart"): ([0.05] * 10, 3),
            ("one", "apart"): ([0.02] * 10, 1),
            ("never", "wins"): ([NEVER_MARGIN * d] * 10, 2),
            ("always", "wins"): ([TOUCH] * 10, 2),
            ("neutral", "low"): ([0.05] * 10, 2)}
    names = list(cols)
    sampled = PairSamples(names, np.array([cols[p][0] for p in names]).T, [("x", "y")],
                          np.array([cols[p][1] for p in names]))
    neutral = np.array([0.5 if p != ("neutral", "low") else 0.004 for p in names])
    kept, excluded = collision_matrix(sampled, neutral, d, limited=True)
    why = {(e.a, e.b): e.reason for e in excluded}
    assert why == {("x", "y"): "adjacent", ("at", "margin"): "limited", ("one", "apart"): "limited",
                   ("never", "wins"): "never", ("always", "wins"): "always"}
    assert sorted(kept) == sorted([("below", "margin"), ("three", "apart"), ("neutral", "low")])
    assert collision_matrix(sampled, neutral, d, limited=True, limited_joints=3)[0] == [("below", "margin"),
                                                                                          ("neutral", "low")]
    assert ("below", "margin") not in collision_matrix(sampled, neutral, d, limited=True, limited_margin=0.004)[0]
    e = next(e for e in excluded if e.reason == "limited")
    assert e.why(d) == ("limited: 2 joints apart, clearance >= 0.0050 m in all 10 samples (their joints' limits "
                        "keep them apart)")
    assert "limited" in REASONS


@pytest.mark.parametrize("kwargs, message", [
    (dict(limited=1), "limited must be True or False"), (dict(limited="yes"), "limited must be True or False"),
    (dict(limited=True, limited_joints=0), "limited_joints"),
    (dict(limited=True, limited_joints=2.0), "limited_joints"),
    (dict(limited=True, limited_margin=0.0), "limited_margin"),
    (dict(limited=True, limited_margin=float("nan")), "limited_margin")])
def test_bad_rule_arguments_raise_naming_them(kwargs, message):
    sampled = PairSamples([("a", "b")], np.full((4, 1), 0.05), [], np.array([2]))
    with pytest.raises(ValueError, match=message):
        collision_matrix(sampled, np.array([0.05]), 0.1, **kwargs)


def test_the_rule_needs_the_joint_counts():
    sampled = PairSamples([("a", "b")], np.full((4, 1), 0.05), [])
    assert collision_matrix(sampled, np.array([0.05]), 0.1)[0] == [("a", "b")]  # off: not needed
    with pytest.raises(ValueError, match="sampled.apart is None"):
        collision_matrix(sampled, np.array([0.05]), 0.1, limited=True)
    with pytest.raises(ValueError, match="sampled.apart must be one joint count per sampled pair"):
        collision_matrix(PairSamples([("a", "b")], np.full((4, 1), 0.05), [], np.array([2, 2])),
                         np.array([0.05]), 0.1, limited=True)


# --- the generator, the command line, explain and the SRDF ----------------------------------------

def test_the_flag_off_is_the_generation_without_the_rule(primitive):
    _, on, off = primitive
    assert not off.limited and on.limited and "limited" not in off.toml() and "limited" not in off.report()
    np.testing.assert_array_equal(on.neutral.q, off.neutral.q)  # the neutral is searched as without the rule
    limited = [(e.a, e.b) for e in on.exclusions if e.reason == "limited"]
    assert limited and sorted(off.pairs) == sorted(on.pairs + limited)
    assert [repr(e) for e in on.exclusions if e.reason != "limited"] == [repr(e) for e in off.exclusions]
    assert f"{len(limited)} limited (of 300 samples" in on.report()
    spec = tomllib.loads(on.toml())
    assert sorted(map(tuple, spec["exclude"])) == sorted((e.a, e.b) for e in on.exclusions)
    with pytest.raises(ValueError, match="limited must be True or False"):
        skeleton_from_urdf(primitive[0], lock={"wheel_joint": 0.0}, samples=10, limited="yes")


def test_the_cli_flag_is_on_the_command_line_and_in_the_comments(tmp_path, capsys):
    args = cli.parser().parse_args(["skeleton", "r.urdf", "--base", "free", "--limited", "-o", "x.toml"])
    assert args.limited and cli._skeleton_command(args) == "wbc skeleton r.urdf --base free --limited -o x.toml"
    assert not cli.parser().parse_args(["skeleton", "r.urdf"]).limited
    urdf = primitive_urdf(tmp_path / "prim.urdf")
    for flag, spec in (([], tmp_path / "off.toml"), (["--limited"], tmp_path / "on.toml")):
        assert cli.main(["skeleton", str(urdf), "--lock", "wheel_joint=0", "--samples", "300", "--seed", "3", *flag,
                         "-o", str(spec)]) == 0
    on, off = (tmp_path / "on.toml").read_text(), (tmp_path / "off.toml").read_text()
    assert re.match(r"# Generated by `wbc skeleton \S+prim\.urdf --samples 300 --seed 3 --lock wheel_joint=0 "
                    r"--limited -o \S+on\.toml`", on)
    assert "--limited" not in off and "limited:" not in off
    lines = [line for line in on.splitlines() if "# limited:" in line]
    assert lines and all(re.search(r"# limited: 2 joints apart, clearance >= \d\.\d{4} m in all 300 samples \(their "
                                   r"joints' limits keep them apart\)$", line) for line in lines)
    assert "limited (of 300 samples" in capsys.readouterr().out


def test_explain_names_the_limited_pairs_of_a_spec(primitive, tmp_path):
    _, on, _ = primitive
    spec = tmp_path / "robot.toml"
    spec.write_text(on.toml(spec))
    robot = load_spec(spec)
    why = {frozenset((e.a, e.b)): e.reason for e in explain(robot, samples=300, seed=3)}
    for e in on.exclusions:
        assert why[frozenset((e.a, e.b))] == e.reason
    assert "user" not in why.values()
    off = {frozenset((e.a, e.b)): e.reason for e in explain(robot, samples=300, seed=3, limited=False)}
    assert {k for k, r in off.items() if r == "user"} == {k for k, r in why.items() if r == "limited"}


def test_the_srdf_says_never_for_a_limited_pair(primitive, tmp_path):
    _, on, _ = primitive
    assert export.MOVEIT_REASONS["limited"] == "Never"
    srdf = tmp_path / "prim.srdf"
    on.export(srdf=srdf)
    text = srdf.read_text()
    links = export.segment_links(on.robot)
    reasons = {frozenset((d.get("link1"), d.get("link2"))): d.get("reason")
               for d in ET.fromstring(text).iter("disable_collisions")}
    for e in (e for e in on.exclusions if e.reason == "limited"):
        for la in links[e.a]:
            for lb in links[e.b]:
                assert reasons[frozenset((la, lb))] == "Never"
    assert re.search(r'reason="Never"/>\s*<!-- [^>]*limited: 2 joints apart', text)


def test_the_full_bodies_rest_without_the_limited_springs():
    """G1's pairs its joints' limits keep apart (the pelvis from the waist roll link at 1.4 cm, a
    shoulder's pitch from its yaw link, a hip's pitch from its yaw link), which pushed 40-52 N each
    at rest, are out of its skeleton; its torso and shoulder roll links, which the samples find in
    contact (the arm rolled in), stay. The avoidance's total push at the standing neutral (60 N at
    contact) is then under 550 N on G1 (980 N with them) and 350 N on TALOS (586 N)."""
    need_robot_data()
    g1 = wbc.robots.load("g1_full")
    pairs = {frozenset((p.a, p.b)) for p in g1.skeleton.pairs}
    for side in ("left", "right"):
        assert frozenset((f"{side}_shoulder_pitch_link", f"{side}_shoulder_yaw_link")) not in pairs
        assert frozenset((f"{side}_hip_pitch_link", f"{side}_hip_yaw_link")) not in pairs
        assert frozenset(("torso_link", f"{side}_shoulder_roll_link")) in pairs
    assert frozenset(("pelvis", "waist_roll_link")) not in pairs
    for name, most in (("g1_full", 550.0), ("talos_full", 350.0)):
        robot = wbc.robots.load(name)
        state = wbc.State(robot)
        state.update(robot.neutral(), np.zeros(robot.nv))
        task = wbc.tasks.SkeletonAvoidance(robot, d_start=robot.d_start, stiffness=60.0 / robot.d_start)
        task.compute(state, np.zeros(robot.nv))
        assert 0.0 < float(np.sum(task.h)) < most, name
