"""robot.toml for real robots: URDF from a package, package_dirs, locked joints, base, continuous
joints, effort overrides, and the geometry that follows the reduced model."""

import math

import numpy as np
import pinocchio as pin
import pytest
from primitive_robot import primitive_urdf
from wbc.robots import load_spec

import wbc
from wbc.model.urdf import build, example_robot_data, load_urdf, source_of

SEGMENTS = """
[[segments]]
name = "torso"
frame = "torso"
a = [0.0, 0.0, 0.0]
b = [0.0, 0.0, 0.5]
radius = 0.1
[[segments]]
name = "left_fore"
frame = "left_fore"
a = [0.0, 0.0, 0.0]
b = [0.28, 0.0, 0.0]
radius = 0.04
"""


@pytest.fixture(scope="module")
def urdf(tmp_path_factory):
    return primitive_urdf(tmp_path_factory.mktemp("prim") / "prim.urdf")


def spec(tmp_path, urdf, body: str) -> wbc.Robot:
    path = tmp_path / "robot.toml"
    path.write_text(f'urdf = "{urdf}"\n{body}\n{SEGMENTS}')
    return load_spec(path)


def test_continuous_joint_must_be_locked_or_unbounded(tmp_path, urdf):
    with pytest.raises(wbc.SkeletonError, match=r"joint 'wheel_joint' is continuous: lock it with "
                                                 r"`lock = \{wheel_joint = 0.0\}`, or list it in `unbounded"):
        spec(tmp_path, urdf, "")
    robot = spec(tmp_path, urdf, 'unbounded = ["wheel_joint"]')
    assert robot.nq == robot.nv + 1  # the wheel's (cos, sin)
    locked = spec(tmp_path, urdf, "[lock]\nwheel_joint = 0.5")
    assert locked.nq == locked.nv == robot.nv - 1
    with pytest.raises(wbc.SkeletonError, match=r"unbounded: 'torso_yaw' is not a continuous joint"):
        spec(tmp_path, urdf, 'unbounded = ["torso_yaw"]')


def test_lock_patterns_values_and_errors(tmp_path, urdf):
    robot = spec(tmp_path, urdf, '[lock]\nwheel_joint = 0.0\n"*_hand_pitch" = 0.3')
    assert "left_hand_pitch" not in robot.joint_names and "right_hand_pitch" not in robot.joint_names
    # the locked value stays in the model: the hand frame sits where the full model puts it at 0.3 rad
    full = pin.buildModelFromUrdf(str(urdf))
    qf = pin.neutral(full)
    jm = full.joints[full.getJointId("left_hand_pitch")]
    qf[jm.idx_q] = 0.3
    qf[full.joints[full.getJointId("wheel_joint")].idx_q:][:2] = (1.0, 0.0)
    df = full.createData()
    pin.framesForwardKinematics(full, df, qf)
    pin.framesForwardKinematics(robot.model, robot.data, robot.full(robot.neutral()))
    tcp = robot.model.getFrameId("left_tcp")
    assert np.allclose(robot.data.oMf[tcp].translation, df.oMf[full.getFrameId("left_tcp")].translation)
    # bad lock entries: tests/test_bad_inputs.py


def test_planar_base_and_effort_override(tmp_path, urdf):
    robot = spec(tmp_path, urdf, 'base = "planar"\n[lock]\nwheel_joint = 0.0\n[effort]\nleft_elbow = 7.5')
    assert robot.model.names[1] == "root_joint" and robot.model.joints[1].nq == 4 and robot.model.joints[1].nv == 3
    assert robot.torque_limit[robot.joint_index("left_elbow")] == 7.5
    ctrl = wbc.scenarios.arm_stack(robot)
    tau = ctrl.compute(robot.neutral(), np.zeros(robot.nv), 0.0)
    assert tau.shape == (robot.nv,) and np.all(np.isfinite(tau))  # bad base and effort entries: test_bad_inputs


def test_package_locations(tmp_path, urdf):
    with pytest.raises(wbc.SkeletonError, match=r"urdf: package 'no-such-package' is not installed"):
        spec_path = tmp_path / "robot.toml"
        spec_path.write_text('urdf = { package = "no-such-package", path = "x.urdf" }\n' + SEGMENTS)
        load_spec(spec_path)
    with pytest.raises(wbc.SkeletonError, match=r"package_dirs\[0\]: no such folder"):
        spec(tmp_path, urdf, 'package_dirs = ["nowhere"]\n[lock]\nwheel_joint = 0.0')
    with pytest.raises(wbc.SkeletonError, match=r"urdf must be a path \(a string\) or \{package = name, path"):
        spec_path.write_text("urdf = 3\n" + SEGMENTS)
        load_spec(spec_path)


def test_locked_mimic_followers_are_locked_along():
    robots = example_robot_data()
    if robots is None:
        pytest.skip("example-robot-data is not installed")
    urdf = robots / "baxter_description" / "urdf" / "baxter.urdf"
    model, coupling, _ = load_urdf(urdf)
    assert "l_gripper_r_finger_joint" in coupling  # the mimic follower of l_gripper_l_finger_joint
    model, coupling, _ = load_urdf(urdf, lock={"l_gripper_l_finger_joint": 0.01})
    assert not model.existJointName("l_gripper_r_finger_joint") and "l_gripper_r_finger_joint" not in coupling
    assert "r_gripper_r_finger_joint" in coupling


def test_geometry_follows_the_reduced_model():
    """robot.geometry() on a locked Talos places every shape where the full model puts it at the
    same joint values (an independent pinocchio build of the full model)."""
    robot = wbc.robots.load("talos")
    src = robot.source
    full = pin.buildModelFromUrdf(str(src.path))
    gfull = pin.buildGeomFromUrdf(full, str(src.path), pin.GeometryType.COLLISION,
                                  package_dirs=[str(d) for d in src.package_dirs])
    g = robot.geometry("collision")
    assert g.ngeoms == gfull.ngeoms > 0
    q = robot.random_configuration(np.random.default_rng(1))
    qf = pin.neutral(full)
    for j in range(1, robot.model.njoints):
        name = robot.model.names[j]
        qf[full.joints[full.getJointId(name)].idx_q] = robot.full(q)[robot.model.joints[j].idx_q]
    d, df = robot.model.createData(), full.createData()
    gd, gdf = pin.GeometryData(g), pin.GeometryData(gfull)
    pin.updateGeometryPlacements(robot.model, d, g, gd, robot.full(q))
    pin.updateGeometryPlacements(full, df, gfull, gdf, qf)
    names = [go.name for go in gfull.geometryObjects]
    for go, M in zip(g.geometryObjects, gd.oMg, strict=True):
        assert np.allclose(M.homogeneous, gdf.oMg[names.index(go.name)].homogeneous, atol=1e-9)
    with pytest.raises(ValueError, match=r"kind must be 'visual' or 'collision', got 'mesh'"):
        robot.geometry("mesh")


def test_source_of_checks_its_arguments(urdf, tmp_path):
    with pytest.raises(ValueError, match=r"package_dirs must be a list of folders"):
        source_of(urdf, package_dirs="abc")
    with pytest.raises(ValueError, match=r"lock must be a mapping"):
        source_of(urdf, lock=[("wheel_joint", 0.0)])
    with pytest.raises(ValueError, match=r"base must be one of"):
        source_of(urdf, base="floating")
    model = build(source_of(urdf, lock={"wheel_joint": math.pi / 2}))[0]
    assert not model.existJointName("wheel_joint")
