"""A floating base on its contacts, each equation against an independent computation: the contacts'
force basis A and drift (pinocchio's frames at the corners, its classical accelerations, finite
differences), the centre of mass (finite differences of pinocchio's centerOfMass, J M^-1 J^T = I/m),
the support polygon and margin (scipy's convex hull, brute force), the sum mode's force
distribution and the QP mode's contact rows (pinocchio's dynamics, DAQP through qpsolvers on the
same problem), the controller's contract, and a standing G1 in MuJoCo (no fall, no slip, friction
cones, the storage function).

The standing G1 is built here from the shipped fixed-base G1 spec: a free base without a drive,
the legs unlocked with their capsules (from ``wbc skeleton --base free`` on the same URDF), the
soles, and a standing neutral."""

from __future__ import annotations

import re
import time

import numpy as np
import pinocchio as pin
import pytest
import qpsolvers
import wbc.robots
from hypothesis import given, settings
from hypothesis import strategies as hst
from scipy.optimize import nnls
from scipy.spatial import ConvexHull, QhullError
from wbc.tasks import CenterOfMass, Contact, GravityCompensation

import wbc
from wbc.collision.repulsion import smoothstep
from wbc.control.balance import Balance
from wbc.model.standing import margin, support_polygon
from wbc.sim.humanoid import humanoid_stack, run_standing
from wbc.sim.mujoco_plant import Floor

GRAVITY = 9.81
SIDES = ("left", "right")

# ------------------------------------------------------------------ robots

#: G1's leg capsules (a, b, radius in the link's frame), left side; the right side mirrors y
LEG_SEGMENTS = {
    "hip_pitch_link": ((0.0020, 0.0513, -0.0319), (0.0061, 0.0315, -0.0101), 0.0566),
    "hip_roll_link": ((0.0259, -0.0002, -0.1190), (0.0417, 0.0001, -0.0092), 0.0563),
    "hip_yaw_link": ((-0.0706, -0.0061, -0.1770), (0.0008, -0.0002, -0.0217), 0.0599),
    "knee_link": ((0.0078, -0.0021, -0.2651), (0.0097, 0.0015, 0.0030), 0.0565),
    "ankle_pitch_link": ((-0.0078, 0.0001, -0.0175), (-0.0001, 0.0001, -0.0042), 0.0179),
    "ankle_roll_link_1": ((0.12, 0.03, -0.03), (0.12, -0.0301, -0.03), 0.0053),
    "ankle_roll_link_2": ((-0.05, 0.025, -0.03), (-0.05, -0.025, -0.03), 0.0053),
}
LEG_JOINTS = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")


def standing_g1_spec() -> str:
    """The shipped G1 spec made a standing robot (module docstring)."""
    text = (wbc.robots.HERE / "g1" / "robot.toml").read_text()
    assert 'base = "fixed"' in text
    text = text.replace('base = "fixed"', 'base = "free"\nunactuated = ["root_joint"]', 1)
    text, n = re.subn(r"\[lock\]\n(?:[^\n]+\n)+\n", "", text)
    assert n == 1
    # the fixed-base pelvis capsule encloses the locked legs; the free base's encloses the pelvis only
    text, n = re.subn(r'(name = "pelvis"\nframe = "pelvis"\n)a = .*\nb = .*\nradius = .*\n',
                      r"\1a = [-0.0001, 0.0, -0.0998]\nb = [0.0, 0.0, -0.0598]\nradius = 0.078\n", text)
    assert n == 1
    soles = "".join(f'[soles.{s}]\nframe = "{s}_ankle_roll_link"\ncentre = [0.035, 0.0, -0.035]\nsize = [0.17, 0.05]\n'
                    for s in SIDES)
    legs = "".join(f"{s}_{j}_joint = 0.0\n" for s in SIDES for j in LEG_JOINTS)
    text = text.replace("[neutral]\n", f"{soles}\n[neutral]\nroot_joint = [0, 0, 0.7919, 0, 0, 0, 1]\n{legs}", 1)
    lower = ["pelvis"]
    for side in SIDES:
        for name, (a, b, r) in LEG_SEGMENTS.items():
            seg = f"{side}_{name}"
            lower.append(seg)
            frame = f"{side}_{name.rsplit('_', 1)[0]}" if name[-1].isdigit() else seg
            a, b = ([p[0], p[1] if side == "left" else -p[1], p[2]] for p in (a, b))
            text += f'\n[[segments]]\nname = "{seg}"\nframe = "{frame}"\na = {a}\nb = {b}\nradius = {r}\n'
    # the lower body's capsules overlap each other at the neutral posture: their pairs are left out
    extra = "".join(f'  ["{p}", "{q}"],\n' for i, p in enumerate(lower) for q in lower[i + 1:])
    return text.replace("exclude = [\n", "exclude = [\n" + extra, 1)


@pytest.fixture(scope="module")
def g1(tmp_path_factory):
    """The shipped full-body G1 if there is one, else the standing G1 built from the fixed-base spec."""
    if "g1_full" in wbc.robots.available():
        robot = wbc.robots.load("g1_full")
    else:
        path = tmp_path_factory.mktemp("g1_standing") / "robot.toml"
        path.write_text(standing_g1_spec())
        robot = wbc.robots.load_spec(path)
    assert robot.na == robot.nv - 6 == 29 and set(robot.soles) == set(SIDES)
    return robot


def test_the_standing_spec_is_a_standing_g1(tmp_path):
    """The fallback robot (built from the fixed-base spec) loads in well under 2 s, on a free base
    without a drive, its soles on the floor at its neutral posture."""
    path = tmp_path / "robot.toml"
    path.write_text(standing_g1_spec())
    start = time.perf_counter()
    robot = wbc.robots.load_spec(path)
    assert time.perf_counter() - start < 2.0
    assert robot.unactuated == ["root_joint"] and robot.na == 29 and len(robot.skeleton.segments) == 36
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.full(robot.neutral()))
    for sole in robot.soles.values():
        placement = data.oMf[robot.frame_id(sole.frame)]
        assert abs((placement.translation + placement.rotation @ np.array(sole.centre))[2]) < 5e-3
        assert placement.rotation[2, 2] > 1 - 1e-9


def _rot(rpy) -> np.ndarray:
    return pin.rpy.rpyToMatrix(np.array(rpy, dtype=float))


