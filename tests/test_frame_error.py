"""wbc.frame_error.orientation_error, the orientation error of the impedance and of the velocity
mode's frame tasks: against pinocchio's log3/Jlog3, and its Jacobian by finite differences; and
the velocity tasks' cost arguments kept as attributes."""

import numpy as np
import pinocchio as pin
import pytest

import wbc.kinematic as kin
from wbc.frame_error import orientation_error


def rotations(rng, n=40):
    """Random rotations, with angles up to pi - 1e-3 (Jlog3's far end) and near the identity."""
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, np.pi - 1e-3, n - 4), [0.0, 1e-9, 1e-4, np.pi - 1e-3]])
    return [pin.exp3(a * u) for a, u in zip(angles, axes, strict=True)]


def test_is_pinocchios_log3_and_jlog3():
    for E in rotations(np.random.default_rng(0)):
        e, Jl = orientation_error(E)
        np.testing.assert_array_equal(e, pin.log3(E))
        np.testing.assert_array_equal(Jl, pin.Jlog3(E))
        np.testing.assert_allclose(pin.exp3(e), E, atol=1e-12)


def test_jacobian_matches_finite_differences():
    """log3(E exp3(w)) = e + Jl w + O(|w|^2): central differences along each axis."""
    eps = 1e-6
    for E in rotations(np.random.default_rng(1)):
        _, Jl = orientation_error(E)
        e = [[orientation_error(E @ pin.exp3(s * eps * w))[0] for s in (1, -1)] for w in np.eye(3)]
        fd = np.column_stack([(plus - minus) / (2 * eps) for plus, minus in e])
        np.testing.assert_allclose(fd, Jl, atol=2e-6 * max(1.0, np.abs(Jl).max()))


def test_velocity_tasks_keep_their_cost_arguments(justin):
    """FrameTask(position_cost, orientation_cost) and PostureTask(cost): the arguments read back
    under their names, set them and the rows' weights follow; bad values are refused by name."""
    task = kin.FrameTask(justin, "left_tcp", position_cost=2.0, orientation_cost=0.1)
    assert task.position_cost == 2.0 and task.orientation_cost == 0.1
    np.testing.assert_array_equal(task.weights, [2.0] * 3 + [0.1] * 3)
    task.orientation_cost = 0.5
    np.testing.assert_array_equal(task.weights, [2.0] * 3 + [0.5] * 3)
    rel = kin.RelativeFrameTask(justin, "left_tcp", "right_tcp", position_cost=3.0)
    assert rel.position_cost == 3.0 and rel.orientation_cost == 1.0
    posture = kin.PostureTask(justin, cost=0.01)
    posture.cost = 0.02
    assert posture.cost == 0.02 and np.all(posture.weights == 0.02) and posture.weights.shape == (justin.nv,)
    with pytest.raises(ValueError, match="orientation_cost must be finite and >= 0"):
        task.orientation_cost = -1.0
    with pytest.raises(ValueError, match="cost must be finite and >= 0"):
        posture.cost = float("nan")
