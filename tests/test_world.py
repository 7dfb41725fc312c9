"""The static environment: [[world]] entries of a robot.toml, boxes as enclosing capsules, moving
externals in the Simulator (motion, log.externals) and in the viewer's pages."""

import base64
import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from hypothesis import given, settings
from hypothesis import strategies as st
from wbc.robots import load_spec
from wbc.tasks import GravityCompensation, JointPosture, SkeletonAvoidance

import wbc
from wbc import viz
from wbc.collision.environment import MAX_CAPSULES, RADIUS_RATIO, box_capsules

URDF = Path(__file__).parent / "data" / "two_arm" / "two_arm.urdf"
ROBOT = f"""urdf = "{URDF}"
[arms.left]
joints = ["l1", "l2"]
tcp = "l_tcp"
[[segments]]
name = "body"
frame = "body"
a = [0.0, 0.0, 0.0]
b = [0.0, 0.0, 0.5]
radius = 0.1
[[segments]]
name = "l_fore"
frame = "l_fore"
a = [0.0, 0.0, 0.0]
b = [0.0, 0.0, 0.3]
radius = 0.05
"""
TABLE = """[[world]]
name = "table"
box = { center = [0.6, 0.0, 0.4], size = [0.4, 0.8, 0.04], rpy = [0.0, 0.0, 0.3] }
d_start = 0.05
"""
WALL = """[[world]]
name = "wall"
a = [-0.6, -1.0, 0.0]
b = [-0.6, 1.0, 2.0]
radius = 0.05
pairs = ["l_fore"]
"""


def spec(tmp_path, world: str) -> wbc.Robot:
    path = tmp_path / "robot.toml"
    path.write_text(ROBOT + world if world.startswith("[[") else world + "\n" + ROBOT)  # a top-level key first
    return load_spec(path)


def test_a_table_and_a_wall_load_as_static_externals_with_their_pairs(tmp_path):
    robot = spec(tmp_path, TABLE + WALL)
    sk = robot.skeleton
    table = [e for e in robot.externals if e.name.startswith("table_")]
    assert len(table) >= 2 and all(e.static and e.d_start == 0.05 for e in table)
    (wall,) = [e for e in robot.externals if e.name == "wall"]
    assert wall.static and wall.d_start is None and wall.radius == 0.05
    np.testing.assert_allclose(wall.b, [-0.6, 1.0, 2.0])
    pairs = {(p.a, p.b) for p in sk.pairs}
    assert {("body", "table_0"), ("l_fore", "table_0"), ("l_fore", "wall")} <= pairs
    assert ("body", "wall") not in pairs  # the wall's pairs name l_fore only
    assert sk.external_pairs.sum() == 2 * len(table) + 1
    assert list(sk.names[:2]) == ["body", "l_fore"] and sk.external[2:].all()


def distance_to_segments(points: np.ndarray, caps) -> np.ndarray:
    """(n,) distance of each point to the nearest capsule's surface (< 0 inside), m."""
    out = np.full(len(points), np.inf)
    for e in caps:
        d = e.b - e.a
        s = np.clip((points - e.a) @ d / (d @ d), 0.0, 1.0)
        out = np.minimum(out, np.linalg.norm(points - (e.a + s[:, None] * d), axis=1) - e.radius)
    return out


def box_points(center, size, rpy, rng) -> np.ndarray:
    """The box's 8 corners, its 12 edges' mid-points and random points on its 6 faces (world, m)."""
    half = 0.5 * np.asarray(size)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    local = [signs, *(np.where(np.arange(3) == k, 0.0, signs) for k in range(3))]
    for k in range(3):
        face = rng.uniform(-1.0, 1.0, (200, 3))
        face[:, k] = rng.choice([-1.0, 1.0], 200)
        local.append(face)
    R = pin.rpy.rpyToMatrix(*rpy)
    return np.asarray(center) + (np.vstack(local) * half) @ R.T


