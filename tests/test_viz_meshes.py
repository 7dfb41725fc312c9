"""The robot's own visual shapes in the meshcat scene: Baxter's and Talos's meshes (example-robot-data)
as objects posed where pinocchio places them, mirrored meshes wound outwards, decimation, shapes that
cannot be drawn skipped and named, the camera fitted to the robot, and HTML of bounded size that a
browser draws."""

import base64
import re
from pathlib import Path

import coal
import meshcat
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from test_browser import CHROMIUM, screenshot  # the one Chromium screenshot helper
from wbc.tasks import GravityCompensation, JointPosture

import wbc
from wbc import viz
from wbc.model.urdf import example_robot_data, load_urdf, source_of

HTML_CAP = 30_000_000  # bytes: a replay or snapshot of a mesh robot stays below this


def robots_folder() -> Path:
    robots = example_robot_data()
    if robots is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    return robots


@pytest.fixture(scope="module")
def baxter_meshes():
    """Baxter from its URDF with its package folders: 38 visual shapes, most of them DAE meshes."""
    urdf = robots_folder() / "baxter_description" / "urdf" / "baxter.urdf"
    model, coupling, offset = load_urdf(urdf)
    return wbc.Robot(model, [wbc.Segment("torso", "torso", (0, 0, 0), (0, 0, 0.6), 0.17)], coupling=coupling,
                     coupling_offset=offset, name="baxter", source=source_of(urdf))


@pytest.fixture(scope="module")
def talos():
    """Talos's reduced model (legs and grippers locked): STL meshes, the right side's mirrored
    (scale 1 -1 1), all attached to the reduced model."""
    urdf = robots_folder() / "talos_data" / "robots" / "talos_reduced.urdf"
    lock = {"leg_*": 0.0, "gripper_*": 0.0}
    model, coupling, offset = load_urdf(urdf, lock=lock)
    return wbc.Robot(model, [wbc.Segment("torso", "torso_2_link", (0, 0, 0), (0, 0, 0.3), 0.17)], coupling=coupling,
                     coupling_offset=offset, name="talos", source=source_of(urdf, lock=lock))


def lowered(cmds) -> list[dict]:
    return [c.lower() for c in cmds]


def robot_objects(cmds) -> dict[str, dict]:
    """{geometry object name: its set_object command} of the robot's shapes."""
    out = {}
    for c in lowered(cmds):
        m = re.fullmatch(r"/robot/(.+)/shape", c["path"])
        if c["type"] == "set_object" and m:
            out[m.group(1)] = c
    return out


def mesh_arrays(cmd: dict) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (n, 3), faces (m, 3)) of a TriangularMeshGeometry's set_object command."""
    geom = cmd["object"]["geometries"][0]
    assert geom["type"] == "BufferGeometry"
    pos = np.frombuffer(geom["data"]["attributes"]["position"]["array"].data, dtype=np.float32).reshape(-1, 3)
    idx = np.frombuffer(geom["data"]["index"]["array"].data, dtype=np.uint32).reshape(-1, 3)
    return pos, idx


