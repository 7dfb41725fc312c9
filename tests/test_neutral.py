"""find_neutral (wbc.model.neutral) checked independently: TCP positions by pinocchio's frame
placements, clearances by the brute-force-validated capsule distance of tests/test_matrix.py,
limits and midpoints from the pinocchio model's own position limits."""

from __future__ import annotations

import tomllib
import warnings

import numpy as np
import pinocchio as pin
import pytest
from primitive_robot import primitive_urdf
from test_matrix import clearances

import wbc
from wbc.model.neutral import find_neutral
from wbc.model.urdf import example_robot_data, load_urdf

TCPS = ("left_tcp", "right_tcp")


def tcp_positions(robot, q, frames) -> dict[str, np.ndarray]:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(q))
    return {f: data.oMf[robot.model.getFrameId(f)].translation.copy() for f in frames}


def model_limits(robot):
    """(lower, upper, bounded) of the robot's q from the model's position limits, by joint."""
    model = robot.model
    lo, hi, bounded = [], [], []
    for name in robot.joint_names:
        jm = model.joints[model.getJointId(name)]
        scalar = jm.nq == 1 and jm.nv == 1
        for k in range(jm.idx_q, jm.idx_q + jm.nq):
            lo.append(model.lowerPositionLimit[k] if scalar else -np.inf)
            hi.append(model.upperPositionLimit[k] if scalar else np.inf)
            bounded.append(scalar)
    return np.array(lo), np.array(hi), np.array(bounded)


def shrunk(robot, limit_margin):
    lo, hi, bounded = model_limits(robot)
    w = np.where(bounded, hi - lo, 0.0)
    return np.where(bounded, lo + limit_margin * w, -np.inf), np.where(bounded, hi - limit_margin * w, np.inf)


def midpoints(robot) -> np.ndarray:
    """Joint midpoints; coordinates without limits at pinocchio's neutral configuration."""
    lo, hi, bounded = model_limits(robot)
    model = robot.model
    neutral = pin.neutral(model)
    q = []
    for name in robot.joint_names:
        jm = model.joints[model.getJointId(name)]
        q += list(neutral[jm.idx_q:jm.idx_q + jm.nq])
    q = np.array(q)
    q[bounded] = 0.5 * (lo[bounded] + hi[bounded])
    return q


def independent_one_dof(robot, coupled) -> list[str]:
    """The model's joints with one coordinate and one velocity, less the coupled ones."""
    model = robot.model
    return [model.names[j] for j in range(1, model.njoints)
            if model.joints[j].nq == 1 and model.joints[j].nv == 1 and model.names[j] not in coupled]


def justin_pairs(robot):
    return robot.skeleton.segments, [(p.a, p.b) for p in robot.skeleton.pairs]


def reachable_targets(robot, rng, spread):
    """TCP positions of a random configuration within the shrunk limits (spread: the fraction of the
    range around the midpoints it is drawn from) whose pairs are 5 cm clear."""
    segs, pairs = justin_pairs(robot)
    lo, hi = shrunk(robot, 0.05)
    while True:
        q0 = 0.5 * (lo + hi) + spread * 0.5 * (hi - lo) * rng.uniform(-1.0, 1.0, len(lo))
        if clearances(robot, segs, pairs, q0).min() > 0.05:
            return q0, tcp_positions(robot, q0, TCPS)


def check_result(robot, res, targets, segments, pairs, limit_margin=0.05):
    """Independent (TCP errors (m), clearances (m)) of a result; asserts what holds whatever the
    targets: q inside the shrunk limits (the coupled joints inside the model's), the reported
    tcp_error and min_clearance true."""
    lo, hi = shrunk(robot, limit_margin)
    assert np.all(res.q >= lo - 1e-12) and np.all(res.q <= hi + 1e-12)
    qm = robot.full(res.q)
    assert np.all(qm >= robot.model.lowerPositionLimit - 1e-9) and np.all(qm <= robot.model.upperPositionLimit + 1e-9)
    at = tcp_positions(robot, res.q, targets)
    err = {f: float(np.linalg.norm(at[f] - np.asarray(p))) for f, p in targets.items()}
    assert set(res.tcp_error) == set(targets)
    for f in targets:
        assert res.tcp_error[f] == pytest.approx(err[f], abs=1e-9)
    c = clearances(robot, segments, pairs, res.q)
    assert res.min_clearance == pytest.approx(c.min(), abs=1e-6)
    return err, c


def check_margin(c, margin, what, pairs=None) -> None:
    """Every clearance in c at least half the margin (the posture returned is the best met, clearance
    counted up to half the margin: a pair held just under the margin by its own row counts as clear);
    a clearance under the margin itself is reported as a warning, not hidden."""
    worst = float(c.min())
    where = dict(zip(pairs, c.round(4).tolist(), strict=True)) if pairs else worst
    assert worst >= 0.5 * margin - 1e-6, (what, where)
    if worst < margin - 1e-6:
        warnings.warn(f"{what}: smallest clearance {worst:.4f} m is under the margin {margin} m", stacklevel=2)