sides = st.floats(0.005, 2.0)
angles = st.floats(-np.pi, np.pi)


@settings(max_examples=60, deadline=None)
@given(size=st.tuples(sides, sides, sides), rpy=st.tuples(angles, angles, angles),
       center=st.tuples(*[st.floats(-2.0, 2.0)] * 3))
def test_box_capsules_enclose_the_box(size, rpy, center):
    caps = box_capsules("box", center, size, rpy)
    assert 1 <= len(caps) <= MAX_CAPSULES and [e.name for e in caps] == [f"box_{k}" for k in range(len(caps))]
    assert all(e.static for e in caps)
    d = distance_to_segments(box_points(center, size, rpy, np.random.default_rng(0)), caps)
    assert d.max() <= 1e-9 * max(size)
    if len(caps) < MAX_CAPSULES:
        assert caps[0].radius <= RADIUS_RATIO * min(size) / 2 * (1 + 1e-9)
    # along the longest side, across the middle one
    assert np.linalg.norm(caps[0].b - caps[0].a) == pytest.approx(max(size))


def test_box_capsules_shapes():
    (cube,) = box_capsules("cube", [0, 0, 0], [0.2, 0.2, 0.2])
    assert cube.radius == pytest.approx(0.1 * np.sqrt(2))
    plate = box_capsules("plate", [0, 0, 0], [1.2, 0.8, 0.04])
    assert len(plate) == MAX_CAPSULES and plate[0].radius == pytest.approx(0.5 * np.hypot(0.1, 0.04))
    np.testing.assert_allclose(plate[0].b - plate[0].a, [1.2, 0, 0], atol=1e-12)
    shelf = box_capsules("shelf", [0, 0, 0], [0.1, 0.3, 1.0], d_start=0.2)
    assert len(shelf) == 3 and all(e.d_start == 0.2 for e in shelf)
    with pytest.raises(ValueError, match=r"size must be 3 numbers > 0 \(m\)"):
        box_capsules("flat", [0, 0, 0], [1.0, 0.0, 1.0])


@pytest.mark.parametrize("world, message", [
    ('[[world]]\nname = "table"\nbox = { center = [0.6, 0, 0.4], size = [0.4, 0, 0.04] }',
     r"world\[0\] \('table'\): size must be 3 numbers > 0 \(m\), got \[0\.4, 0, 0\.04\]"),
    ('[[world]]\nname = "t"\nbox = { center = [0.6, 0, 0.4], size = [0.4, 0.1] }',
     r"world\[0\] \('t'\): size must be 3 numbers > 0"),
    ('[[world]]\nname = "t"\nbox = { center = [0.6, 0, 0.4], size = [0.4, 0.1, 0.1], rpy = [0, "x", 0] }',
     r"world\[0\] \('t'\): rpy must be 3 numbers"),
    ('[[world]]\nname = "t"\nbox = { centre = [0.6, 0, 0.4], size = [0.4, 0.1, 0.1] }',
     r"world\[0\] \('t'\): box: unknown keys \['centre'\], missing keys \['center'\]"),
    ('[[world]]\nname = "t"\nbox = [1, 2]', r"world\[0\] \('t'\): box must be a table"),
    (WALL + '[[world]]\nname = "t"\nradius = 0.1\nbox = { center = [0.6, 0, 0.4], size = [0.4, 0.1, 0.1] }',
     r"world\[1\] \('t'\): give either a capsule \(a, b, radius\) or a box, not both"),
    ('[[world]]\nname = "w"\na = [1, 0, 0]\nb = [1, 1, 0]', r"world\[0\] \('w'\): missing keys \['radius'\]"),
    ('[[world]]\nname = "w"\na = [1, 0, 0]\nb = [1, 1]\nradius = 0.1', r"world\[0\] \('w'\): b must be 3 numbers"),
    ('[[world]]\nname = "w"\na = [1, 0, 0]\nb = [1, 1, 0]\nradius = true', r"world\[0\] \('w'\): radius must be"),
    ('[[world]]\nname = "w"\na = [1, 0, 0]\nb = [1, 1, 0]\nradius = 0.1\ncolour = "red"',
     r"world\[0\] \('w'\): unknown keys \['colour'\]"),
    ('[[world]]\na = [1, 0, 0]\nb = [1, 1, 0]\nradius = 0.1', r"world\[0\] \(None\): name must be a non-empty"),
    ('[[world]]\nname = "w"\na = [1, 0, 0]\nb = [1, 1, 0]\nradius = 0.1\nd_start = 0',
     r"world\[0\] \('w'\): d_start must be a number > 0"),
    ('[[world]]\nname = "w"\na = [1, 0, 0]\nb = [1, 1, 0]\nradius = 0.1\npairs = ["hand"]',
     r"world\[0\] \('w'\): pairs: \['hand'\] are not segments of the robot"),
    ('[[world]]\nname = "body"\na = [1, 0, 0]\nb = [1, 1, 0]\nradius = 0.1',
     r"world\[0\] \('body'\): external: the name 'body' is taken"),
    ('[[world]]\nname = "post"\na = [0.1, 0, 0]\nb = [0.1, 0, 1]\nradius = 0.05',
     r"world\[0\] \('post'\): capsule 'post' overlaps the robot's segment 'body' at the neutral posture"),
    ('world = 3', r"world must be an array of tables"),
])
def test_bad_world_entries_name_the_entry_and_the_key(tmp_path, world, message):
    with pytest.raises(wbc.SkeletonError, match=message):
        spec(tmp_path, world)


