"""The tracked person (wbc.sim.human): its capsules from markers, the recorded reach past Justin's
hands, the recording's interpolation and the checks of bad inputs."""

import importlib.util
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import wbc.robots

from wbc.collision.pairs import PairEvaluator
from wbc.geometry import closest_points
from wbc.model.urdf import example_robot_data
from wbc.sim.human import (
    DEFAULT_D_START,
    ENDS,
    MARKERS,
    PARTS,
    Human,
    HumanBody,
    HumanMotion,
    human_reach_path,
    segment_ends,
    standing_markers,
)

BODY = HumanBody()


@pytest.fixture(scope="module")
def reach() -> HumanMotion:
    return HumanMotion.from_csv(human_reach_path())


def track(motion: HumanMotion, marker: str) -> np.ndarray:
    """(N, 3) the recorded positions of one marker (m)."""
    return motion.positions[:, MARKERS.index(marker)]


def pose(seed: int = 0) -> dict[str, np.ndarray]:
    """A standing person 2 m in front of the origin with every marker moved by up to 2 cm."""
    rng = np.random.default_rng(seed)
    return {m: p + rng.uniform(-0.02, 0.02, 3) for m, p in standing_markers(floor=(2.0, 0.5, 0.0)).items()}


def test_ten_named_capsules_with_their_d_start_and_radii():
    human = Human("bob")
    assert [e.name for e in human.externals] == [f"bob_{p}" for p in PARTS]
    assert len(human.externals) == 10 and set(ENDS) == set(PARTS)
    assert {p: e.d_start for p, e in human.parts.items()} == {p: DEFAULT_D_START.get(p) for p in PARTS}
    assert DEFAULT_D_START == {"head": 0.25, "torso": 0.20}
    assert human.parts["left_forearm"].radius == BODY.forearm_radius == 0.045
    assert human.parts["right_upper_arm"].radius == 0.055 and human.parts["head"].radius == 0.11
    assert human.parts["torso"].radius == 0.17 and human.parts["left_hand"].radius == 0.05
    custom = Human(d_start={"right_hand": 0.3})
    assert custom.parts["right_hand"].d_start == 0.3 and custom.parts["head"].d_start is None
    # until the first set, the person stands far from any robot
    assert all(np.linalg.norm(e.a) > 50 for e in human.externals)


def test_markers_give_the_capsules_end_points():
    human, markers = Human(), pose()
    human.set(markers, t=0.0)
    for part, (a, b) in ENDS.items():
        if part == "head":
            continue
        np.testing.assert_array_equal(human.parts[part].a, markers[a])
        np.testing.assert_array_equal(human.parts[part].b, markers[b])
    head = human.parts["head"]
    mid = (markers["left_shoulder"] + markers["right_shoulder"]) / 2
    np.testing.assert_array_equal(head.a, markers["head"])
    assert np.linalg.norm(head.b - head.a) == pytest.approx(BODY.head_height)
    assert np.linalg.norm(np.cross(head.b - head.a, mid - head.a)) < 1e-12  # towards the shoulders' midpoint
    assert (head.b - head.a) @ (mid - head.a) > 0


def test_given_velocities_reach_the_capsules_and_the_neck_point_moves_with_them():
    rng = np.random.default_rng(1)
    markers, v = pose(), {m: rng.normal(size=3) for m in MARKERS}
    human = Human()
    human.set(markers, t=0.0, velocities=v)
    np.testing.assert_array_equal(human.parts["left_forearm"].velocity, [v["left_elbow"], v["left_wrist"]])
    dt = 1e-6
    moved = segment_ends({m: p + dt * v[m] for m, p in markers.items()})["head"][1]
    np.testing.assert_allclose(human.parts["head"].velocity[1], (moved - human.parts["head"].b) / dt, atol=1e-4)


