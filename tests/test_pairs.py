"""Pair evaluation: the analytic and coal backends agree, the Jacobians match finite differences."""

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from fd import jacobian

from wbc.collision import layout
from wbc.collision.config import PairConfig
from wbc.collision.pairs import PairEvaluator, PairResult
from wbc.geometry import closest_points


@pytest.fixture(scope="module")
def evaluators(justin):
    return PairEvaluator(justin, "analytic"), PairEvaluator(justin, "coal")


def test_backends_agree_at_random_configurations(justin, evaluators):
    ea, ec = evaluators
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = justin.random_configuration(rng)
        A, C = ea.evaluate(q), ec.evaluate(q)
        np.testing.assert_allclose(A.d, C.d, atol=1e-9)
        np.testing.assert_allclose(A.clearance, C.clearance, atol=1e-9)
        np.testing.assert_allclose(A.pa, C.pa, atol=1e-9)
        np.testing.assert_allclose(A.pb, C.pb, atol=1e-9)
        np.testing.assert_allclose(A.normal, C.normal, atol=1e-7)
        np.testing.assert_allclose(A.Ja, C.Ja, atol=1e-9)
        np.testing.assert_allclose(A.Jb, C.Jb, atol=1e-9)


def test_matches_numpy_reference(justin, evaluators):
    """World endpoints from pinocchio, closest points from wbc.geometry."""
    ea = evaluators[0]
    sk, m, d = justin.skeleton, justin.model, justin.model.createData()
    rng = np.random.default_rng(8)
    for _ in range(20):
        q = justin.random_configuration(rng)
        res = ea.evaluate(q)
        pin.forwardKinematics(m, d, justin.full(q))
        A = np.array([d.oMi[int(j)].act(a) for j, a in zip(sk.joint, sk.a_joint, strict=True)])
        B = np.array([d.oMi[int(j)].act(b) for j, b in zip(sk.joint, sk.b_joint, strict=True)])
        i, j = sk.pair_index.T
        pa, pb, sa, sb, dist = closest_points(A[i], B[i], A[j], B[j])
        np.testing.assert_allclose(res.d, dist, atol=1e-12)
        np.testing.assert_allclose(res.pa, pa, atol=1e-12)
        np.testing.assert_allclose(res.sb, sb, atol=1e-9)
        np.testing.assert_allclose(res.clearance, dist - sk.radius[i] - sk.radius[j], atol=1e-12)
        np.testing.assert_allclose(res.normal, (pa - pb) / dist[:, None], atol=1e-12)


def body_points(robot, data, joints, local):
    """f(q): the world positions (n, 3) of points fixed on the bodies of the given joints (local coordinates)."""
    def at(q):
        pin.forwardKinematics(robot.model, data, robot.full(q))
        return np.array([data.oMi[int(j)].act(p) for j, p in zip(joints, local, strict=True)])
    return at


def test_collision_point_jacobians_match_finite_differences(justin, evaluators):
    """J_a is the Jacobian of the body-fixed point at the witness position (eq. 9)."""
    ea = evaluators[0]
    sk, m, d = justin.skeleton, justin.model, justin.model.createData()
    rng = np.random.default_rng(9)
    ja, jb = sk.joint[sk.pair_index[:, 0]], sk.joint[sk.pair_index[:, 1]]
    for _ in range(5):
        q = justin.random_configuration(rng)
        res = ea.evaluate(q)
        pin.forwardKinematics(m, d, justin.full(q))
        local_a = [d.oMi[int(sk.joint[i])].actInv(p) for i, p in zip(sk.pair_index[:, 0], res.pa, strict=True)]
        local_b = [d.oMi[int(sk.joint[i])].actInv(p) for i, p in zip(sk.pair_index[:, 1], res.pb, strict=True)]
        np.testing.assert_allclose(res.Ja, jacobian(body_points(justin, d, ja, local_a), justin, q), atol=1e-8)
        np.testing.assert_allclose(res.Jb, jacobian(body_points(justin, d, jb, local_b), justin, q), atol=1e-8)


def test_distance_gradient_matches_finite_differences(justin, evaluators):
    """grad d = n^T (J_a - J_b): the sliding of the witness points along the segments adds nothing
    to first order (docs/theory.md)."""
    ea = evaluators[0]
    rng = np.random.default_rng(10)
    checked = 0
    for _ in range(10):
        q = justin.random_configuration(rng)
        res = ea.evaluate(q)
        fd = jacobian(lambda x: ea.evaluate(x).d, justin, q, eps=1e-7)
        # distances are smooth where the closest points are unique and apart
        ok = res.d > 1e-3
        np.testing.assert_allclose(res.grad[ok], fd[ok], atol=1e-6)
        checked += ok.sum()
    assert checked > 150


def test_result_shapes_and_names(justin, evaluators):
    res = evaluators[0].evaluate(justin.neutral())
    P = len(justin.skeleton.pairs)
    assert res.names[0] == ("abdomen", "left_upper") and len(res.names) == P
    assert res.Ja.shape == (P, 3, justin.nv) and res.grad.shape == (P, justin.nv)
    assert np.allclose(np.linalg.norm(res.normal, axis=1), 1.0)