def biped_model() -> pin.Model:
    """A free-flyer trunk on two legs (hip and knee pitch, ankle roll), each foot with a sole frame
    offset and turned in its joint's frame (the drift's and the basis' frame placement matter)."""
    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(root, pin.Inertia(8.0, np.array([0.0, 0.0, 0.05]), np.diag([0.2, 0.15, 0.1])),
                            pin.SE3.Identity())
    model.addBodyFrame("trunk", root, pin.SE3.Identity(), 0)

    def limits(lo, hi):
        return np.array([40.0]), np.array([5.0]), np.array([lo]), np.array([hi])

    for side, y in (("left", 0.1), ("right", -0.1)):
        hip = model.addJoint(root, pin.JointModelRY(), pin.SE3(_rot([y, 0, 0]), np.array([0.0, y, -0.1])),
                             f"{side}_hip", *limits(-1.5, 1.5))
        model.appendBodyToJoint(hip, pin.Inertia(2.0, np.array([0.0, 0.0, -0.2]), np.diag([0.03, 0.03, 0.005])),
                                pin.SE3.Identity())
        model.addBodyFrame(f"{side}_thigh", hip, pin.SE3.Identity(), 0)
        knee = model.addJoint(hip, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.4])),
                              f"{side}_knee", *limits(0.0, 2.5))
        model.appendBodyToJoint(knee, pin.Inertia(1.5, np.array([0.0, 0.0, -0.2]), np.diag([0.02, 0.02, 0.004])),
                                pin.SE3.Identity())
        model.addBodyFrame(f"{side}_shin", knee, pin.SE3.Identity(), 0)
        ankle = model.addJoint(knee, pin.JointModelRX(), pin.SE3(_rot([0, 0.2, 0]), np.array([0.0, 0.0, -0.4])),
                               f"{side}_ankle", *limits(-0.8, 0.8))
        model.appendBodyToJoint(ankle, pin.Inertia(0.5, np.array([0.03, 0.0, -0.03]),
                                                   np.diag([0.002, 0.004, 0.004])), pin.SE3.Identity())
        foot = model.addBodyFrame(f"{side}_foot", ankle, pin.SE3.Identity(), 0)
        placement = pin.SE3(_rot([0.3, -0.2, 0.4]), np.array([0.04, 0.01, -0.06]))
        model.addFrame(pin.Frame(f"{side}_sole", ankle, foot, placement, pin.FrameType.OP_FRAME))
    return model


BIPED_SEGMENTS = [wbc.Segment("trunk", "trunk", (0, 0, -0.05), (0, 0, 0.2), 0.08)] + [
    wbc.Segment(f"{s}_{link}", f"{s}_{link}", (0, 0, -0.05), (0, 0, -0.35), 0.03)
    for s in SIDES for link in ("thigh", "shin")]
BIPED_SOLES = {s: {"frame": f"{s}_sole", "centre": [0.02, -0.01, 0.0], "size": [0.16, 0.07]} for s in SIDES}


def make_biped(**kwargs) -> wbc.Robot:
    args = {"unactuated": ["root_joint"], "soles": BIPED_SOLES,
            "neutral": {"root_joint": [0, 0, 0.9, 0, 0, 0, 1], "left_knee": 0.3, "right_knee": 0.3}}
    args.update(kwargs)
    return wbc.Robot(biped_model(), BIPED_SEGMENTS, name="biped", **args)


@pytest.fixture(scope="module")
def biped():
    return make_biped()


@pytest.fixture(params=["g1", "biped"])
def floating(request):
    return request.getfixturevalue(request.param)


@pytest.fixture(scope="module")
def sum_ctrl(g1):
    return humanoid_stack(g1, "sum")


@pytest.fixture(scope="module")
def qp_ctrl(g1):
    return humanoid_stack(g1, "qp")


# ------------------------------------------------------------------ independent references


def _symmetric_M(model, q) -> np.ndarray:
    M = pin.crba(model, model.createData(), q)
    return np.triu(M) + np.triu(M, 1).T


def with_points(model: pin.Model, fid: int, points) -> tuple[pin.Model, list[int]]:
    """A copy of the model with a frame at each point (in frame fid's coordinates), axes as fid's."""
    m2 = pin.Model(model)
    f = model.frames[fid]
    ids = [m2.addFrame(pin.Frame(f"wbc_test_point_{k}", f.parentJoint, fid,
                                 f.placement * pin.SE3(np.eye(3), np.asarray(p, dtype=float)), pin.FrameType.OP_FRAME))
           for k, p in enumerate(points)]
    return m2, ids


def reference_force(model, contact: Contact, q, lam) -> np.ndarray:
    """sum over corners of J_point^T f_corner, f_corner = sum_j lambda_j (n + mu/sqrt(2) d_j), d_j the
    diagonals +-t1 +- t2, with pinocchio's LOCAL_WORLD_ALIGNED Jacobian of a frame added at each corner."""
    m2, ids = with_points(model, contact.frame_id, contact.corners)
    d2 = m2.createData()
    pin.computeJointJacobians(m2, d2, q)
    pin.updateFramePlacements(m2, d2)
    R = d2.oMf[contact.frame_id].rotation
    n, t1, t2 = R[:, 2], R[:, 0], R[:, 1]
    mu = contact.mu / np.sqrt(2.0)
    edges = np.array([n + mu * (t1 + t2), n + mu * (t1 - t2), n + mu * (t2 - t1), n - mu * (t1 + t2)])
    out = np.zeros(model.nv)
    for k, i in enumerate(ids):
        f = lam[4 * k:4 * k + 4] @ edges
        out += pin.getFrameJacobian(m2, d2, i, pin.LOCAL_WORLD_ALIGNED)[:3].T @ f
    return out


def reference_basis(model, contact: Contact, q) -> np.ndarray:
    """(generators, nv) the independent A: reference_force of each unit lambda."""
    eye = np.eye(contact.generators)
    return np.array([reference_force(model, contact, q, e) for e in eye])


def reference_acceleration(model, contact: Contact, q, v, qdd=None) -> tuple[np.ndarray, np.ndarray]:
    """The contact point's (a sole's frame origin, a point contact's point) classical acceleration
    over the frame's angular acceleration (world axes) and its Jacobian rows, from pinocchio."""
    point = contact.centre if contact.kind == "point" else np.zeros(3)
    m2, (pid,) = with_points(model, contact.frame_id, [point])
    d2 = m2.createData()
    pin.forwardKinematics(m2, d2, q, v, np.zeros(model.nv) if qdd is None else qdd)
    pin.updateFramePlacements(m2, d2)
    a = pin.getFrameClassicalAcceleration(m2, d2, pid, pin.LOCAL_WORLD_ALIGNED)
    pin.computeJointJacobians(m2, d2, q)
    J = pin.getFrameJacobian(m2, d2, pid, pin.LOCAL_WORLD_ALIGNED)
    rows = contact.rows
    return np.r_[a.linear, a.angular][:rows], J[:rows]


def _state(robot, contacts, q, v):
    st = wbc.State(robot)
    for c in contacts:
        st.track(c.frame)
    st.update(q, v, 0.0)
    return st


def _contacts(robot, **kwargs):
    """A sole contact on the left sole and a point contact at a nonzero centre under the right foot."""
    right = robot.soles["right"].frame
    return [Contact(robot, "left", mu=0.6, **kwargs),
            Contact(robot, right, centre=[0.03, -0.02, -0.01], mu=0.9, name="point", **kwargs)]