def controller(robot):
    return wbc.Controller(robot, [GravityCompensation(robot), JointPosture(robot, stiffness=5.0),
                                  SkeletonAvoidance(robot, d_start=0.10)])


@pytest.fixture(scope="module")
def moving(tmp_path_factory):
    """A robot with a table and a hand, and a 0.2 s run that moves the hand along -y at 1 m/s."""
    robot = spec(tmp_path_factory.mktemp("world"), TABLE)
    hand = wbc.External("hand", [0.5, 0.5, 1.0], [0.5, 0.5, 1.2], 0.05)
    robot.add_external(hand)
    calls = []

    def move(t):
        calls.append(t)
        hand.set([0.5, 0.5 - t, 1.0], [0.5, 0.5 - t, 1.2], t=t)

    log = wbc.Simulator(robot, controller(robot)).run(0.2, motion=[move], every=2)
    return robot, log, calls


def test_motion_is_called_at_every_step_and_log_records_the_externals(moving):
    robot, log, calls = moving
    np.testing.assert_allclose(calls, np.arange(200) * 1e-3, atol=1e-12)
    E = len(robot.externals)
    assert log.external_names == [e.name for e in robot.externals] and log.external_names[-1] == "hand"
    assert log.externals.shape == (len(log.t), E, 2, 3) == (100, E, 2, 3)
    np.testing.assert_allclose(log.externals[:, -1, 0, 1], 0.5 - log.t, atol=1e-12)  # a's y, at each row's t
    np.testing.assert_allclose(log.externals[:, -1, 1, 2], 1.2)
    np.testing.assert_allclose(log.externals[:, 0], np.broadcast_to([robot.externals[0].a, robot.externals[0].b],
                                                                     (100, 2, 3)))  # the table stays
    assert ("l_fore", "hand") in log.pair_names and log.clearance.shape[1] == len(log.pair_names)


