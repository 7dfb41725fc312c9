"""Capsule fitting (wbc.model.fit): the enclosing capsule against independent checks, the points of the
primitives, fits of real robots from example-robot-data and of a small URDF built here, bad inputs."""

from __future__ import annotations

import itertools
import math
import re
import time

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.transform import Rotation

from wbc.model.fit import (
    Capsule,
    enclosed_fraction,
    enclosing_capsule,
    fit_capsules,
    geometry_points,
    hull_volume,
)
from wbc.model.urdf import example_robot_data, geometry, load_urdf

SETTINGS = settings(max_examples=50, deadline=None)
ROBOTS = {"baxter": "baxter_description/urdf/baxter.urdf", "talos": "talos_data/robots/talos_reduced.urdf",
          "panda": "panda_description/urdf/panda.urdf"}


# ---------------------------------------------------------------- independent references


def distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances of points to the segment [a, b]: the nearest of the two endpoints and, where the foot of
    the perpendicular falls inside the segment, the distance to the line."""
    d = np.minimum(np.linalg.norm(points - a, axis=1), np.linalg.norm(points - b, axis=1))
    ab = b - a
    if ab @ ab == 0:
        return d
    s = (points - a) @ ab / (ab @ ab)
    inside = (s > 0) & (s < 1)
    line = np.linalg.norm(np.cross(points - a, ab), axis=1) / np.linalg.norm(ab)
    return np.where(inside, np.minimum(d, line), d)


def encloses(capsule: Capsule, points: np.ndarray) -> bool:
    return bool(np.all(distances(points, capsule.a, capsule.b) <= capsule.radius))


def brute_circle(q: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimal circle enclosing planar points q (n, 2), by trying every pair and triple of hull points."""
    try:
        q = q[ConvexHull(q).vertices]
    except (QhullError, ValueError):
        pass
    best = (q[0], math.inf)
    candidates = [((x + y) / 2, None) for x, y in itertools.combinations(q, 2)]
    for x, y, z in itertools.combinations(q, 3):
        b, c = y - x, z - x
        d = 2 * (b[0] * c[1] - b[1] * c[0])
        if abs(d) > 1e-300:
            candidates.append((x + np.array([c[1] * (b @ b) - b[1] * (c @ c), b[0] * (c @ c) - c[0] * (b @ b)]) / d,
                               None))
    for centre, _ in candidates or [(q[0], None)]:
        r = float(np.linalg.norm(q - centre, axis=1).max())
        if r < best[1]:
            best = (centre, r)
    return best


