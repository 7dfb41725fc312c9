"""Standing full-body specs (wbc.model.standing, ``wbc skeleton URDF --base free``) checked
independently: the soles' corners and frames from pinocchio's frame placements, the feet's
placements against the zero posture's, the centre of mass (pinocchio's) against scipy's convex hull
of the soles, and the sole rectangles against the foot's collision shapes read from the geometry
model. The shipped G1 and TALOS, Romeo (not shipped) generated afresh, Solo12 (point feet on legs
of 3 joints: it stands straight), and a fixed base (no soles, every joint driven)."""

from __future__ import annotations

import re
import time
import tomllib

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

import wbc
from wbc import cli
from wbc.model import standing
from wbc.model.generate import leg_chains, skeleton_from_urdf
from wbc.model.neutral import find_neutral
from wbc.model.urdf import build, example_robot_data, geometry, source_of

pytestmark = pytest.mark.skipif(example_robot_data() is None,
                                reason="example-robot-data is not installed (pip install -e '.[robots]')")
ERD = example_robot_data()
#: shipped name: (URDF, lock, drives, velocity coordinates)
SHIPPED = {"g1_full": ("g1_description/urdf/g1_29dof_rev_1_0.urdf", {}, 29, 35),
           "talos_full": ("talos_data/robots/talos_full_v2.urdf", {"gripper_*": 0.0}, 30, 36)}
ROMEO = "romeo_description/urdf/romeo_small.urdf"
BAND = 0.005  # m: the sole's points, as the module documents
STEP = 1e-4  # m: the written rounding of soles


def corners(model, data, sole) -> np.ndarray:
    """(4, 3) the world corners of a sole from the frame placement in data."""
    M = data.oMf[model.getFrameId(sole.frame)]
    c, (lx, ly) = np.array(sole.centre), sole.size
    local = [c + [sx * lx / 2, sy * ly / 2, 0.0] for sx in (-1, 1) for sy in (-1, 1)]
    return np.array([M.act(p) for p in local])


def support_margin(point_xy, soles_xy) -> float:
    """The distance of a point inside the convex hull of the points soles_xy (n, 2); < 0 outside."""
    hull = ConvexHull(soles_xy)
    return float(-(hull.equations[:, :2] @ point_xy + hull.equations[:, 2]).max())


def check_stands(robot, tol: float = 1e-6) -> float:
    """Soles on z = 0 and level, the base upright, the CoM inside the soles' polygon: its margin (m)."""
    q = robot.full(robot.neutral())
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    assert robot.model.joints[1].shortname() == "JointModelFreeFlyer" and robot.unactuated == ["root_joint"]
    np.testing.assert_allclose(q[3:7], [0.0, 0.0, 0.0, 1.0], atol=1e-12)
    pts = []
    for sole in robot.soles.values():
        c = corners(robot.model, data, sole)
        np.testing.assert_allclose(c[:, 2], 0.0, atol=tol)
        z_axis = data.oMf[robot.model.getFrameId(sole.frame)].rotation[:, 2]
        np.testing.assert_allclose(z_axis, [0.0, 0.0, 1.0], atol=tol)
        pts.append(c[:, :2])
    com = pin.centerOfMass(robot.model, robot.model.createData(), q)
    return support_margin(com[:2], np.vstack(pts))


@pytest.fixture(scope="module", params=list(SHIPPED))
def shipped(request):
    t = time.perf_counter()
    robot = wbc.robots.load(request.param)
    return request.param, robot, time.perf_counter() - t


def test_a_shipped_full_body_is_on_a_free_base_with_every_joint_driven(shipped):
    name, robot, seconds = shipped
    _, _, drives, nv = SHIPPED[name]
    assert robot.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert robot.nv == nv and robot.na == drives == nv - 6
    assert robot.actuated == [j for j in robot.joint_names if j != "root_joint"]
    assert set(robot.soles) == {"left", "right"}
    assert all(s.frame.startswith(("left", "leg_left")) == (n == "left") for n, s in robot.soles.items())
    assert seconds < 2.0, f"{name} took {seconds:.2f} s to load"


def test_a_shipped_full_body_stands_flat_on_the_floor_over_its_soles(shipped):
    name, robot, _ = shipped
    assert check_stands(robot) > 0.02  # G1 74 mm, TALOS 48 mm inside the nearest edge