def test_touching_segments_get_the_fallback_normal(justin):
    """Two segments made to intersect: d = 0 and the normal is the unit common normal."""
    from wbc.collision.pairs import _fallback_normal as fallback_normal  # the kernel, callable from Python
    n = fallback_normal(np.array([1.0, 0, 0]), np.array([0, 2.0, 0]))
    np.testing.assert_allclose(n, [0, 0, 1])
    n = fallback_normal(np.array([1.0, 0, 0]), np.array([-3.0, 0, 0]))
    assert abs(n @ [1, 0, 0]) < 1e-15 and np.linalg.norm(n) == pytest.approx(1.0)
    np.testing.assert_allclose(fallback_normal(np.zeros(3), np.zeros(3)), [0, 0, 1])


def test_unknown_backend(justin):
    with pytest.raises(ValueError, match=r"backend must be one of \('analytic', 'coal'\), got 'fcl'"):
        PairEvaluator(justin, "fcl")


def test_evaluator_arrays_are_views_of_its_groups(justin):
    """PairResult's arrays are contiguous views of the evaluator's arrays grouped by shape (what the
    compiled kernels take), so a kernel's writes are the result."""
    ev = PairEvaluator(justin)
    r = ev.result
    groups = {"points": (r.pa, r.pb, r.normal), "scalars": (r.sa, r.sb, r.d, r.clearance), "jacobians": (r.Ja, r.Jb),
              "ends": (ev.end_a, ev.end_b), "pair_index": (ev.pair_a, ev.pair_b)}
    for name, views in groups.items():
        group = getattr(ev, name)
        for k, view in enumerate(views):
            assert view.base is group and view.flags.c_contiguous and np.shares_memory(view, group[k])
    np.testing.assert_array_equal(ev.pair_index.T, justin.skeleton.pair_index)
    ev.evaluate(justin.neutral(), copy=False)
    np.testing.assert_allclose(r.d, np.linalg.norm(r.pa - r.pb, axis=1), atol=1e-12)


def test_layout_names_index_the_groups(justin):
    """wbc.collision.layout's names pick each group's member the kernels read."""
    ev = PairEvaluator(justin)
    r = ev.evaluate(justin.neutral(), copy=False)
    for group, member, view in ((ev.scalars, layout.SA, r.sa), (ev.scalars, layout.SB, r.sb),
                                (ev.scalars, layout.DISTANCE, r.d), (ev.scalars, layout.CLEARANCE, r.clearance),
                                (ev.points, layout.PA, r.pa), (ev.points, layout.PB, r.pb),
                                (ev.points, layout.NORMAL, r.normal), (ev.jacobians, layout.SIDE_A, r.Ja),
                                (ev.jacobians, layout.SIDE_B, r.Jb), (ev.ends, layout.SIDE_A, ev.end_a),
                                (ev.pair_index, layout.SIDE_B, ev.pair_b)):
        assert np.shares_memory(group[member], view) and group[member].shape == view.shape


def test_copy_is_deep_and_complete(justin):
    r = PairEvaluator(justin).evaluate(justin.neutral())
    c = r.copy()
    for f in dataclasses.fields(PairResult):
        a, b = getattr(r, f.name), getattr(c, f.name)
        assert a is not b and not (isinstance(a, np.ndarray) and np.shares_memory(a, b))
        np.testing.assert_array_equal(a, b)


def test_the_pair_configuration_sets_the_jacobians(justin):
    """Jacobians for the pairs below their jacobian_cutoff only; a wrong configuration is named."""
    P = len(justin.skeleton.pairs)
    q = justin.neutral()
    full = PairEvaluator(justin).evaluate(q)
    cut = np.where(np.arange(P) % 2 == 0, np.inf, 1e-6)
    ev = PairEvaluator(justin, pairs=PairConfig(np.zeros(P), cut))
    r = ev.evaluate(q)
    assert not ev.config.jacobian_cutoff.flags.writeable and ev.jacobian_cutoff.flags.writeable
    np.testing.assert_array_equal(ev.jacobian_cutoff, cut)
    np.testing.assert_array_equal(r.Ja[::2], full.Ja[::2])
    assert not np.any(r.Ja[1::2]) and not np.any(r.grad[1::2])
    for bad in (np.full(P, 0.3), PairConfig.from_distances(P + 1, [0.3]), PairConfig(np.zeros(P), np.zeros(P))):
        with pytest.raises(ValueError, match=rf"pairs must be a wbc\.collision\.config\.PairConfig of the robot's {P}"):
            PairEvaluator(justin, pairs=bad)


def test_pair_config_is_the_largest_d_start_per_pair():
    c = PairConfig.from_distances(3, [0.3, np.array([0.1, 0.5, 0.2])])
    np.testing.assert_array_equal(c.d_start, [0.3, 0.5, 0.3])
    np.testing.assert_array_equal(c.jacobian_cutoff, c.d_start)
    none = PairConfig.from_distances(3, [])
    np.testing.assert_array_equal(none.d_start, 0.0)
    np.testing.assert_array_equal(none.jacobian_cutoff, np.inf)
    assert c.pairs == 3