# ------------------------------------------------------------------ 1. the force basis A


def test_force_basis_is_the_corners_jacobians_transposed(floating):
    """A^T lambda == sum_k J_k^T f_k for random q and lambda >= 0 (pinocchio's Jacobians of frames
    at the corners); the corners are the sole's (centre +- length/2 x +- width/2 y) or the point;
    the stored normal is the frame's z axis."""
    robot, model = floating, floating.model
    rng = np.random.default_rng(1)
    contacts = _contacts(robot)
    sole = robot.soles["left"]
    (length, width), centre = sole.size, np.array(sole.centre)
    corners = {tuple(np.round(centre + [x * length / 2, y * width / 2, 0.0], 12)) for x in (-1, 1) for y in (-1, 1)}
    assert {tuple(np.round(p, 12)) for p in contacts[0].corners} == corners and len(contacts[0].corners) == 4
    np.testing.assert_array_equal(contacts[1].corners, [[0.03, -0.02, -0.01]])
    st = _state(robot, contacts, robot.neutral(), np.zeros(robot.nv))
    for _ in range(3):
        q = robot.random_configuration(rng)
        st.update(q, rng.normal(size=robot.nv), 0.0)
        for c in contacts:
            A = c.update(st)
            assert A.shape == (c.generators, robot.nv) == ((16 if c.kind == "surface" else 4), robot.nv)
            lam = rng.uniform(0.0, 50.0, c.generators)
            ref = reference_force(model, c, q, lam)
            np.testing.assert_allclose(A.T @ lam, ref, atol=1e-10 * max(1.0, np.abs(ref).max()))
            data = model.createData()
            pin.framesForwardKinematics(model, data, q)
            np.testing.assert_allclose(c.normal, data.oMf[c.frame_id].rotation[:, 2], atol=1e-12)


def test_every_generator_is_inside_the_friction_cone_and_the_cop_inside_the_sole(g1):
    """Each generator's force, and so any lambda >= 0, is inside |f_t| <= mu f_n (n the frame's z);
    the centre of pressure of any lambda >= 0 is inside the sole rectangle and the resultant is the
    sum of the corners' forces."""
    rng = np.random.default_rng(2)
    c = Contact(g1, "left", mu=0.7)
    q = g1.random_configuration(rng)
    st = _state(g1, [c], q, np.zeros(g1.nv))
    c.update(st)
    fs = st.frame(c.frame_id)
    R, p = fs.R, fs.p
    ratios = []
    for k in range(c.generators):
        f, _ = c.resultant(st, np.eye(c.generators)[k])
        fn, ft = f @ R[:, 2], np.linalg.norm(f - (f @ R[:, 2]) * R[:, 2])
        assert fn > 0 and ft <= c.mu * fn * (1 + 1e-12)
        ratios.append(ft / fn)
    # every edge on the cone: the square pyramid inscribed in it (docstring)
    np.testing.assert_allclose(ratios, c.mu, rtol=1e-12)
    half = np.array(g1.soles["left"].size) / 2
    centre = np.array(g1.soles["left"].centre)
    for _ in range(50):
        lam = rng.exponential(size=c.generators) * (rng.uniform(size=c.generators) < 0.4)
        if lam.sum() == 0:
            continue
        f, cop = c.resultant(st, lam)
        fn = f @ R[:, 2]
        assert np.linalg.norm(f - fn * R[:, 2]) <= c.mu * fn * (1 + 1e-12)
        local = R.T @ (cop - p) - centre
        assert np.all(np.abs(local[:2]) <= half + 1e-12) and abs(local[2]) < 1e-12
        assert fn == pytest.approx(lam.sum(), rel=1e-12)  # n . (n + mu' d_j) = 1 per unit lambda


# ------------------------------------------------------------------ 2. the drift


@pytest.mark.parametrize("k_v", [0.0, 7.0])
def test_drift_is_pinocchios_classical_acceleration(floating, k_v):
    """drift == the frame's classical acceleration (linear at the contact point, angular) at
    qdd = 0 plus k_v J v, for a sole and a point contact with a nonzero centre; jacobian_rows are
    pinocchio's world-aligned Jacobian at the same point."""
    robot, model = floating, floating.model
    rng = np.random.default_rng(3)
    contacts = _contacts(robot, k_v=k_v)
    st = _state(robot, contacts, robot.neutral(), np.zeros(robot.nv))
    for _ in range(3):
        q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
        st.update(q, v, 0.0)
        for c in contacts:
            ref, J = reference_acceleration(model, c, q, v)
            np.testing.assert_allclose(c.jacobian_rows(st), J, atol=1e-12)
            d = c.drift(st).copy()
            assert d.shape == (c.rows,)
            np.testing.assert_allclose(d, ref + k_v * J @ v, atol=1e-10 * max(1.0, np.abs(ref).max()))


def test_drift_is_the_time_derivative_of_the_rows_velocity(floating):
    """With qdd = 0 (v constant, q moving along it): d/dt (J_c(q) v) by central differences over
    pinocchio's integrate equals the drift (k_v = 0)."""
    robot = floating
    rng = np.random.default_rng(4)
    contacts = _contacts(robot, k_v=0.0)
    st = _state(robot, contacts, robot.neutral(), np.zeros(robot.nv))
    h = 1e-6
    for _ in range(2):
        q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
        for c in contacts:
            st.update(robot.integrate(q, h * v), v, 0.0)
            plus = c.jacobian_rows(st) @ v
            st.update(robot.integrate(q, -h * v), v, 0.0)
            minus = c.jacobian_rows(st) @ v
            st.update(q, v, 0.0)
            d = c.drift(st)
            np.testing.assert_allclose(d, (plus - minus) / (2 * h), atol=1e-6 * max(1.0, np.abs(d).max()))


# ------------------------------------------------------------------ 3. the centre of mass