def test_the_support_check_can_fail(shipped):
    """The same soles with the centre of mass moved 0.3 m forward: outside."""
    _, robot, _ = shipped
    q = robot.full(robot.neutral())
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    pts = np.vstack([corners(robot.model, data, s)[:, :2] for s in robot.soles.values()])
    com = pin.centerOfMass(robot.model, robot.model.createData(), q)
    assert support_margin(com[:2], pts) > 0 > support_margin(com[:2] + [0.3, 0.0], pts)


def lowest_points(robot, sole) -> np.ndarray:
    """(n, 3) in the sole frame: the sphere's bottom for a sphere, a mesh's vertices, within BAND of
    the lowest, from the foot body's collision geometry objects."""
    model = robot.model
    frame = model.frames[model.getFrameId(sole.frame)]
    out = []
    for go in robot.geometry("collision").geometryObjects:
        if go.parentJoint != frame.parentJoint:
            continue
        M = frame.placement.actInv(go.placement)  # shape -> sole frame
        if isinstance(go.geometry, coal.Sphere):
            out.append(M.translation - [0.0, 0.0, go.geometry.radius])
        else:
            out += [M.act(v) for v in np.array(go.geometry.vertices())]
    pts = np.array(out)
    return pts[pts[:, 2] <= pts[:, 2].min() + BAND]


def test_the_sole_rectangle_is_the_box_of_the_foots_lowest_collision_points(shipped):
    _, robot, _ = shipped
    for sole in robot.soles.values():
        pts = lowest_points(robot, sole)
        c, half = np.array(sole.centre), np.array(sole.size) / 2
        assert np.all(np.abs(pts[:, :2] - c[:2]) <= half + 1e-12)  # encloses them
        # tight: the centre rounded to STEP and the size rounded up from it add at most 2 STEP
        extent = pts[:, :2].max(axis=0) - pts[:, :2].min(axis=0)
        assert np.all(2 * half - extent <= 2 * STEP + 1e-12) and np.all(2 * half >= extent)
        assert abs(c[2] - pts[:, 2].min()) <= STEP / 2


def test_g1s_soles_are_its_four_corner_spheres():
    """G1's foot collision shapes are four spheres of radius 5 mm at x -0.05 and 0.12, y +-0.025 and
    +-0.03, z -0.03: the sole spans them, at their bottoms."""
    robot = wbc.robots.load("g1_full")
    assert robot.soles["left"].frame == "left_ankle_roll_link" and robot.soles["right"].frame == "right_ankle_roll_link"
    for sole in robot.soles.values():
        assert sole.centre == (0.035, 0.0, -0.035) and sole.size == (0.17, 0.06)


@pytest.mark.parametrize("name", list(SHIPPED))
def test_the_legs_put_the_feet_where_the_crouch_asks(name):
    """stand() on the URDF's model: each foot's placement relative to the base is its zero posture's
    raised by 5 % of the leg length (hip joint over sole), the knees bent; the shipped spec's legs
    and base are that posture exactly."""
    urdf, lock, _, _ = SHIPPED[name]
    src = source_of(ERD / urdf, lock=lock, base="free")
    model = build(src)[0]
    legs = {("left" if "left" in c.tcp else "right"): c for c in leg_chains(model)}
    found = standing.stand(model, standing.feet(model, legs, geometry(model, src.path, "collision", src.package_dirs)))
    zero = model.createData()
    pin.framesForwardKinematics(model, zero, pin.neutral(model))
    data = model.createData()
    pin.framesForwardKinematics(model, data, found.q)
    lengths = []
    for foot in found.feet.values():
        fid = model.getFrameId(foot.sole.frame)
        lengths.append(zero.oMi[model.getJointId(foot.leg[0])].translation[2]
                       - zero.oMf[fid].act(np.array(foot.sole.centre))[2])
    drop = 0.05 * np.mean(lengths)
    assert found.drop == pytest.approx(drop, abs=1e-12) and 0.03 < drop < 0.05
    for foot in found.feet.values():
        fid = model.getFrameId(foot.sole.frame)
        bMf = data.oMi[1].actInv(data.oMf[fid])
        np.testing.assert_allclose(bMf.rotation, zero.oMf[fid].rotation, atol=1e-9)
        np.testing.assert_allclose(bMf.translation, zero.oMf[fid].translation + [0.0, 0.0, drop], atol=1e-9)
        knee = next(j for j in foot.leg if "knee" in j or j.endswith("_4_joint"))
        assert found.q[model.joints[model.getJointId(knee)].idx_q] > 0.3
    np.testing.assert_allclose(found.q[2], -min(corners(model, zero, f.sole)[:, 2].min() for f in found.feet.values())
                               - drop, atol=1e-12)
    robot = wbc.robots.load(name)
    q = robot.full(robot.neutral())
    idx = [0, 1, 2, 3, 4, 5, 6] + [model.joints[model.getJointId(j)].idx_q for f in found.feet.values() for j in f.leg]
    np.testing.assert_array_equal(q[idx], found.q[idx])


