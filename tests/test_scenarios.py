"""The paper's experiments (sec. III) in summation mode, on Justin's arms or any two, the report
built from them (Fig. 6 for any robot), and arm_push's drag through the other arm on every shipped
robot."""

import numpy as np
import pinocchio as pin
import pytest
from wbc.robots import load_spec

import wbc
from wbc.collision.pairs import PairEvaluator
from wbc.geometry import closest_points
from wbc.model.urdf import example_robot_data
from wbc.sim import report
from wbc.sim.scenarios import D_START, DRAG_PAST, arm_drag, arm_pairs, arm_segments, push_stack

ARMS = {side: {"joints": [f"{side}_arm_{k}" for k in range(1, 8)], "tcp": f"{side}_tcp"} for side in ("left", "right")}


def arm_to_arm(log):
    return [k for k, (a, b) in enumerate(log.pair_names) if a.startswith("left") and b.startswith("right")]


@pytest.fixture(scope="module")
def logs(justin):
    return {1: wbc.scenarios.experiment1("sum", robot=justin), 2: wbc.scenarios.experiment2("sum", robot=justin)}


def test_experiment1_right_arm_driven_in_left_arm_yields(justin, logs):
    log = logs[1]
    cols = arm_to_arm(log)
    assert log.clearance[0, cols].min() > D_START  # apart at the start
    assert log.clearance[:, cols].min() < D_START - 0.05  # the driven hand gets well inside d_start
    assert log.min_clearance > 0.0  # no capsule ever touches
    left = list(justin.arms["left"].joints)
    assert np.abs(log.q[:, left] - log.q[0, left]).max() > 0.1  # the left arm moves away
    assert not log.saturated.any() and not log.fallback


def test_experiment2_hands_held_inside_d_start(justin, logs):
    log = logs[2]
    k = log.pair("left_hand", "right_hand")
    held = (log.t > 1.5) & (log.t < 4.0)
    assert log.clearance[0, k] > D_START
    assert np.all(log.clearance[held, k] < D_START)  # held closer than d_start while pushed
    assert log.min_clearance > 0.0
    assert log.clearance[-1, k] > D_START  # released, they part again
    assert not log.saturated.any()


def test_torso_takes_a_small_part_when_the_hands_meet(justin, logs):
    """The paper's symmetry remark: the torso joints take a much smaller part than the arm joints."""
    assert report.torso_share(logs[2], justin, (1.5, 4.0)) < 0.2


def test_report_and_figures(justin, logs, tmp_path):
    text = report.summary(logs[2], D_START)
    assert "left_hand - right_hand" in text and "capsules touched: no" in text
    paths = report.fig6(logs[2], justin, D_START, tmp_path, "e2")
    assert [p.name for p in paths] == ["e2_fig6a_distances.png", "e2_fig6b_torques.png"]
    assert all(p.stat().st_size > 20_000 for p in paths)


def test_unknown_mode_is_named(justin):
    with pytest.raises(ValueError, match=r"mode must be one of"):
        wbc.scenarios.experiment1("pid", robot=justin)


# ---------------------------------------------------------------- arm_push on any robot (issue 21)

def drag_kinematically(robot, drag, target, steps=60, iters=5, damping=1e-2):
    """Clearances (steps + 1, pairs) along a damped-least-squares IK of the pushed arm alone, its TCP
    led along the straight line from drag.start (neutral) to target; collisions ignored, joints
    clipped to their limits."""
    model, data = robot.model, robot.model.createData()
    fid, cols = robot.frame_id(robot.arms[drag.pushed].tcp), list(robot.arms[drag.pushed].joints)
    evaluator = PairEvaluator(robot)
    q = robot.neutral()
    out = [evaluator.evaluate(q).clearance]
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        goal = drag.start + s * (target - drag.start)
        for _ in range(iters):
            pin.computeJointJacobians(model, data, robot.full(q))
            pin.updateFramePlacements(model, data)
            J = (pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)[:3] @ robot.coupling)[:, cols]
            dv = np.zeros(robot.nv)
            dv[cols] = J.T @ np.linalg.solve(J @ J.T + damping * np.eye(3), goal - data.oMf[fid].translation)
            q = np.clip(robot.integrate(q, dv), robot.lower, robot.upper)
        out.append(evaluator.evaluate(q).clearance)
    return np.array(out)


def entered(clearance, d_start, pairs):
    """(pairs,) bool: the pairs selected that start at or beyond d_start and come inside it."""
    return pairs & (clearance[0] >= d_start) & (clearance.min(axis=0) < d_start)