@pytest.mark.parametrize("rate", [np.inf, 4.0])
def test_center_of_mass_jacobian_torque_and_potential(floating, rate):
    """J_c == finite differences of pinocchio's centerOfMass; c and c_dot are pinocchio's; on a
    free base J_c M^-1 J_c^T == I/m; tau == J_c^T (K e - D c_dot), D = min(2 zeta sqrt(K m),
    rate m); potential 1/2 K e^2."""
    robot, model = floating, floating.model
    rng = np.random.default_rng(5)
    K, zeta = np.array([300.0, 200.0, 100.0]), 0.8
    target = np.array([0.05, -0.02, 0.6])
    com = CenterOfMass(robot, target=target, stiffness=K, damping_ratio=zeta)
    st = wbc.State(robot)
    st.max_damping_rate = rate
    m = pin.computeTotalMass(model)
    h = 1e-6
    for _ in range(3):
        q, v = robot.random_configuration(rng), rng.normal(size=robot.nv)
        st.update(q, v, 0.0)
        out = np.zeros(robot.nv)
        U = com.compute(st, out)
        J = com.jacobian(st)[0].copy()
        fd = np.zeros((3, robot.nv))
        for i in range(robot.nv):
            e = np.zeros(robot.nv)
            e[i] = h
            fd[:, i] = (pin.centerOfMass(model, model.createData(), robot.integrate(q, e))
                        - pin.centerOfMass(model, model.createData(), robot.integrate(q, -e))) / (2 * h)
        np.testing.assert_allclose(J, fd, atol=1e-7)
        data = model.createData()
        c = pin.centerOfMass(model, data, q, v)
        np.testing.assert_allclose(com.c, c, atol=1e-12)
        np.testing.assert_allclose(com.c_dot, data.vcom[0], atol=1e-10)
        np.testing.assert_allclose(J @ np.linalg.solve(_symmetric_M(model, q), J.T), np.eye(3) / m, atol=1e-9)
        e = target - c
        D = np.minimum(2 * zeta * np.sqrt(K * m), rate * m)
        np.testing.assert_allclose(out, fd.T @ (K * e - D * data.vcom[0]), atol=1e-5 * max(1.0, np.abs(out).max()))
        assert U == pytest.approx(0.5 * K @ (e * e), rel=1e-12)


def test_center_of_mass_default_target_is_the_neutral_com(g1):
    com = CenterOfMass(g1)
    ref = pin.centerOfMass(g1.model, g1.model.createData(), g1.full(g1.neutral()))
    np.testing.assert_allclose(com.target, ref, atol=1e-12)


# ------------------------------------------------------------------ 4. support polygon and margin

_coord = hst.floats(-1.0, 1.0, allow_nan=False).map(lambda x: round(x, 3))
_points = hst.lists(hst.tuples(_coord, _coord), min_size=3, max_size=12)


def _segment_distance(p, a, b) -> float:
    ab = b - a
    t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def _inside(poly, p) -> bool:
    """Brute force: p is left of (or on) every edge of the counter-clockwise polygon."""
    a, b = poly, np.roll(poly, -1, axis=0)
    cross = (b[:, 0] - a[:, 0]) * (p[1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (p[0] - a[:, 0])
    return bool(np.all(cross >= 0))


@settings(max_examples=60, deadline=None)
@given(points=_points)
def test_support_polygon_is_the_convex_hull(points):
    pts = np.array(points, dtype=float)
    try:
        hull = ConvexHull(pts)
    except QhullError:  # degenerate (collinear or repeated points): a segment or a point, no margin
        poly = support_polygon(pts)
        assert len(poly) <= 2 and margin(poly, pts[0]) == -np.inf
        return
    if hull.volume < 1e-9:
        return
    poly = support_polygon(pts)
    ref = {tuple(np.round(pts[i], 9)) for i in hull.vertices}
    assert {tuple(np.round(p, 9)) for p in poly} == ref
    assert _area(poly) == pytest.approx(hull.volume, rel=1e-9)  # counter-clockwise: positive area
    # convex: every turn is to the left
    a, b, c = poly, np.roll(poly, -1, axis=0), np.roll(poly, -2, axis=0)
    assert np.all((b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0]) > 0)


def _area(poly) -> float:
    x, y = np.asarray(poly, dtype=float).T
    return 0.5 * float(x @ np.roll(y, -1) - y @ np.roll(x, -1))


@settings(max_examples=80, deadline=None)
@given(points=_points, probe=hst.tuples(hst.floats(-1.5, 1.5), hst.floats(-1.5, 1.5)))
def test_margin_is_the_distance_to_the_nearest_edge(points, probe):
    """Inside: margin == the distance to the boundary (brute force over the edges); outside:
    margin < 0 and |margin| <= the distance to the polygon."""
    poly = support_polygon(np.array(points, dtype=float))
    if len(poly) < 3 or _area(poly) < 1e-6:
        return
    p = np.array(probe)
    dist = min(_segment_distance(p, a, b) for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True))
    m = margin(poly, p)
    if _inside(poly, p):
        assert m == pytest.approx(dist, abs=1e-9)
    else:
        assert m < 0 and -m <= dist + 1e-9


# ------------------------------------------------------------------ 5. the sum mode's distribution


def _standing(robot, **kwargs):
    """A State at the standing neutral (at rest), the two sole contacts updated on it, and a Balance."""
    contacts = [Contact(robot, s, mu=0.8, name=f"contact_{s}", **kwargs.get(s, {})) for s in SIDES]
    st = _state(robot, contacts, robot.neutral(), np.zeros(robot.nv))
    for c in contacts:
        c.update(st)
    return st, contacts, Balance(robot, contacts)


def test_balance_reproduces_the_tasks_generalised_force(g1):
    """Gravity alone at the standing neutral: expand_torque(tau_a) + A^T lambda == tau_d on every
    coordinate (A independent, from pinocchio), lambda >= 0, the feet carry the weight; the
    optimum equals DAQP's (qpsolvers) and scipy's NNLS of the same least squares."""
    st, contacts, bal = _standing(g1)
    tau_d = pin.computeGeneralizedGravity(g1.model, g1.model.createData(), g1.neutral())
    tau_a, fallback = bal.distribute(st, tau_d, 0.0)
    assert fallback is None and tau_a.shape == (g1.na,)
    lam = bal.lam.copy()
    assert lam.min() >= -1e-9
    A = np.vstack([reference_basis(g1.model, c, g1.neutral()) for c in contacts])
    u = g1.expand_torque(tau_a) + A.T @ lam
    np.testing.assert_allclose(u, tau_d, atol=1e-3 * np.abs(tau_d).max())
    np.testing.assert_allclose(u[:6], tau_d[:6], atol=1e-5 * np.abs(tau_d).max())
    assert bal.residual == pytest.approx(np.linalg.norm(A[:, :6].T @ lam - tau_d[:6]), abs=1e-9)
    total = sum(c.resultant(st, lam[sl])[0] for c, sl in zip(contacts, bal.spans, strict=True))
    m = pin.computeTotalMass(g1.model)
    np.testing.assert_allclose(total, [0.0, 0.0, m * GRAVITY], atol=1e-5 * m * GRAVITY)
    # the same problem, solved elsewhere: min 1/2 |S T (A_b^T lam - tau_b)|^2 + eps/2 |lam|^2, lam >= 0,
    # l <= sum per contact <= u, with T the base wrench to the force and the moment about the centre
    # of mass (pinocchio's, in the base frame) and S = diag(1, 1, 1, sqrt(MOMENT_WEIGHT) x 3)
    from wbc.control.balance import MOMENT_WEIGHT, REGULARISER

    data = g1.model.createData()
    com = pin.centerOfMass(g1.model, data, g1.neutral())
    base = data.oMi[1]
    rc = base.rotation.T @ (com - base.translation)
    T = np.eye(6)
    T[3:, :3] = -pin.skew(rc)
    ST = np.diag([1.0, 1.0, 1.0, *[np.sqrt(MOMENT_WEIGHT)] * 3]) @ T
    Ab, tb = A[:, :6], tau_d[:6]
    W = ST.T @ ST
    G = np.r_[bal.C, -bal.C]
    h = np.r_[bal.u, -bal.l]
    keep = np.isfinite(h)
    x = qpsolvers.solve_qp(Ab @ W @ Ab.T + REGULARISER * np.eye(bal.n), -Ab @ W @ tb, G[keep], h[keep],
                           lb=np.zeros(bal.n), solver="daqp")
    np.testing.assert_allclose(lam, x, atol=1e-6 * np.abs(x).max())
    # the normal-force bounds (5 N per contact here: f_min 0) are inactive: NNLS of the stacked system
    xn, _ = nnls(np.r_[(ST @ Ab.T), np.sqrt(REGULARISER) * np.eye(bal.n)], np.r_[ST @ tb, np.zeros(bal.n)])
    np.testing.assert_allclose(lam, xn, atol=1e-6 * np.abs(x).max())


