"""Standing full-body specs (wbc.model.standing, ``wbc skeleton URDF --base free``) checked
independently: the soles' corners and frames from pinocchio's frame placements, the feet's
placements against the zero posture's (and the stance's outward move), the centre of mass
(pinocchio's) against scipy's convex hull of the soles, and the sole rectangles against the foot's
collision shapes read from the geometry model. The shipped G1 and TALOS (its legs apart), Romeo
(not shipped) generated afresh, Solo12 (point feet on legs of 3 joints: it stands straight), a
one-legged robot, and a fixed base (no soles, every joint driven)."""

from __future__ import annotations

import re
import time
import tomllib
from types import SimpleNamespace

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
#: shipped name: the stance (m) its spec was generated with (--stance)
STANCE = {"g1_full": 0.0, "talos_full": 0.05}
#: TALOS's legs standing with crouch 0.05 and no stance, as robots/talos_full/robot.toml had them
#: before --stance (each side's, hip first)
TALOS_NO_STANCE = (0.0, 0.0, -0.3144157859025943, 0.6843964646413401, -0.36998067873874574, 0.0)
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
    raised by 5 % of the leg length (hip joint over sole) and moved outwards by the spec's stance,
    the knees bent; the shipped spec's legs and base are that posture exactly."""
    model, feet = model_and_feet(name)
    stance = STANCE[name]
    found = standing.stand(model, feet, stance=stance)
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
        side = 1.0 if foot.name == "left" else -1.0
        np.testing.assert_allclose(bMf.translation, zero.oMf[fid].translation + [0.0, side * stance, drop], atol=1e-9)
        knee = next(j for j in foot.leg if "knee" in j or j.endswith("_4_joint"))
        assert found.q[model.joints[model.getJointId(knee)].idx_q] > 0.3
    np.testing.assert_allclose(found.q[2], -min(corners(model, zero, f.sole)[:, 2].min() for f in found.feet.values())
                               - drop, atol=1e-12)
    robot = wbc.robots.load(name)
    q = robot.full(robot.neutral())
    idx = [0, 1, 2, 3, 4, 5, 6] + [model.joints[model.getJointId(j)].idx_q for f in found.feet.values() for j in f.leg]
    np.testing.assert_array_equal(q[idx], found.q[idx])


def model_and_feet(name: str):
    """A shipped robot's URDF model on a free base and its feet {"left", "right"}."""
    urdf, lock, _, _ = SHIPPED[name]
    src = source_of(ERD / urdf, lock=lock, base="free")
    model = build(src)[0]
    legs = {("left" if "left" in c.tcp else "right"): c for c in leg_chains(model)}
    return model, standing.feet(model, legs, geometry(model, src.path, "collision", src.package_dirs))


def sole_placements(model, q, feet) -> dict:
    """{name: world placement of the foot's sole frame} at q (pinocchio's frame placements)."""
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    return {n: data.oMf[model.getFrameId(f.sole.frame)].copy() for n, f in feet.items()}


@pytest.mark.parametrize("stance", [0.03, 0.05])
def test_the_stance_moves_each_foot_outwards_by_it_and_keeps_it_flat(stance):
    """TALOS: against stand() without a stance, each sole frame is the same but stance further from
    the sagittal plane along the world y axis (left +y, right -y), same x, same orientation, level,
    its corners on z = 0; the base where it was."""
    model, feet = model_and_feet("talos_full")
    narrow, wide = standing.stand(model, feet), standing.stand(model, feet, stance=stance)
    assert wide.stance == stance and narrow.stance == 0.0 and wide.note == ""
    np.testing.assert_allclose(wide.q[:7], narrow.q[:7], atol=1e-12)
    before, after = sole_placements(model, narrow.q, feet), sole_placements(model, wide.q, feet)
    data = model.createData()
    pin.framesForwardKinematics(model, data, wide.q)
    for n, foot in feet.items():
        side = {"left": 1.0, "right": -1.0}[n]
        np.testing.assert_allclose(after[n].translation - before[n].translation, [0.0, side * stance, 0.0], atol=1e-6)
        np.testing.assert_allclose(after[n].rotation, before[n].rotation, atol=1e-9)
        np.testing.assert_allclose(after[n].rotation[:, 2], [0.0, 0.0, 1.0], atol=1e-9)
        np.testing.assert_allclose(corners(model, data, foot.sole)[:, 2], 0.0, atol=1e-9)
    gap = after["left"].translation[1] - after["right"].translation[1]
    assert gap == pytest.approx(before["left"].translation[1] - before["right"].translation[1] + 2 * stance, abs=1e-6)
    roll = wide.q[model.joints[model.getJointId("leg_left_2_joint")].idx_q]
    assert roll > 0.0 and wide.q[model.joints[model.getJointId("leg_right_2_joint")].idx_q] == pytest.approx(-roll)