@pytest.fixture(scope="module")
def romeo(tmp_path_factory):
    """Romeo (not shipped) through the command line, standing."""
    out = tmp_path_factory.mktemp("romeo") / "robot.toml"
    assert cli.main(["skeleton", str(ERD / ROMEO), "--base", "free", "--samples", "100", "--name", "romeo",
                     "-o", str(out)]) == 0
    return out


def test_an_unshipped_humanoid_generates_a_spec_that_loads_and_stands(romeo):
    text = romeo.read_text()
    assert re.match(r"# Generated by `wbc skeleton \S+romeo_small\.urdf --base free --samples 100 --name romeo -o "
                    r"\S+robot\.toml` from romeo_small\.urdf", text)
    assert 'unactuated = ["root_joint"]' in text and "[soles.left]" in text and "[soles.right]" in text
    robot = wbc.robots.load_spec(romeo)
    assert {s.frame for s in robot.soles.values()} == {"l_ankle", "r_ankle"}
    assert robot.na == robot.nv - 6
    assert check_stands(robot) > 0.05
    segmented = {robot.model.frames[robot.model.getFrameId(s.frame)].parentJoint for s in robot.skeleton.segments}
    for chain in leg_chains(robot.model):  # a capsule on the foot, the shin and the thigh
        assert {robot.model.getJointId(j) for j in chain.joints[-3:]} & segmented
        assert robot.model.getJointId(chain.joints[-1]) in segmented
    names = [(p.a, p.b) for p in robot.skeleton.pairs]
    left = [s.name for s in robot.skeleton.segments if s.frame.startswith("l_")]
    right = [s.name for s in robot.skeleton.segments if s.frame.startswith("r_")]
    assert any(a in left and b in right or a in right and b in left for a, b in names)  # leg against leg


def test_the_neutral_writes_the_standing_joints_in_full(romeo):
    """The held joints' values read back as floats that are not DIGITS-rounded, the others rounded."""
    neutral = tomllib.loads(romeo.read_text())["neutral"]
    assert len(neutral["root_joint"]) == 7 and neutral["root_joint"][3:] == [0.0, 0.0, 0.0, 1.0]
    assert neutral["LKneePitch"] != round(neutral["LKneePitch"], 4)
    assert neutral["LShoulderPitch"] == round(neutral["LShoulderPitch"], 4)


def test_a_point_foot_quadruped_stands_straight(tmp_path):
    """Solo12's legs have 3 joints: they cannot keep a foot flat in a crouch, so it stands at its
    zero leg posture; each foot's sole is the patch of its lowest mesh points, on z = 0."""
    gen = skeleton_from_urdf(ERD / "solo_description/robots/solo12.urdf", base="free", arms={}, samples=100)
    assert set(gen.robot.soles) == {"FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"}
    assert gen.standing.crouch == 0.0 and "fewer than 6 joints" in gen.standing.note
    (tmp_path / "robot.toml").write_text(gen.toml(tmp_path / "robot.toml"))
    robot = wbc.robots.load_spec(tmp_path / "robot.toml")
    assert np.all(robot.neutral()[7:] == 0.0)
    assert check_stands(robot) > 0.1


