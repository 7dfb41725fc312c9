"""``wbc skeleton`` on a URDF no tool has seen: a spec that loads and runs, capsules that enclose
every shape, exclusions with reasons, and a neutral posture inside the limits and clear."""

import tomllib

import numpy as np
import pytest
from primitive_robot import primitive_urdf
from wbc.robots import load_spec

import wbc
from wbc import cli
from wbc.model.generate import detect_arms, enclosure, skeleton_from_urdf
from wbc.model.matrix import REASONS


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
    import pinocchio as pin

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
    with pytest.raises(SystemExit) as exc:
        cli.main(argv)
    assert message in str(exc.value)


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
    import pinocchio as pin

    pin.framesForwardKinematics(robot.model, robot.data, robot.full(robot.neutral()))
    assert np.linalg.norm(robot.data.oMf[robot.frame_id("left_tcp")].translation - [0.35, 0.35, 0.55]) < 0.01
