"""``wbc skeleton`` on a URDF no tool has seen: a spec that loads and runs, capsules that enclose
every shape, exclusions with reasons, and a neutral posture inside the limits and clear."""

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from inputs import TINY_URDF
from primitive_robot import primitive_urdf
from wbc.robots import load_spec
from wbc.tasks import SkeletonAvoidance

import wbc
from wbc import cli
from wbc.model.fit import Capsule
from wbc.model.generate import detect_arms, enclosure, leaf_chains, no_arms_message, skeleton_from_urdf
from wbc.model.matrix import REASONS
from wbc.model.urdf import example_robot_data


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    """wbc skeleton run as a user would, from the command line, on the primitive robot."""
    folder = tmp_path_factory.mktemp("prim")
    urdf = primitive_urdf(folder / "prim.urdf")
    spec = folder / "spec" / "robot.toml"
    spec.parent.mkdir()
    assert cli.main(["skeleton", str(urdf), "--lock", "wheel_joint=0", "--samples", "400", "-o", str(spec)]) == 0
    return urdf, spec


def test_the_spec_loads_and_runs_contact_free_in_both_modes(generated):
    urdf, spec = generated
    robot = load_spec(spec)
    assert set(robot.arms) == {"left", "right"} and robot.d_start == pytest.approx(0.10)
    for mode in ("sum", "qp"):
        log = wbc.scenarios.arm_push(robot, mode, duration=4.0, progress=False)
        assert np.all(np.isfinite(log.tau))
        assert log.clearance.min() > 0.0, mode


def test_every_shape_is_inside_the_capsules(generated):
    robot = load_spec(generated[1])
    rows = enclosure(robot, configurations=6)
    links = {r.link for r in rows}
    assert {"base", "wheel", "torso", "left_upper", "left_fore", "left_hand", "right_wrist"} <= links
    assert all(r.enclosed == 1.0 for r in rows), [r for r in rows if r.enclosed < 1.0]
    assert next(r for r in rows if r.link == "left_hand").source == "visual"  # the hand has no collision shape


def test_written_spec_states_its_evidence(generated):
    urdf, spec = generated
    text = spec.read_text()
    data = tomllib.loads(text)
    assert data["urdf"] == "../prim.urdf" and data["lock"] == {"wheel_joint": 0.0}
    excluded = data["exclude"]
    comments = [line.split("#", 1)[1].strip() for line in text.splitlines() if line.lstrip().startswith('["')]
    assert len(comments) == len(excluded) > 0
    assert all(c.split(":")[0] in REASONS for c in comments)
    assert any(c.startswith("never:") and "400 samples" in c for c in comments)
    for seg in data["segments"]:
        assert seg["radius"] > 0


def test_generation_is_deterministic_and_pairs_add_up(tmp_path):
    urdf = primitive_urdf(tmp_path / "prim.urdf")
    a = skeleton_from_urdf(urdf, lock={"wheel_joint": 0.0}, samples=300, seed=3)
    b = skeleton_from_urdf(urdf, lock={"wheel_joint": 0.0}, samples=300, seed=3)
    assert a.toml() == b.toml()
    n = len(a.fits)
    assert len(a.pairs) + len(a.exclusions) == n * (n - 1) // 2
    assert sorted((p.a, p.b) for p in a.robot.skeleton.pairs) == sorted(a.pairs)
    q = a.robot.neutral()
    assert np.all(q >= a.robot.lower) and np.all(q <= a.robot.upper)


def test_targets_place_the_neutral_tcps(tmp_path):
    urdf = primitive_urdf(tmp_path / "prim.urdf")
    targets = {"left_tcp": [0.35, 0.35, 0.55], "right_tcp": [0.35, -0.35, 0.55]}
    gen = skeleton_from_urdf(urdf, lock={"wheel_joint": 0.0}, samples=200, targets=targets)
    r = gen.robot
    pin.framesForwardKinematics(r.model, r.data, r.full(r.neutral()))
    for frame, p in targets.items():
        assert np.linalg.norm(r.data.oMf[r.frame_id(frame)].translation - p) < 0.02


def test_arms_are_found_on_the_tree(tmp_path):
    model = wbc.model.urdf.load_urdf(primitive_urdf(tmp_path / "p.urdf"), lock={"wheel_joint": 0.0})[0]
    arms = detect_arms(model)
    assert arms["left"]["tcp"] == "left_tcp" and arms["left"]["joints"][0] == "left_shoulder_pitch"
    assert arms["right"]["joints"][-1] == "right_hand_pitch"


