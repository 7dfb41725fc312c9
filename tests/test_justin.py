"""The Justin-like reference robot: figures from DESIGN.md, coupling, neutral posture."""

import numpy as np
import pinocchio as pin
import pytest
import wbc.robots


def test_committed_urdf_is_what_the_generator_writes():
    from wbc.robots.justin.build_urdf import urdf
    assert (wbc.robots.HERE / "justin" / "justin.urdf").read_text() == urdf()


def test_dimensions(justin):
    lengths = {s.name: s.length for s in justin.skeleton.segments}
    assert lengths["left_upper"] == pytest.approx(0.40) and lengths["right_upper"] == pytest.approx(0.40)
    assert lengths["left_fore"] == pytest.approx(0.39) and lengths["right_fore"] == pytest.approx(0.39)
    m, d = justin.model, justin.data
    pin.framesForwardKinematics(m, d, justin.full(np.zeros(justin.nq)))
    assert d.oMi[m.getJointId("torso_1")].translation[2] == pytest.approx(0.6939)
    for side, y in (("left", 0.256), ("right", -0.256)):
        np.testing.assert_allclose(d.oMi[m.getJointId(f"{side}_arm_1")].translation, [0.088, y, 0.6939 + 0.6 + 0.19])
        shoulder = d.oMi[m.getJointId(f"{side}_arm_2")].translation
        elbow = d.oMi[m.getJointId(f"{side}_arm_4")].translation
        wrist = d.oMi[m.getJointId(f"{side}_arm_6")].translation
        tcp = d.oMf[justin.frame_id(f"{side}_tcp")].translation
        assert np.linalg.norm(elbow - shoulder) == pytest.approx(0.40)
        assert np.linalg.norm(wrist - elbow) == pytest.approx(0.39)
        assert np.linalg.norm(tcp - wrist) == pytest.approx(0.10)
        # the arm's base axis points outwards and 30 deg down
        z = d.oMi[m.getJointId(f"{side}_arm_1")].rotation[:, 2]
        np.testing.assert_allclose(z, [0, np.sign(y) * np.cos(np.pi / 6), -0.5], atol=1e-12)


def test_limits_and_masses(justin):
    m = justin.model
    arm = [176, 176, 100, 100, 100, 38, 38]
    for side in ("left", "right"):
        idx = list(justin.arms[side].joints)
        np.testing.assert_allclose(justin.effort_limit[idx], arm)
        np.testing.assert_allclose(justin.upper[idx], [2.967, 2.094, 2.967, 2.094, 2.967, 1.396, 2.356])
        np.testing.assert_allclose(justin.lower[idx], [-2.967, -2.094, -2.967, -2.094, -2.967, -0.785, -0.785])
        mass = sum(m.inertias[m.getJointId(f"{side}_arm_{i}")].mass for i in range(1, 8))
        assert mass == pytest.approx(14.0)
    np.testing.assert_allclose(justin.effort_limit[:3], 300.0)
    for inertia in m.inertias[1:]:
        assert inertia.mass > 0 and np.all(np.linalg.eigvalsh(inertia.inertia) > 0)


def test_coupling_keeps_the_chest_upright(justin):
    rng = np.random.default_rng(3)
    m, d = justin.model, justin.data
    i2, i3, i4 = (m.joints[m.getJointId(f"torso_{k}")].idx_q for k in (2, 3, 4))
    for _ in range(20):
        q = justin.random_configuration(rng)
        qm = justin.full(q)
        assert qm[i4] == pytest.approx(-(qm[i2] + qm[i3]))
        assert m.lowerPositionLimit[i4] <= qm[i4] <= m.upperPositionLimit[i4]
        pin.forwardKinematics(m, d, qm)
        R4 = d.oMi[m.getJointId("torso_4")].rotation
        R1 = d.oMi[m.getJointId("torso_1")].rotation
        np.testing.assert_allclose(R4, R1, atol=1e-12)  # pitch cancels: chest keeps the hip's attitude
        np.testing.assert_allclose(justin.reduce(qm), q)
    assert justin.nq == justin.nv == 17 and m.nq == 18


def test_neutral_is_collision_free_non_singular_arms_in_front(justin):
    from wbc.collision.pairs import PairEvaluator
    q = justin.neutral()
    assert np.all(q >= justin.lower) and np.all(q <= justin.upper)
    res = PairEvaluator(justin).evaluate(q)
    assert res.clearance.min() > 0.2
    for k, (a, b) in enumerate(res.names):
        if a != "abdomen":  # the shoulders sit 0.23 m from the abdomen whatever the arms do
            assert res.clearance[k] > 0.30, (a, b)
    m, d = justin.model, justin.data
    pin.computeJointJacobians(m, d, justin.full(q))
    pin.updateFramePlacements(m, d)
    for side in ("left", "right"):
        fid = justin.frame_id(f"{side}_tcp")
        J = pin.getFrameJacobian(m, d, fid, pin.LOCAL_WORLD_ALIGNED) @ justin.coupling
        J = J[:, list(justin.arms[side].joints)]
        assert np.linalg.svd(J, compute_uv=False).min() > 0.1
        assert d.oMf[fid].translation[0] > 0.4  # in front of the torso
        assert abs(q[justin.arms[side].joints[3]]) > 1.0  # elbow bent


def test_load_errors_list_valid_robots():
    with pytest.raises(ValueError, match=r"unknown robot 'nao'; available robots are \['baxter', 'dual_panda', "
                                         r"'g1', 'g1_full', 'icub', 'justin', 'pr2', 'talos', 'talos_full', "
                                         r"'tiago'\]"):
        wbc.robots.load("nao")


def test_check_configuration(justin):
    with pytest.raises(ValueError, match=r"q must have shape \(17,\)"):
        justin.check_configuration(np.zeros(18))
    with pytest.raises(ValueError, match="q must be finite"):
        justin.check_configuration(np.full(17, np.nan))


def test_excluded_pairs_cannot_collide(justin):
    """The spec drops (upper arm, own hand): over random configurations their clearance stays well
    above zero, so the exclusion removes no possible contact."""
    import wbc
    from wbc.collision.pairs import PairEvaluator
    from wbc.model.skeleton import build_skeleton
    sk_all = build_skeleton(justin.model, justin.skeleton.segments)
    full = wbc.Robot(justin.model, justin.skeleton.segments, coupling={"torso_4": {"torso_2": -1.0, "torso_3": -1.0}})
    ev = PairEvaluator(full)
    cols = [k for k, p in enumerate(sk_all.pairs) if {p.a, p.b} in ({"left_upper", "left_hand"},
                                                                    {"right_upper", "right_hand"})]
    rng = np.random.default_rng(11)
    worst = min(ev.evaluate(justin.random_configuration(rng), copy=False).clearance[cols].min()
                for _ in range(20000))
    assert worst > 0.1
