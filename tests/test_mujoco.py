"""MuJoCo as the second plant (wbc.sim.mujoco_plant, Simulator(engine="mujoco")): the same
dynamics as pinocchio's where they must agree, and the joint stops, capsule contacts and the
coupling of its own; the experiments and a 5 ms delay held in MuJoCo too."""

import numpy as np
import pinocchio as pin
import pytest
from wbc.tasks import CartesianImpedance, GravityCompensation, JointPosture

import wbc
from wbc.sim.faults import Faults
from wbc.sim.report import limit_use
from wbc.sim.scenarios import HumanPush, justin_stack

mujoco = pytest.importorskip("mujoco")
from wbc.sim.mujoco_plant import Divergence, MujocoPlant  # noqa: E402


@pytest.fixture(scope="module")
def plant(justin):
    return MujocoPlant(justin, 1e-3)


def test_mass_matrix_and_gravity_are_pinocchios(justin, plant):
    """At random configurations MuJoCo's M and bias forces (at v = 0) on the model's joints equal
    pinocchio's crba and gravity (1e-9): the same URDF, read by two engines."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        assert_dynamics_match(justin, plant, justin.random_configuration(rng), 1e-9)


def assert_dynamics_match(robot, plant, q, tol):
    """MuJoCo's M and bias forces at (q, v = 0) on the model's joints equal pinocchio's crba and
    gravity, to tol relative to their largest entry (absolute below 1)."""
    data = robot.model.createData()
    plant.reset(q, np.zeros(robot.nv))
    M = np.zeros((plant.model.nv, plant.model.nv))
    mujoco.mj_fullM(plant.model, plant.data, M)
    qm = robot.full(q)
    Mp = pin.crba(robot.model, data, qm)
    Mp = np.triu(Mp) + np.triu(Mp, 1).T
    np.testing.assert_allclose(M[np.ix_(plant.dof, plant.dof)], Mp, atol=tol * max(1.0, np.abs(Mp).max()))
    g = pin.computeGeneralizedGravity(robot.model, data, qm)
    np.testing.assert_allclose(plant.data.qfrc_bias[plant.dof], g, atol=tol * max(1.0, np.abs(g).max()))


def test_free_motion_matches_the_own_engine(justin):
    """Gravity compensation and a posture PD from a displaced start, 0.3 s: MuJoCo's trajectory
    and the own engine's agree to 2e-3 rad (different integrators, a soft coupling constraint)."""
    q0 = justin.neutral()
    q0[[3, 5, 11]] += 0.3
    runs = {}
    for engine in ("own", "mujoco"):
        ctrl = wbc.Controller(justin, [GravityCompensation(justin), JointPosture(justin, stiffness=50.0)])
        runs[engine] = wbc.Simulator(justin, ctrl, engine=engine).run(0.3, q0=q0, record=("q",))
    moved = np.abs(runs["own"].q[-1] - q0).max()
    assert moved > 0.05
    assert np.abs(runs["own"].q - runs["mujoco"].q).max() < 2e-3


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_the_experiments_hold_in_mujoco(justin, mode):
    """Experiments 1 and 2 run in MuJoCo as in the own engine: contact free, the same smallest
    clearance to 5 mm, no joint at its stops, the speed limits kept."""
    for exp, tcp, pushes in (
        ("1", (400.0, 50.0), [HumanPush("right_tcp", [0.55, 0.35, 1.15], 400.0, 80.0, 0.5, 3.5, 10.0)]),
        ("2", (400.0, 400.0), [HumanPush(f"{a}_tcp", [0.55, y, 1.12], 400.0, 100.0, 0.5, 4.0, 10.0)
                               for a, y in (("left", -0.1), ("right", 0.1))])):
        logs = {e: wbc.Simulator(justin, justin_stack(justin, mode, tcp_stiffness=tcp), engine=e).run(
            5.0, disturbance=pushes, record=("clearance",)) for e in ("own", "mujoco")}
        assert logs["mujoco"].min_clearance > 0.15, exp
        assert abs(logs["mujoco"].min_clearance - logs["own"].min_clearance) < 5e-3, exp
        use = limit_use(logs["mujoco"], justin)
        assert use["speed"] <= 1.0 and use["beyond"] == 0.0, (exp, use)


