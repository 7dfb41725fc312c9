"""MuJoCo's plant with a free or planar base, a floor and drive armature (wbc.sim.mujoco_plant):
the base's coordinates mapped to pinocchio's (state, mass matrix, gravity and the accelerations
under torques, against pinocchio's ABA), a free base not actuated, the floor holding a falling
G1, the armature on the mass matrix's diagonal; the own engine refuses a legged robot on a free
base."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from wbc.tasks import GravityCompensation

import wbc
from wbc.model.generate import skeleton_from_urdf
from wbc.model.matrix import endpoints
from wbc.model.urdf import example_robot_data

mujoco = pytest.importorskip("mujoco")
from wbc.sim.mujoco_plant import PRIMITIVES, Floor, MujocoPlant  # noqa: E402

pytestmark = pytest.mark.skipif(example_robot_data() is None, reason="example-robot-data is not installed")


@pytest.fixture(scope="module", params=["free", "planar"])
def g1_base(request):
    """G1 29-DoF, every joint free, on a free or a planar base (a skeleton generated from its URDF)."""
    urdf = example_robot_data() / "g1_description" / "urdf" / "g1_29dof_rev_1_0.urdf"
    return skeleton_from_urdf(urdf, base=request.param, samples=100).robot


def base_map(plant, qm):
    """T (model.nv, model.nv) with MuJoCo's qvel = T v (the base's linear velocity rotated to the world)."""
    T = np.eye(plant.robot.model.nv)
    n = 3 if plant.base == "free" else 2
    T[:n, :n] = plant._base_rotation(qm)[:n, :n]
    return T


def test_the_base_maps_to_mujocos_coordinates_and_dynamics(g1_base):
    """At random states (capsule contacts off): reset then state gives q and v back; MuJoCo's mass
    matrix and gravity in pinocchio's coordinates, T^T M T and T^T g, are pinocchio's; and with
    v != 0 and torques on every coordinate, MuJoCo's accelerations, mapped (the base's linear one
    rotated back and the rotating frame's omega x v removed), are pinocchio's ABA to 1e-10."""
    assert_base_dynamics(g1_base)


def test_a_planar_base_with_a_mimic_joint_maps_too():
    """The mobile arm of tests/test_parity.py: a planar base and a mimic finger (a tendon in MuJoCo),
    the same checks on its model's coordinates."""
    from test_parity import build_mobile_arm

    assert_base_dynamics(build_mobile_arm(), coupled=True)


def assert_base_dynamics(robot, coupled: bool = False):
    """The checks of test_the_base_maps_to_mujocos_coordinates_and_dynamics; coupled: the robot has
    a coupling (a MuJoCo tendon equality), so only the state round trip and M are compared (the
    coupling's constraint force enters MuJoCo's accelerations)."""
    plant = MujocoPlant(robot, 1e-3, contacts=False, floor=None)
    assert plant.base in ("free", "planar")
    rng = np.random.default_rng(0)
    data = robot.model.createData()
    for _ in range(3):
        q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
        plant.reset(q, v)
        q2, v2 = plant.state()
        assert np.abs(robot.difference(q, q2)).max() < 1e-12 and np.abs(v2 - v).max() < 1e-12
        qm, vm = robot.full(q), robot.full_velocity(v)
        T = base_map(plant, qm)
        plant.reset(q, np.zeros(robot.nv))
        M = np.zeros((plant.model.nv, plant.model.nv))
        mujoco.mj_fullM(plant.model, plant.data, M)
        Mp = pin.crba(robot.model, data, qm)
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        np.testing.assert_allclose(T.T @ M[np.ix_(plant.dof, plant.dof)] @ T, Mp, atol=1e-12 * np.abs(Mp).max())
        g = pin.computeGeneralizedGravity(robot.model, data, qm)
        np.testing.assert_allclose(T.T @ plant.data.qfrc_bias[plant.dof], g, atol=1e-12 * np.abs(g).max())
        if coupled:
            continue
        tau = 5.0 * rng.normal(size=robot.model.nv)
        plant.reset(q, v)
        plant.data.qfrc_applied[:] = 0.0
        plant.data.qfrc_applied[plant.dof] = T @ tau  # tau's power, T^-T = T on the rotation block
        mujoco.mj_forward(plant.model, plant.data)
        acc = plant.data.qacc[plant.dof].copy()
        n = 3 if plant.base == "free" else 2
        w = vm[3:6] if plant.base == "free" else np.array([0.0, 0.0, vm[2]])
        lin = np.r_[vm[:n], np.zeros(3 - n)]
        acc[:n] = ((T[:3, :3] if n == 3 else np.pad(T[:2, :2], (0, 1))).T @ np.r_[acc[:n], np.zeros(3 - n)]
                   - np.cross(w, lin))[:n]
        expected = pin.aba(robot.model, data, qm, vm, tau)
        np.testing.assert_allclose(acc, expected, atol=1e-10 * np.abs(expected).max())