def test_a_fixed_base_spec_has_no_soles_and_every_joint_driven(tmp_path):
    for base, lock in (("fixed", None), ("planar", None), ("free", {"?Hip*": 0.0, "?Knee*": 0.0, "?Ankle*": 0.0})):
        gen = skeleton_from_urdf(ERD / ROMEO, base=base, lock=lock, samples=50)
        text = gen.toml(tmp_path / "robot.toml")
        assert gen.standing is None and gen.balance is None, base
        assert "unactuated" not in text and "[soles" not in text and "root_joint" not in text, base
        (tmp_path / "robot.toml").write_text(text)
        robot = wbc.robots.load_spec(tmp_path / "robot.toml")
        assert robot.soles == {} and robot.unactuated == [] and robot.na == robot.nv, base


def test_find_neutral_holds_and_prefers_what_it_is_told():
    robot = wbc.robots.load("g1_full")
    q0 = robot.neutral()
    hold = {"root_joint": list(q0[:7]), "left_knee_joint": 0.5}
    out = find_neutral(robot, hold=hold, prefer={"waist_pitch_joint": 0.1})
    assert out.held == ("root_joint", "left_knee_joint") and out.values["root_joint"] == hold["root_joint"]
    assert out.q[robot.q_names.index("left_knee_joint")] == 0.5
    assert out.q[robot.q_names.index("waist_pitch_joint")] == pytest.approx(0.1)
    k = robot.q_names.index("right_knee_joint")
    assert out.q[k] == pytest.approx(0.5 * (robot.lower[k] + robot.upper[k]))  # the others at their midpoints
    assert "left_knee_joint = 0.5\n" in out.toml() and "root_joint = [0.0, 0.0, " in out.toml()
    with pytest.raises(ValueError, match="hold\\['left_knee_joint'\\].*outside the joint's limits"):
        find_neutral(robot, hold={"left_knee_joint": 9.0})
    with pytest.raises(ValueError, match="hold: 'knee' is not an independent joint"):
        find_neutral(robot, hold={"knee": 0.0})
    with pytest.raises(ValueError, match="hold: a quaternion"):
        find_neutral(robot, hold={"root_joint": [0.0, 0.0, 0.8, 0.0, 0.0, 0.0, 2.0]})
    with pytest.raises(ValueError, match="prefer and hold both name"):
        find_neutral(robot, hold={"left_knee_joint": 0.5}, prefer={"left_knee_joint": 0.5})
    with pytest.raises(ValueError, match="prefer: 'root_joint' must be a 1-DoF joint"):
        find_neutral(robot, prefer={"root_joint": [0.0] * 7})


def test_the_sole_frame_is_a_level_frame_of_the_foot():
    """iCub's foot body frames have z down: its sole frame is l_sole (z up). A foot whose frames are
    all tilted (G1's ankle turned 0.3 rad) is refused, naming the joint."""
    model = build(source_of(ERD / "icub_description/robots/icub.urdf", base="free"))[0]
    for chain in leg_chains(model):
        joint = model.frames[model.getFrameId(chain.tcp)].parentJoint
        assert standing.sole_frame(model, joint) in ("l_sole", "r_sole")
    text = (ERD / SHIPPED["g1_full"][0]).read_text()
    head, _, tail = text.partition('<joint name="left_ankle_roll_joint"')
    tail = tail.replace('<origin xyz="0 0 -0.017558" rpy="0 0 0"/>', '<origin xyz="0 0 -0.017558" rpy="0.3 0 0"/>', 1)
    tilted = pin.buildModelFromXML(head + '<joint name="left_ankle_roll_joint"' + tail, pin.JointModelFreeFlyer())
    with pytest.raises(ValueError, match="foot of joint 'left_ankle_roll_joint': no frame on its body has its z axis"):
        standing.sole_frame(tilted, tilted.getJointId("left_ankle_roll_joint"))


def test_a_crouch_out_of_range_is_refused():
    with pytest.raises(ValueError, match=r"crouch must be a fraction of the leg length in \[0, 0.3\], got 0.5"):
        skeleton_from_urdf(ERD / ROMEO, base="free", crouch=0.5)
    model = build(source_of(ERD / ROMEO, base="fixed"))[0]
    with pytest.raises(ValueError, match="a standing posture needs a free base"):
        standing.stand(model, {})