def test_add_to_puts_the_capsules_in_the_skeleton():
    robot, human = wbc.robots.load("justin"), Human()
    human.add_to(robot, pairs=["left_hand", "right_hand"])
    assert [s.name for s in robot.skeleton.segments[-10:]] == [e.name for e in human.externals]
    human.set(pose(), t=0.0)
    ev = PairEvaluator(robot)
    ev.evaluate(robot.neutral())
    np.testing.assert_allclose(ev.end_a[-10:], [e.a for e in human.externals], atol=1e-12)
    np.testing.assert_allclose(ev.end_b[-10:], [e.b for e in human.externals], atol=1e-12)


def test_recording_keeps_the_body_lengths(reach):
    lengths = {"upper_arm": BODY.upper_arm, "forearm": BODY.forearm, "hand": BODY.hand,
               "shoulders": BODY.shoulder_width, "hips": BODY.hip_width, "torso": BODY.torso}
    for part, (a, b) in ENDS.items():
        if part == "head":
            continue
        length = np.linalg.norm(track(reach, b) - track(reach, a), axis=1)
        assert np.ptp(length) < 1e-3, part
        expected = lengths[part.removeprefix("left_").removeprefix("right_")]
        assert np.abs(length - expected).max() < 1e-3, part
    mid = (track(reach, "left_shoulder") + track(reach, "right_shoulder")) / 2
    assert np.ptp(np.linalg.norm(mid - track(reach, "head"), axis=1)) < 1e-3


def test_recording_timeline_and_hand_speed(reach):
    assert reach.t[0] == 0.0 and reach.duration == pytest.approx(6.0)
    np.testing.assert_allclose(np.diff(reach.t), 0.01, atol=1e-9)
    assert human_reach_path().stat().st_size < 300_000
    hand = track(reach, "right_hand")
    speed = np.linalg.norm(np.diff(hand, axis=0), axis=1) / np.diff(reach.t)
    assert 0.5 < speed.max() < 1.5
    mid_t = reach.t[:-1] + 0.005
    # still (sway only: a few mm/s) before the reach and after the retraction
    assert speed[mid_t < 1.0].max() < 0.01 and speed[mid_t > 4.0].max() < 0.01
    assert np.all(np.ptp(track(reach, "chest"), axis=0) < 0.01)  # torso sway: millimetres


def test_person_stands_in_front_of_justin_and_reaches_past_its_arms(reach, justin):
    pelvis = track(reach, "pelvis")
    assert np.all((1.0 <= pelvis[:, 0]) & (pelvis[:, 0] <= 1.2)) and np.abs(pelvis[:, 1]).max() < 0.05
    assert 1.2 < track(reach, "chest")[0, 2] < 1.4  # a standing adult's chest height
    ev = PairEvaluator(justin)
    ev.evaluate(justin.neutral())
    arm = [i for i, s in enumerate(justin.skeleton.segments) if s.name.startswith(("left_", "right_"))]
    a, b = ev.end_a[arm], ev.end_b[arm]
    wrist, hand = track(reach, "right_wrist"), track(reach, "right_hand")
    d = closest_points(wrist[:, None], hand[:, None], a[None], b[None])[4]  # (N, arm segments)
    assert d.min() < 0.15
    assert d[reach.t < 1.0].min() > 0.3  # standing, the person is out of reach
    assert np.argmin(d.min(axis=1)) in range(100, 300)  # at the end of the reach


def test_interpolation_and_its_slope():
    rng = np.random.default_rng(2)
    t = np.cumsum(rng.uniform(0.01, 0.1, 20))
    motion = HumanMotion(t, {m: rng.normal(size=(20, 3)) for m in MARKERS})
    np.testing.assert_allclose(motion.markers_at(t[3])["head"], motion.positions[3, 0])
    np.testing.assert_allclose(motion.markers_at((t[3] + t[4]) / 2)["left_hip"],
                               (motion.positions[3, -2] + motion.positions[4, -2]) / 2)
    np.testing.assert_array_equal(motion.markers_at(t[0] - 1)["chest"], motion.positions[0, 1])
    np.testing.assert_array_equal(motion.markers_at(t[-1] + 1)["chest"], motion.positions[-1, 1])
    h = 1e-7
    for tq in (t[5] + 0.3 * (t[6] - t[5]), t[0] + 1e-3, t[-2] + 0.9 * (t[-1] - t[-2])):
        v = motion.velocities_at(tq)
        fd = {m: (motion.markers_at(tq + h)[m] - motion.markers_at(tq - h)[m]) / (2 * h) for m in MARKERS}
        for m in MARKERS:
            np.testing.assert_allclose(v[m], fd[m], rtol=1e-6, atol=1e-6)
    assert all(np.all(v == 0) for v in motion.velocities_at(t[-1] + 0.5).values())
    assert all(np.all(v == 0) for v in motion.velocities_at(t[0] - 0.5).values())