@pytest.mark.parametrize("argv, message", [
    (["skeleton", "x.urdf", "--lock", "wheel"], "--lock must be JOINT=VALUE"),
    (["skeleton", "nowhere.urdf"], "urdf: no such file"),
    (["skeleton", "nao"], "robot 'nao' is neither a shipped robot"),
    (["skeleton", "x.urdf", "--target", "tcp=1,2"], "--target must be FRAME=X,Y,Z"),
])
def test_cli_errors_name_the_fix(argv, message, capsys):
    assert cli.main(argv) == 2
    assert message in capsys.readouterr().err


def test_cli_reports_on_a_shipped_robot(capsys):
    assert cli.main(["skeleton", "dual_panda"]) == 0
    out = capsys.readouterr().out
    assert "worst enclosure 100.00 %" in out and "left_panda_link5" in out


def test_cli_targets_place_the_neutral(tmp_path, capsys):
    urdf = primitive_urdf(tmp_path / "prim.urdf")
    spec = tmp_path / "out" / "robot.toml"
    assert cli.main(["skeleton", str(urdf), "--lock", "wheel_joint=0", "--samples", "100", "--target",
                     "left_tcp=0.35,0.35,0.55", "-o", str(spec)]) == 0
    assert "left_tcp" in spec.read_text().split("[neutral]")[0].rsplit("\n", 2)[-2]  # the neutral comment
    robot = load_spec(spec)
    pin.framesForwardKinematics(robot.model, robot.data, robot.full(robot.neutral()))
    assert np.linalg.norm(robot.data.oMf[robot.frame_id("left_tcp")].translation - [0.35, 0.35, 0.55]) < 0.01


# ---------------------------------------------------------------- what the generator refuses (issue 21)

def _tiny(tmp_path, old: str = "", new: str = "") -> Path:
    """tests/inputs.py's tiny one-arm URDF (shapes on the base and the hand only) with old replaced by new."""
    path = tmp_path / "tiny.urdf"
    path.write_text(TINY_URDF.replace(old, new) if old else TINY_URDF)
    return path


def _chain(prefix: str, y: float, tip: str, step: str = "0 0 -0.2") -> str:
    """A three-joint chain from the base at (0, y, 0) to a frame named tip, its links along step (m):
    straight down by default."""
    links, parent = [], "base"
    for k in range(3):
        name = f"{prefix}{k}"
        links.append(f'<link name="{name}"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" '
                     f'ixy="0" ixz="0" iyz="0"/></inertial><collision><origin xyz="0 0 -0.1"/><geometry><cylinder '
                     f'radius="0.03" length="0.2"/></geometry></collision></link>')
        xyz = f"0 {y} 0" if k == 0 else step
        links.append(f'<joint name="{name}_joint" type="revolute"><parent link="{parent}"/><child link="{name}"/>'
                     f'<origin xyz="{xyz}"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="20" '
                     f'velocity="2"/></joint>')
        parent = name
    links.append(f'<link name="{tip}"/><joint name="{tip}_joint" type="fixed"><parent link="{parent}"/>'
                 f'<child link="{tip}"/><origin xyz="{step}"/></joint>')
    return "".join(links)


def _legged(tmp_path, chains) -> pin.Model:
    body = ('<link name="base"><inertial><mass value="5"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" '
            'iyz="0"/></inertial><collision><geometry><box size="0.3 0.5 0.1"/></geometry></collision></link>')
    path = tmp_path / "legged.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="legged">{body}{"".join(_chain(*c) for c in chains)}</robot>')
    return wbc.model.urdf.load_urdf(path)[0]


def test_legs_and_heads_are_not_arms(tmp_path):
    # named like feet, or reaching the lowest point at q = 0 with another chain: legs; a lone hanging chain is an arm
    assert detect_arms(_legged(tmp_path, [("a", 0.2, "a_tip"), ("b", -0.2, "b_tip")])) == {}
    assert list(detect_arms(_legged(tmp_path, [("a", 0.2, "a_tip")]))) == ["arm0"]
    assert detect_arms(_legged(tmp_path, [("a", 0.2, "l_sole")])) == {}
    assert detect_arms(_legged(tmp_path, [("a", 0.2, "gaze")])) == {}
    chains = [("a", 0.2, "a_tip"), ("b", -0.2, "b_tip"), ("c", 0.3, "r_hand", "0.2 0 0")]
    roles = {c.tcp: c.role for c in leaf_chains(_legged(tmp_path, chains))}
    assert roles == {"a_tip": "leg", "b_tip": "leg", "r_hand": "arm"}