def signed_volume(V: np.ndarray, F: np.ndarray) -> float:
    """Volume enclosed by a triangle mesh, > 0 when its triangles are wound outwards."""
    a, b, c = (V[F[:, k]].astype(float) for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def is_mesh(go) -> bool:
    return isinstance(go.geometry, coal.BVHModelBase)


def html_commands(html: str) -> list[dict]:
    blobs = re.findall(r'"([A-Za-z0-9+/=]{40,})"', html.split("var commands = ")[1])
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def test_baxter_meshes_are_scene_objects(baxter_meshes):
    scene = viz.SceneBuilder(baxter_meshes)
    visual = baxter_meshes.geometry("visual")
    assert scene.skipped == []
    objs = robot_objects(scene.objects())
    assert len(objs) == len(visual.geometryObjects) - len(scene.skipped) == len(scene.drawn)
    meshes = [go for go in visual.geometryObjects if is_mesh(go)]
    assert len(meshes) >= 25  # DAE meshes: torso, head, arms, grippers, pedestal
    drawn = {name: c for name, c in objs.items() if c["object"]["geometries"][0]["type"] == "BufferGeometry"}
    assert sorted(drawn) == sorted(go.name for go in meshes)
    total = 0
    for go in meshes:
        V, F = mesh_arrays(drawn[go.name])
        assert 0 < len(F) <= viz.meshes.MESH_TRIANGLES and F.max() < len(V)
        lo, hi = go.geometry.vertices().min(axis=0), go.geometry.vertices().max(axis=0)
        assert np.all(V >= lo - 1e-6) and np.all(V <= hi + 1e-6)  # in the mesh's own frame and scale
        if go.geometry.num_tris <= viz.meshes.MESH_TRIANGLES // 2:  # small meshes are sent as loaded
            np.testing.assert_allclose(V, go.geometry.vertices(), atol=1e-6)
            assert len(F) == go.geometry.num_tris
        total += len(F)
    assert total <= viz.meshes.SCENE_TRIANGLES
    # colours: the URDF's material, else a neutral grey
    colour = {name: c["object"]["materials"][0]["color"] for name, c in objs.items()}
    assert colour["torso_0"] == 0x333333  # <material> rgba 0.2 0.2 0.2
    assert colour["left_upper_shoulder_0"] == 0x801A1A  # darkred 0.5 0.1 0.1
    assert colour["left_gripper_base_link_0"] == viz.scene.NEUTRAL_GREY  # no material in the URDF


@pytest.mark.parametrize("name", ["baxter_meshes", "talos"])
def test_mesh_updates_pose_them_where_pinocchio_does(name, request):
    robot = request.getfixturevalue(name)
    scene = viz.SceneBuilder(robot)
    rng = np.random.default_rng(7)
    model = robot.model
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    qm = np.where(np.isfinite(lo) & np.isfinite(hi), lo + rng.random(model.nq) * (hi - lo), 0.0)
    q = robot.reduce(qm)
    assert np.abs(q - robot.neutral()).max() > 0.3
    ups = {u.path: u for u in scene.updates(q)}
    visual = robot.geometry("visual")
    data, gdata = model.createData(), pin.GeometryData(visual)
    pin.forwardKinematics(model, data, robot.full(q))
    pin.updateGeometryPlacements(model, data, visual, gdata)
    for i, go in enumerate(visual.geometryObjects):
        np.testing.assert_allclose(ups[f"robot/{go.name}"].pose, gdata.oMg[i].homogeneous, atol=1e-12)
    # and the world points of a drawn mesh are pinocchio's: a vertex of the left forearm (Baxter) or arm
    go = next(g for g in visual.geometryObjects if is_mesh(g) and "left" in g.name)
    V, _ = mesh_arrays(robot_objects(scene.objects())[go.name])
    M = gdata.oMg[visual.getGeometryId(go.name)]
    world = V.astype(float) @ M.rotation.T + M.translation
    pose = ups[f"robot/{go.name}"].pose
    np.testing.assert_allclose(V.astype(float) @ pose[:3, :3].T + pose[:3, 3], world, atol=1e-9)


def test_mirrored_meshes_are_wound_outwards(talos):
    scene = viz.SceneBuilder(talos)
    objs = robot_objects(scene.objects())
    visual = talos.geometry("visual")
    mirrored = [go for go in visual.geometryObjects if is_mesh(go) and np.prod(go.meshScale) < 0]
    assert len(mirrored) >= 6  # the right leg's and the right arm's
    for go in mirrored:
        twin = go.name.replace("right", "left")
        if visual.geometryObjects[visual.getGeometryId(twin)].meshPath != go.meshPath:
            continue  # arm_right_7 has a mesh of its own
        V, F = mesh_arrays(objs[go.name])
        Vl, Fl = mesh_arrays(objs[twin])
        assert signed_volume(V, F) > 0 and signed_volume(Vl, Fl) > 0
        assert signed_volume(V, F) == pytest.approx(signed_volume(Vl, Fl), rel=1e-3)


def test_decimation_keeps_the_shape_and_its_winding():
    V, F = viz.meshes.capsule_mesh(0.1, 0.2, n=240)  # 240 around, 60 rings per cap: 29 k triangles
    assert len(F) > 20_000
    volume = signed_volume(V, F)
    assert volume == pytest.approx(np.pi * 0.1**2 * 0.4 + 4 / 3 * np.pi * 0.1**3, rel=1e-2)
    Vd, Fd = viz.decimate_mesh(V, F, 2_000)
    assert 500 < len(Fd) <= 2_000 and Fd.max() < len(Vd)
    assert signed_volume(Vd, Fd) == pytest.approx(volume, rel=0.1)
    assert np.all(Vd >= V.min(axis=0) - 1e-12) and np.all(Vd <= V.max(axis=0) + 1e-12)
    Vs, Fs = viz.decimate_mesh(V, F, len(F))  # small enough: unchanged
    assert np.array_equal(Vs, V) and np.array_equal(Fs, F)


def test_a_shape_that_cannot_be_drawn_is_skipped_and_named(baxter_meshes, monkeypatch):
    visual = baxter_meshes.geometry("visual").copy()
    joint = visual.geometryObjects[0].parentJoint
    frame = visual.geometryObjects[0].parentFrame
    visual.addGeometryObject(pin.GeometryObject("empty_mesh", joint, frame, pin.SE3.Identity(), coal.BVHModelOBBRSS()))
    visual.addGeometryObject(pin.GeometryObject("floor", joint, frame, pin.SE3.Identity(),
                                                coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)))
    scene = viz.SceneBuilder(baxter_meshes, visual=visual)
    assert [name for name, _ in scene.skipped] == ["empty_mesh", "floor"]
    assert "no triangles" in scene.skipped[0][1] and "Halfspace" in scene.skipped[1][1]
    objs = robot_objects(scene.objects())
    assert len(objs) == len(visual.geometryObjects) - 2 and "floor" not in objs
    assert "robot/floor" not in {u.path for u in scene.updates(baxter_meshes.neutral())}
    # a visual geometry that cannot be built at all: the skeleton is drawn alone
    monkeypatch.setattr(baxter_meshes, "geometry", lambda kind="visual": (_ for _ in ()).throw(OSError("no mesh")))
    scene = viz.SceneBuilder(baxter_meshes)
    assert scene.skipped == [("visual geometry", "OSError: no mesh")] and not robot_objects(scene.objects())
    assert any(c["path"].startswith("/skeleton/torso/") for c in lowered(scene.objects()))
    with pytest.raises(ValueError, match="visual"):
        viz.SceneBuilder(baxter_meshes, visual="baxter.urdf")