def test_a_free_base_is_not_actuated_a_planar_one_is(g1_base):
    """At a random, rotated base: a torque on the base's coordinates alone moves nothing on a free
    base (no drive acts there: the step equals the unforced one), and on a planar base it is the
    drive's force; an external force on the base, given in pinocchio's coordinates (the base's
    frame), moves the robot exactly as the same force applied in the world by MuJoCo
    (xfrc_applied on the root body, moved from its centre of mass to its origin)."""
    robot = g1_base
    plant = MujocoPlant(robot, 1e-3, contacts=False, floor=None)
    q, v = robot.random_configuration(np.random.default_rng(5)), np.zeros(robot.nv)
    if plant.base == "free":  # a base turned about every axis
        q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.3, -0.2, 0.8)).coeffs()
    else:
        q[2:4] = np.cos(0.8), np.sin(0.8)
    R = plant._base_rotation(robot.full(q))
    assert np.abs(R - np.eye(3)).max() > 0.1
    tau = np.zeros(robot.nv)
    n = 6 if plant.base == "free" else 3
    tau[:n] = 50.0
    plant.reset(q, v)
    pushed = plant.step(tau, np.zeros(robot.nv))
    plant.reset(q, v)
    unforced = plant.step(np.zeros(robot.nv), np.zeros(robot.nv))
    moved = np.abs(pushed[1] - unforced[1]).max()
    assert (moved == 0.0) if plant.base == "free" else (moved > 1e-3)
    assert not plant.actuated[:n].any() if plant.base == "free" else plant.actuated.all()
    F = np.array([150.0, -80.0, 0.0 if plant.base == "planar" else 120.0])  # world frame
    ext = np.zeros(robot.nv)
    k = 3 if plant.base == "free" else 2
    ext[:k] = (R.T @ F)[:k]  # the generalised force of F at the base's origin, in the base's frame
    plant.reset(q, v)
    ours = plant.step(np.zeros(robot.nv), ext)
    plant.reset(q, v)
    d = plant.data  # MuJoCo applies xfrc at the body's centre of mass: F at the origin adds a moment there
    d.xfrc_applied[1] = np.r_[F, np.cross(d.xpos[1] - d.xipos[1], F)]  # the root link is MuJoCo's first body
    theirs = plant.step(np.zeros(robot.nv), np.zeros(robot.nv))
    plant.data.xfrc_applied[:] = 0.0
    assert np.abs(ours[1] - unforced[1]).max() > 1e-3
    np.testing.assert_allclose(ours[1], theirs[1], atol=1e-10)


def lowest(robot, q) -> float:
    """The lowest point of the robot's capsules at q (world z, m)."""
    A, B = endpoints(robot, robot.skeleton, q)
    return float(np.min(np.minimum(A[:, 2], B[:, 2]) - robot.skeleton.radius))


@pytest.mark.parametrize("height", [0.0, 0.3])
def test_the_floor_holds_a_falling_g1_the_own_engine_refuses_it(g1_base, height):
    """G1 on a free base, held only by gravity compensation (which no drive can apply to the base:
    the log records zero there), dropped 2 cm above a floor at `height`: in MuJoCo it falls onto the
    floor and stays on it (its capsules at most 1 cm into it after 1.5 s); without a floor it falls
    through. The floor touches every capsule but the feet's, the URDF's primitive shapes but the
    feet's sole spheres, and the soles' boxes, with its friction. A start
    inside the floor is refused; the default start is the neutral posture standing on the floor.
    The own engine, which has no ground, refuses the robot, naming its feet and the MuJoCo engine."""
    robot = g1_base
    if robot.source.base != "free":
        pytest.skip("the floor is a free base's")
    q0 = robot.neutral()
    q0[2] -= lowest(robot, q0) - 0.02 - height
    ctrl = wbc.Controller(robot, [GravityCompensation(robot)])
    floor = Floor(height=height, friction=0.8)
    sim = wbc.Simulator(robot, ctrl, engine="mujoco", floor=floor)
    m = sim._mujoco.model
    on_floor = m.pair_geom1 == mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "wbc_floor")
    import xml.etree.ElementTree as ET
    root = ET.parse(robot.source.path).getroot()
    feet = {s.frame for s in robot.soles.values()}
    assert feet == {"left_ankle_roll_link", "right_ankle_roll_link"}  # the generator's soles
    shapes = [g[0].tag for link in root.iter("link") if link.get("name") not in feet
              for g in link.iter("geometry") if g[0].tag in PRIMITIVES]
    on_feet = [g[0].tag for link in root.iter("link") if link.get("name") in feet for g in link.iter("geometry")]
    assert on_feet.count("sphere") == 8  # the soles' 2 x 4 spheres, which the soles' boxes stand in for
    capsules = [s for s in robot.skeleton.segments if s.frame not in feet]
    names = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in m.pair_geom2[on_floor]}
    assert {"wbc_sole_left", "wbc_sole_right"} <= names
    # the capsules and the URDF's primitives but the feet's, and the two soles
    assert on_floor.sum() == len(capsules) + len(shapes) + 2
    assert np.all(m.pair_friction[on_floor, :2] == 0.8) and np.all(m.pair_friction[on_floor, 2:] == 0.0)
    assert m.geom_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "wbc_floor"), 2] == height
    log = sim.run(1.5, q0=q0, record=("q", "tau"))
    heights = [lowest(robot, q) for q in log.q[::50]]
    assert log.q[-1][2] < q0[2] - 0.05  # it fell
    assert min(heights) > height - 0.01
    assert np.all(log.tau[:, :6] == 0.0) and np.abs(log.tau[:, 6:]).max() > 1.0
    through = wbc.Simulator(robot, ctrl, engine="mujoco", floor=False).run(0.6, q0=q0, record=("q",))
    assert lowest(robot, through.q[-1]) < height - 1.0
    sunk = robot.neutral()
    sunk[2] -= lowest(robot, sunk) - height + 0.05  # the feet 5 cm below the floor
    with pytest.raises(ValueError, match="inside the floor"):
        sim.run(0.1, q0=sunk)
    start = sim.run(0.01, record=("q",)).q[0]  # by default: the neutral posture lowered onto the floor
    assert np.abs(robot.difference(start, robot.neutral())[[0, 1, *range(3, robot.nv)]]).max() == 0.0
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(start))
    soles = [data.oMf[robot.frame_id(s.frame)].act(np.array(s.centre))[2] for s in robot.soles.values()]
    assert np.allclose(soles, height, atol=1e-6)  # it stands on its soles, the neutral's feet flat on the floor
    with pytest.raises(ValueError, match=r"free base with legs \(.*ankle.*\).*engine='mujoco'"):
        wbc.Simulator(robot, ctrl)
    with pytest.raises(ValueError, match="floor and armature are the MuJoCo plant's"):
        wbc.Simulator(wbc.robots.load("justin"), wbc.scenarios.justin_stack(wbc.robots.load("justin")), floor=True)