@pytest.mark.skipif(example_robot_data() is None, reason="example-robot-data is not installed")
@pytest.mark.parametrize("urdf, lock, arms", [
    ("anymal_b_simple_description/robots/anymal-kinova.urdf", {}, {"arm0": "j2s6s200_link_finger_tip_2"}),
    ("romeo_description/urdf/romeo_small.urdf", {}, {"left": "l_gripper", "right": "r_gripper"}),
    ("centauro_description/urdf/centauro.urdf", {"j_wheel_*": 0.0}, {"arm0": "ball1_tip", "arm1": "ball2_tip"}),
])
def test_legs_of_real_robots_are_not_arms(urdf, lock, arms):
    model = wbc.model.urdf.load_urdf(example_robot_data() / urdf, lock=lock)[0]
    assert {a: spec["tcp"] for a, spec in detect_arms(model).items()} == arms


@pytest.mark.skipif(example_robot_data() is None, reason="example-robot-data is not installed")
def test_no_arm_found_lists_the_leaf_chains():
    model = wbc.model.urdf.load_urdf(example_robot_data() / "tiago_pro_description/robots/tiago_pro.urdf",
                                     lock={"wheel_*": 0.0})[0]
    assert detect_arms(model) == {}
    message = no_arms_message(model)
    assert "gripper_left_fingertip_left_link" in message and "['gripper_left_base_link', 'gripper_right_base_link']" \
        in message and "--arm NAME=TCP" in message


def test_no_arm_found_is_an_error(tmp_path):
    urdf = _tiny(tmp_path, 'link name="tcp"', 'link name="foot"').read_text().replace('child link="tcp"',
                                                                                       'child link="foot"')
    (tmp_path / "leg.urdf").write_text(urdf)
    with pytest.raises(ValueError, match=r"no arm found among the tree's leaf chains: 'foot' \(3 joints, a leg\).*"
                                         r"--arm NAME=TCP"):
        skeleton_from_urdf(tmp_path / "leg.urdf", samples=20)
    gen = skeleton_from_urdf(tmp_path / "leg.urdf", samples=20, arms={}, allow_no_pairs=True)  # asked for: accepted
    assert gen.arms == {}


def test_zero_pairs_is_an_error_unless_asked_for(tmp_path, capsys):
    urdf = _tiny(tmp_path)  # the arm's links have no shape: a base and a hand capsule, chain neighbours
    with pytest.raises(ValueError, match=r"the skeleton has no pair to check: 2 segments \['base', 'hand'\].*"
                                         r"joints \['shoulder', 'elbow'\] have no collision or visual shape.*"
                                         r"allow_no_pairs=True \(--allow-no-pairs\)"):
        skeleton_from_urdf(urdf, samples=20)
    gen = skeleton_from_urdf(urdf, samples=20, allow_no_pairs=True)
    assert gen.pairs == [] and len(gen.fits) == 2
    with pytest.warns(UserWarning, match=r"SkeletonAvoidance: robot 'tiny' has no skeleton pair"):
        SkeletonAvoidance(gen.robot)
    spec = tmp_path / "out" / "robot.toml"
    assert cli.main(["skeleton", str(urdf), "--samples", "20", "--allow-no-pairs", "-o", str(spec)]) == 0
    assert load_spec(spec).skeleton.pairs == []


def test_absurd_capsules_are_refused(tmp_path):
    urdf = _tiny(tmp_path, '<cylinder radius="0.05" length="0.4"/>', '<box size="30 30 30"/>')
    with pytest.raises(ValueError, match=r"segment 'base' \(links \['base'\], collision shapes\): capsule radius "
                                         r"23\.2 m is outside the accepted range \[0, 10\] m"):
        skeleton_from_urdf(urdf, samples=20, allow_no_pairs=True)


@pytest.mark.skipif(example_robot_data() is None, reason="example-robot-data is not installed")
def test_ambiguous_frame_names_are_refused():
    # so100 names a joint and a link "gripper": a spec could not say which frame a segment is on
    with pytest.raises(ValueError, match=r"frame 'gripper': 2 frames of the model have this name \(BODY, JOINT\)"):
        skeleton_from_urdf(example_robot_data() / "so_arm_description/urdf/so100.urdf", samples=20)


def test_endpoints_that_round_together_are_written_as_a_point(tmp_path):
    urdf = primitive_urdf(tmp_path / "prim.urdf")
    gen = skeleton_from_urdf(urdf, lock={"wheel_joint": 0.0}, samples=50)
    fit = gen.fits[0]
    a = np.array(fit.capsule.a)
    gen.fits[0] = dataclasses.replace(fit, capsule=Capsule(a, a + 3e-5, fit.capsule.radius))  # 0.03 mm apart
    spec = tmp_path / "robot.toml"
    spec.write_text(gen.toml(spec))
    assert tomllib.loads(spec.read_text())["segments"][0]["allow_point"] is True
    load_spec(spec)