def test_drive_sets_the_recording(reach):
    human = Human()
    drive = reach.drive(human)
    for tq in (0.0, 1.503, 2.0, 6.5):
        drive(tq)
        markers, v = reach.markers_at(tq), reach.velocities_at(tq)
        ends = segment_ends(markers, velocities=v)
        for part, ext in human.parts.items():
            np.testing.assert_allclose([ext.a, ext.b], ends[part][:2], atol=1e-12)
            np.testing.assert_allclose(ext.velocity, ends[part][2:], atol=1e-12)
        np.testing.assert_array_equal(human.parts["right_forearm"].b, markers["right_wrist"])
    assert np.linalg.norm(human.parts["right_hand"].velocity) == 0.0  # t = 6.5: held after the end
    drive(1.5)
    assert np.linalg.norm(human.parts["right_hand"].velocity[1]) > 0.5  # mid-reach


def test_nan_marker_holds_the_capsules_it_ends():
    human, markers = Human(), pose()
    human.set(markers, t=0.0)
    before = {p: (e.a, e.b) for p, e in human.parts.items()}
    moved = {m: p + 0.01 for m, p in markers.items()}
    moved["left_elbow"] = np.array([np.nan, 0.0, 1.0])
    human.set(moved, t=0.01)
    for part in ("left_upper_arm", "left_forearm"):
        assert human.parts[part].held == 1
        np.testing.assert_array_equal(human.parts[part].a, before[part][0])
    assert human.parts["right_forearm"].held == 0
    np.testing.assert_allclose(human.parts["right_forearm"].a, moved["right_elbow"])
    human.set(moved, t=0.02, velocities={m: np.zeros(3) for m in MARKERS})
    assert human.parts["left_forearm"].held == 2


def test_bad_inputs_name_the_argument(tmp_path):
    human, markers = Human(), pose()
    with pytest.raises(ValueError, match=r"markers: missing \['left_hip'\].*right_hip"):
        human.set({m: p for m, p in markers.items() if m != "left_hip"}, t=0.0)
    with pytest.raises(ValueError, match=r"markers: unknown \['nose'\].*head"):
        human.set({**markers, "nose": np.zeros(3)}, t=0.0)
    with pytest.raises(ValueError, match=r"markers\['chest'\] must have shape \(3,\)"):
        human.set({**markers, "chest": np.zeros(2)}, t=0.0)
    with pytest.raises(ValueError, match=r"velocities: missing"):
        human.set(markers, t=0.0, velocities={"head": np.zeros(3)})
    with pytest.raises(ValueError, match=r"t \(s\) is needed"):
        human.set(markers)
    with pytest.raises(ValueError, match="markers must be a mapping"):
        human.set([0.0, 0.0, 0.0], t=0.0)
    with pytest.raises(ValueError, match="d_start"):
        Human(d_start={"tail": 0.2})
    with pytest.raises(ValueError, match=r"d_start\['head'\]"):
        Human(d_start={"head": -0.2})
    with pytest.raises(ValueError, match="upper_arm"):
        HumanBody(upper_arm=-0.3)
    with pytest.raises(ValueError, match="human must be a Human"):
        HumanMotion([0.0, 1.0], {m: np.zeros((2, 3)) for m in MARKERS}).drive(object())
    data = {m: np.zeros((3, 3)) for m in MARKERS}
    with pytest.raises(ValueError, match=r"t must be strictly increasing: t\[2\]"):
        HumanMotion([0.0, 1.0, 1.0], data)
    with pytest.raises(ValueError, match=r"t must have shape"):
        HumanMotion([[0.0, 1.0, 2.0]], data)
    with pytest.raises(ValueError, match=r"markers\['head'\] must have shape \(3, 3\)"):
        HumanMotion([0.0, 1.0, 2.0], {**data, "head": np.zeros((3, 2))})
    with pytest.raises(ValueError, match=r"markers: missing \['head'\]"):
        HumanMotion([0.0, 1.0, 2.0], {m: v for m, v in data.items() if m != "head"})
    lines = human_reach_path().read_text().splitlines()
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines[:4] + [lines[2]] + lines[5:8]) + "\n")  # line 5 repeats t of line 3
    with pytest.raises(ValueError, match=r"path: .* line 5 .*strictly increasing"):
        HumanMotion.from_csv(bad)
    bad.write_text("\n".join([lines[0].replace("head_x", "nose_x")] + lines[1:4]) + "\n")
    with pytest.raises(ValueError, match=r"path: .*missing \['head_x'\], unknown \['nose_x'\]"):
        HumanMotion.from_csv(bad)
    bad.write_text("\n".join(lines[:3] + [lines[3].rsplit(",", 1)[0]]) + "\n")
    with pytest.raises(ValueError, match=r"path: .* line 4: 39 fields"):
        HumanMotion.from_csv(bad)
    with pytest.raises(ValueError, match="path: no such file"):
        HumanMotion.from_csv(tmp_path / "none.csv")