def test_a_run_without_externals_records_none_and_motion_is_checked(justin):
    sim = wbc.Simulator(justin, wbc.Controller(justin, [GravityCompensation(justin)]))
    log = sim.run(0.005, motion=lambda t: None)
    assert log.externals.shape == (5, 0, 2, 3) and log.external_names == []
    with pytest.raises(ValueError, match=r"motion must be None, a callable f\(t\) or a list of them, got 3"):
        sim.run(0.005, motion=3)
    with pytest.raises(ValueError, match=r"motion\[1\] must be callable f\(t\)"):
        sim.run(0.005, motion=[print, "x"])


def commands(html: str) -> list[dict]:
    blobs = re.findall(r'"([A-Za-z0-9+/=]{40,})"', html.split("var commands = ")[1])
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_replay_draws_the_externals_and_moves_the_moving_ones(moving):
    robot, log, _ = moving
    cmds = commands(viz.replay_html(log, robot, fps=100))
    objects = {c["path"]: c for c in cmds if c["type"] == "set_object"}
    colours = {p.split("/")[2]: c["object"]["materials"][0]["color"] for p, c in objects.items()
               if p.startswith("/externals/") and p.endswith("/body/mesh")}
    assert set(colours) == set(log.external_names)
    assert colours["hand"] == viz.scene.MOVING_COLOUR and colours["table_0"] == viz.scene.STATIC_COLOUR
    assert not any(p.startswith("/skeleton/hand") or p.startswith("/skeleton/table") for p in objects)
    anim = next(c for c in cmds if c["type"] == "set_animation")
    tracks = {a["path"]: a for a in anim["animations"]}
    assert "/externals/hand/a" in tracks and "/externals/hand/body" in tracks
    assert not any(p.startswith("/externals/table") for p in tracks)  # static: posed once
    # the hand's end a, frame by frame (every 5th row at 100 fps, 2 ms rows), where the log has it
    clip = tracks["/externals/hand/a"]["clip"]["tracks"][0]
    assert clip["name"] == ".position"
    y = np.array([key["value"][1] for key in clip["keys"]])
    np.testing.assert_allclose(y, log.externals[::5, -1, 0, 1], atol=1e-6)
    assert y[0] - y[-1] > 0.15
    static = next(c for c in cmds if c["type"] == "set_transform" and c["path"] == "/externals/table_0/a")
    np.testing.assert_allclose(np.reshape(static["matrix"], (4, 4)).T[:3, 3], robot.externals[0].a, atol=1e-6)


def test_scene_poses_externals_from_the_overlay_without_moving_them(moving):
    robot, log, _ = moving
    hand = robot.externals[-1]
    before = hand.a
    scene = viz.SceneBuilder(robot, 0.1)
    ups = {u.path: u for u in scene.updates(log.q[0], viz.overlay_from_log(log, 0))}
    np.testing.assert_allclose(ups["externals/hand/a"].pose[:3, 3], log.externals[0, -1, 0])
    assert ups["externals/hand/body"].scale[1] == pytest.approx(0.2)
    np.testing.assert_allclose(hand.a, before)  # the robot's external is where it was
    ups = {u.path: u for u in scene.updates(log.q[0])}  # no overlay: where it is now
    np.testing.assert_allclose(ups["externals/hand/a"].pose[:3, 3], before)
    with pytest.raises(ValueError, match=r"overlay\.externals must be the end points"):
        scene.updates(log.q[0], viz.Overlay(externals=np.zeros((1, 2, 3))))


def test_camera_box_holds_the_static_environment_not_the_moving_externals(tmp_path):
    robot = spec(tmp_path, TABLE)
    robot.add_external(wbc.External("far", [50.0, 0.0, 0.0], [50.0, 1.0, 0.0], 0.1))
    lo, hi = viz.SceneBuilder(robot, 0.1).bounds
    ends = np.array([p for e in robot.externals if e.static for p in (e.a, e.b)])
    assert np.all(ends >= lo) and np.all(ends <= hi) and hi[0] < 5.0
    paths = {c.get("path") for c in commands(viz.preview_html(robot))}
    assert {"/externals/table_0/body/mesh", "/externals/far/a"} <= paths