def test_legs_of_two_joints_are_legs_too():
    """Solo8's legs have two joints each (shorter than an arm chain), and are named like feet: its
    free-base model is legged; the same robot on a planar base, and the shipped robots, are not."""
    from wbc.sim.simulator import legged

    urdf = example_robot_data() / "solo_description" / "robots" / "solo.urdf"
    assert len(legged(skeleton_from_urdf(urdf, base="free", arms={}, samples=50).robot)) == 4
    assert legged(skeleton_from_urdf(urdf, base="planar", arms={}, samples=50).robot) == []
    standing = {n for n in wbc.robots.available() if legged(wbc.robots.load(n))}
    assert standing == {"g1_full", "talos_full"}  # the shipped robots on legs: the full bodies


def test_a_root_link_at_an_offset_from_the_world_is_refused(tmp_path):
    """The mobile arm's URDF with a world link fixed to its base at an offset: a free base there would
    lose the offset in MuJoCo, so the plant refuses it, naming the link."""
    from test_parity import URDF

    text = URDF.read_text()
    root = text.index("<link")
    text = (text[:root] + '<link name="world"/><joint name="mount" type="fixed"><parent link="world"/>'
            '<child link="base"/><origin xyz="0.1 0 0.2" rpy="0 0 0.5"/></joint>' + text[root:])
    (tmp_path / "arm.urdf").write_text(text)
    model = pin.buildModelFromUrdf(str(tmp_path / "arm.urdf"), pin.JointModelFreeFlyer())
    robot = wbc.Robot(model, [wbc.Segment("mast", "mast", (0.0, 0.0, 0.0), (0.0, 0.0, 0.6), 0.05)],
                      urdf_path=tmp_path / "arm.urdf")
    with pytest.raises(ValueError, match="root link is fixed to 'base' at an offset"):
        MujocoPlant(robot, 1e-3, floor=None)


def test_armature_adds_to_the_mass_matrix_diagonal(justin):
    """armature on every 1-DoF joint of the model: MuJoCo's mass matrix is pinocchio's plus it on
    the joints' diagonal, and nothing else."""
    plant = MujocoPlant(justin, 1e-3, armature=0.01)
    bare = MujocoPlant(justin, 1e-3)
    q = justin.random_configuration(np.random.default_rng(3))
    mats = []
    for p in (plant, bare):
        p.reset(q, np.zeros(justin.nv))
        M = np.zeros((p.model.nv, p.model.nv))
        mujoco.mj_fullM(p.model, p.data, M)
        mats.append(M[np.ix_(p.dof, p.dof)])
    np.testing.assert_allclose(mats[0] - mats[1], 0.01 * np.eye(justin.model.nv), atol=1e-12)
    with pytest.raises(ValueError, match="armature"):
        MujocoPlant(justin, 1e-3, armature=-1.0)


def test_floor_arguments_are_checked(justin):
    with pytest.raises(ValueError, match="friction must be > 0"):
        Floor(friction=0.0)
    with pytest.raises(ValueError, match="height"):
        Floor(height=float("nan"))
    with pytest.raises(ValueError, match="floor must be a wbc.sim.mujoco_plant.Floor"):
        MujocoPlant(justin, 1e-3, floor="yes")
    assert MujocoPlant(justin, 1e-3).floor is None  # a fixed base gets none by default
    assert MujocoPlant(justin, 1e-3, floor=Floor(height=-0.5)).floor == Floor(height=-0.5)