def test_balance_keeps_the_normal_force_bounds(g1):
    """Each contact's total normal force stays within [w f_min, w f_max] when the bounds bind."""
    st, contacts, bal = _standing(g1, left={"f_max": 120.0}, right={"f_min": 250.0})
    tau_d = st.g.copy()
    tau_a, fallback = bal.distribute(st, tau_d, 0.0)
    assert fallback is None
    sums = [bal.lam[sl].sum() for sl in bal.spans]
    assert sums[0] <= 120.0 + 1e-6 and sums[1] >= 250.0 - 1e-6
    assert bal.lam.min() >= -1e-9
    assert bal.residual > 1.0  # the weight's moment no longer balances: reported
    np.testing.assert_allclose(g1.expand_torque(tau_a)[6:] + bal.force()[6:], tau_d[6:], atol=1e-9)


def test_a_released_contact_carries_no_force_and_its_weight_is_c1(g1):
    st, contacts, bal = _standing(g1, left={"ramp": 0.1, "f_max": 400.0})
    left = contacts[0]
    tau_d = st.g.copy()
    left.release(0.2)
    ts = np.linspace(0.15, 0.35, 2001)
    w = np.array([left.weight(t) for t in ts])
    assert w[0] == 1.0 and w[-1] == 0.0 and np.all(np.diff(w) <= 0)
    np.testing.assert_allclose(w, 1.0 - np.array([smoothstep.py_func((t - 0.2) / 0.1) for t in ts]), atol=1e-15)
    dw = np.diff(w) / np.diff(ts)
    assert np.max(np.abs(np.diff(dw))) < 0.02 * np.max(np.abs(dw))  # no jump in w' (C1): steps of O(dt)
    assert abs(dw[0]) < 1e-12 and abs(dw[-1]) < 1e-12
    for t in (0.25, 0.29):  # during the ramp the left foot's load is bounded by w f_max
        bal.distribute(st, tau_d, t)
        assert bal.lam[bal.spans[0]].sum() <= left.weight(t) * 400.0 + 1e-6
    tau_a, fallback = bal.distribute(st, tau_d, 0.31)
    assert fallback is None
    np.testing.assert_allclose(bal.lam[bal.spans[0]], 0.0, atol=1e-9)
    assert bal.lam[bal.spans[1]].sum() > 0.9 * pin.computeTotalMass(g1.model) * GRAVITY
    # switched back on half way through a ramp: the weight continues from where it stands
    left.activate(0.4)
    assert left.weight(0.4) == 0.0 and left.weight(0.45) == pytest.approx(0.5) and left.weight(0.6) == 1.0
    left.release(0.65)
    left.activate(0.7)
    assert left.weight(0.7) == pytest.approx(0.5)


def test_a_released_contact_unloads_continuously_with_the_default_f_max(g1):
    """contact.py: while a contact switches its normal force is bounded by w f_ramp (the robot's
    weight without an f_max), so that a lifted foot's force goes to zero continuously, at most at
    the ramp's steepest rate 1.5 f_ramp / ramp (smoothstep's largest slope is 1.5)."""
    st, contacts, bal = _standing(g1)  # f_max inf, ramp 0.1 s
    c = contacts[0]
    assert c.f_ramp == pytest.approx(pin.computeTotalMass(g1.model) * 9.81, rel=1e-3)
    c.release(0.0)
    dt = 1e-3
    loads = []
    for t in np.arange(0.0, 0.12, dt):
        bal.distribute(st, st.g, t)
        loads.append(bal.lam[bal.spans[0]].sum())
    assert loads[0] > 100.0 and loads[-1] == 0.0
    assert np.max(np.abs(np.diff(loads))) <= 1.5 * c.f_ramp * dt / c.ramp * (1 + 1e-6)


# ------------------------------------------------------------------ 6. the QP mode's rows


def _perturbed(robot, seed, speed=0.2):
    rng = np.random.default_rng(seed)
    dq = np.r_[rng.normal(0, 0.02, 6), rng.normal(0, 0.05, robot.na)]
    return robot.integrate(robot.neutral(), dq), rng.normal(0, speed, robot.nv)


def _independent_optimum(qp, M, A, tau0):
    """DAQP's (qpsolvers) optimum of the torque QP posed directly over x = (tau, slacks, lambda):
    1/2 (u - tau0)^T M^-1 (u - tau0) + sum w_j/2 x_j^2 with u = tau + A^T lambda, the rows over
    (qdd, slacks) qp.G, qp.lq, qp.uq with qdd = M^-1 (u - h_eff), the box qp.lb, qp.ub; M from
    pinocchio, A from reference_basis: none of the least-distance form the solver got."""
    nv, n = qp.nv, qp.G.shape[1]
    F = qp.forces
    P = np.eye(n)
    P[:nv, F] = A.T  # u = P[:nv] x
    Minv = np.linalg.inv(M)
    W = np.zeros((n, n))
    W[:nv, :nv] = Minv
    W[range(nv, n), range(nv, n)] = qp._layout.weights
    H = P.T @ W @ P
    g = -P[:nv].T @ Minv @ tau0
    C = qp.G.copy()
    C[:, :nv] = 0.0
    C += qp.G[:, :nv] @ Minv @ P[:nv]
    shift = qp.G[:, :nv] @ Minv @ qp._h_eff
    l, u = qp.lq + shift, qp.uq + shift
    eq = np.isfinite(l) & (l == u)
    up, lo = ~eq & np.isfinite(u), ~eq & np.isfinite(l)
    return qpsolvers.solve_qp(H, g, np.r_[C[up], -C[lo]], np.r_[u[up], -l[lo]], C[eq], l[eq], qp.lb, qp.ub,
                              solver="daqp"), (H, g)


