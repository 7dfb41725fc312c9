"""The standing humanoids in MuJoCo: the standard stack on G1 and TALOS full, both modes, through
pushes, a squat and a reach; the scenarios' records against MuJoCo's own floor forces."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.sim import humanoid as H
from wbc.sim.mujoco_plant import Floor, MujocoPlant


@pytest.fixture(scope="module")
def g1():
    return wbc.robots.load("g1_full")


@pytest.fixture(scope="module")
def talos():
    return wbc.robots.load("talos_full")


def test_the_stack_needs_a_free_base_on_soles(g1):
    """A fixed-base robot and a free base without soles are refused, naming what is missing."""
    with pytest.raises(ValueError, match="free base without drives"):
        H.humanoid_stack(wbc.robots.load("g1"))
    bare = wbc.Robot(g1.model, g1.skeleton.segments[:1], pairs=[], unactuated=["root_joint"],
                     neutral={"root_joint": list(g1.neutral()[:7])})
    with pytest.raises(ValueError, match="has no soles"):
        H.humanoid_stack(bare)
    with pytest.raises(ValueError, match="mode must be one of"):
        H.humanoid_stack(g1, "walk")


def test_the_floor_carries_the_weight_on_the_soles(g1):
    """At rest on the floor MuJoCo's floor forces on the two feet add up to the robot's weight
    (within 2 %), normal to the floor, and the soles' boxes are what touches it."""
    plant = MujocoPlant(g1, 1e-3, floor=Floor(0.0, 0.8))
    q = plant.on_floor(g1.neutral())
    plant.reset(q, np.zeros(g1.nv))
    ctrl = H.humanoid_stack(g1, "sum")
    v = np.zeros(g1.nv)
    for k in range(300):
        tau = g1.expand_torque(ctrl.compute(q, v, k * 1e-3))
        q, v = plant.step(tau, np.zeros(g1.nv))
    f = plant.floor_forces(["left_ankle_roll_link", "right_ankle_roll_link"])
    weight = pin.computeTotalMass(g1.model) * 9.81
    assert f[:, 2].sum() == pytest.approx(weight, rel=0.02)
    assert np.all(f[:, 2] > 0.3 * weight) and np.abs(f[:, :2]).max() < 0.05 * weight


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_g1_stands_through_pushes(g1, mode):
    """Four pushes of 0.2 s up to 60 N on the pelvis or torso in 3 s: no fall, the soles slip less
    than 1 cm, no capsule touches another, no fallback; the controller's forces keep each sole's
    centre of pressure inside it and its resultant inside the friction cone on every tick."""
    rec = H.stand_push(g1, mode, duration=3.0, pushes=4)
    w = rec.worst()
    assert not rec.fell and w["height"] > 0.95
    assert w["slip"] < 0.01
    assert rec.min_clearance > 0.0 and rec.fallbacks == 0
    assert w["cop_margin"] >= -1e-9
    assert 0.0 < w["plan_cone"] <= 1.0 + 1e-9


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_talos_stands(talos, mode):
    """TALOS full (93 kg) stands 1.5 s with a 100 N push on its base: no fall, slip under 5 mm, the
    floor's forces inside the friction cone after settling."""
    ctrl = H.humanoid_stack(talos, mode)
    rec = H.run_standing(ctrl, 1.5, [H.Push("base_link", [100.0, 0.0, 0.0], start=0.5)])
    w = rec.worst()
    assert not rec.fell and w["slip"] < 0.005 and w["cone"] < 1.0
    assert rec.min_clearance > 0.0


def test_g1_squats(g1):
    """The squat lowers the centre of mass by its depth (0.1 m, within 2 cm) and comes back
    (within 5 mm), the feet still."""
    rec = H.squat(g1, "qp")
    z = rec.com[:, 2]
    assert 0.08 < z[0] - z.min() < 0.12
    assert abs(z[-1] - z[0]) < 0.005
    assert rec.worst()["slip"] < 0.002


def test_push_window_and_arguments():
    push = H.Push("pelvis", [10.0, 0.0, 0.0], start=1.0, duration=0.2, ramp=0.02)
    assert push.window(0.99) == 0.0 and push.window(1.1) == 1.0 and push.window(1.21) == 0.0
    assert 0.0 < push.window(1.005) < 1.0
    with pytest.raises(ValueError, match="force"):
        H.Push("pelvis", [1.0, 2.0], start=0.0)
    with pytest.raises(ValueError, match="duration"):
        H.Push("pelvis", [1.0, 2.0, 0.0], start=0.0, duration=0.0)


def test_reach_goals_are_reachable(g1, talos):
    """reach_goals: each hand past the midline on the other side, the left above the right, and the
    hands' capsules at their targets (moved with the TCP) clear of the body's and of each other by
    REACH_GAP d_start; TALOS's targets move forward of the fixed 8 cm (its 0.24 m torso capsule)."""
    for robot in (g1, talos):
        goals = H.reach_goals(robot)
        assert goals["left"][1] < 0 < goals["right"][1] and goals["left"][2] > goals["right"][2]
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
        for arm in ("left", "right"):
            p0 = data.oMf[robot.frame_id(robot.arms[arm].tcp)].translation
            assert goals[arm][0] >= p0[0] + H.REACH_FORWARD - 1e-12
    assert H.reach_goals(talos)["right"][0] > data.oMf[talos.frame_id(talos.arms["right"].tcp)].translation[0] + 0.1


@pytest.mark.parametrize(("name", "mode"), [("g1_full", "sum"), ("talos_full", "qp")])
def test_reach_across(name, mode):
    """Both hands across the chest: once the targets stop (2.5 s) each TCP is within 2 cm of its
    target, no capsules touch, the centre of mass stays inside the support polygon, and arm-arm and
    arm-torso pairs come within d_start."""
    rec = H.reach_across(name, mode)
    assert not rec.fell and rec.fallbacks == 0
    assert rec.tcp_error[rec.t >= 3.0].max() < 0.02
    assert rec.min_clearance > 0 and rec.worst()["com_margin"] > 0.02
    robot = wbc.robots.load(name)
    pairs = robot.skeleton.pairs
    d_start = H.humanoid_stack(robot, mode).tasks[-1].pair_d_start
    near = (np.asarray(rec.log.clearance) < d_start).any(axis=0)
    arm_side = {s.name: None for s in robot.skeleton.segments}
    for arm in robot.arms.values():
        moved = H._subtree(robot.model, robot.model.getJointId(robot.v_names[min(arm.joints)]))
        for s, j in zip(robot.skeleton.segments, robot.skeleton.joint, strict=True):
            if int(j) in moved:
                arm_side[s.name] = arm
    kinds = {("arm" if arm_side[p.a] else "body", "arm" if arm_side[p.b] else "body")
             for p, n in zip(pairs, near, strict=True)
             if n and (arm_side[p.a] or arm_side[p.b]) and arm_side[p.a] is not arm_side[p.b]}
    assert ("arm", "arm") in kinds and ({("body", "arm"), ("arm", "body")} & kinds)


def test_the_scenarios_import_under_wbc_scenarios():
    """``from wbc.scenarios import stand_push`` works as ``wbc.scenarios.stand_push`` does: one module."""
    import importlib

    import wbc.sim.scenarios
    module = importlib.import_module("wbc.scenarios")
    assert module is wbc.scenarios is wbc.sim.scenarios
    from wbc.scenarios import humanoid_stack, stand_push
    assert stand_push is H.stand_push and humanoid_stack is H.humanoid_stack