def pca_capsule_volume(points: np.ndarray) -> float:
    """Volume of the capsule along the principal axis of points (largest eigenvalue of the scatter matrix
    of the centred points), its line through the minimal circle of the projected points, its radius that
    circle's (>= 1e-4 m) and its segment the shortest within that radius of every point."""
    x = points - points.mean(axis=0)
    u = np.linalg.eigh(x.T @ x)[1][:, -1]
    e1 = np.cross(u, [1.0, 0, 0] if abs(u[0]) < 0.9 else [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    q = np.stack([x @ e1, x @ e2], axis=1)
    centre, r = brute_circle(q)
    r = max(r, 1e-4)
    t, rho = x @ u, np.linalg.norm(q - centre, axis=1)
    h = np.sqrt(np.maximum(r * r - rho * rho, 0))
    length = max(0.0, float((t - h).max() - (t + h).min()))
    return math.pi * r * r * length + 4 / 3 * math.pi * r**3


def rotation(seed: int) -> np.ndarray:
    return Rotation.random(random_state=seed).as_matrix()


# ---------------------------------------------------------------- clouds


@st.composite
def clouds(draw) -> np.ndarray:
    """Random point clouds (m): capsule-shaped, box-shaped or anisotropic Gaussian, rotated and moved."""
    seed = draw(st.integers(0, 2**31 - 1))
    n = draw(st.integers(5, 60))
    kind = draw(st.sampled_from(["capsule", "box", "gauss"]))
    rng = np.random.default_rng(seed)
    if kind == "capsule":
        r, half = rng.uniform(0.01, 0.2), rng.uniform(0.0, 0.5)
        v = rng.normal(size=(n, 3))
        p = v / np.linalg.norm(v, axis=1, keepdims=True) * r * rng.uniform(0.5, 1.0, (n, 1))
        p[:, 2] += rng.uniform(-half, half, n)
    elif kind == "box":
        half = rng.uniform(0.005, 0.5, 3)
        corners = np.array(list(itertools.product([-1, 1], repeat=3))) * half
        p = np.vstack([corners, rng.uniform(-half, half, (n, 3))])
    else:
        p = rng.normal(size=(n, 3)) * rng.uniform(0.01, 0.4, 3)
    return p @ rotation(seed).T + rng.uniform(-1, 1, 3)


@SETTINGS
@given(clouds())
def test_enclosing_capsule_encloses_and_beats_the_pca_axis(points):
    capsule = enclosing_capsule(points)
    assert encloses(capsule, points)
    assert capsule.volume <= pca_capsule_volume(points) * (1 + 1e-5) + 1e-15
    assert capsule.volume >= hull_volume(points) * (1 - 1e-9)
    assert enclosed_fraction(points, capsule, tol=0.0) == 1.0


def capsule_surface(r: float, length: float, n: int, rng) -> np.ndarray:
    """n points uniformly on the surface of the capsule of radius r around the segment [0, length] on z."""
    side, ball = 2 * math.pi * r * length, 4 * math.pi * r * r
    k = int(n * side / (side + ball))
    phi = rng.uniform(0, 2 * math.pi, k)
    cylinder = np.stack([r * np.cos(phi), r * np.sin(phi), rng.uniform(0, length, k)], axis=1)
    v = rng.normal(size=(n - k, 3))
    caps = r * v / np.linalg.norm(v, axis=1, keepdims=True)
    caps[:, 2] += np.where(caps[:, 2] > 0, length, 0.0)
    return np.vstack([cylinder, caps])


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.02, 0.3), st.floats(1.0, 6.0))
def test_enclosing_capsule_recovers_a_sampled_capsule(seed, r, aspect):
    rng = np.random.default_rng(seed)
    length = aspect * r
    rot, shift = rotation(seed), rng.uniform(-1, 1, 3)
    points = capsule_surface(r, length, 3000, rng) @ rot.T + shift
    fit = enclosing_capsule(points)
    true = Capsule(shift, rot @ [0, 0, length] + shift, r)
    assert fit.radius == pytest.approx(r, rel=0.03)
    assert fit.length == pytest.approx(length, rel=0.03, abs=0.03 * r)
    assert fit.volume == pytest.approx(true.volume, rel=0.03)
    axis = (fit.b - fit.a) / fit.length
    assert abs(axis @ rot[:, 2]) > math.cos(0.05)


@pytest.mark.parametrize("points", [
    [[0.3, -0.2, 1.0]],
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
    [[0.0, 0.0, 0.0], [0.1, 0.2, -0.3]],
    [[0.1 * k, -0.05 * k, 0.02 * k] for k in range(12)],
    [[0.1 * k % 0.37, 0.03 * k % 0.21, 0.0] for k in range(30)],
    np.random.default_rng(1).normal(size=(40, 2)) @ [[1.0, 0.5, 0.2], [0.0, 0.3, -0.4]] + [1.0, 2.0, 3.0],
], ids=["one point", "two equal", "two points", "collinear", "coplanar", "coplanar rotated"])
def test_enclosing_capsule_degenerate_inputs(points):
    points = np.asarray(points, dtype=float)
    capsule = enclosing_capsule(points)
    assert np.all(np.isfinite(capsule.a)) and np.all(np.isfinite(capsule.b)) and math.isfinite(capsule.radius)
    assert capsule.radius >= 1e-4
    assert encloses(capsule, points)
    assert hull_volume(points) == 0.0
    span = float(np.linalg.norm(points[:, None] - points[None], axis=-1).max())
    assert capsule.length <= span + 1e-9 and capsule.radius <= max(span, 1e-4) * 1.01


