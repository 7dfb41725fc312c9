"""Every velocity task of wbc.kinematic, found by walking the package, has the Jacobian its
residual claims: residual(state) -> (A, e) with de/dt = -A v, so -A equals de/dv by central
differences along each velocity coordinate (tests/fd.py; steps with robot.integrate, so pr2's
continuous joints stay on their circles).

A new velocity task needs a recipe in RECIPES: the test fails for a KinematicTask subclass without one."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
from fd import jacobian

import wbc
import wbc.kinematic
from wbc.kinematic import FrameTask, KinematicState, PostureTask, RelativeFrameTask
from wbc.kinematic.tasks import KinematicTask

Recipe = Callable[[wbc.Robot, np.random.Generator], KinematicTask]  # (robot, rng) -> task


def velocity_task_classes() -> set[type]:
    """Every public KinematicTask subclass defined in a module of wbc.kinematic."""
    found = set()
    for info in pkgutil.walk_packages(wbc.kinematic.__path__, "wbc.kinematic."):
        module = importlib.import_module(info.name)
        found |= {cls for _, cls in inspect.getmembers(module, inspect.isclass)
                  if issubclass(cls, KinematicTask) and cls is not KinematicTask
                  and cls.__module__ == module.__name__ and not cls.__name__.startswith("_")}
    return found


def pose_far(robot, rng, frame: str, root: str | None = None) -> pin.SE3:
    """A target pose up to 2.5 rad and 0.3 m from the frame's pose at neutral (relative to root if given)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
    pose = data.oMf[robot.frame_id(frame)]
    if root is not None:
        pose = data.oMf[robot.frame_id(root)].actInv(pose)
    axis = rng.normal(size=3)
    rotation = pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0.0, 2.5))
    return pin.SE3(pose.rotation @ rotation, pose.translation + rng.uniform(-0.3, 0.3, 3))


def frame_task(robot, rng):
    tcp = robot.arms["left"].tcp
    return FrameTask(robot, tcp, target=pose_far(robot, rng, tcp), position_cost=1.0, orientation_cost=0.5)


def relative_task(robot, rng):
    left, right = robot.arms["left"].tcp, robot.arms["right"].tcp
    return RelativeFrameTask(robot, left, right, target=pose_far(robot, rng, left, right))


def posture_task(robot, rng):
    return PostureTask(robot, robot.random_configuration(rng))


RECIPES: dict[type, Recipe] = {FrameTask: frame_task, RelativeFrameTask: relative_task, PostureTask: posture_task}


@pytest.fixture(scope="module")
def pr2():
    """A robot with continuous joints (nq = 19 > nv = 15)."""
    return wbc.robots.load("pr2")


def test_every_velocity_task_has_a_recipe():
    found = velocity_task_classes()
    assert found, "no KinematicTask subclass found in wbc.kinematic"
    missing = sorted(c.__name__ for c in found - set(RECIPES))
    assert not missing, f"add a recipe to RECIPES in tests/test_kinematic_jacobians.py for: {missing}"
    assert set(RECIPES) <= found, sorted(c.__name__ for c in set(RECIPES) - found)


@pytest.mark.parametrize("which", ["justin", "pr2"])
@pytest.mark.parametrize("cls", sorted(RECIPES, key=lambda c: c.__name__), ids=lambda c: c.__name__)
def test_jacobian_matches_finite_differences(request, which, cls):
    robot = request.getfixturevalue(which)
    rng = np.random.default_rng(7)
    task = RECIPES[cls](robot, rng)
    state = KinematicState(robot)

    def error(q):
        state.update(q)
        return task.residual(state)[1].copy()

    for _ in range(3):
        q = robot.random_configuration(rng)
        state.update(q)
        A = task.residual(state)[0].copy()
        assert A.shape == (len(task.weights), robot.nv)
        de_dv = jacobian(error, robot, q, eps=1e-5)
        np.testing.assert_allclose(-A, de_dv, rtol=0, atol=1e-6 * max(1.0, np.abs(A).max()))


def test_the_check_can_fail(justin):
    """The frame task's A without Jlog3 (the angular Jacobian alone) fails the comparison."""
    rng = np.random.default_rng(8)
    task, state, q = frame_task(justin, rng), KinematicState(justin), justin.random_configuration(rng)
    state.update(q)
    A = task.residual(state)[0].copy()
    A[3:] = state.frame(task.frame).J[3:]

    def error(x):
        state.update(x)
        return task.residual(state)[1].copy()

    with pytest.raises(AssertionError):
        np.testing.assert_allclose(-A, jacobian(error, justin, q, eps=1e-5), rtol=0, atol=1e-6 * np.abs(A).max())