def meshcat_default_fov() -> float:
    """The vertical field of view (deg) of the camera meshcat's viewer creates, from its script."""
    js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    fov = set(re.findall(r"create_camera\(\)\{.*?new THREE\.PerspectiveCamera\(([\d.]+),", js))
    assert len(fov) == 1
    return float(fov.pop())


def camera_of(scene) -> tuple[np.ndarray, np.ndarray]:
    """(target, position) in the robot's world coordinates, read from the scene's commands: the
    camera at meshcat's origin (offset in its Y-up frame), the scene shifted by -target."""
    cmds = lowered(scene.objects())
    assert cmds[0]["type"] == "set_transform" and cmds[0]["path"] == "/Cameras/default"
    assert np.allclose(np.reshape(cmds[0]["matrix"], (4, 4)), np.eye(4))
    assert cmds[1]["type"] == "set_property" and cmds[1]["property"] == "position"
    x, y, z = cmds[1]["value"]
    offset = np.array([x, -z, y])  # meshcat's "rotated" node turns Y-up into Z-up (Rx(pi/2))
    shifts = {c["path"]: np.reshape(c["matrix"], (4, 4)).T for c in cmds if c["type"] == "set_transform"
              and c["path"] in ("/robot", "/skeleton", "/Axes", "/Grid")}
    grid = shifts.pop("/Grid")  # shifted too, from the floor's height
    assert len(shifts) == 3 and all(np.allclose(T, shifts["/robot"]) for T in shifts.values())
    np.testing.assert_allclose(grid[:3, 3], shifts["/robot"][:3, 3] + [0.0, 0.0, scene.floor], atol=1e-12)
    target = -shifts["/robot"][:3, 3]
    return target, target + offset


def in_view(points: np.ndarray, target: np.ndarray, position: np.ndarray, fov_deg: float) -> np.ndarray:
    """Which points a camera at position looking at target (up +z) sees inside its field of view,
    taken as fov_deg both up-down and left-right (a square view: the narrowest case)."""
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    v = points - position
    depth = v @ forward
    t = np.tan(np.radians(fov_deg) / 2)
    return (depth > 0.01) & (np.abs(v @ right) <= t * depth) & (np.abs(v @ up) <= t * depth)


def neutral_points(robot, scene) -> np.ndarray:
    """Points of the robot at its neutral posture: its capsules' ends and radii, the drawn meshes'
    vertices and the primitives' centres."""
    pe = wbc.collision.pairs.PairEvaluator(robot)
    pe.evaluate_model(robot.full(robot.neutral()))
    r = np.array([seg.radius for seg in robot.skeleton.segments])[:, None]
    pts = [end + s * r * e for end in (pe.end_a, pe.end_b) for s in (-1, 1) for e in np.eye(3)]
    visual = scene.visual
    data, gdata = robot.model.createData(), pin.GeometryData(visual)
    pin.forwardKinematics(robot.model, data, robot.full(robot.neutral()))
    pin.updateGeometryPlacements(robot.model, data, visual, gdata)
    for i, go in enumerate(visual.geometryObjects):
        M = gdata.oMg[i]
        local = np.asarray(go.geometry.vertices()) if is_mesh(go) else np.zeros((1, 3))
        pts.append(local @ M.rotation.T + M.translation)
    return np.vstack([np.reshape(p, (-1, 3)) for p in pts])