def test_find_neutral_reaches_targets_near_the_midpoints(justin):
    """Targets from random 5 cm-clear configurations within +-25 % of each range around the midpoints:
    every TCP within 1 cm (the solver stops at 1 mm; one of these eight stalls at 6.8 mm, see
    test_a_joint_at_its_shrunk_limit_does_not_stall_the_tcps), every pair margin clear (check_margin)."""
    segs, pairs = justin_pairs(justin)
    rng = np.random.default_rng(2024)
    for _ in range(8):
        q0, targets = reachable_targets(justin, rng, 0.5)
        res = find_neutral(justin, segs, pairs, targets=targets)
        err, c = check_result(justin, res, targets, segs, pairs)
        assert max(err.values()) < 1e-2, (q0.round(4).tolist(), err)
        check_margin(c, 0.02, f"justin near the midpoints, q0 {q0.round(4).tolist()}")


def test_find_neutral_with_targets_anywhere_in_the_range(justin):
    """Targets from 5 cm-clear configurations uniform in the shrunk limits (torso turned up to 2.7
    rad): the damped least squares is local and misses some TCP targets, reported as warnings. What
    must hold for each: limits, truthful tcp_error and min_clearance, every pair margin-clear
    (check_margin: the midpoints are, and the posture returned is the best met); and most targets
    are reached."""
    segs, pairs = justin_pairs(justin)
    rng = np.random.default_rng(7)
    trials, missed = 16, []
    for k in range(trials):
        q0, targets = reachable_targets(justin, rng, 1.0)
        res = find_neutral(justin, segs, pairs, targets=targets)
        err, c = check_result(justin, res, targets, segs, pairs)
        check_margin(c, 0.02, f"justin trial {k}, q0 {q0.round(4).tolist()}")
        if max(err.values()) >= 1e-2:
            missed.append(k)
            warnings.warn(f"justin trial {k}: q0 {q0.round(4).tolist()}: TCP errors "
                          f"{ {f: round(e * 1000, 1) for f, e in err.items()} } mm, smallest clearance "
                          f"{c.min():.4f} m after {res.iterations} steps", stacklevel=1)
    assert len(missed) <= trials // 4, missed


# seed 7, trial 8 of the test above: reachable (the configuration is 0.105 m clear, inside the limits)
# with the torso turned 2.1 rad; before 0e5fd90 the result ended in contact (abdomen-left_fore -0.0058 m,
# TCPs 246 and 129 mm off)
UNREACHED_Q0 = [2.118, -0.1622, -1.531, 1.5997, 0.5447, 1.1801, 1.8724, 2.3455, 0.9788, 1.5689, -0.5607, 0.5323,
                -1.6852, 0.9781, 1.3762, 0.7399, 0.6295]


# seed 2024, trial 7 of test_find_neutral_reaches_targets_near_the_midpoints
STALLED_Q0 = [-0.9646, 0.6659, -0.6383, 0.8013, -0.7038, -0.753, 0.8152, 0.1677, 0.0149, 0.6778, -0.29, -0.6967,
              0.2463, -0.8444, -1.1755, 0.0688, 0.6017]


def test_the_neutral_cases_are_feasible(justin):
    """What the cases below rely on (here, where a failure is not absorbed by an xfail): UNREACHED_Q0
    and STALLED_Q0 are inside the shrunk limits and 0.1 m clear, and the 0.5 m forearm has postures
    inside the shrunk limits that are 5 mm clear."""
    segs, pairs = justin_pairs(justin)
    lo, hi = shrunk(justin, 0.05)
    for q0 in (np.array(UNREACHED_Q0), np.array(STALLED_Q0)):
        assert np.all(q0 >= lo) and np.all(q0 <= hi)
        assert clearances(justin, segs, pairs, q0).min() > 0.1
    segs = inflated(justin, "left_fore", 0.5)
    assert clearances(justin, segs, pairs, midpoints(justin)).min() < -0.05
    rng = np.random.default_rng(0)
    assert any(clearances(justin, segs, pairs, rng.uniform(lo, hi)).min() > 0.005 for _ in range(3000))


def test_targets_behind_the_torso_do_not_trade_away_the_clearance(justin):
    segs, pairs = justin_pairs(justin)
    targets = tcp_positions(justin, np.array(UNREACHED_Q0), TCPS)
    res = find_neutral(justin, segs, pairs, targets=targets)
    err, c = check_result(justin, res, targets, segs, pairs)
    check_margin(c, 0.02, "justin, targets of UNREACHED_Q0", pairs)
    assert max(err.values()) < 1e-2, err