def test_hull_volume_and_enclosed_fraction():
    box = np.array(list(itertools.product([0, 0.1], [0, 0.2], [0, 0.3])))
    assert hull_volume(box) == pytest.approx(0.006)
    capsule = Capsule([0, 0, 0], [0, 0, 1], 0.1)
    assert capsule.volume == pytest.approx(math.pi * 0.01 + 4 / 3 * math.pi * 0.001)
    points = [[0, 0, -0.05], [0.1, 0, 0.5], [0, 0.11, 0.5], [0, 0, 1.2]]
    assert enclosed_fraction(points, capsule) == 0.5
    assert enclosed_fraction(points, capsule, tol=0.02) == 0.75


# ---------------------------------------------------------------- primitives


def unit_vectors(rng, n: int) -> np.ndarray:
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def surface(geom, rng, n: int = 400) -> np.ndarray:
    """n random points on the surface of a coal primitive (its rims and tips included)."""
    if isinstance(geom, coal.Box):
        p = rng.uniform(-1, 1, (n, 3))
        p[np.arange(n), rng.integers(0, 3, n)] = rng.choice([-1.0, 1.0], n)
        return p * geom.halfSide
    if isinstance(geom, coal.Sphere):
        return geom.radius * unit_vectors(rng, n)
    if isinstance(geom, coal.Ellipsoid):
        return unit_vectors(rng, n) * geom.radii
    phi = rng.uniform(0, 2 * math.pi, n)
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros(n)], axis=1)
    hl = geom.halfLength
    if isinstance(geom, coal.Cylinder):
        rim = geom.radius * ring * np.where(rng.uniform(size=(n, 1)) < 0.5, 1.0, np.sqrt(rng.uniform(size=(n, 1))))
        return rim + np.stack([np.zeros(n), np.zeros(n), rng.choice([-hl, hl, *rng.uniform(-hl, hl, 8)], n)], axis=1)
    if isinstance(geom, coal.Capsule):
        v = geom.radius * unit_vectors(rng, n)
        v[:, 2] += np.where(v[:, 2] > 0, hl, -hl)
        side = geom.radius * ring + np.outer(rng.uniform(-hl, hl, n), [0, 0, 1])
        return np.vstack([v, side])
    if isinstance(geom, coal.Cone):
        s = rng.uniform(0, 1, (n, 1))
        slant = geom.radius * (1 - s) * ring + np.hstack([np.zeros((n, 2)), -hl + 2 * hl * s])
        return np.vstack([slant, geom.radius * ring - [0, 0, hl], [[0, 0, hl]]])
    raise AssertionError(type(geom))


def inside_hull(points: np.ndarray, vertices: np.ndarray, tol: float = 1e-9) -> bool:
    eq = ConvexHull(vertices).equations
    return bool(np.all(points @ eq[:, :3].T + eq[:, 3] <= tol))


@SETTINGS
@given(st.integers(0, 2**31 - 1), st.sampled_from(["box", "sphere", "ellipsoid", "cylinder", "capsule", "cone"]))
def test_geometry_points_contain_the_primitive(seed, kind):
    rng = np.random.default_rng(seed)
    a, b, c = rng.uniform(0.005, 0.5, 3)
    geom = {"box": lambda: coal.Box(a, b, c), "sphere": lambda: coal.Sphere(a),
            "ellipsoid": lambda: coal.Ellipsoid(a, b, c), "cylinder": lambda: coal.Cylinder(a, b),
            "capsule": lambda: coal.Capsule(a, b), "cone": lambda: coal.Cone(a, b)}[kind]()
    points = geometry_points(geom)
    assert points.shape[1] == 3 and len(points) >= 8
    assert inside_hull(surface(geom, rng), points)
    scale = rng.uniform(0.5, 2.0, 3)
    assert inside_hull(surface(geom, rng) * scale, geometry_points(geom, scale))