def test_camera_fits_the_robot(justin, baxter_meshes):
    fov = meshcat_default_fov()
    assert fov == viz.scene.CAMERA_FOV == 75.0
    small = wbc.robots.load_spec(Path(__file__).parent / "data" / "two_arm" / "robot.toml")  # capsules only
    fits = {}
    for name, robot in (("justin", justin), ("baxter", baxter_meshes), ("two_arm", small)):
        scene = viz.SceneBuilder(robot)
        target, position = camera_of(scene)
        lo, hi = scene.bounds
        np.testing.assert_allclose(target, 0.5 * (lo + hi), atol=1e-9)
        np.testing.assert_allclose(position, scene.camera_position, atol=1e-9)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        assert in_view(corners, target, position, fov).all()  # the whole box is in view
        pts = neutral_points(robot, scene)
        assert np.all(pts >= lo - 1e-9) and np.all(pts <= hi + 1e-9)  # and the box holds the robot
        d = position - target
        assert d[0] > 0 and d[1] < 0 and d[2] > 0  # from the front (+x), the right (-y), a little above
        assert not in_view(corners, target, position, 0.75 * fov).all()  # not from much farther than needed
        fits[name] = (target, np.linalg.norm(d), np.linalg.norm(hi - lo))
    assert fits["justin"][0][2] > 0.5  # Justin stands on the floor: the box centre is up at his waist
    assert fits["two_arm"][1] < 0.7 * fits["justin"][1] < 0.7 * fits["baxter"][1]  # the smaller, the closer
    for name in fits:  # the distance scales with the box
        assert fits[name][1] / fits[name][2] == pytest.approx(fits["justin"][1] / fits["justin"][2], rel=0.5)
    assert not np.allclose(fits["justin"][0], fits["two_arm"][0], atol=0.05)


@pytest.fixture(scope="module")
def baxter_log(baxter_meshes):
    ctrl = wbc.Controller(baxter_meshes, [GravityCompensation(baxter_meshes), JointPosture(baxter_meshes)])
    return wbc.Simulator(baxter_meshes, ctrl).run(0.5)


def test_replay_and_snapshot_html_carry_the_meshes_within_the_cap(baxter_meshes, baxter_log, talos, tmp_path):
    scene = viz.SceneBuilder(baxter_meshes)
    meshes = {go.name for go in scene.visual.geometryObjects if is_mesh(go)}
    replay = viz.replay_html(baxter_log, baxter_meshes, tmp_path / "baxter.html")
    snapshot = viz.snapshot_html(baxter_log, baxter_meshes, -1, tmp_path / "baxter_end.html")
    ctrl = wbc.Controller(talos, [GravityCompensation(talos), JointPosture(talos)])
    talos_html = viz.snapshot_html(wbc.Simulator(talos, ctrl).run(0.05), talos, 0)
    for html in (replay, snapshot, talos_html):
        assert 1_000_000 < len(html.encode()) < HTML_CAP
    for html in (replay, snapshot):
        cmds = html_commands(html)
        drawn = {c["path"].split("/")[2] for c in cmds if c["type"] == "set_object" and c["path"].startswith("/robot/")
                 and c["object"]["geometries"][0]["type"] == "BufferGeometry"}
        assert drawn == meshes
    anim = next(c for c in html_commands(replay) if c["type"] == "set_animation")
    paths = {a["path"] for a in anim["animations"]}
    assert {f"/robot/{name}" for name in meshes} <= paths


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed")
def test_a_browser_draws_the_meshes(baxter_meshes, baxter_log, tmp_path):
    page = tmp_path / "baxter.html"
    viz.snapshot_html(baxter_log, baxter_meshes, 0, page)
    scene = viz.SceneBuilder(baxter_meshes)
    empty = tmp_path / "empty.html"
    empty.write_text(viz.static_html(scene.objects()[:2]))  # the camera only
    shot = screenshot(page, tmp_path / "baxter.png", tmp_path / "p1", 3000)
    blank = screenshot(empty, tmp_path / "empty.png", tmp_path / "p2", 1500)
    differs = np.abs(shot - blank).max(axis=2) > 0.08
    assert differs.mean() > 0.03  # the robot covers a good part of the view
    red = (shot[..., 0] > 0.3) & (shot[..., 0] > 2.0 * shot[..., 1]) & (shot[..., 0] > 2.0 * shot[..., 2])
    assert red.sum() > 2000  # the dark red arms (meshes: the capsule is only on the torso)
    rows, cols = np.nonzero(differs)
    assert 150 < rows.mean() < 550 and 250 < cols.mean() < 750  # around the middle of the view