def test_a_joint_at_its_shrunk_limit_does_not_stall_the_tcps(justin):
    segs, pairs = justin_pairs(justin)
    targets = tcp_positions(justin, np.array(STALLED_Q0), TCPS)
    res = find_neutral(justin, segs, pairs, targets=targets)
    err, _ = check_result(justin, res, targets, segs, pairs)
    assert max(err.values()) < 1e-3, err


@pytest.mark.parametrize("name", ["justin", "pr2"])
def test_without_targets_the_midpoints_are_kept(name):
    """Nothing to separate: q is the midpoints (pr2's continuous joints at pinocchio's neutral), in 0 steps."""
    if name != "justin" and example_robot_data() is None:
        pytest.skip("example-robot-data is not installed")
    robot = wbc.robots.load(name)
    for res in (find_neutral(robot), find_neutral(robot, robot.skeleton.segments, [], targets=None),
                find_neutral(robot, robot.skeleton.segments, [(p.a, p.b) for p in robot.skeleton.pairs],
                             iterations=0)):
        np.testing.assert_allclose(res.q, midpoints(robot), rtol=0, atol=1e-12)
        assert res.iterations == 0 and res.tcp_error == {}
    assert find_neutral(robot).min_clearance == float("inf")


def primitive_robot(tmp_path, segments):
    model, coupling, offset = load_urdf(primitive_urdf(tmp_path / "prim.urdf"), lock={"wheel_joint": 0.0})
    arms = {s: {"joints": [f"{s}_shoulder_pitch", f"{s}_shoulder_yaw", f"{s}_elbow", f"{s}_wrist_roll",
                           f"{s}_hand_pitch"], "tcp": f"{s}_tcp"} for s in ("left", "right")}
    return wbc.Robot(model, segments, pairs=[], coupling=coupling, coupling_offset=offset, arms=arms, name="prim")


def test_midpoints_in_contact_are_separated_on_the_primitive_robot(tmp_path):
    """Forearm capsules of radius 0.2 m, 0.34 m apart at the midpoints (overlapping by 6 cm)."""
    S = wbc.Segment
    segs = [S("torso", "torso", (0, 0, 0), (0, 0, 0.5), 0.1),
            S("left_upper", "left_upper", (0, 0, 0), (0.3, 0, 0), 0.04),
            S("right_upper", "right_upper", (0, 0, 0), (0.3, 0, 0), 0.04),
            S("left_fore", "left_fore", (0, 0, 0), (0.28, 0, 0), 0.2),
            S("right_fore", "right_fore", (0, 0, 0), (0.28, 0, 0), 0.2)]
    robot = primitive_robot(tmp_path, segs)
    pairs = [("left_fore", "right_fore"), ("torso", "left_fore"), ("torso", "right_fore"),
             ("left_upper", "right_upper"), ("left_fore", "right_upper")]
    before = clearances(robot, segs, pairs, midpoints(robot))
    assert before[0] < -0.05
    res = find_neutral(robot, segs, pairs, margin=0.02)
    lo, hi = shrunk(robot, 0.05)
    assert np.all(res.q >= lo - 1e-12) and np.all(res.q <= hi + 1e-12)
    after = clearances(robot, segs, pairs, res.q)
    check_margin(after, 0.02, "primitive robot, forearms of radius 0.2 m", pairs)
    assert res.min_clearance == pytest.approx(after.min(), abs=1e-6)
    assert res.iterations >= 1


def inflated(robot, name, radius):
    return [wbc.Segment(s.name, s.frame, s.a, s.b, radius) if s.name == name else s for s in robot.skeleton.segments]


def test_midpoints_in_contact_are_separated_on_justin(justin):
    """Justin's left forearm inflated to 0.47 m radius overlaps the chest at the midpoints by 2 cm
    (random configurations reach 4 cm of clearance)."""
    segs = inflated(justin, "left_fore", 0.47)
    pairs = [(p.a, p.b) for p in justin.skeleton.pairs]
    before = clearances(justin, segs, pairs, midpoints(justin))
    assert before[pairs.index(("chest", "left_fore"))] < -0.015
    res = find_neutral(justin, segs, pairs, margin=0.02)
    lo, hi = shrunk(justin, 0.05)
    assert np.all(res.q >= lo - 1e-12) and np.all(res.q <= hi + 1e-12)
    after = clearances(justin, segs, pairs, res.q)
    check_margin(after, 0.02, "justin, left forearm of radius 0.47 m", pairs)