def test_no_stance_is_the_posture_before_the_stance_existed():
    """stance 0 (the default) gives TALOS's legs exactly as its spec had them before --stance, and
    G1's shipped spec (generated without a stance) exactly (test_the_legs_put_the_feet_where_the_crouch_asks)."""
    model, feet = model_and_feet("talos_full")
    default, zero = standing.stand(model, feet), standing.stand(model, feet, stance=0.0)
    np.testing.assert_array_equal(default.q, zero.q)
    assert default.values == zero.values
    for side in ("left", "right"):
        legs = [default.values[f"leg_{side}_{k}_joint"] for k in range(1, 7)]
        assert legs == list(TALOS_NO_STANCE)
    assert default.values["root_joint"] == [0.0, 0.0, 1.04283, 0.0, 0.0, 0.0, 1.0]


ONE_LEG = """<robot name="pogo">
  <link name="pelvis"><collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
    <inertial><mass value="10"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  {joints}
  <link name="foot"><collision><origin xyz="0.03 0 -0.04"/><geometry><box size="0.2 0.1 0.02"/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>"""


def one_leg_model():
    """A one-legged robot, its leg of 6 joints (yaw, roll, pitch, knee, pitch, roll) under y = 0."""
    chain = [("hip_yaw", "0 0 1", "0 0 -0.05"), ("hip_roll", "1 0 0", "0 0 0"), ("hip_pitch", "0 1 0", "0 0 0"),
             ("knee", "0 1 0", "0 0 -0.4"), ("ankle_pitch", "0 1 0", "0 0 -0.4"), ("ankle_roll", "1 0 0", "0 0 0")]
    links = ["pelvis"] + [f"{n}_link" for n, _, _ in chain[:-1]] + ["foot"]
    inertial = ('<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>'
                '</inertial>')
    joints = "".join(
        (f'<link name="{links[i]}">{inertial}</link>' if 0 < i else "")
        + f'<joint name="{n}" type="revolute"><parent link="{links[i]}"/><child link="{links[i + 1]}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/><limit lower="-2.5" upper="2.5" effort="100" velocity="5"/></joint>'
        for i, (n, axis, xyz) in enumerate(chain))
    xml = ONE_LEG.format(joints=joints)
    model = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer())
    collision = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.COLLISION)
    leg = SimpleNamespace(tcp="foot", joints=[n for n, _, _ in chain])
    return model, standing.feet(model, {"foot": leg}, collision)


def test_a_foot_on_the_sagittal_plane_does_not_move_with_the_stance():
    """A single foot under the base (y = 0 at the zero posture) keeps its x and y whatever the
    stance; the crouch still lowers the hips."""
    model, feet = one_leg_model()
    found = standing.stand(model, feet, stance=0.1)
    assert found.stance == 0.1 and found.drop > 0.0
    zero = sole_placements(model, pin.neutral(model), feet)["foot"]
    sole = sole_placements(model, found.q, feet)["foot"]
    np.testing.assert_allclose(sole.translation[:2], zero.translation[:2], atol=1e-9)
    np.testing.assert_allclose(sole.rotation, np.eye(3), atol=1e-9)
    np.testing.assert_array_equal(found.q, standing.stand(model, feet).q)