@pytest.fixture(scope="module", params=wbc.robots.available())
def shipped(request):
    if request.param != "justin" and example_robot_data() is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    return wbc.robots.load(request.param)


def test_the_drag_brings_a_pair_of_the_pushed_arm_inside_d_start_without_a_controller(shipped):
    drag = arm_drag(shipped)
    d_start = shipped.d_start or D_START
    assert drag.pushed == "right" and drag.other == "left"
    assert arm_segments(shipped, drag.other)[shipped.skeleton.index(drag.segment)]
    clearance = drag_kinematically(shipped, drag, drag.target)
    assert entered(clearance, d_start, arm_pairs(shipped, drag.pushed, drag.other)).any()


def test_the_drag_check_can_fail(justin):
    """Led the other way (away from the left arm), no pair of the two arms comes inside d_start."""
    drag = arm_drag(justin)
    clearance = drag_kinematically(justin, drag, 2.0 * drag.start - drag.target)
    cross = arm_pairs(justin, "right", "left")
    assert not entered(clearance, D_START, cross).any() and clearance[:, cross].min() > D_START


def test_the_drag_goes_through_the_nearest_capsule_of_the_other_arm(justin):
    drag = arm_drag(justin)
    data = justin.model.createData()
    pin.framesForwardKinematics(justin.model, data, justin.full(justin.neutral()))
    np.testing.assert_allclose(drag.start, data.oMf[justin.frame_id("right_tcp")].translation)
    sk, left = justin.skeleton, arm_segments(justin, "left")
    assert [n for n, m in zip(sk.names, left, strict=True) if m] == ["left_upper", "left_fore", "left_hand"]
    surface = {}
    for k in np.flatnonzero(left):
        a, b = (data.oMi[int(sk.joint[k])].act(e[k]) for e in (sk.a_joint, sk.b_joint))
        _, p, _, _, d = closest_points(drag.start, drag.start, a, b)
        surface[sk.names[k]] = d - sk.radius[k]
        if sk.names[k] == drag.segment:
            np.testing.assert_allclose(p, drag.point)
    assert drag.segment == min(surface, key=surface.get)
    u = (drag.point - drag.start) / np.linalg.norm(drag.point - drag.start)
    np.testing.assert_allclose(drag.target, drag.point + DRAG_PAST * u)


def test_the_drag_needs_two_arms_with_segments(justin):
    neutral = dict(zip(justin.joint_names, justin.neutral(), strict=True))
    one = wbc.Robot(justin.model, segments=justin.skeleton.segments, arms={"right": {
        "joints": [f"right_arm_{k}" for k in range(1, 8)], "tcp": "right_tcp"}}, neutral=neutral)
    with pytest.raises(ValueError, match=r"robot 'robot' has arms \['right'\]; a drag through another arm needs two"):
        arm_drag(one)
    with pytest.raises(ValueError, match=r"pushed must be one of \('left', 'right'\)"):
        arm_drag(justin, "middle")
    bare = [s for s in justin.skeleton.segments if not s.name.startswith("left")]
    armless = wbc.Robot(justin.model, segments=bare, arms=ARMS, neutral=neutral)
    with pytest.raises(ValueError, match=r"no arm but 'right' moves a segment of the skeleton"):
        arm_drag(armless)


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_arm_push_on_justin_comes_inside_d_start_without_contact(justin, mode):
    log = wbc.scenarios.arm_push(justin, mode, progress=False)
    cross = arm_pairs(justin, "right", "left")
    inside = entered(log.clearance, D_START, cross)
    assert inside.any() and log.clearance[:, inside].min() < D_START - 0.05
    assert log.min_clearance > 0.0 and log.peaks.fallbacks == 0


# ---------------------------------------------------------------- the experiments on any two arms

def renamed_justin(folder):
    """Justin with its arms called "port" (the left) and "starboard" (the right), from its own spec."""
    spec = (wbc.robots.HERE / "justin" / "robot.toml").read_text()
    spec = spec.replace('urdf = "justin.urdf"', f'urdf = "{wbc.robots.HERE / "justin" / "justin.urdf"}"')
    spec = spec.replace("[arms.left]", "[arms.port]").replace("[arms.right]", "[arms.starboard]")
    (folder / "robot.toml").write_text(spec)
    return load_spec(folder / "robot.toml")