def test_geometry_points_of_a_mesh_and_a_swept_sphere():
    robots = example_robot_data()
    if robots is None:
        pytest.skip("example-robot-data is not installed")
    mesh = coal.MeshLoader().load(str(robots / "panda_description/meshes/collision/link4.stl"), np.ones(3))
    vertices = np.array(mesh.vertices())
    points = geometry_points(mesh)
    assert len(points) <= len(vertices)
    assert np.all(np.isin(points, vertices).all(axis=1))
    assert inside_hull(vertices, points)
    assert inside_hull(vertices * [1, 2, 3], geometry_points(mesh, [1, 2, 3]))
    box = coal.Box(0.1, 0.2, 0.3)
    box.setSweptSphereRadius(0.05)
    corner = np.array([0.05, 0.1, 0.15])
    rng = np.random.default_rng(0)
    rounded = corner * rng.choice([-1, 1], (300, 3)) + 0.05 * unit_vectors(rng, 300)
    assert inside_hull(rounded, geometry_points(box))


# ---------------------------------------------------------------- robots


def check_fits(model: pin.Model, collision: pin.GeometryModel, visual, fits, seed: int = 0) -> None:
    """The structural properties of fits, and the enclosure of every collision vertex (or primitive point)
    of each link, placed by pinocchio at random configurations, by the capsules that list that link."""
    names = [f.name for f in fits]
    assert len(set(names)) == len(names)
    joints = []
    for f in fits:
        assert model.existFrame(f.frame)
        frame = model.frames[model.getFrameId(f.frame)]
        assert frame.type == pin.FrameType.BODY
        joints.append(frame.parentJoint)
        assert f.enclosed >= 0.995
        assert math.isfinite(f.volume_ratio) and f.volume_ratio >= 0.9
        assert f.source in ("collision", "visual", "collision+visual")
        assert f.points > 0 and f.links and all(model.existFrame(link) for link in f.links)
    assert joints == sorted(joints)
    data, gdata = model.createData(), collision.createData()
    rng = np.random.default_rng(seed)
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    for _ in range(3):
        q = pin.neutral(model)
        bounded = (np.abs(lo) < 1e3) & (np.abs(hi) < 1e3)
        q[bounded] = rng.uniform(lo[bounded], hi[bounded])
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, collision, gdata)
        for go, placement in zip(collision.geometryObjects, gdata.oMg, strict=True):
            link = model.frames[go.parentFrame].name
            owners = [f for f in fits if link in f.links]
            assert owners, link
            g = go.geometry
            local = np.array(g.vertices()) if isinstance(g, coal.BVHModelBase) else geometry_points(g)
            world = local @ placement.rotation.T + placement.translation
            inside = np.zeros(len(world), dtype=bool)
            for f in owners:
                m = data.oMf[model.getFrameId(f.frame)]
                a, b = m.act(f.capsule.a), m.act(f.capsule.b)
                inside |= distances(world, a, b) <= f.capsule.radius * (1 + 1e-6) + 1e-9
            assert inside.all(), (link, int((~inside).sum()))


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def robot_fit(request):
    robots = example_robot_data()
    if robots is None:
        pytest.skip("example-robot-data is not installed (pip install -e '.[robots]')")
    # package://example-robot-data/robots/... resolves in the share folder above the robots folder
    model, collision, visual = pin.buildModelsFromUrdf(str(robots / ROBOTS[request.param]),
                                                       package_dirs=[str(robots.parent.parent)])
    start = time.perf_counter()
    fits = fit_capsules(model, collision, visual)
    return request.param, model, collision, visual, fits, time.perf_counter() - start