@pytest.mark.parametrize("seed", [0, 1])
def test_qp_solution_meets_the_contact_dynamics(g1, qp_ctrl, seed):
    """From a perturbed, moving state: x = (tau, ..., lambda) has tau_b = 0 (no drive on the base, so
    u = tau + A^T lambda has u_b = A_b^T lambda; A from pinocchio), the soles held (pinocchio's
    classical acceleration of each sole at qdd = M^-1 (u - h) is -k_v J v), lambda >= 0, the
    drives' torques tau_a are the returned torques and within the limits, and x is DAQP's optimum
    of the QP posed directly over x (_independent_optimum)."""
    ctrl = qp_ctrl
    ctrl.reset()
    q, v = _perturbed(g1, seed)
    tau = ctrl.compute(q, v, 0.0)
    qp, d = ctrl.qp, ctrl.diagnostics
    assert tau.shape == (g1.na,) and qp.solved and d.fallback is None, d.qp.status
    x = qp.x.copy()
    nv, act = g1.nv, g1.actuated_v
    tau_x, lam = x[:nv], x[qp.forces]
    np.testing.assert_array_equal(d.contact_forces, lam)
    assert lam.size == 32 and lam.min() >= -1e-9
    A = np.vstack([reference_basis(g1.model, c, q) for c in ctrl.contacts])
    np.testing.assert_array_equal(tau_x[:6], 0.0)
    u = tau_x + A.T @ lam
    M = _symmetric_M(g1.model, q)
    h = pin.nonLinearEffects(g1.model, g1.model.createData(), q, v)
    qdd = np.linalg.solve(M, u - h)
    for c in ctrl.contacts:
        acc, J = reference_acceleration(g1.model, c, q, v, qdd)
        np.testing.assert_allclose(acc + c.k_v * J @ v, 0.0, atol=1e-6)
    tau_a = u[act] - A[:, act].T @ lam
    np.testing.assert_allclose(tau, tau_a, atol=1e-6)
    np.testing.assert_array_equal(tau, tau_x[act])
    assert np.all(np.abs(tau_a) <= g1.torque_limit[act] * (1 + 1e-9))
    xi, (H, g) = _independent_optimum(qp, M, A, d.torques.sum(axis=0))
    assert xi is not None
    scale = max(1.0, np.abs(x).max())
    np.testing.assert_allclose(x, xi, atol=1e-5 * scale)
    assert 0.5 * x @ H @ x + g @ x == pytest.approx(0.5 * xi @ H @ xi + g @ xi, rel=1e-7)