@pytest.mark.parametrize("experiment", [wbc.scenarios.experiment1, wbc.scenarios.experiment2])
def test_experiments_on_any_two_arms_are_the_same_runs(justin, tmp_path, experiment):
    ship = renamed_justin(tmp_path)
    assert list(ship.arms) == ["port", "starboard"]
    ours = experiment("sum", duration=1.5, robot=ship, progress=False, arms=("port", "starboard"))
    ref = experiment("sum", duration=1.5, robot=justin, progress=False)
    np.testing.assert_array_equal(ours.tau, ref.tau)
    np.testing.assert_array_equal(ours.clearance, ref.clearance)
    with pytest.raises(ValueError, match=r"robot: the experiments need arms 'left' and 'right' \(arms=\('left', "
                                         r"'right'\)\); robot 'justin' has \['port', 'starboard'\]"):
        experiment("sum", duration=1.5, robot=ship)


def test_master_slave_on_any_two_arms(justin, tmp_path):
    ship = renamed_justin(tmp_path)
    log, target = wbc.scenarios.master_slave("starboard", duration=0.3, robot=ship, progress=False,
                                             arms=("port", "starboard"))
    ref, ref_target = wbc.scenarios.master_slave("right", duration=0.3, robot=justin, progress=False)
    np.testing.assert_array_equal(target, ref_target)
    np.testing.assert_array_equal(log.tau, ref.tau)
    with pytest.raises(ValueError, match=r"master must be one of \('port', 'starboard'\)"):
        wbc.scenarios.master_slave("right", robot=ship, arms=("port", "starboard"))


@pytest.mark.parametrize("arms", [("left",), "left", ("left", "left"), ("left", 5), None])
def test_experiment_arms_are_two_distinct_names(justin, arms):
    with pytest.raises(ValueError, match=r"arms must be two distinct arm names \(a, b\) of the robot, "
                                         r"\['left', 'right'\], got"):
        wbc.scenarios.experiment2("sum", duration=0.1, robot=justin, arms=arms)


# ---------------------------------------------------------------- Fig. 6 on any robot

def test_fig6_plots_the_pairs_that_came_within_d_start_on_the_runs_time_axis(justin, logs):
    log = logs[2]
    pairs = report.near_pairs(log, justin, D_START)
    cmin = log.clearance.min(axis=0)
    assert {k for k, _ in pairs} == set(np.flatnonzero(cmin < D_START))  # and no other
    assert [cmin[k] for k, _ in pairs] == sorted(cmin[k] for k, _ in pairs)
    assert dict(pairs)[log.pair("left_hand", "right_hand")] == "left_hand (left_arm_6) - right_hand (right_arm_6)"
    ax = report.fig6a(log, justin, D_START).axes[0]
    assert [line.get_label() for line in ax.lines[:len(pairs)]] == [label for _, label in pairs]
    assert ax.get_xlim() == (log.t[0], log.t[-1]) and log.t[-1] > 5.9
    np.testing.assert_array_equal(ax.lines[0].get_xdata(), log.t)
    panels = report.fig6b(log, justin).axes
    assert [a.get_ylabel() for a in panels] == ["no arm (N m)", "left arm (N m)", "right arm (N m)"]
    assert [line.get_label() for line in panels[0].lines] == ["torso_1", "torso_2", "torso_3"]
    assert all(a.get_xlim() == (log.t[0], log.t[-1]) for a in panels)


def test_fig6_of_a_run_where_nothing_came_near(justin):
    log = wbc.Simulator(justin, wbc.scenarios.justin_stack(justin)).run(0.05)
    assert report.near_pairs(log, justin, 0.01) == []
    ax = report.fig6a(log, justin, 0.01).axes[0]
    assert [line.get_label() for line in ax.lines] == ["d_start"]
    assert "no pair came within d_start = 0.01 m" in ax.texts[0].get_text()


def test_the_push_helpers_name_their_arguments(justin):
    with pytest.raises(ValueError, match=r"arm must be one of \('left', 'right'\), got 'middle'"):
        arm_segments(justin, "middle")
    with pytest.raises(ValueError, match=r"other must be one of \('left', 'right'\), got 'middle'"):
        arm_pairs(justin, "right", "middle")
    with pytest.raises(ValueError, match=r"pushed must be one of \('left', 'right'\), got 'middle'"):
        push_stack(justin, "sum", "middle")
    cross = arm_pairs(justin, "right", "left")
    names = [tuple(sorted((p.a, p.b))) for p, c in zip(justin.skeleton.pairs, cross, strict=True) if c]
    assert len(names) == 9 and all(a.startswith("left") and b.startswith("right") for a, b in names)
    torso = arm_pairs(justin, "right") & ~cross  # the right arm to the torso (the chest is its upper arm's neighbour)
    assert [(p.a, p.b) for p, c in zip(justin.skeleton.pairs, torso, strict=True) if c] == [
        ("abdomen", "right_upper"), ("abdomen", "right_fore"), ("abdomen", "right_hand"), ("chest", "right_fore"),
        ("chest", "right_hand")]