def test_fit_capsules_of_robots(robot_fit):
    name, model, collision, visual, fits, seconds = robot_fit
    check_fits(model, collision, visual, fits)
    ratios = np.array([f.volume_ratio for f in fits])
    print(f"\n{name}: {len(fits)} capsules in {seconds:.1f} s, worst enclosure {min(f.enclosed for f in fits):.4f}, "
          f"volume ratio median {np.median(ratios):.2f} max {ratios.max():.2f}")
    for f in fits:
        print(f"  {f.name:34s} r {f.capsule.radius:.3f} m  L {f.capsule.length:.3f} m  ratio {f.volume_ratio:5.2f}"
              f"  {f.source:16s} {f.note}")
    assert seconds < 30


# ---------------------------------------------------------------- a URDF built here

URDF = """<?xml version="1.0"?>
<robot name="fit_test">
  <link name="base">
    <collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <link name="sensor">
    <visual><origin xyz="0 0 0.08"/><geometry><cylinder radius="0.03" length="0.06"/></geometry></visual>
  </link>
  <joint name="sensor_mount" type="fixed"><parent link="base"/><child link="sensor"/></joint>
  <link name="arm">
    <collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.04" length="0.5"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1"/>
  </joint>
  <link name="tiny">
    <collision><origin xyz="0.05 0 0"/><geometry><box size="0.02 0.01 0.01"/></geometry></collision>
  </link>
  <joint name="tiny_joint" type="revolute">
    <parent link="arm"/><child link="tiny"/><origin xyz="0.04 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>
  </joint>
  <link name="ell">
    <collision><origin xyz="0.2 0 0"/><geometry><box size="0.4 0.04 0.04"/></geometry></collision>
    <collision><origin xyz="0.38 0 0.2"/><geometry><box size="0.04 0.04 0.4"/></geometry></collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="arm"/><child link="ell"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <link name="hub">
    <collision><origin rpy="0 1.5708 0"/><geometry><cylinder radius="0.005" length="0.3"/></geometry></collision>
  </link>
  <joint name="hub_joint" type="revolute">
    <parent link="base"/><child link="hub"/><origin xyz="0 0.3 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="blade">
    <collision><origin xyz="0.025 0 0"/><geometry><box size="0.01 0.01 0.01"/></geometry></collision>
  </link>
  <joint name="blade_joint" type="revolute">
    <parent link="hub"/><child link="blade"/><axis xyz="0 0 1"/>
    <limit lower="-3.1" upper="3.1" effort="1" velocity="1"/>
  </joint>
  <link name="slider">
    <collision><geometry><box size="0.01 0.01 0.01"/></geometry></collision>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="arm"/><child link="slider"/><origin xyz="0 0.04 0.1"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.05" effort="1" velocity="1"/>
  </joint>
  <link name="empty"/>
  <joint name="empty_joint" type="revolute">
    <parent link="base"/><child link="empty"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="cube">
    <collision><geometry><mesh filename="cube.stl" scale="0.1 0.2 0.3"/></geometry></collision>
  </link>
  <joint name="cube_mount" type="revolute">
    <parent link="base"/><child link="cube"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
</robot>
"""


def cube_stl() -> str:
    """An ASCII STL of the cube [-0.5, 0.5]^3 (12 triangles)."""
    faces = []
    for axis, sign in itertools.product(range(3), (-0.5, 0.5)):
        u, v = [k for k in range(3) if k != axis]
        quad = []
        for a, b in ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)):
            p = [0.0, 0.0, 0.0]
            p[axis], p[u], p[v] = sign, a, b
            quad.append(p)
        faces += [quad[:3], [quad[0], quad[2], quad[3]]]
    body = "".join("facet normal 0 0 0\n outer loop\n" + "".join(f"  vertex {x} {y} {z}\n" for x, y, z in tri)
                   + " endloop\nendfacet\n" for tri in faces)
    return f"solid cube\n{body}endsolid cube\n"