def test_capsule_contacts_and_joint_stops_act(justin):
    """Without avoidance the hands are pushed into each other: the own engine lets the capsules
    pass through each other, MuJoCo's contacts stop them within 1 cm. A posture past a joint's limit
    without the limit task: the own engine passes the limit by > 0.3 rad, MuJoCo's stop holds it
    within 0.05 rad."""
    pushes = [HumanPush(f"{a}_tcp", [0.55, y, 1.12], 2000.0, 150.0, 0.1, 1.5, 20.0)
              for a, y in (("left", -0.15), ("right", 0.15))]
    q_ref = justin.neutral()
    i = justin.joint_index("torso_1")
    q_ref[i] = justin.upper[i] + 0.6
    q0 = justin.neutral()
    q0[i] = justin.upper[i] - 0.2
    out = {}
    for engine in ("own", "mujoco"):
        tasks = [GravityCompensation(justin),
                 *(CartesianImpedance(justin, f"{a}_tcp", stiffness=100.0) for a in ("left", "right")),
                 JointPosture(justin, q_ref, stiffness=200.0, joints=["torso_1"])]
        log = wbc.Simulator(justin, wbc.Controller(justin, tasks), engine=engine).run(
            2.0, q0=q0, disturbance=pushes, record=("clearance",))
        out[engine] = (log.min_clearance, limit_use(log, justin)["beyond"])
    assert out["own"][0] < -0.03 and out["mujoco"][0] > -0.01, out
    assert out["own"][1] > 0.3 and out["mujoco"][1] < 0.05, out


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_a_told_delay_holds_in_mujoco(justin, mode):
    """5 ms delay and 0.01 rad/s velocity noise in MuJoCo: told (delay and the 50 Hz filter), the
    run stays within 1.05x the speed limits (measured 1.003x in sum mode since the damping bound is
    shared by two terms; 0.97x before) and contact free, the torque's per-tick change p99.9 under
    5 N m; untold (sum mode), it is far past the speed limits."""
    pushes = [HumanPush(f"{a}_tcp", [0.55, y, 1.12], 400.0, 100.0, 0.3, 2.5, 10.0)
              for a, y in (("left", -0.1), ("right", 0.1))]
    faults = Faults(delay=0.005, v_noise=0.01, seed=1)
    tasks = justin_stack(justin, mode).tasks
    told = wbc.Simulator(justin, wbc.Controller(justin, tasks, mode=mode, delay=0.005, velocity_cutoff=50.0),
                         faults=faults, engine="mujoco").run(3.0, disturbance=pushes, record=("tau",))
    assert told.min_clearance > 0.15 and limit_use(told, justin)["speed"] <= 1.05
    assert np.percentile(np.abs(np.diff(told.tau, axis=0)), 99.9) <= 5.0
    if mode == "sum":
        untold = wbc.Simulator(justin, wbc.Controller(justin, justin_stack(justin).tasks), faults=faults,
                               engine="mujoco").run(3.0, disturbance=pushes, record=())
        assert limit_use(untold, justin)["speed"] > 5.0


def test_unsupported_joints_are_named():
    """A spherical joint (here the mobile arm's base) is not mapped to MuJoCo: a ValueError names
    the joint; the same arm on its planar base is (tests/test_mujoco_base.py checks the base)."""
    from test_parity import URDF, build_mobile_arm

    planar = build_mobile_arm()
    assert MujocoPlant(planar, 1e-3).base == "planar"
    model = pin.buildModelFromUrdf(str(URDF), pin.JointModelSpherical())
    robot = wbc.Robot(model, [wbc.Segment("mast", "mast", (0.0, 0.0, 0.0), (0.0, 0.0, 0.6), 0.05)], urdf_path=URDF)
    with pytest.raises(ValueError, match="engine 'mujoco': joint 'root_joint' .* is not a 1-DoF"):
        MujocoPlant(robot, 1e-3)


REAL = ["baxter", "talos", "g1", "tiago", "pr2", "icub", "dual_panda"]


@pytest.mark.parametrize("name", ["talos", "tiago", "pr2"])
def test_real_robots_locked_joints_and_continuous_joints_map_to_mujoco(name):
    """Talos and TIAGo with their legs, grippers, hands, wheels and casters locked (joint
    equalities in MuJoCo), PR2 with continuous forearm and wrist rolls (MuJoCo hinges): MuJoCo's M
    and bias forces on the independent joints equal pinocchio's on the reduced model, and a state
    set in MuJoCo reads back unchanged."""
    from wbc.model.urdf import example_robot_data

    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed")
    robot = wbc.robots.load(name)
    plant = MujocoPlant(robot, 1e-3)
    assert plant.locked or name == "pr2"
    rng = np.random.default_rng(1)
    tol = 1e-6 if plant.inertia_fixed else 1e-9  # the links whose inertia MuJoCo refused: 1e-6 of the largest
    for _ in range(3):
        q = robot.random_configuration(rng)
        v = rng.uniform(-0.5, 0.5, robot.nv)
        plant.reset(q, v)
        q1, v1 = plant.state()
        np.testing.assert_allclose(robot.full(q1), robot.full(q), atol=1e-12)
        np.testing.assert_allclose(v1, v, atol=1e-12)
        assert_dynamics_match(robot, plant, q, tol)


@pytest.mark.parametrize("mode", ["sum", "qp"])
@pytest.mark.parametrize("name", REAL)
def test_real_robots_push_is_contact_free_in_mujoco(name, mode):
    from wbc.model.urdf import example_robot_data

    if example_robot_data() is None:
        pytest.skip("example-robot-data is not installed")
    robot = wbc.robots.load(name)
    log = wbc.scenarios.arm_push(robot, mode, progress=False, engine="mujoco")
    assert np.all(np.isfinite(log.tau)) and log.clearance.min() > 0.0


def test_divergence_raises_naming_the_joint_and_the_time(justin, tmp_path, monkeypatch):
    """A torque MuJoCo cannot integrate (1e12 N m on one joint) makes it reset its state with a
    warning: the plant raises Divergence naming the joint and the step's time instead of going on
    from the reset state; the steps before it, and a plant reset afterwards, run as usual. (MuJoCo
    writes its warning to MUJOCO_LOG.TXT in the working directory: here a temporary one.)"""
    monkeypatch.chdir(tmp_path)
    plant = MujocoPlant(justin, 1e-3)
    plant.reset(justin.neutral(), np.zeros(justin.nv))
    zero = np.zeros(justin.nv)
    for _ in range(3):
        plant.step(zero, zero)
    tau = zero.copy()
    tau[justin.joint_index("left_arm_1")] = 1e12
    with pytest.raises(Divergence, match=r"MuJoCo diverged at t = 0\.0030 s: .* at joint '[\w]+'") as err:
        plant.step(tau, zero)
    assert err.value.t == pytest.approx(3e-3)
    plant.reset(justin.neutral(), np.zeros(justin.nv))
    q, _ = plant.step(zero, zero)
    assert np.all(np.isfinite(q)) and plant.time == pytest.approx(1e-3)
    assert (tmp_path / "MUJOCO_LOG.TXT").exists()