def test_fig6_needs_the_clearance(justin):
    log = wbc.Simulator(justin, wbc.scenarios.justin_stack(justin)).run(0.01, record=("q",))
    with pytest.raises(ValueError, match=r"the log has no clearance: run the simulation with record including "
                                         r"'clearance'"):
        report.near_pairs(log, justin, D_START)


# ---------------------------------------------------------------- both hands pushed together (issue 21)

@pytest.fixture(scope="module")
def talos():
    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    return wbc.robots.load("talos")


@pytest.mark.parametrize("name", ["justin", "talos"])
def test_hands_together_brings_a_pair_of_the_two_arms_inside_d_start(justin, talos, name):
    robot = {"justin": justin, "talos": talos}[name]
    d_start = robot.d_start or D_START
    log = wbc.scenarios.hands_together(robot, "sum", duration=2.0, progress=False)
    inside = entered(log.clearance, d_start, arm_pairs(robot, "left", "right"))
    assert inside.any()
    assert log.min_clearance > 0.0 and log.peaks.fallbacks == 0
    forces = wbc.scenarios.hands_forces(robot)
    assert forces == {"left": pytest.approx(100.0 if name == "justin" else 23.9, abs=0.05),
                      "right": pytest.approx(forces["left"])}
    np.testing.assert_allclose(np.linalg.norm(log.forces["push_left"], axis=1).max(), forces["left"], rtol=1e-9)


def test_hands_together_pulls_each_hand_past_the_mid_point(justin):
    log = wbc.scenarios.hands_together(justin, "sum", duration=1.1, force=10.0, progress=False)
    left, right = log.force_targets["push_left"], log.force_targets["push_right"]
    np.testing.assert_allclose(left, [0.606, -0.10, 1.15], atol=2e-3)  # Justin's TCPs at y = +-0.321 m
    np.testing.assert_allclose(right, left * [1, -1, 1], atol=1e-9)
    assert np.linalg.norm(log.forces["push_left"], axis=1).max() <= 10.0 + 1e-9
    assert np.all(log.forces["push_left"][log.t < 0.5] == 0.0) and np.all(log.forces["push_left"][log.t > 0.601] == 0.0)
    ctrl = wbc.scenarios.hands_stack(justin, "qp", force=50.0, delay=2e-3)
    assert ctrl.delay == 2e-3 and ctrl.mode == "qp"
    np.testing.assert_allclose(ctrl.tasks[1].Kp, 200.0)  # 50 N / 0.25 m


def test_hands_together_names_its_bad_arguments(justin):
    with pytest.raises(ValueError, match=r"mode must be one of"):
        wbc.scenarios.hands_together(justin, "pid")
    with pytest.raises(ValueError, match=r"duration must be > 1 s \(the push lasts from 0\.5 s to duration - 0\.5 s\), "
                                         r"got 1\.0"):
        wbc.scenarios.hands_together(justin, duration=1.0)
    with pytest.raises(ValueError, match=r"duration must be finite and > 0"):
        wbc.scenarios.hands_together(justin, duration=-1.0)
    with pytest.raises(ValueError, match=r"force \(N\) must be finite and > 0"):
        wbc.scenarios.hands_together(justin, force=0.0)
    with pytest.raises(ValueError, match=r"engine must be one of \('own', 'mujoco'\)"):
        wbc.scenarios.hands_together(justin, engine="bullet")
    with pytest.raises(ValueError, match=r"faults must be a wbc\.sim\.faults\.Faults or None"):
        wbc.scenarios.hands_together(justin, faults={"delay": 1e-3})
    with pytest.raises(ValueError, match=r"progress must be True or False or None"):
        wbc.scenarios.hands_together(justin, progress="no")
    with pytest.raises(ValueError, match=r"controller must be None or a callable \(robot, mode\) -> wbc\.Controller"):
        wbc.scenarios.hands_together(justin, controller="arm_stack")
    with pytest.raises(ValueError, match=r"arms must be two distinct arm names \(a, b\) of the robot"):
        wbc.scenarios.hands_together(justin, arms=("left", "left"))
    with pytest.raises(ValueError, match=r"controller must be a wbc\.Controller"):
        wbc.scenarios.hands_together(justin, duration=1.1, controller=lambda r, m: None)
    one = wbc.Robot(justin.model, segments=justin.skeleton.segments, arms={"right": ARMS["right"]},
                    neutral=dict(zip(justin.joint_names, justin.neutral(), strict=True)))
    with pytest.raises(ValueError, match=r"robot 'robot' has arms \['right'\]; hands_together pushes two hands"):
        wbc.scenarios.hands_together(one)