def test_a_bad_stance_is_refused_naming_it(capsys):
    model, feet = model_and_feet("talos_full")
    for bad, match in ((-0.01, "stance must be finite and >= 0, got -0.01"),
                       (float("nan"), "stance must be finite and >= 0, got nan"),
                       ("wide", "stance must be a number"),
                       (0.41, r"stance must be each foot's outward move in \[0, 0.5 x the leg length\] = "
                              r"\[0, 0.4062\] m, got 0.41")):
        with pytest.raises(ValueError, match=match):
            standing.stand(model, feet, stance=bad)
    with pytest.raises(ValueError, match="stance must be finite and >= 0, got -1"):
        skeleton_from_urdf(ERD / ROMEO, base="free", stance=-1)  # before anything is fitted
    assert cli.main(["skeleton", str(ERD / ROMEO), "--base", "free", "--stance", "-0.1"]) == 2
    assert "wbc skeleton: error: stance must be finite and >= 0, got -0.1" in capsys.readouterr().err


def test_a_stance_on_point_feet_is_noted_and_not_applied():
    """Solo12's legs of 3 joints cannot keep a foot flat as it moves out: it stands straight."""
    src = source_of(ERD / "solo_description/robots/solo12.urdf", base="free")
    model = build(src)[0]
    feet = standing.feet(model, {c.tcp: c for c in leg_chains(model)},
                         geometry(model, src.path, "collision", src.package_dirs))
    found = standing.stand(model, feet, crouch=0.0, stance=0.02)
    assert found.stance == 0.0 and "cannot keep their feet flat in a stance" in found.note
    np.testing.assert_array_equal(found.q[7:], 0.0)


def test_the_stance_is_on_the_command_line_and_in_the_spec():
    """--stance after --crouch in the spec's command line (left out at 0); TALOS's spec records it."""
    args = cli.parser().parse_args(["skeleton", "r.urdf", "--base", "free", "--stance", "0.05", "--crouch", "0.1"])
    assert args.stance == 0.05
    assert cli._skeleton_command(args) == "wbc skeleton r.urdf --base free --crouch 0.1 --stance 0.05"
    assert cli._skeleton_command(cli.parser().parse_args(["skeleton", "r.urdf"])) == "wbc skeleton r.urdf"
    text = (wbc.robots.HERE / "talos_full" / "robot.toml").read_text()
    assert re.match(r"# Generated by `wbc skeleton \S+talos_full_v2\.urdf --base free --stance 0\.05 "
                    r"--name talos_full ", text)
    assert "each foot flat at its zero posture's x and y moved 50.0 mm outwards along y (stance 0.05 m)" in text


def leg_pairs(robot) -> dict[tuple[str, str], float]:
    """{(a, b): neutral clearance (m)} of the skeleton's pairs of a left leg and a right leg segment."""
    frames = {s.name: s.frame for s in robot.skeleton.segments}
    clearance = robot.neutral_clearance()
    return {(p.a, p.b): float(clearance[k]) for k, p in enumerate(robot.skeleton.pairs)
            if {frames[p.a][:9], frames[p.b][:9]} == {"leg_left_", "leg_right"}}


def test_talos_stands_with_its_legs_apart():
    """The shipped TALOS (stance 0.05 m): every leg-leg pair at least 65 mm apart at neutral (before
    the stance: 3 mm foot to shin, 7 mm knee to knee) but the hip-roll links' (11 mm, their capsules'
    inner ends on the roll axes: no stance moves them), the feet's pair kept (it was excluded, in
    contact); the skeleton's avoidance at neutral then asks the hip rolls for 20 N m, not 290 N m
    (their limit 160 N m); the centre of mass 49 mm inside the soles."""
    robot = wbc.robots.load("talos_full")
    pairs = leg_pairs(robot)
    hips = ("leg_left_2_link", "leg_right_2_link")
    assert pairs.pop(hips) > 0.010
    assert len(pairs) >= 27 and min(pairs.values()) > 0.063
    assert pairs[("leg_left_6_link", "leg_right_6_link")] > 0.078
    state = wbc.State(robot)
    state.update(robot.neutral(), np.zeros(robot.nv))
    tau = np.zeros(robot.nv)
    wbc.tasks.SkeletonAvoidance(robot, d_start=robot.d_start, stiffness=60.0 / robot.d_start).compute(state, tau)
    for side in ("left", "right"):
        k = 6 + robot.actuated.index(f"leg_{side}_2_joint")
        assert abs(tau[k]) < 25.0
    legs = [6 + i for i, n in enumerate(robot.actuated) if n.startswith("leg_")]
    assert np.abs(tau[legs]).max() < 25.0
    assert check_stands(robot) > 0.045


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