def test_the_least_distance_form_is_the_torque_qp_in_other_coordinates(g1, qp_ctrl):
    """The solver's QP (H = I, wbc.qp.assembly.least_distance) at random z against the torque QP at
    x = from_least(z), with M and A from pinocchio: the cost differs by a constant, each active row
    over (qdd, slacks) has the same margin to its bounds (qdd = M^-1 (tau + A^T lambda - h_eff)),
    the rows after them are the torques tau, and the box holds the slacks and forces alike."""
    from wbc.qp.assembly import from_least

    ctrl = qp_ctrl
    ctrl.reset()
    q, v = _perturbed(g1, 5)
    ctrl.compute(q, v, 0.0)
    qp, nv = ctrl.qp, g1.nv
    H, g, C, l, u, zlb, zub = qp.problem
    np.testing.assert_array_equal(H, np.eye(H.shape[0]))
    M = _symmetric_M(g1.model, q)
    A = np.vstack([reference_basis(g1.model, c, q) for c in ctrl.contacts])
    F, m0 = qp.forces, qp.G.shape[0]
    w = qp._layout.weights
    tau0 = ctrl.diagnostics.torques.sum(axis=0)
    rng = np.random.default_rng(0)
    costs = []
    active = np.isfinite(qp.lq) | np.isfinite(qp.uq)
    for _ in range(3):
        z = rng.normal(0.0, 3.0, H.shape[0])
        x = np.empty_like(z)
        from_least(z, ctrl.state.L, A, F.start, qp._scale, x)
        uf = x[:nv] + A.T @ x[F]
        costs.append((0.5 * z @ z + g @ z) - (0.5 * (uf - tau0) @ np.linalg.solve(M, uf - tau0)
                                              + 0.5 * w @ x[nv:] ** 2))
        qdd = np.linalg.solve(M, uf - qp._h_eff)
        rows = qp.G[:, :nv] @ qdd + qp.G[:, nv:] @ x[nv:]
        Cz = C @ z
        lo = np.isfinite(qp.lq) & active
        np.testing.assert_allclose((Cz[:m0] - l[:m0])[lo], (rows - qp.lq)[lo], rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(Cz[m0:], x[:nv], rtol=1e-9, atol=1e-8)
        np.testing.assert_allclose(l[m0:], qp.lb[:nv])
        np.testing.assert_allclose(u[m0:], qp.ub[:nv])
        np.testing.assert_allclose(zlb[nv:] * qp._scale, qp.lb[nv:])
        np.testing.assert_allclose(zub[nv:] * qp._scale, qp.ub[nv:])
    assert np.ptp(costs) < 1e-7 * max(1.0, abs(costs[0]))


def test_priority_levels_on_a_floating_base_are_strict(g1):
    """Levels in qp mode on the standing G1 (safety: the skeleton's and the limits' rows; then the
    contacts, the centre of mass and the trunk; then the hands; then the posture): moving the posture's target
    changes neither higher level's task accelerations (J qdd with qdd = M^-1 (tau + A^T lambda - h),
    M, h and A from pinocchio) beyond 1e-6, moving the right hand's target changes the first
    level's not at all and its own by more than 1e-2; each solve keeps the feet held."""
    q, v = _perturbed(g1, 7, speed=0.1)

    def hierarchy():
        tasks = humanoid_stack(g1, "qp").tasks
        by = {t.name: t for t in tasks}
        levels = [[by["gravity"], by["skeleton"], by["joint_limits"]],  # the safety level: the QP's rows
                  [by[n] for n in ("contact_left", "contact_right", "com", "trunk")],
                  [by["tcp_left"], by["tcp_right"]], [by["posture"]]]
        ctrl = wbc.Controller(g1, tasks, mode="qp", levels=levels, qp_solver="daqp")
        return ctrl, by

    (c0, b0), (c1, b1), (c2, b2) = hierarchy(), hierarchy(), hierarchy()
    b1["posture"].q_ref = b1["posture"].q_ref + 0.1
    R, p = b2["tcp_right"].target_at(0.0)
    b2["tcp_right"].set_target(pin.SE3(R, p + [0.05, 0.0, 0.05]))
    M = _symmetric_M(g1.model, q)
    h = pin.nonLinearEffects(g1.model, g1.model.createData(), q, v)
    acc = []
    for ctrl in (c0, c1, c2):
        ctrl.compute(q, v, 0.0)
        assert ctrl.qp.solved and ctrl.diagnostics.fallback is None, ctrl.diagnostics.qp.status
        x = ctrl.qp.x
        A = np.vstack([reference_basis(g1.model, c, q) for c in ctrl.contacts])
        qdd = np.linalg.solve(M, x[:g1.nv] + A.T @ x[ctrl.qp.forces] - h)
        for c in ctrl.contacts:
            a, J = reference_acceleration(g1.model, c, q, v, qdd)
            np.testing.assert_allclose(a + c.k_v * J @ v, 0.0, atol=1e-6)
        st = ctrl.state
        acc.append({n: b0[n].jacobian(st)[0] @ qdd for n in ("com", "trunk", "tcp_left", "tcp_right")})
    for n in ("com", "trunk", "tcp_left", "tcp_right"):
        np.testing.assert_allclose(acc[1][n], acc[0][n], atol=1e-6)
    for n in ("com", "trunk"):
        np.testing.assert_allclose(acc[2][n], acc[0][n], atol=1e-6)
    assert np.abs(acc[2]["tcp_right"] - acc[0]["tcp_right"]).max() > 1e-2


def test_qp_released_contact_gets_no_force_and_no_rows(g1, qp_ctrl):
    ctrl = qp_ctrl
    left = ctrl.contacts[0]
    ctrl.reset()
    try:
        left.release(-1.0)
        q, v = _perturbed(g1, 3)
        ctrl.compute(q, v, 0.0)
        qp = ctrl.qp
        assert qp.solved
        lam = qp.x[qp.forces]
        np.testing.assert_allclose(lam[:16], 0.0, atol=1e-9)
        assert lam[16:].sum() > 0
        A = reference_basis(g1.model, ctrl.contacts[1], q)
        np.testing.assert_array_equal(qp.x[:6], 0.0)
        u = qp.x[:g1.nv] + A.T @ lam[16:]
        h = pin.nonLinearEffects(g1.model, g1.model.createData(), q, v)
        qdd = np.linalg.solve(_symmetric_M(g1.model, q), u - h)
        acc, J = reference_acceleration(g1.model, ctrl.contacts[1], q, v, qdd)
        np.testing.assert_allclose(acc + ctrl.contacts[1].k_v * J @ v, 0.0, atol=1e-6)
    finally:
        left.activate(-10.0)
        ctrl.reset()
    assert left.weight(0.0) == 1.0


# ------------------------------------------------------------------ 7. the controller's contract


def test_sum_mode_returns_the_drives_torques(g1, sum_ctrl):
    """compute returns (na,) torques; with the contact forces they give the tasks' summed force
    (exactly on the drives, to the base residual on the base); the diagnostics hold the forces.
    In a perturbed posture at rest, and the base residual small at the neutral posture."""
    ctrl = sum_ctrl
    ctrl.reset()
    assert ctrl.floating and [c.name for c in ctrl.contacts] == ["contact_left", "contact_right"]
    q, v = _perturbed(g1, 7, speed=0.0)
    tau = ctrl.compute(q, v, 0.0)
    d = ctrl.diagnostics
    assert tau.shape == (g1.na,) and d.fallback is None and not d.clipped
    tau_d = d.torques.sum(axis=0)
    lam = d.contact_forces
    np.testing.assert_array_equal(lam, ctrl.balance.lam)
    A = np.vstack([reference_basis(g1.model, c, q) for c in ctrl.contacts])
    u = g1.expand_torque(tau) + A.T @ lam
    np.testing.assert_allclose(u[6:], tau_d[6:], atol=1e-9)
    assert np.linalg.norm(u[:6] - tau_d[:6]) == pytest.approx(d.base_residual, abs=1e-6)
    ctrl.reset()
    tau = ctrl.compute(g1.neutral(), np.zeros(g1.nv), 0.0)
    d = ctrl.diagnostics
    tau_d = d.torques.sum(axis=0)
    u = g1.expand_torque(tau) + ctrl.balance.force()
    assert d.base_residual < 1e-4 * np.abs(tau_d[:6]).max()
    np.testing.assert_allclose(u, tau_d, atol=1e-4 * np.abs(tau_d).max())


def test_skeleton_damping_is_internal(g1, sum_ctrl):
    """The robot's own pairs push its bodies apart: equal and opposite forces along the pair's
    normal, whose base wrench is zero whatever the velocity; a rigid motion of the whole robot
    (the base's velocity only) changes no clearance and is not damped."""
    sk = next(t for t in sum_ctrl.tasks if t.name == "skeleton")
    st = wbc.State(g1, pairs=sum_ctrl.pair_config)
    st.max_damping_rate, st.max_stiffness_rate = sum_ctrl.loop_rates
    rng = np.random.default_rng(11)
    q = _perturbed(g1, 11, speed=0.0)[0]
    st.update(q, np.zeros(g1.nv), 0.0)
    assert st.pairs.clearance.min() < sk.d_start  # pairs are active
    rest = np.zeros(g1.nv)
    sk.compute(st, rest)
    for v in (np.r_[0.1, -0.05, 0.02, 0.1, -0.2, 0.3, np.zeros(g1.na)], rng.normal(0, 0.3, g1.nv)):
        st.update(q, v, 0.0)
        out = np.zeros(g1.nv)
        sk.compute(st, out)
        np.testing.assert_allclose(out[:6], 0.0, atol=1e-9 * max(1.0, np.abs(out).max()))
    st.update(q, np.r_[0.1, -0.05, 0.02, 0.1, -0.2, 0.3, np.zeros(g1.na)], 0.0)
    sk.compute(st, out)
    np.testing.assert_allclose(out, rest, atol=1e-9 * max(1.0, np.abs(rest).max()))


def test_robot_actuation(g1, biped):
    assert "root_joint" not in g1.actuated and g1.unactuated == ["root_joint"]
    assert g1.actuated == [j for j in g1.joint_names if j != "root_joint"]
    np.testing.assert_array_equal(g1.actuated_v, np.arange(6, g1.nv))
    assert g1.na == g1.nv - 6 and g1.actuated_mask.sum() == g1.na and not g1.actuated_mask[:6].any()
    tau = np.arange(1.0, biped.na + 1)
    np.testing.assert_array_equal(biped.expand_torque(tau), np.r_[np.zeros(6), tau])
    assert biped.soles["left"].frame == "left_sole" and biped.soles["left"].size == (0.16, 0.07)


def test_a_small_biped_controller(biped):
    """The library's tasks on the synthetic biped: (na,) torques; the feet carry its weight."""
    contacts = [Contact(biped, s, mu=0.8, name=f"contact_{s}") for s in SIDES]
    ctrl = wbc.Controller(biped, [GravityCompensation(biped), *contacts, CenterOfMass(biped)])
    tau = ctrl.compute(biped.neutral(), np.zeros(biped.nv), 0.0)
    assert tau.shape == (biped.na,) == (6,)
    d = ctrl.diagnostics
    lam = d.contact_forces
    assert lam.shape == (32,) and lam.min() >= -1e-9
    # the base at the identity: the base's linear force is the contacts' total force, world axes
    total = sum(c.resultant(ctrl.state, lam[sl])[0] for c, sl in zip(contacts, ctrl.balance.spans, strict=True))
    tau_d = d.torques.sum(axis=0)
    np.testing.assert_allclose(total, ctrl.balance.force()[:3], atol=1e-9)
    assert np.linalg.norm(total - tau_d[:3]) <= d.base_residual + 1e-9
    assert tau_d[2] == pytest.approx(pin.computeTotalMass(biped.model) * GRAVITY, rel=1e-9)


def test_contacts_need_a_floating_base():
    robot = wbc.robots.load("g1")  # a fixed base: every joint has a drive
    assert robot.na == robot.nv
    with pytest.raises(ValueError, match="contact tasks .*contact_left_ankle_roll_link.*unactuated"):
        wbc.Controller(robot, [GravityCompensation(robot), Contact(robot, "left_ankle_roll_link", size=(0.1, 0.05))])


@pytest.mark.parametrize("kwargs, match", [
    ({"unactuated": ["nope"]}, r"unactuated: \['nope'\] are not independent joints"),
    ({"unactuated": "root_joint"}, "unactuated must be a list of joint names"),
    ({"unactuated": [1]}, "unactuated must be a list of joint names"),
    ({"unactuated": ["root_joint", "left_hip", "left_knee", "left_ankle", "right_hip", "right_knee", "right_ankle"]},
     "unactuated: every joint is listed"),
    ({"soles": ["left"]}, "soles must be a mapping"),
    ({"soles": {"left": {"frame": "left_sole", "centre": [0, 0, 0]}}}, r"soles\['left'\] must be a mapping"),
    ({"soles": {"left": {"frame": "nowhere", "centre": [0, 0, 0], "size": [0.1, 0.1]}}},
     r"soles\['left'\]: frame must be a frame of the model"),
    ({"soles": {"left": {"frame": "left_sole", "centre": [0, 0], "size": [0.1, 0.1]}}},
     r"soles\['left'\]: centre must be three finite numbers"),
    ({"soles": {"left": {"frame": "left_sole", "centre": [0, 0, np.nan], "size": [0.1, 0.1]}}},
     r"soles\['left'\]: centre must be three finite numbers"),
    ({"soles": {"left": {"frame": "left_sole", "centre": [0, 0, 0], "size": [0.1, -0.1]}}},
     r"soles\['left'\]: size must be two numbers > 0"),
    pytest.param({"soles": {"left": {"frame": "left_sole", "centre": [0, 0, 0], "size": "big"}}},
                 r"soles\['left'\]: size must be two numbers > 0"),
])
def test_bad_actuation_and_soles_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_biped(**kwargs)


# ------------------------------------------------------------------ 8. standing in MuJoCo


@pytest.mark.parametrize("mode", ["sum", "qp"])
def test_standing_in_mujoco(g1, sum_ctrl, qp_ctrl, mode):
    """0.6 s standing: no fall, the soles do not slip (< 2 mm), MuJoCo's floor forces inside the
    friction cones after settling and carrying the weight, the controller's centres of pressure
    inside the soles."""
    ctrl = sum_ctrl if mode == "sum" else qp_ctrl
    rec = run_standing(ctrl, 0.6)
    worst = rec.worst()
    assert rec.height.min() > 0.95 and not rec.fell
    assert worst["slip"] < 2e-3 and worst["cone"] < 1.0
    assert worst["cop_margin"] > -1e-9 and worst["com_margin"] > 0.0
    assert rec.fallbacks == 0
    weight = pin.computeTotalMass(g1.model) * GRAVITY
    settled = rec.forces[rec.settled].sum(axis=1)  # (N, 3) the floor's total force
    assert np.mean(settled[:, 2]) == pytest.approx(weight, rel=0.03)
    assert np.max(np.abs(settled[:, :2])) < 0.1 * weight


def test_standing_is_passive(g1, sum_ctrl):
    """Sum mode, no disturbance, from a settled stand with the joints' velocities kicked: the
    storage T + the tasks' potentials (diagnostics.V) does not grow."""
    ctrl = sum_ctrl
    sim = wbc.Simulator(g1, ctrl, engine="mujoco", floor=Floor(0.0, 0.8))
    log = sim.run(0.5, record=("q", "v"))
    q0, v0 = log.q[-1].copy(), log.v[-1].copy()
    v0[6:] += np.random.default_rng(8).normal(0.0, 0.2, g1.na)
    log = sim.run(0.5, q0=q0, v0=v0, record=("energy",))
    V = log.V
    rise = V - np.minimum.accumulate(V)  # above its lowest so far (J)
    assert log.T[0] > 0.05  # the kick is felt
    assert V.max() <= V[0] + 2e-3
    assert rise.max() < 0.05  # the kicked feet's impact on the floor, in the first ticks
    assert rise[log.t >= 0.02].max() < 0.01
    assert V[0] - V[-1] > 0.5 * log.T[0]  # the kick's energy is dissipated


@pytest.mark.parametrize("weight", [1.0, 0.4])
def test_contact_damping_is_the_contact_inertia_times_its_velocity(g1, weight):
    """Contact.compute = -w k_v J^T (J M^-1 J^T)^-1 J v, with M from pinocchio's crba and J the
    contact's rows (pinocchio's frame Jacobian; a point's shifted), k_v capped at the State's
    damping rate; zero for a released contact; power -v^T tau >= 0 (it dissipates)."""
    rng = np.random.default_rng(3)
    contacts = _contacts(g1, k_v=25.0, ramp=1.0)
    q, v = g1.random_configuration(rng), rng.normal(0, 0.3, g1.nv)
    st = _state(g1, contacts, q, v)
    M = pin.crba(g1.model, g1.model.createData(), g1.full(q))
    M = np.triu(M) + np.triu(M, 1).T
    for c in contacts:
        if weight < 1.0:
            c.release(-0.5)  # half way down its 1 s ramp at t = 0: weight 0.5
        w = c.weight(0.0)
        assert w == pytest.approx(weight if weight == 1.0 else 0.5)
        J = c.jacobian_rows(st).copy()
        out = np.zeros(g1.nv)
        c.compute(st, out)
        k = min(25.0, st.max_damping_rate)
        expected = -w * k * J.T @ np.linalg.solve(J @ np.linalg.solve(M, J.T), J @ v)
        np.testing.assert_allclose(out, expected, rtol=1e-8, atol=1e-9 * np.abs(expected).max())
        assert -(v @ out) >= 0.0
    contacts[0].release(-10.0)
    out = np.ones(g1.nv)
    contacts[0].compute(st, out)
    assert not out.any()