def test_a_margin_out_of_reach_still_ends_clear(justin):
    """Justin's left forearm at 0.5 m radius: chest-left_fore -0.051 m at the midpoints, postures 5 mm
    clear exist (test_the_neutral_cases_are_feasible), 3 cm may not. Before 0e5fd90, margin=0.03 went
    to +0.0105 m at step 3 and then diverged to chest-left_fore -0.187 m after 300 steps; the result
    must be clear and no deeper in contact than the start."""
    segs = inflated(justin, "left_fore", 0.5)
    pairs = [(p.a, p.b) for p in justin.skeleton.pairs]
    start = clearances(justin, segs, pairs, midpoints(justin)).min()
    res = find_neutral(justin, segs, pairs, margin=0.03)
    lo, hi = shrunk(justin, 0.05)
    assert np.all(res.q >= lo - 1e-12) and np.all(res.q <= hi + 1e-12)
    after = clearances(justin, segs, pairs, res.q)
    assert after.min() > 0.0 and after.min() >= start, dict(zip(pairs, after.round(4), strict=True))
    assert res.min_clearance == pytest.approx(after.min(), abs=1e-6)


@pytest.mark.parametrize("name", ["justin", "pr2"])
def test_toml_holds_every_independent_one_dof_joint(name):
    if name != "justin" and example_robot_data() is None:
        pytest.skip("example-robot-data is not installed")
    robot = wbc.robots.load(name)
    rng = np.random.default_rng(1)
    if name == "justin":
        _, targets = reachable_targets(robot, rng, 0.5)
        res = find_neutral(robot, *justin_pairs(robot), targets=targets)
    else:
        res = find_neutral(robot)
    table = tomllib.loads(res.toml())["neutral"]
    spec = tomllib.loads((wbc.robots.HERE / name / "robot.toml").read_text())
    coupled = set(spec.get("coupling", {}))
    assert robot.coupling.shape[0] - robot.coupling.shape[1] == len(coupled)  # no mimic joints besides
    joints = independent_one_dof(robot, coupled)
    assert sorted(table) == sorted(joints)
    if name == "justin":
        assert "torso_4" not in table  # coupled
    else:
        assert len(joints) < len(robot.joint_names)  # the continuous joints are not 1-DoF coordinates
    qm = robot.full(res.q)
    for j in joints:
        assert table[j] == pytest.approx(qm[robot.model.joints[robot.model.getJointId(j)].idx_q], abs=5.01e-5)
    again = wbc.Robot(robot.model, robot.skeleton.segments, pairs=[], coupling=spec.get("coupling"), neutral=table)
    np.testing.assert_allclose(again.neutral(), res.q, atol=5.01e-5)


@pytest.mark.parametrize("renamed", [
    "torso.yaw",
    "left elbow"])
def test_toml_of_joint_names_that_are_not_bare_keys(tmp_path, renamed):
    urdf = primitive_urdf(tmp_path / "prim.urdf")
    old = {"torso.yaw": "torso_yaw", "left elbow": "left_elbow"}[renamed]
    urdf.write_text(urdf.read_text().replace(f'"{old}"', f'"{renamed}"'))
    model, coupling, offset = load_urdf(urdf, lock={"wheel_joint": 0.0})
    robot = wbc.Robot(model, [wbc.Segment("t", "torso", (0, 0, 0), (0, 0, 0.5), 0.1)], pairs=[], coupling=coupling,
                      coupling_offset=offset)
    res = find_neutral(robot)
    assert renamed in res.values
    assert tomllib.loads(res.toml())["neutral"][renamed] == pytest.approx(res.values[renamed], abs=5.01e-5)


@pytest.mark.parametrize("kwargs, argument", [
    (dict(margin=-0.01), "margin"), (dict(margin=float("nan")), "margin"), (dict(margin="0.02"), "margin"),
    (dict(limit_margin=0.5), "limit_margin"), (dict(limit_margin=0.7), "limit_margin"),
    (dict(limit_margin=-0.1), "limit_margin"),
    (dict(iterations=10.0), "iterations"), (dict(iterations="10"), "iterations"), (dict(iterations=True), "iterations"),
    (dict(iterations=-1), "iterations"), (dict(damping=-0.1), "damping"),
    (dict(targets={"left_tcp": [0.5, 0.2]}), "targets"), (dict(targets={"left_tcp": [0.5, np.nan, 1.0]}), "targets"),
    (dict(targets={"no_such_frame": [0.5, 0.2, 1.0]}), "no_such_frame")])
def test_bad_inputs_raise_naming_the_argument(justin, kwargs, argument):
    segs, pairs = justin_pairs(justin)
    with pytest.raises(ValueError, match=argument):
        find_neutral(justin, segs, pairs, **kwargs)


def test_an_unknown_target_frame_names_the_targets_argument(justin):
    with pytest.raises(ValueError, match="targets"):
        find_neutral(justin, targets={"no_such_frame": [0.5, 0.2, 1.0]})


def test_robot_must_be_a_robot(justin):
    with pytest.raises(ValueError, match="robot"):
        find_neutral(justin.model)
