"""A legged robot's standing posture and its feet's soles (``wbc skeleton URDF --base free``).

From the model on its free base at the URDF's zero posture (base at the origin, every joint at 0)
and its legs (:func:`wbc.model.generate.leg_chains`):

1. the feet (:func:`feet`): a leg's foot is the body its last joint moves; its sole frame is that
   body's link frame when the frame's z axis points up at the zero posture, else the first frame on
   the body whose z axis does, one named like a sole first (iCub's l_foot has z down, its l_sole up);
   a foot without such a frame is an error;
2. its sole (:func:`sole_points`, :func:`sole_rectangle`): the foot's collision shapes (visual ones
   when it has none) in the sole frame, each by its lowest points (a sphere's and a capsule's
   exactly, a mesh's vertices, a box's corners, the circumscribing polyhedron of another
   primitive); the points within SOLE_BAND of the lowest give the rectangle's x and y extent, the
   lowest its height; rounded outwards to DIGITS decimals (0.1 mm), at least MIN_SOLE a side (a
   point foot's sole is a MIN_SOLE square around it);
3. the posture (:func:`stand`): the hips lowered by ``crouch`` of the leg length (the height of the
   leg's first joint over its sole at zero), each sole frame otherwise kept at its zero placement
   relative to the base (same x and y, same orientation, its z axis made exactly vertical where
   the URDF's is within LEVEL of it, the soles in one plane) but for ``stance``: each foot moved
   that far (m) outwards along the world y axis, away from the base's sagittal plane (the sign of
   the sole frame's y at zero; a foot at y = 0 stays), to stand the legs apart; found by damped
   Gauss-Newton on pinocchio's frame Jacobians and the log6 error of each foot's placement, from
   the zero posture with each knee (the leg's lateral joint farthest from both its ends) bent by
   KNEE_SEED towards the side its limits allow more of. A leg of fewer than 6 joints cannot keep its foot flat in a
   crouch: a robot with one (Solo's and ANYmal's point feet on legs of 3 joints) stands at its
   zero leg posture, straight (no crouch, no stance);
4. the base: orientation identity, over the origin, at the height that puts the lowest corner of
   the soles at z = 0.

:func:`balance` gives the centre of mass (pinocchio's) against the support polygon, the convex hull
of the soles' rectangles.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from wbc.checks import check_model, scalar
from wbc.model.fit import shape_points
from wbc.model.robot import Sole
from wbc.model.spec import DIGITS

SOLE_BAND = 0.005  #: m: a foot's collision points this close to its lowest one are on the sole
MIN_SOLE = 0.001  #: m: the smallest side of a sole rectangle (a point foot's)
CROUCH = 0.05  #: the fraction of the leg length the hips are lowered by when standing
MAX_CROUCH = 0.3  #: the deepest crouch accepted
MAX_STANCE = 0.5  #: the widest stance accepted, a fraction of the leg length (each foot's outward move)
KNEE_SEED = 0.3  #: rad: the knee's bend the posture's search starts from (a straight leg is singular)
LEVEL = 1e-9  #: a frame is level when its z axis is within this of the world's (1 - cos of the tilt)
TOLERANCE = 1e-12  #: the largest foot error (m, rad) at the standing posture
ITERATIONS = 100  #: the most Gauss-Newton steps
DAMPING = 1e-6  #: of the damped least squares
MAX_STEP = 0.2  #: rad or m: the largest joint step per iteration
SNAP = 1e-12  #: rad or m: a leg joint this close to 0 at the posture found is set to 0


@dataclass(frozen=True)
class Foot:
    """A leg's foot and its sole.

    Attributes:
        name: the sole's name ("left", "right", or the leg's TCP frame).
        leg: the leg's 1-DoF joints, hip first.
        joint: the joint that moves the foot (the leg's last).
        sole: the sole rectangle in its frame (:class:`wbc.model.robot.Sole`).
        points: (n, 3) the lowest points of the foot's shapes in the sole frame (m), those within
            SOLE_BAND of the lowest: the rectangle encloses their x and y.
        source: "collision" or "visual", the shapes they come from.
    """

    name: str
    leg: tuple[str, ...]
    joint: str
    sole: Sole
    points: np.ndarray
    source: str


@dataclass(frozen=True)
class Standing:
    """The standing posture :func:`stand` found.

    Attributes:
        q: (model.nq,) the model's configuration: the base and the legs standing, every other joint
            at pinocchio's neutral value.
        values: {joint: value}: the free base's coordinates as a list (x y z qx qy qz qw) and each leg
            joint's value (rad or m), a spec's [neutral] entries.
        feet: {sole name: :class:`Foot`}.
        targets: {sole name: the sole frame's placement relative to the base}, the search's goal.
        crouch: the fraction of the leg length the hips were lowered by (0 with a leg of fewer
            than 6 joints, see note).
        leg_length: the height of the legs' first joints over their soles at the zero posture (m).
        drop: crouch * leg_length (m).
        height: the base's height over the ground (m).
        error: the largest foot error left (m, rad of the log6).
        iterations: the Gauss-Newton steps taken.
        note: why the crouch (or stance) asked for was not applied, else "".
        stance: how far (m) each foot was moved outwards along the world y axis from its zero
            posture's y (0 with a leg of fewer than 6 joints, see note).
    """

    q: np.ndarray
    values: dict[str, float | list[float]]
    feet: dict[str, Foot]
    targets: dict[str, pin.SE3]
    crouch: float
    leg_length: float
    drop: float
    height: float
    error: float
    iterations: int
    note: str = ""
    stance: float = 0.0

    def soles(self) -> dict[str, dict]:
        """{name: {"frame", "centre", "size"}}: the soles as :class:`wbc.Robot`'s soles argument."""
        return {n: {"frame": f.sole.frame, "centre": list(f.sole.centre), "size": list(f.sole.size)}
                for n, f in self.feet.items()}


@dataclass(frozen=True)
class Balance:
    """The centre of mass against the support polygon (:func:`balance`).

    Attributes:
        com: (3,) the centre of mass, world (m).
        polygon: (k, 2) the support polygon's vertices, counter-clockwise (world x, y, m).
        centre: (2,) the polygon's centroid (m).
        margin: the distance (m) of the CoM's x, y inside the polygon's nearest edge; < 0 outside.
    """

    com: np.ndarray
    polygon: np.ndarray
    centre: np.ndarray
    margin: float

    @property
    def inside(self) -> bool:
        """Whether the CoM's x, y is strictly inside the support polygon (the robot stands)."""
        return self.margin > 0.0


def _zero(model: pin.Model) -> tuple[np.ndarray, pin.Data]:
    """pinocchio's neutral configuration and a Data with its frames' placements and joint Jacobians."""
    q = pin.neutral(model)
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    return q, data


def _level(M: pin.SE3) -> bool:
    return bool(M.rotation[2, 2] >= 1.0 - LEVEL)


def _levelled(R: np.ndarray) -> np.ndarray:
    """R turned by the smallest rotation that makes its z axis the world's."""
    axis = np.cross(R[:, 2], [0.0, 0.0, 1.0])
    s = float(np.linalg.norm(axis))
    if s == 0.0:
        return R.copy()
    return pin.exp3(axis / s * np.arctan2(s, R[2, 2])) @ R


def sole_frame(model: pin.Model, joint: int, data: pin.Data | None = None) -> str:
    """The name of the sole frame of the body joint moves (module docstring, step 1)."""
    if data is None:
        data = _zero(model)[1]
    frames = [i for i, f in enumerate(model.frames) if f.parentJoint == joint]
    bodies = [i for i in frames if model.frames[i].type == pin.FrameType.BODY]
    level = [i for i in frames if _level(data.oMf[i])]
    soles = [i for i in level if "sole" in model.frames[i].name.lower()]
    order = bodies[:1] + [i for i in soles if i in bodies] + soles + [i for i in level if i in bodies] + level
    chosen = next((i for i in order if i in level), None)
    if chosen is None:
        tilt = {model.frames[i].name: np.round(data.oMf[i].rotation[:, 2], 3).tolist() for i in frames}
        raise ValueError(f"foot of joint {model.names[joint]!r}: no frame on its body has its z axis pointing up at "
                         f"the zero posture (z axes {tilt}), so no sole can be placed in one; add a sole link to "
                         "the URDF, fixed to the foot with its z axis up")
    return model.frames[chosen].name


def _lowest(go: pin.GeometryObject, to_frame: pin.SE3) -> np.ndarray:
    """(n, 3) the lowest points of a shape along -z of the frame, in the frame (m), or the points of
    its hull when they are not one or two points (module docstring, step 2)."""
    M = to_frame * go.placement
    geom = go.geometry
    down = M.rotation.T @ np.array([0.0, 0.0, -1.0])  # the frame's -z in the shape's frame
    if isinstance(geom, coal.Sphere):
        local = np.array([geom.radius * down])
    elif isinstance(geom, coal.Capsule):
        ends = np.array([[0.0, 0.0, geom.halfLength], [0.0, 0.0, -geom.halfLength]])
        local = ends + geom.radius * down
    else:
        local = shape_points(geom)
    return local @ M.rotation.T + M.translation


def sole_points(model: pin.Model, joint: int, frame: str, collision: pin.GeometryModel,
                visual: pin.GeometryModel | None = None) -> tuple[np.ndarray, str]:
    """((n, 3) the lowest points of the shapes on joint's body in frame (m), within SOLE_BAND of the
    lowest, "collision" or "visual"): the collision shapes, the visual ones when it has none."""
    check_model(model)
    f = model.frames[model.getFrameId(frame)]
    to_frame = f.placement.inverse()  # joint frame -> sole frame
    for source, gm in (("collision", collision), ("visual", visual)):
        shapes = [go for go in ([] if gm is None else gm.geometryObjects) if go.parentJoint == joint]
        if shapes:
            points = np.vstack([_lowest(go, to_frame) for go in shapes])
            return points[points[:, 2] <= points[:, 2].min() + SOLE_BAND], source
    raise ValueError(f"foot of joint {model.names[joint]!r}: its body has no collision or visual shape to find the "
                     "sole from")


def sole_rectangle(points: np.ndarray) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """(centre, size) of the sole rectangle around points (n, 3) in its frame (m): x and y the middle
    of their extent, z their lowest, rounded to DIGITS decimals; the size rounded up so that the
    rectangle encloses them, at least MIN_SOLE."""
    step = 10.0 ** -DIGITS
    lo, hi = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
    centre = np.round(0.5 * (lo + hi), DIGITS)
    half = np.maximum(hi - centre, centre - lo)
    size = np.maximum(np.ceil(np.round(2.0 * half / step, 6)) * step, MIN_SOLE)
    z = round(float(points[:, 2].min()), DIGITS)
    return (float(centre[0]) + 0.0, float(centre[1]) + 0.0, z + 0.0), tuple(round(float(s), DIGITS) for s in size)


def feet(model: pin.Model, legs: Mapping[str, object], collision: pin.GeometryModel,
         visual: pin.GeometryModel | None = None) -> dict[str, Foot]:
    """{sole name: :class:`Foot`} of the legs, {sole name: leg chain} (chains with ``tcp`` and
    ``joints``, :func:`wbc.model.generate.leg_chains`), their soles from the shapes (module
    docstring, steps 1 and 2)."""
    check_model(model)
    data = _zero(model)[1]
    out = {}
    for name, chain in legs.items():
        joint = model.frames[model.getFrameId(chain.tcp)].parentJoint
        frame = sole_frame(model, joint, data)
        points, source = sole_points(model, joint, frame, collision, visual)
        centre, size = sole_rectangle(points)
        out[name] = Foot(name, tuple(chain.joints), model.names[joint], Sole(name, frame, centre, size), points,
                         source)
    return out


def sole_corners(model: pin.Model, data: pin.Data, sole: Sole) -> np.ndarray:
    """(4, 3) the world corners of a sole (m), from data's frame placements."""
    M = data.oMf[model.getFrameId(sole.frame)]
    hx, hy = 0.5 * sole.size[0], 0.5 * sole.size[1]
    local = np.array(sole.centre) + np.array([[-hx, -hy, 0.0], [hx, -hy, 0.0], [hx, hy, 0.0], [-hx, hy, 0.0]])
    return local @ M.rotation.T + M.translation


def _knee(model: pin.Model, data: pin.Data, leg: Iterable[str], foot: Foot) -> tuple[int, float] | None:
    """(velocity index, seed angle) of the leg's knee at the zero posture (module docstring), or None."""
    top = data.oMi[model.getJointId(next(iter(leg)))].translation[2]
    bottom = sole_corners(model, data, foot.sole)[:, 2].min()
    best = None
    for name in leg:
        j = model.getJointId(name)
        k = model.joints[j].idx_v
        axis = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)[3:, k]
        z = data.oMi[j].translation[2]
        score = min(top - z, z - bottom)
        if abs(axis[1]) > 0.9 and score > 0 and (best is None or score > best[0]):
            lo, hi = model.lowerPositionLimit[model.joints[j].idx_q], model.upperPositionLimit[model.joints[j].idx_q]
            sign = 1.0 if hi >= -lo else -1.0
            room = hi if sign > 0 else -lo
            best = (score, k, sign * min(KNEE_SEED, 0.5 * room))
    return None if best is None else best[1:]


def stand(model: pin.Model, feet: Mapping[str, Foot], crouch: float = CROUCH, stance: float = 0.0) -> Standing:
    """The standing posture of a model on a free base (module docstring, steps 3 and 4).

    Args:
        model: the model, its first joint a free-flyer.
        feet: {sole name: :class:`Foot`} (:func:`feet`).
        crouch: the fraction of the leg length the hips are lowered by, in [0, MAX_CROUCH].
        stance: how far (m) each foot moves outwards along the world y axis from its zero posture's
            y (the sign of the sole frame's y there; a foot at y = 0 stays), in [0, MAX_STANCE x the
            leg length]; 0 keeps the zero posture's x and y.

    Raises:
        ValueError: for a model whose first joint is not a free-flyer, a crouch outside [0, MAX_CROUCH],
            a stance outside [0, MAX_STANCE x the leg length], no feet, a search that does not reach
            TOLERANCE, or a leg joint outside its limits at the posture found (crouch or stance less).
    """
    check_model(model)
    if model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer":
        raise ValueError("model: a standing posture needs a free base (its first joint a free-flyer, base='free')")
    crouch = scalar("crouch", crouch)
    if not 0.0 <= crouch <= MAX_CROUCH:
        raise ValueError(f"crouch must be a fraction of the leg length in [0, {MAX_CROUCH}], got {crouch!r}")
    stance = scalar("stance", stance)
    if not feet:
        raise ValueError("feet: a standing posture needs at least one foot")
    q, data = _zero(model)
    fids = {n: model.getFrameId(f.sole.frame) for n, f in feet.items()}
    lengths = [data.oMi[model.getJointId(f.leg[0])].translation[2] - sole_corners(model, data, f.sole)[:, 2].min()
               for f in feet.values()]
    leg_length = float(np.mean(lengths))
    if stance > MAX_STANCE * leg_length:
        raise ValueError(f"stance must be each foot's outward move in [0, {MAX_STANCE:g} x the leg length] = "
                         f"[0, {MAX_STANCE * leg_length:.4f}] m, got {stance!r}")
    cols = {n: [model.joints[model.getJointId(j)].idx_v for j in f.leg] for n, f in feet.items()}
    short = [n for n, c in cols.items() if len(c) < 6]
    note = ""
    if short and (crouch > 0.0 or stance > 0.0):
        note = (f"legs of fewer than 6 joints ({', '.join(f'{n}: {len(cols[n])}' for n in short)}) cannot keep their "
                f"feet flat in a {'crouch' if stance == 0.0 else 'crouch or a stance' if crouch > 0.0 else 'stance'}: "
                "standing at the zero leg posture")
        crouch = stance = 0.0
    drop = crouch * leg_length
    targets = {n: pin.SE3(data.oMf[i].rotation.copy() if short else _levelled(data.oMf[i].rotation),
                          data.oMf[i].translation + [0.0, float(np.sign(data.oMf[i].translation[1])) * stance, drop])
               for n, i in fids.items()}
    if not short:  # the soles in one plane (a URDF's feet may differ in height by its rounding)
        heights = {n: float(targets[n].act(np.array(f.sole.centre))[2]) for n, f in feet.items()}
        for n in targets:
            targets[n].translation = targets[n].translation + [0.0, 0.0, min(heights.values()) - heights[n]]
    if drop > 0.0 or stance > 0.0:
        for f in feet.values():
            knee = _knee(model, data, f.leg, f)
            if knee is not None:
                v = np.zeros(model.nv)
                v[knee[0]] = knee[1]
                q = pin.integrate(model, q, v)

    steps = 0
    while True:  # pinocchio's inverse kinematics example, per leg
        pin.framesForwardKinematics(model, data, q)
        err = {n: data.oMf[i].actInv(targets[n]) for n, i in fids.items()}
        worst = max(float(np.abs(pin.log6(iMd).vector).max()) for iMd in err.values())
        if worst <= TOLERANCE or steps >= ITERATIONS:
            break
        steps += 1
        v = np.zeros(model.nv)
        for n, iMd in err.items():
            c = cols[n]
            J = -pin.Jlog6(iMd.inverse()) @ pin.computeFrameJacobian(model, data, q, fids[n], pin.LOCAL)[:, c]
            v[c] = -J.T @ np.linalg.solve(J @ J.T + DAMPING ** 2 * np.eye(J.shape[0]), pin.log6(iMd).vector)
        v *= min(1.0, MAX_STEP / max(float(np.abs(v).max()), 1e-300))
        q = pin.integrate(model, q, v)
    wide = f", stance {stance:g} m" if stance > 0.0 else ""
    if worst > TOLERANCE:
        raise ValueError(f"the standing posture (hips {drop * 1000:.1f} mm lower, crouch {crouch:g}{wide}) was not "
                         f"found: a foot is {worst:.3g} (m, rad) from its placement after {steps} steps; try another "
                         f"crouch{' or stance' if wide else ''}")
    for f in feet.values():
        for name in f.leg:
            k = model.joints[model.getJointId(name)].idx_q
            lo, hi = model.lowerPositionLimit[k], model.upperPositionLimit[k]
            if not lo <= q[k] <= hi:
                raise ValueError(f"the standing posture (crouch {crouch:g}{wide}) puts joint {name!r} at {q[k]:.4f}, "
                                 f"outside its limits [{lo:.4f}, {hi:.4f}]; try a smaller crouch"
                                 f"{' or stance' if wide else ''}")
    q = q.copy()
    legs = [model.joints[model.getJointId(j)].idx_q for f in feet.values() for j in f.leg]
    q[legs] = np.where(np.abs(q[legs]) < SNAP, 0.0, q[legs])  # the search's rounding noise on joints left at 0
    pin.framesForwardKinematics(model, data, q)
    worst = max(float(np.abs(pin.log6(data.oMf[i].actInv(targets[n])).vector).max()) for n, i in fids.items())
    lowest = min(float(sole_corners(model, data, f.sole)[:, 2].min()) for f in feet.values())
    q[:7] = [0.0, 0.0, -lowest, 0.0, 0.0, 0.0, 1.0]
    values: dict[str, float | list[float]] = {model.names[1]: [float(x) for x in q[:7]]}
    for f in feet.values():
        values.update({j: float(q[model.joints[model.getJointId(j)].idx_q]) for j in f.leg})
    return Standing(q, values, dict(feet), targets, crouch, leg_length, drop, -lowest, worst, steps, note, stance)


def support_polygon(points: np.ndarray) -> np.ndarray:
    """The convex hull (k, 2) counter-clockwise of points (n, 2) or (n, 3) (m; x, y are taken), the
    support polygon of contacts' corners projected on the ground (Andrew's monotone chain); fewer
    than 3 distinct points are returned as they are."""
    pts = sorted(set(map(tuple, np.round(np.asarray(points, dtype=float)[:, :2], 12))))
    if len(pts) < 3:
        return np.array(pts, dtype=float)

    def half(seq):
        out: list = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out[:-1]

    return np.array(half(pts) + half(pts[::-1]), dtype=float)


def margin(polygon: np.ndarray, point) -> float:
    """The signed distance (m) of a ground point (its x, y) inside a convex counter-clockwise polygon
    (k, 2) to its nearest edge: > 0 inside, < 0 outside (-inf for fewer than 3 vertices)."""
    if len(polygon) < 3:
        return -np.inf
    p = np.asarray(point, dtype=float)[:2]
    edges = np.roll(polygon, -1, axis=0) - polygon
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1) / np.linalg.norm(edges, axis=1)[:, None]  # outwards
    return float(-((p - polygon) * normals).sum(axis=1).max())


def centroid(polygon: np.ndarray) -> np.ndarray:
    """(2,) the area centroid (m) of a counter-clockwise polygon (k, 2), k >= 3."""
    x, y = polygon[:, 0], polygon[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = 0.5 * cross.sum()
    return np.array([((x + np.roll(x, -1)) * cross).sum(), ((y + np.roll(y, -1)) * cross).sum()]) / (6.0 * area)


def balance(model: pin.Model, q: np.ndarray, soles: Iterable[Sole]) -> Balance:
    """The centre of mass (pinocchio's centerOfMass) at the model configuration q (model.nq,) against
    the support polygon of the soles (the convex hull of their rectangles' world corners)."""
    check_model(model)
    data = model.createData()
    com = pin.centerOfMass(model, data, np.asarray(q, dtype=float))
    pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
    poly = support_polygon(np.vstack([sole_corners(model, data, s) for s in soles]))
    return Balance(np.array(com), poly, centroid(poly), margin(poly, com))