def _origin(joint: ET.Element) -> np.ndarray:
    return np.array([float(x) for x in joint.find("origin").get("xyz").split()])


def test_body_constants_are_the_human_description_urdf():
    robots = example_robot_data()
    found = sorted((robots / "human_description").rglob("human.urdf")) if robots is not None else []
    if not found:
        pytest.skip("example-robot-data (with human_description) is not installed")
    root = ET.parse(found[0]).getroot()
    joint = {j.get("name"): _origin(j) for j in root.iter("joint")}
    hand = next(link for link in root.iter("link") if link.get("name") == "left_hand")
    head = next(link for link in root.iter("link") if link.get("name") == "middle_head")
    y = 1  # the URDF's up axis; z is sideways
    assert BODY.upper_arm == pytest.approx(np.linalg.norm(joint["left_elbow_Z"]))
    assert BODY.forearm == pytest.approx(np.linalg.norm(joint["left_wrist_Z"]))
    assert BODY.hand == pytest.approx(-_origin(hand.find("inertial"))[y])
    shoulder = {s: joint[f"{s}_clavicle_joint_X"] + joint[f"{s}_shoulder_Z"] for s in ("left", "right")}
    assert BODY.shoulder_width == pytest.approx(abs(shoulder["left"][2] - shoulder["right"][2]))
    assert BODY.shoulder_height == pytest.approx(shoulder["left"][y]) == pytest.approx(shoulder["right"][y])
    assert BODY.torso == pytest.approx(joint["middle_thoracic_Z"][y] + joint["middle_lumbar_Z"][y])
    assert BODY.neck == pytest.approx(joint["middle_cervical_Z"][y])
    assert BODY.head_height == pytest.approx(_origin(head.find("inertial"))[y])
    assert BODY.hip_width == pytest.approx(abs(joint["left_hip_Z"][2] - joint["right_hip_Z"][2]))
    assert BODY.hip_drop == pytest.approx(-joint["left_hip_Z"][y]) == pytest.approx(-joint["right_hip_Z"][y])
    assert BODY.thigh == pytest.approx(-joint["left_knee_Z"][y]) == pytest.approx(-joint["right_knee_Z"][y])
    assert BODY.shank == pytest.approx(-joint["left_ankle_Z"][y]) == pytest.approx(-joint["right_ankle_Z"][y])


def test_the_script_writes_the_packaged_recording(reach, tmp_path):
    script = human_reach_path().parent / "make_human_reach.py"
    spec = importlib.util.spec_from_file_location("make_human_reach", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    t, markers = module.make()
    module.write(tmp_path / "again.csv", t, markers)
    assert (tmp_path / "again.csv").read_bytes() == human_reach_path().read_bytes()