@pytest.fixture(scope="module")
def small_robot(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fit_urdf")
    (folder / "cube.stl").write_text(cube_stl())
    (folder / "robot.urdf").write_text(URDF.replace("cube.stl", str(folder / "cube.stl")))
    return pin.buildModelsFromUrdf(str(folder / "robot.urdf"))


def test_fit_capsules_merges_splits_and_falls_back_to_visual(small_robot):
    model, collision, visual = small_robot
    fits = fit_capsules(model, collision, visual)
    check_fits(model, collision, visual, fits, seed=1)
    by_name = {f.name: f for f in fits}
    assert [f.name for f in fits] == ["base", "cube", "hub_1", "hub_2", "arm", "ell_1", "ell_2"]
    assert by_name["base"].source == "collision+visual" and by_name["base"].links == ("base", "sensor")
    arm = by_name["arm"]
    assert arm.links == ("arm", "slider", "tiny") or arm.links == ("arm", "tiny", "slider")
    assert "'tiny' swept over joint 'tiny_joint'" in arm.note and "'slider' swept over joint 'slide'" in arm.note
    assert all(f.frame not in ("tiny", "slider", "empty") for f in fits)
    split = re.search(r"split in 2 \(volume ratio ([\d.]+) -> ([\d.]+)\)", by_name["ell_1"].note)
    assert split and float(split[2]) <= 0.75 * float(split[1])
    assert {by_name["ell_1"].links, by_name["ell_2"].links} == {("ell",)}
    ell = np.vstack([geometry_points(go.geometry) @ go.placement.rotation.T + go.placement.translation
                     for go in collision.geometryObjects if go.name.startswith("ell")])
    one = enclosing_capsule(ell)
    assert by_name["ell_1"].capsule.volume + by_name["ell_2"].capsule.volume <= 0.75 * one.volume
    assert {link for f in fits if f.frame == "hub" for link in f.links} == {"hub", "blade"}
    # the mesh scale is applied once: the capsule of the 0.1 x 0.2 x 0.3 m cube holds it snugly
    assert 1.0 <= by_name["cube"].capsule.volume / 0.006 <= 3.0
    assert by_name["cube"].points == 8 and by_name["cube"].enclosed == 1.0


def test_swept_tiny_body_is_enclosed_at_every_angle(small_robot):
    model, collision, visual = small_robot
    hub = [f for f in fit_capsules(model, collision, max_split=1) if f.frame == "hub"]
    assert [f.links for f in hub] == [("hub", "blade")]
    data, gdata = model.createData(), collision.createData()
    blade = next(go for go in collision.geometryObjects if model.frames[go.parentFrame].name == "blade")
    k = model.joints[model.getJointId("blade_joint")].idx_q
    for angle in np.linspace(-3.1, 3.1, 621):
        q = pin.neutral(model)
        q[k] = angle
        pin.framesForwardKinematics(model, data, q)
        pin.updateGeometryPlacements(model, data, collision, gdata)
        m = gdata.oMg[collision.getGeometryId(blade.name)]
        world = geometry_points(blade.geometry) @ m.rotation.T + m.translation
        m = data.oMf[model.getFrameId("hub")]
        d = np.min([distances(world, m.act(f.capsule.a), m.act(f.capsule.b)) - f.capsule.radius for f in hub], axis=0)
        assert np.all(d <= 0), angle


def test_fit_capsules_in_body_frames_off_their_joints():
    """A hand-built model whose BODY frames are not at their joints: the capsule points are converted from
    the joint frame (GeometryObject placements) to the body frame."""
    model = pin.Model()
    rot = Rotation.from_euler("xyz", [0.3, -0.2, 0.5]).as_matrix()
    base = model.addBodyFrame("base", 0, pin.SE3(rot.T, np.array([0.1, 0.0, -0.05])), 0)
    joint = model.addJoint(0, pin.JointModelRY(), pin.SE3(rot, np.array([0.1, 0.0, 0.2])), "j1")
    link = model.addBodyFrame("link", joint, pin.SE3(rot, np.array([0.05, -0.02, 0.1])), base)
    geometry = pin.GeometryModel()
    for name, frame, j, geom, xyz in (("g0", base, 0, coal.Box(0.3, 0.1, 0.05), [0.0, 0.1, 0.0]),
                                      ("g1", link, joint, coal.Cylinder(0.03, 0.4), [0.0, 0.0, 0.2]),
                                      ("g2", link, joint, coal.Sphere(0.05), [0.1, 0.0, 0.4])):
        geometry.addGeometryObject(pin.GeometryObject(name, j, frame, pin.SE3(rot, np.array(xyz)), geom))
    fits = fit_capsules(model, geometry, max_split=1)
    assert [(f.name, f.frame) for f in fits] == [("base", "base"), ("link", "link")]
    check_fits(model, geometry, None, fits, seed=3)


def test_fit_capsules_options(small_robot):
    model, collision, visual = small_robot
    fits = fit_capsules(model, collision, merge_below=0.0, max_split=1, directions=30)
    assert [f.name for f in fits] == ["base", "cube", "hub", "blade", "arm", "ell", "slider", "tiny"]
    assert all(f.note == "" for f in fits) and all(f.source == "collision" for f in fits)
    check_fits(model, collision, None, fits, seed=2)


# ---------------------------------------------------------------- bad inputs


def test_bad_inputs(small_robot):
    model, collision, visual = small_robot
    capsule = Capsule([0, 0, 0], [0, 0, 1], 0.1)
    bad = [
        (lambda: enclosing_capsule([[0, 1]]), "points"),
        (lambda: enclosing_capsule(np.zeros((0, 3))), "points"),
        (lambda: enclosing_capsule([[0, 0, math.nan]]), "points"),
        (lambda: enclosing_capsule("abc"), "points"),
        (lambda: enclosing_capsule([[0, 0, 0]], directions=0), "directions"),
        (lambda: enclosing_capsule([[0, 0, 0]], directions=2.5), "directions"),
        (lambda: enclosing_capsule([[0, 0, 0]], directions=True), "directions"),
        (lambda: enclosed_fraction([[0, 0, 0]], "capsule"), "capsule"),
        (lambda: enclosed_fraction([[0, 0, 0]], capsule, tol=-1), "tol"),
        (lambda: enclosed_fraction([1, 2, 3], capsule), "points"),
        (lambda: hull_volume([[0, 0, 0, 0]]), "points"),
        (lambda: geometry_points(coal.Plane(np.array([0, 0, 1.0]), 0.0)), "geom"),
        (lambda: geometry_points("box"), "geom"),
        (lambda: geometry_points(coal.Box(1, 1, 1), mesh_scale=(0, 1, 1)), "mesh_scale"),
        (lambda: geometry_points(coal.Box(1, 1, 1), mesh_scale=(1, 1)), "mesh_scale"),
        (lambda: Capsule([0, 0], [0, 0, 1], 0.1), "Capsule a"),
        (lambda: Capsule([0, 0, 0], [0, 0, 1], -0.1), "Capsule radius"),
        (lambda: fit_capsules(None, collision), "model"),
        (lambda: fit_capsules(model, None), "collision"),
        (lambda: fit_capsules(model, collision, "visual"), "visual"),
        (lambda: fit_capsules(model, collision, merge_below=-0.1), "merge_below"),
        (lambda: fit_capsules(model, collision, split_above=0), "split_above"),
        (lambda: fit_capsules(model, collision, split_above="2"), "split_above"),
        (lambda: fit_capsules(model, collision, max_split=0), "max_split"),
        (lambda: fit_capsules(model, collision, directions=0), "directions"),
    ]
    for call, name in bad:
        with pytest.raises(ValueError, match=name):
            call()
    plane = pin.GeometryModel()
    plane.addGeometryObject(pin.GeometryObject("floor", 0, model.getFrameId("base"), pin.SE3.Identity(),
                                               coal.Plane(np.array([0, 0, 1.0]), 0.0)))
    with pytest.raises(ValueError, match="collision: geometry object 'floor'"):
        fit_capsules(model, plane)
    wrong = pin.GeometryModel()
    wrong.addGeometryObject(pin.GeometryObject("box", 0, model.getFrameId("arm"), pin.SE3.Identity(),
                                               coal.Box(0.1, 0.1, 0.1)))
    with pytest.raises(ValueError, match="collision: geometry object 'box'.*parentFrame 'arm'"):
        fit_capsules(model, wrong)


MESH_URDF = """<?xml version="1.0"?><robot name="m">
<link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
<link name="arm"><collision><geometry><mesh filename="{mesh}" scale="{scale}"/></geometry></collision></link>
<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""


@pytest.mark.parametrize("mesh, scale, message", [
    ("nan.stl", "1 1 1", r"collision: geometry object 'arm_0' of link 'arm' \(mesh '.*nan\.stl'\): 1 of its 9 "
                         r"vertices are not finite"),
    ("empty.stl", "1 1 1", r"link 'arm': its collision mesh '.*empty\.stl' cannot be read from '.*empty\.stl' "
                           r"\(Mesh with invalid primitive type: e\)"),
    ("garbage.stl", "1 1 1", r"link 'arm': its collision mesh '.*garbage\.stl' cannot be read .*STL storage"),
    ("none.stl", "1 1 1", r"link 'arm': its collision mesh '.*none\.stl' cannot be read .*Unable to open file"),
    ("cube.stl", "1e30 1e30 1e30", r"link 'arm': its collision mesh '.*cube\.stl' has scale '1e30 1e30 1e30'; a "
                                   r"scale is 3 numbers whose magnitudes are in \[1e-06, 1000\]"),
    ("cube.stl", "0 1 1", r"link 'arm': its collision mesh '.*cube\.stl' has scale '0 1 1'"),
    ("cube.stl", "nan 1 1", r"link 'arm': its collision mesh '.*cube\.stl' has scale 'nan 1 1'"),  # urdfdom drops it
])
def test_mesh_problems_name_the_file_and_the_link(tmp_path, mesh, scale, message):
    (tmp_path / "cube.stl").write_text(cube_stl())
    (tmp_path / "nan.stl").write_text(cube_stl().replace("vertex 0.5 0.5 0.5", "vertex nan 0.5 0.5", 1))
    (tmp_path / "empty.stl").write_text("solid e\nendsolid e\n")
    (tmp_path / "garbage.stl").write_text("hello world\n")
    urdf = tmp_path / "robot.urdf"
    urdf.write_text(MESH_URDF.format(mesh=tmp_path / mesh, scale=scale))
    model = load_urdf(urdf)[0]
    with pytest.raises(ValueError, match=message):
        fit_capsules(model, geometry(model, urdf, "collision"))


def test_mesh_scale_of_a_geometry_model_is_checked(small_robot):
    model, collision, visual = small_robot
    mirrored = collision.copy()
    cube = mirrored.geometryObjects[mirrored.getGeometryId(next(g.name for g in collision.geometryObjects
                                                                    if g.name.startswith("cube")))]
    cube.meshScale = np.array([-1.0, 1.0, 1.0])  # a mirror is a scale of magnitude 1: accepted
    fit_capsules(model, mirrored, visual)
    cube.meshScale = np.array([1e4, 1.0, 1.0])
    with pytest.raises(ValueError, match=r"geometry object 'cube_0' of link 'cube' \(mesh '.*cube\.stl'\): mesh "
                                         r"scale \[10000\.0, 1\.0, 1\.0\] is outside the accepted range: each "
                                         r"factor's magnitude in \[1e-06, 1000\]"):
        fit_capsules(model, mirrored, visual)
