"""Every torque task of wbc.tasks, found by walking the package, is conservative at rest: its
torque at v = 0 is minus the gradient of the potential its compute returns (central differences
along each velocity coordinate, tests/fd.py), tau = -dU/dq (paper eq. 13-14 for the skeleton,
eq. 21 for the sum). Damping terms vanish at v = 0, so this checks a damped task's conservative part.

A new task needs a recipe in RECIPES (a constructor and a configuration at which its torque is
large): the test fails for a Task subclass without one."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
import wbc.tasks
from fd import gradient
from wbc.tasks import (
    CartesianImpedance,
    CenterOfMass,
    Contact,
    GravityCompensation,
    JointLimitAvoidance,
    JointPosture,
    SkeletonAvoidance,
    Task,
)

import wbc

# a recipe: (robot, rng) -> (task, q, potential); potential None means the task's own (compute's return)
Recipe = Callable[[wbc.Robot, np.random.Generator], tuple]


def task_classes() -> set[type]:
    """Every public Task subclass defined in a module of wbc.tasks."""
    found = set()
    for info in pkgutil.walk_packages(wbc.tasks.__path__, "wbc.tasks."):
        module = importlib.import_module(info.name)
        found |= {cls for _, cls in inspect.getmembers(module, inspect.isclass)
                  if issubclass(cls, Task) and cls is not Task and cls.__module__ == module.__name__
                  and not cls.__name__.startswith("_")}
    return found


def gravity(robot, rng):
    """g(q) compensates gravity: its own potential is 0, and g = +dU_g/dq of the model's potential
    energy U_g (pinocchio's computePotentialEnergy), so the reference potential is -U_g."""
    data = robot.model.createData()
    return (GravityCompensation(robot), robot.random_configuration(rng),
            lambda q: -pin.computePotentialEnergy(robot.model, data, robot.full(q)))


def impedance(**gains):
    def make(robot, rng):
        q = robot.random_configuration(rng)
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, robot.full(q))
        pose = data.oMf[robot.frame_id("left_tcp")]
        target = pose * pin.SE3(pin.exp3(rng.uniform(-0.4, 0.4, 3)), rng.uniform(-0.1, 0.1, 3))
        return CartesianImpedance(robot, "left_tcp", target=target, damping_ratio=0.8, **gains), q, None
    return make


def posture(robot, rng):
    task = JointPosture(robot, robot.random_configuration(rng), stiffness=rng.uniform(1.0, 50.0, robot.nv))
    return task, robot.random_configuration(rng), None


def joint_limits(shape):
    def make(robot, rng):
        q = robot.random_configuration(rng)
        for j, gap in ((2, 0.05), (5, 0.12), (9, -0.02)):  # two inside the 0.2 rad band, one beyond the limit
            q[robot.q_index_of_v[j]] = robot.upper_v[j] - gap if j % 2 else robot.lower_v[j] + gap
        return JointLimitAvoidance(robot, shape=shape), q, None
    return make


def avoidance(shape):
    def make(robot, rng):
        q = robot.neutral()
        q[robot.joint_index("left_arm_1")] += 0.55
        q[robot.joint_index("right_arm_1")] -= 0.55
        stiffness = 2.0 if shape == "hyperbolic" else 200.0
        return SkeletonAvoidance(robot, 0.30, shape, stiffness=stiffness, damping=5.0), q, None
    return make


def center_of_mass(robot, rng):
    return CenterOfMass(robot, target=rng.uniform(-0.3, 0.3, 3) + [0.0, 0.0, 0.8],
                        stiffness=rng.uniform(100.0, 500.0, 3)), robot.random_configuration(rng), None


RECIPES: dict[type, list[Recipe]] = {
    CenterOfMass: [center_of_mass],
    GravityCompensation: [gravity],
    CartesianImpedance: [impedance(stiffness=400.0), impedance(stiffness=(300, 400, 500, 20, 30, 40))],
    JointPosture: [posture],
    JointLimitAvoidance: [joint_limits("linear"), joint_limits("hyperbolic")],
    SkeletonAvoidance: [avoidance("linear"), avoidance("hyperbolic"), avoidance("exponential")],
}
CASES = [pytest.param(cls, k, id=f"{cls.__name__}-{k}") for cls, recipes in RECIPES.items()
         for k in range(len(recipes))]


#: tasks without a potential, whose torque at rest is zero (a contact's is a damping of its frame's
#: velocity, checked against pinocchio in tests/test_floating.py)
AT_REST_ZERO = {Contact}


def test_every_task_has_a_recipe():
    """A Task subclass added to wbc.tasks without a recipe here fails (and a recipe of a removed one)."""
    found = task_classes()
    assert found, "no Task subclass found in wbc.tasks"
    missing = sorted(c.__name__ for c in found - set(RECIPES) - AT_REST_ZERO)
    assert not missing, f"add a recipe to RECIPES in tests/test_task_gradients.py for: {missing}"
    assert set(RECIPES) <= found, sorted(c.__name__ for c in set(RECIPES) - found)


@pytest.mark.parametrize("cls, k", CASES)
def test_torque_at_rest_is_minus_the_potential_gradient(justin, state, cls, k):
    task, q, potential = RECIPES[cls][k](justin, np.random.default_rng(k))
    assert type(task) is cls
    zero, scratch = np.zeros(justin.nv), np.zeros(justin.nv)

    def own(x):
        state.update(x, zero, 0.0)
        return task.compute(state, scratch)

    state.update(q, zero, 0.0)
    tau = np.full(justin.nv, np.nan)
    task.compute(state, tau)
    assert np.all(np.isfinite(tau)) and np.abs(tau).max() > 0.1, "the recipe must give a real torque"
    fd = -gradient(potential or own, justin, q)
    np.testing.assert_allclose(tau, fd, rtol=0, atol=1e-5 * np.abs(tau).max())


def test_the_check_can_fail(justin, state):
    """A torque off by 1 % of its largest entry in one coordinate fails the comparison above."""
    task, q, _ = avoidance("linear")(justin, None)
    zero, scratch = np.zeros(justin.nv), np.zeros(justin.nv)

    def own(x):
        state.update(x, zero, 0.0)
        return task.compute(state, scratch)

    state.update(q, zero, 0.0)
    tau = task.torque(state)
    tau[3] += 0.01 * np.abs(tau).max()
    with pytest.raises(AssertionError):
        np.testing.assert_allclose(tau, -gradient(own, justin, q), rtol=0, atol=1e-5 * np.abs(tau).max())


def test_a_contact_at_rest_gives_no_torque_and_no_potential(justin, state):
    """A contact's torque is its frame's damping: at rest exactly zero, as the gradient of its zero
    potential; moving, not zero (so the zero is not vacuous)."""
    contact = Contact(justin, "left_tcp", size=(0.1, 0.05))
    state.track("left_tcp")
    q = justin.random_configuration(np.random.default_rng(5))
    state.update(q, np.zeros(justin.nv), 0.0)
    tau = np.full(justin.nv, np.nan)
    assert contact.compute(state, tau) == 0.0 and not tau.any()
    state.update(q, np.full(justin.nv, 0.3), 0.0)
    contact.compute(state, tau)
    assert np.abs(tau).max() > 0.1
