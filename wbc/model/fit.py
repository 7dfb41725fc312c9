"""Capsules fitted to a robot's link geometry, for a skeleton spec (``wbc skeleton URDF``).

:func:`enclosing_capsule` finds a minimal-volume capsule around a point set by an axis search;
:func:`fit_capsules` gives each body of a pinocchio model (the links joined by fixed joints) one
capsule around its collision geometry (visual geometry for links without), merges tiny bodies into
their parent (swept over their joint's range), splits badly fitting bodies in up to ``max_split``
capsules, and reports how well each capsule fits. Offline code, SI units (m).

A mesh is reduced to its convex-hull vertices first: a capsule is convex, so a capsule that encloses
the hull's vertices encloses the mesh. Non-convex geometry is therefore fitted as its convex hull
(a split may cut the hull of one geometry across, or separate the geometries of a body).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import coal
import numpy as np
import pinocchio as pin
from scipy.spatial import ConvexHull, QhullError
from scipy.spatial.distance import pdist

from wbc.checks import check_model, integer, numbers, positive, scalar, vector

RADIUS_FLOOR = 1e-4  # m, smallest radius of a fitted capsule (a single point or points on a line)
INFLATE = 1e-6  # relative growth of a fitted radius, so that rounding leaves no input point outside
CIRCLE_SIDES = 32  # sides of the polygons circumscribing the circles of cylinders and cones
BALL_POINTS = 100  # points of the polyhedron circumscribing a sphere
SWEEP_STEP = math.pi / 16  # rad, largest step between the sampled angles of a swept revolute joint
SPLIT_GAIN = 0.75  # a split is kept when it brings the total capsule volume to <= this times the one capsule's
BISECTIONS = 7  # candidate cuts per bisection: planes across the axis, and groups of geometries along it
_MEC_ITERATIONS = 100
_REFINE_ROUNDS = 40
_REFINE_STEP = 1e-3  # rad, angular step at which the local refinement of an axis stops
_REFINE_BEST = 3  # distinct best axes of the coarse search refined
_SEARCH_GRIDS = (17, 9)  # radius grids of an axis in the search (relative resolution ~1.5e-2 of the range)
_FINAL_GRIDS = (17, 9, 9, 9)  # and of the axis found (~1.5e-3)
_SEARCH_POINTS = 400  # hull vertices beyond which the axis search runs on extreme points only
_UNBOUNDED = 1e6  # rad or m: a joint limit beyond this is taken as none (pinocchio's default is +-max float)
_PAIRS_EDGES = 60  # hulls of up to this many points are clipped with all point pairs as edges


@dataclass(frozen=True, eq=False)
class Capsule:
    """The points within ``radius`` of the segment [a, b].

    Args:
        a, b: endpoints (m), shape (3,), in the coordinates of whatever frame the caller uses.
        radius: radius (m), >= 0.
    """

    a: np.ndarray
    b: np.ndarray
    radius: float

    def __post_init__(self):
        for name in ("a", "b"):
            object.__setattr__(self, name, _vector(f"Capsule {name}", getattr(self, name)))
        object.__setattr__(self, "radius", scalar("Capsule radius", self.radius))

    @property
    def length(self) -> float:
        """Length |b - a| (m)."""
        return float(np.linalg.norm(self.b - self.a))

    @property
    def volume(self) -> float:
        """Volume pi r^2 |b - a| + 4/3 pi r^3 (m^3)."""
        r = self.radius
        return math.pi * r * r * self.length + 4.0 / 3.0 * math.pi * r**3


@dataclass(frozen=True)
class CapsuleFit:
    """One fitted capsule of :func:`fit_capsules`.

    Args:
        name: segment name, unique: the body's link name, ``<link>_1``, ``<link>_2``... when split.
        frame: the pinocchio BODY frame (a URDF link) the capsule is expressed in.
        capsule: the capsule, in that frame's coordinates (m).
        links: the URDF links whose geometry it encloses.
        source: "collision", "visual" or "collision+visual": the geometry its points came from.
        points: number of points its enclosure was checked on.
        enclosed: fraction of those points (all mesh vertices, the polyhedron points of primitives)
            within the capsule (1e-6 m tolerance).
        volume_ratio: capsule volume / volume of the convex hull of its points (>= 1; inf if the
            hull is flat).
        note: "" or what was done: a split ("split in 2 (volume ratio 4.1 -> 1.9)": the body's total
            capsule volume over the volume of its convex hull, one capsule -> the split ones; below 1
            for a non-convex body), the tiny bodies it encloses swept over their joints.
    """

    name: str
    frame: str
    capsule: Capsule
    links: tuple[str, ...]
    source: str
    points: int
    enclosed: float
    volume_ratio: float
    note: str


# ---------------------------------------------------------------- argument checks


def _vector(name: str, value) -> np.ndarray:
    """value as a new finite float array of shape (3,), read-only (numbers, not bools or strings)."""
    v = vector(name, value, 3).copy()
    v.flags.writeable = False
    return v


def _points(name: str, value) -> np.ndarray:
    """value as a finite float array of shape (n, 3), n >= 1 (numbers, not bools or strings)."""
    p = numbers(name, value, "a finite array of shape (n, 3), n >= 1")
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0 or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be a finite array of shape (n, 3), n >= 1, got shape {p.shape}")
    return p


# ---------------------------------------------------------------- point sets


def _hull_vertices(points: np.ndarray) -> np.ndarray:
    """The vertices (m, 3) of the convex hull of points (n, 3); all distinct points if the set is flat."""
    if len(points) > 4:
        for options in (None, "QJ"):
            try:
                return points[ConvexHull(points, qhull_options=options).vertices]
            except (QhullError, ValueError):
                pass
    return np.unique(points, axis=0)


def hull_volume(points) -> float:
    """Volume (m^3) of the convex hull of points (n, 3); 0 for a flat set (coplanar within rounding)."""
    p = _points("points", points)
    if len(p) < 4:
        return 0.0
    try:
        volume = float(ConvexHull(p).volume)
    except (QhullError, ValueError):
        return 0.0
    return volume if volume > 1e-12 * float(np.ptp(p, axis=0).max()) ** 3 else 0.0


def _segment_distances(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (n,) of points (n, 3) to the segment [a, b] (m)."""
    ab = b - a
    denom = float(ab @ ab)
    s = np.clip((points - a) @ ab / denom, 0.0, 1.0) if denom > 0 else np.zeros(len(points))
    return np.linalg.norm(points - a - s[:, None] * ab, axis=1)


def enclosed_fraction(points, capsule: Capsule, tol: float = 1e-6) -> float:
    """Fraction of points (n, 3) within capsule.radius + tol (m) of the segment [capsule.a, capsule.b]."""
    p = _points("points", points)
    if not isinstance(capsule, Capsule):
        raise ValueError(f"capsule must be a wbc.model.fit.Capsule, got {capsule!r}")
    tol = scalar("tol", tol)
    return float(np.mean(_segment_distances(p, capsule.a, capsule.b) <= capsule.radius + tol))


# ---------------------------------------------------------------- axis search


def _fibonacci(n: int, hemisphere: bool) -> np.ndarray:
    """n unit vectors (n, 3) spread evenly over the sphere, or the hemisphere z > 0 (Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = k / n if hemisphere else 1.0 - 2.0 * k / n
    phi = k * math.pi * (3.0 - math.sqrt(5.0))
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _normal_basis(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors e1, e2 (D, 3) with (e1, e2, u) orthonormal, for unit axes u (D, 3)."""
    helper = np.where(np.abs(u[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    e1 = _unit(np.cross(u, helper))
    return e1, np.cross(u, e1)


# The bases of the minimal circle of 4 points (indices 0..3; a pair repeats its second index):
# the 6 diametral circles and the 4 circumcircles.
_BASES = np.array([[0, 1, 1], [0, 2, 2], [0, 3, 3], [1, 2, 2], [1, 3, 3], [2, 3, 3],
                   [0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])


def _circle_candidates(p: np.ndarray) -> np.ndarray:
    """Centres (A, 10, 2) of the circles through the _BASES of the 4 points p (A, 4, 2); nan if collinear."""
    x, y, z = (p[:, _BASES[:, k]] for k in range(3))
    centres = 0.5 * (x + y)
    b, c = y[:, 6:] - x[:, 6:], z[:, 6:] - x[:, 6:]
    bb, cc = (b * b).sum(-1), (c * c).sum(-1)
    d = 2.0 * (b[..., 0] * c[..., 1] - b[..., 1] * c[..., 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        centres[:, 6:, 0] = x[:, 6:, 0] + (c[..., 1] * bb - b[..., 1] * cc) / d
        centres[:, 6:, 1] = x[:, 6:, 1] + (b[..., 0] * cc - c[..., 0] * bb) / d
    return centres


def _min_circles(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimal enclosing circles, centres (D, 2) and radii (D,), of D planar point sets q (D, m, 2).

    Exact (Elzinga-Hearn): keep the circle of a basis of <= 3 points, add the farthest point outside,
    take the minimal circle of those <= 4 points; the radius grows at each step until none is outside.
    """
    rows = np.arange(len(q))
    basis = np.zeros((len(q), 3), dtype=int)
    centre = q[:, 0].copy()
    r2 = np.zeros(len(q))
    tol = 1e-12 * (q * q).sum(-1).max(1)
    for _ in range(_MEC_ITERATIONS):
        d2 = ((q - centre[:, None]) ** 2).sum(-1)
        far = d2.argmax(1)
        out = rows[d2[rows, far] > r2 * (1.0 + 1e-12) + tol]
        if len(out) == 0:
            break
        cand = np.concatenate([basis[out], far[out, None]], axis=1)
        p = q[out[:, None], cand]
        centres = _circle_candidates(p)
        cover = ((p[:, None] - centres[:, :, None]) ** 2).sum(-1).max(-1)
        best = np.nan_to_num(cover, nan=np.inf).argmin(1)
        k = np.arange(len(out))
        centre[out], r2[out] = centres[k, best], cover[k, best]
        basis[out] = cand[k[:, None], _BASES[best]]
    d2 = ((q - centre[:, None]) ** 2).sum(-1)
    return centre, np.sqrt(d2.max(1))


def _volumes(t: np.ndarray, rho: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For radii r (D, K): capsule volumes (D, K) and the shortest segments [lo, hi] (D, K) on the axes.

    t, rho (D, m): axial coordinates and radial distances of the points from the D axis lines. Point i
    is within r of the segment [lo, hi] iff lo <= t_i + h_i and hi >= t_i - h_i, h_i = sqrt(r^2 - rho_i^2).
    """
    h = np.sqrt(np.maximum(r[:, :, None] ** 2 - rho[:, None] ** 2, 0.0))
    lo = (t[:, None] + h).min(-1)
    hi = (t[:, None] - h).max(-1)
    return math.pi * r * r * np.maximum(hi - lo, 0.0) + 4.0 / 3.0 * math.pi * r**3, lo, hi


def _best_radii(t: np.ndarray, rho: np.ndarray, r0: np.ndarray, grids: tuple[int, ...]
                ) -> tuple[np.ndarray, np.ndarray]:
    """Radii (D,) minimising the capsule volume on each of D axis lines, and those volumes (D,).

    Searched on nested grids (of the given sizes, each spanning two steps of the previous one around its
    best) over [max(r0, RADIUS_FLOOR), radius of the sphere centred on the line at the middle of the
    points], which includes the smallest radius r0 itself.
    """
    rows = np.arange(len(t))
    r_min = np.maximum(r0, RADIUS_FLOOR)
    mid = 0.5 * (t.max(1) + t.min(1))
    r_max = np.maximum(np.sqrt((rho**2 + (t - mid[:, None]) ** 2).max(1)), r_min)
    lo, hi = r_min, r_max
    best_r, best_v = r_min, np.full(len(t), np.inf)
    for k in grids:
        grid = lo[:, None] + (hi - lo)[:, None] * np.linspace(0.0, 1.0, k)
        vol = _volumes(t, rho, grid)[0]
        j = vol.argmin(1)
        better = vol[rows, j] < best_v
        best_r, best_v = np.where(better, grid[rows, j], best_r), np.where(better, vol[rows, j], best_v)
        step = (hi - lo) / (k - 1)
        lo, hi = np.maximum(best_r - step, r_min), np.minimum(best_r + step, r_max)
    return best_r, best_v


def _axis_fits(p: np.ndarray, u: np.ndarray, grids: tuple[int, ...] = _SEARCH_GRIDS
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best capsules of points p (m, 3) along unit axes u (D, 3): volumes (D,), radii (D,), line points (D, 3).

    The axis line passes through the centre of the minimal circle enclosing the points projected on
    the plane normal to the axis; grids: see _best_radii.
    """
    e1, e2 = _normal_basis(u)
    q = np.stack([e1 @ p.T, e2 @ p.T], axis=-1)
    centre, r0 = _min_circles(q)
    rho = np.linalg.norm(q - centre[:, None], axis=-1)
    r, vol = _best_radii(u @ p.T, rho, r0, grids)
    return vol, r, centre[:, :1] * e1 + centre[:, 1:] * e2


def _refine(p: np.ndarray, u: np.ndarray, vol: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Axes u (k, 3) and volumes (k,) improved by a compass search on the sphere (8 neighbours at the
    angular step, which halves when none is better, down to _REFINE_STEP rad)."""
    u, vol = u.copy(), vol.copy()
    steps = np.full(len(u), step)
    angle = np.arange(8) * math.pi / 4
    for _ in range(_REFINE_ROUNDS):
        act = np.flatnonzero(steps > _REFINE_STEP)
        if len(act) == 0:
            break
        e1, e2 = _normal_basis(u[act])
        s = steps[act, None, None]
        ring = np.cos(angle)[None, :, None] * e1[:, None] + np.sin(angle)[None, :, None] * e2[:, None]
        cand = _unit(np.cos(s) * u[act, None] + np.sin(s) * ring)
        v = _axis_fits(p, cand.reshape(-1, 3))[0].reshape(len(act), 8)
        j = v.argmin(1)
        k = np.arange(len(act))
        better = v[k, j] < vol[act]
        u[act[better]], vol[act[better]] = cand[k[better], j[better]], v[k[better], j[better]]
        steps[act[~better]] /= 2
    return u, vol


def _distinct_best(u: np.ndarray, vol: np.ndarray, separation: float) -> np.ndarray:
    """Indices of up to _REFINE_BEST smallest volumes whose axes are > separation (rad) apart."""
    chosen: list[int] = []
    for i in np.argsort(vol):
        if all(abs(float(u[i] @ u[j])) < math.cos(separation) for j in chosen):
            chosen.append(int(i))
            if len(chosen) == _REFINE_BEST:
                break
    return np.array(chosen)


def _principal_axes(points: np.ndarray) -> np.ndarray:
    """The principal axes (3, 3), rows, of points (n, 3) (eigenvectors of their scatter matrix)."""
    x = points - points.mean(axis=0)
    return np.linalg.eigh(x.T @ x)[1].T


def _extreme_points(p: np.ndarray, n: int) -> np.ndarray:
    """The points of p (m, 3) farthest along n directions spread over the sphere (<= n points)."""
    return p[np.unique(np.argmax(_fibonacci(n, hemisphere=False) @ p.T, axis=1))]


def _enclose(points: np.ndarray, hull: np.ndarray, directions: int, refine: bool) -> Capsule:
    """Minimal-volume capsule enclosing points (n, 3), searched on their hull vertices hull (m, 3).

    With more than _SEARCH_POINTS hull vertices, the axes are searched on the extreme points of the hull
    in _SEARCH_POINTS directions; the axis found and the principal axes are then compared on all.
    """
    origin = hull.mean(axis=0)
    p = hull - origin
    search = p if len(p) <= _SEARCH_POINTS else _extreme_points(p, _SEARCH_POINTS)
    principal = _principal_axes(points)
    u = np.vstack([principal, _fibonacci(directions, hemisphere=True)])
    vol = _axis_fits(search, u)[0]
    if refine:
        step = math.sqrt(2.0 * math.pi / directions)
        best = _distinct_best(u, vol, 2.0 * step)
        u, vol = _refine(search, u[best], vol[best], step)
    if search is not p:
        u = np.vstack([u[[int(np.argmin(vol))]], principal])
        vol = _axis_fits(p, u)[0]
    axis = u[[int(np.argmin(vol))]]
    _, r, line = _axis_fits(p, axis, _FINAL_GRIDS)
    t = p @ axis[0]
    rho = np.linalg.norm(p - line - t[:, None] * axis, axis=1)
    _, lo, hi = _volumes(t[None], rho[None], r[:, None])
    lo, hi = float(lo[0, 0]), float(hi[0, 0])
    if hi < lo:
        lo = hi = 0.5 * (lo + hi)
    a, b = origin + line[0] + lo * axis[0], origin + line[0] + hi * axis[0]
    radius = max(float(r[0]), float(_segment_distances(points, a, b).max()))
    return Capsule(a, b, radius * (1.0 + INFLATE))


def enclosing_capsule(points, directions: int = 200) -> Capsule:
    """Minimal-volume capsule enclosing points (n, 3) (m), by an axis search.

    Candidate axes: the 3 principal axes of the points and ``directions`` directions spread over a
    hemisphere, then a compass search on the sphere around the best few. Per axis, the minimal
    enclosing circle of the points projected on the plane normal to it (exact) gives the axis line
    and the smallest radius; for a radius r >= that, the shortest segment on the line within r of
    every point; a 1-D search over r minimises the volume. A single point or collinear points give a
    sphere or a thin capsule of radius >= RADIUS_FLOOR (1e-4 m). The radius is then raised to the
    largest distance of an input point from the segment if larger (rounding), and grown by a relative
    INFLATE (1e-6), so that every input point is enclosed.
    """
    p = _points("points", points)
    directions = integer("directions", directions, 1)
    return _enclose(p, _hull_vertices(p), directions, refine=True)


# ---------------------------------------------------------------- geometry


@cache
def _unit_ball() -> np.ndarray:
    """Points (BALL_POINTS, 3) whose convex hull contains the unit ball: a Fibonacci sphere pushed out
    so that the nearest facet plane of its hull is at distance 1."""
    sphere = _fibonacci(BALL_POINTS, hemisphere=False)
    nearest = float(-ConvexHull(sphere).equations[:, 3].max())
    return sphere / nearest


def _circle(radius: float, z: float) -> np.ndarray:
    """Vertices (CIRCLE_SIDES, 3) of a regular polygon at height z (m) circumscribing the circle of radius
    radius about the z axis (vertices at radius / cos(pi / CIRCLE_SIDES))."""
    phi = np.arange(CIRCLE_SIDES) * 2.0 * math.pi / CIRCLE_SIDES
    rr = radius / math.cos(math.pi / CIRCLE_SIDES)
    return np.stack([rr * np.cos(phi), rr * np.sin(phi), np.full(CIRCLE_SIDES, z)], axis=1)


def shape_points(geom) -> np.ndarray:
    """Points (n, 3) in geom's frame (m) whose convex hull contains the geometry: all the vertices of a
    mesh (not only the hull's: the enclosure reports count them), the corners of a box, the vertices of
    a polyhedron circumscribing any other primitive."""
    if isinstance(geom, coal.BVHModelBase):
        if geom.num_vertices == 0:
            raise ValueError("geom: a mesh without vertices")
        return np.array(geom.vertices(), dtype=float)
    if isinstance(geom, coal.ConvexBase):
        return np.array(geom.points(), dtype=float)
    if isinstance(geom, coal.Box):
        corners = np.array(np.meshgrid([-1.0, 1.0], [-1.0, 1.0], [-1.0, 1.0])).reshape(3, -1).T
        pts = corners * np.asarray(geom.halfSide)
    elif isinstance(geom, coal.Sphere):
        pts = geom.radius * _unit_ball()
    elif isinstance(geom, coal.Ellipsoid):
        pts = _unit_ball() * np.asarray(geom.radii)
    elif isinstance(geom, coal.Capsule):
        ball = geom.radius * _unit_ball()
        pts = np.vstack([ball + [0.0, 0.0, geom.halfLength], ball - [0.0, 0.0, geom.halfLength]])
    elif isinstance(geom, coal.Cylinder):
        pts = np.vstack([_circle(geom.radius, geom.halfLength), _circle(geom.radius, -geom.halfLength)])
    elif isinstance(geom, coal.Cone):
        pts = np.vstack([_circle(geom.radius, -geom.halfLength), [[0.0, 0.0, geom.halfLength]]])
    else:
        raise ValueError("geom must be a coal mesh (BVHModel*, Convex) or a Box, Sphere, Ellipsoid, Capsule, "
                         f"Cylinder or Cone, got {type(geom).__name__}")
    swept = geom.getSweptSphereRadius()
    return (pts[:, None] + swept * _unit_ball()).reshape(-1, 3) if swept > 0 else pts


def geometry_points(geom, mesh_scale=(1.0, 1.0, 1.0)) -> np.ndarray:
    """Points (n, 3), in the geometry's own frame (m), whose enclosure by a convex shape implies the
    enclosure of the geometry, for a coal geometry (a pinocchio GeometryObject's ``.geometry``).

    A mesh (BVHModel*, Convex) gives its convex-hull vertices; a Box its 8 corners; a Sphere, Ellipsoid
    or Capsule the vertices of a polyhedron (BALL_POINTS per ball) whose hull contains its ball(s); a
    Cylinder or Cone those of a prism or pyramid on regular CIRCLE_SIDES-gons circumscribing its
    circles (vertices at radius r / cos(pi / CIRCLE_SIDES)). A swept-sphere radius is added on. The
    points are multiplied by mesh_scale (3 factors > 0; a linear map keeps the containment).
    pinocchio's buildGeomFromUrdf has already applied the URDF's mesh scale to the vertices (the
    GeometryObject's meshScale only records it): keep the default (1, 1, 1) for its geometries.
    """
    scale = _vector("mesh_scale", mesh_scale)
    if np.any(scale <= 0):
        raise ValueError(f"mesh_scale must be 3 finite numbers > 0, got {mesh_scale!r}")
    return _hull_vertices(shape_points(geom) * scale)


# ---------------------------------------------------------------- fitting a robot


@dataclass(frozen=True)
class _Unit:
    """One convex piece of a body's geometry, in the body frame (m): the vertices hull (m, 3) of a
    convex set that contains the points raw (n, 3) that its enclosure is reported on."""

    links: tuple[str, ...]
    sources: frozenset[str]
    hull: np.ndarray
    raw: np.ndarray


@dataclass(frozen=True)
class _Part:
    """Units enclosed by one capsule, and the volume (m^3) of the convex hull of their points."""

    units: tuple[_Unit, ...]
    capsule: Capsule
    hull_volume: float

    @property
    def ratio(self) -> float:
        """Capsule volume / hull volume (inf for a flat hull)."""
        return self.capsule.volume / self.hull_volume if self.hull_volume > 0 else math.inf


def _body_frame(model: pin.Model, joint: int) -> int | None:
    """Frame id of the body of joint: its first BODY frame, else its first frame, None if it has none."""
    frames = [i for i, f in enumerate(model.frames) if f.parentJoint == joint]
    bodies = [i for i in frames if model.frames[i].type == pin.FrameType.BODY]
    return (bodies or frames or [None])[0]


def _act(m: pin.SE3, points: np.ndarray) -> np.ndarray:
    """points (n, 3) mapped by the placement m."""
    return points @ m.rotation.T + m.translation


def _geometry_units(model: pin.Model, geometry: pin.GeometryModel, what: str, links: set[str] | None
                    ) -> dict[int, list[_Unit]]:
    """{joint: units in its body frame} of the geometry objects (of the given links, all if None)."""
    units: dict[int, list[_Unit]] = {}
    for go in geometry.geometryObjects:
        if not (0 <= go.parentFrame < model.nframes and 0 <= go.parentJoint < model.njoints):
            raise ValueError(f"{what}: geometry object {go.name!r} has parentFrame {go.parentFrame} and "
                             f"parentJoint {go.parentJoint}, outside the model's frames and joints")
        frame = model.frames[go.parentFrame]
        if frame.parentJoint != go.parentJoint:
            raise ValueError(f"{what}: geometry object {go.name!r}: its parentFrame {frame.name!r} is on joint "
                             f"{model.names[frame.parentJoint]!r}, its parentJoint is {model.names[go.parentJoint]!r}")
        if links is not None and frame.name not in links:
            continue
        try:
            raw = shape_points(go.geometry)
        except ValueError as exc:
            raise ValueError(f"{what}: geometry object {go.name!r}: {exc}") from None
        to_body = model.frames[_body_frame(model, go.parentJoint)].placement.inverse() * go.placement
        raw = _act(to_body, raw)
        units.setdefault(go.parentJoint, []).append(_Unit((frame.name,), frozenset([what]), _hull_vertices(raw), raw))
    return units


def _link_units(model: pin.Model, collision: pin.GeometryModel, visual: pin.GeometryModel | None
                ) -> dict[int, list[_Unit]]:
    """{joint: units} of each link's collision geometry, or its visual geometry if it has no collision one."""
    units = _geometry_units(model, collision, "collision", None)
    if visual is not None:
        covered = {link for us in units.values() for u in us for link in u.links}
        names = {f.name for f in model.frames} - covered
        for j, us in _geometry_units(model, visual, "visual", names).items():
            units.setdefault(j, []).extend(us)
    return {j: units[j] for j in sorted(units)}


def _smaller(points: np.ndarray, extent: float) -> bool:
    """Whether the largest distance between two of points (n, 3) is < extent (m)."""
    if float(np.ptp(points, axis=0).max()) >= extent:
        return False
    return len(points) < 2 or float(pdist(points).max()) < extent


def _sweep(model: pin.Model, data: pin.Data, joint: int, parent_frame: int, frame: int
           ) -> tuple[list[pin.SE3], tuple[np.ndarray, np.ndarray, float] | None] | None:
    """Placements of joint's body frame in its parent's body frame over the joint's range (its one
    coordinate sampled from lower to upper limit), and for a revolute joint (axis point (3,), axis (3,),
    sample step, rad) to push the samples out radially; None if the joint has no finite range."""
    jm = model.joints[joint]
    lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
    q = pin.neutral(model)
    pin.computeJointJacobians(model, data, q)
    twist = pin.getJointJacobian(model, data, joint, pin.LOCAL)[:, jm.idx_v]
    revolute = np.allclose(twist[:3], 0.0) and np.isclose(np.linalg.norm(twist[3:]), 1.0)
    if revolute and not hi - lo < 2.0 * math.pi:
        lo, hi = -math.pi, math.pi
    if not (abs(lo) < _UNBOUNDED and abs(hi) < _UNBOUNDED and lo <= hi):
        return None
    n = max(9, math.ceil((hi - lo) / SWEEP_STEP) + 1) if revolute else 9
    to_parent = model.frames[parent_frame].placement.inverse()
    poses = []
    for value in np.linspace(lo, hi, n):
        q[jm.idx_q] = value
        pin.forwardKinematics(model, data, q)
        poses.append(to_parent * data.liMi[joint] * model.frames[frame].placement)
    if not revolute:
        return poses, None
    joint_in_parent = to_parent * data.liMi[joint]
    return poses, (joint_in_parent.translation, joint_in_parent.rotation @ twist[3:], (hi - lo) / (n - 1))


def _swept_unit(units: list[_Unit], poses: list[pin.SE3], axis) -> _Unit:
    """One unit enclosing units moved through poses; about a revolute axis (point, direction, step), each
    sample also pushed out radially by 1 / cos(step / 2), so that the hull contains the arcs between."""
    hull = np.vstack([_act(m, u.hull) for m in poses for u in units])
    if axis is not None:
        point, direction, step = axis
        d = hull - point
        along = (d @ direction)[:, None] * direction
        hull = np.vstack([hull, point + along + (d - along) / math.cos(step / 2)])
    raw = np.vstack([_act(m, u.raw) for m in poses for u in units])
    links = tuple(dict.fromkeys(link for u in units for link in u.links))
    return _Unit(links, frozenset().union(*(u.sources for u in units)), _hull_vertices(hull), raw)


def _merge_tiny(model: pin.Model, units: dict[int, list[_Unit]], merge_below: float) -> dict[int, list[str]]:
    """Merge (in place) the units of 1-DoF bodies whose extent is < merge_below (m) into their parent's,
    swept over their joint's range; the notes {joint: [...]} of the parents."""
    data = model.createData()
    notes: dict[int, list[str]] = {}
    for j in range(model.njoints - 1, 0, -1):
        parent, us = model.parents[j], units.get(j)
        if not us or model.joints[j].nq != 1 or _body_frame(model, parent) is None:
            continue
        if not _smaller(np.vstack([u.hull for u in us]), merge_below):
            continue
        sweep = _sweep(model, data, j, _body_frame(model, parent), _body_frame(model, j))
        if sweep is None:
            continue
        units.setdefault(parent, []).append(_swept_unit(us, *sweep))
        del units[j]
        name = model.frames[_body_frame(model, j)].name
        notes.setdefault(parent, []).append(f"encloses {name!r} swept over joint {model.names[j]!r}")
        notes[parent].extend(notes.pop(j, []))
    return notes


def _fit_part(units: tuple[_Unit, ...], directions: int, refine: bool) -> _Part:
    """The capsule of units (searched with directions axes, refined or not)."""
    hull = _hull_vertices(np.vstack([u.hull for u in units]))
    return _Part(units, _enclose(hull, hull, directions, refine), hull_volume(hull))


def _hull_edges(points: np.ndarray) -> np.ndarray:
    """Index pairs (E, 2) including every edge of the convex hull of points (n, 3)."""
    if len(points) > _PAIRS_EDGES:
        for options in (None, "QJ"):
            try:
                tri = ConvexHull(points, qhull_options=options).simplices
                return np.unique(np.sort(np.vstack([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]]), axis=1), axis=0)
            except (QhullError, ValueError):
                pass
    i, j = np.triu_indices(len(points), 1)
    return np.stack([i, j], axis=1)


def _clip(unit: _Unit, axis: np.ndarray, cut: float) -> tuple[_Unit | None, _Unit | None]:
    """unit split by the plane axis . x = cut (m) into its parts below and above (None if empty): the
    hull of each part is the unit's hull clipped by the plane."""
    t = unit.hull @ axis
    if t.max() <= cut:
        return unit, None
    if t.min() > cut:
        return None, unit
    e = _hull_edges(unit.hull)
    ta, tb = t[e[:, 0]], t[e[:, 1]]
    crossing = (ta - cut) * (tb - cut) < 0
    w = ((cut - ta[crossing]) / (tb[crossing] - ta[crossing]))[:, None]
    cap = unit.hull[e[crossing, 0]] * (1.0 - w) + unit.hull[e[crossing, 1]] * w
    below = unit.raw @ axis <= cut
    return (_Unit(unit.links, unit.sources, _hull_vertices(np.vstack([unit.hull[t <= cut], cap])), unit.raw[below]),
            _Unit(unit.links, unit.sources, _hull_vertices(np.vstack([unit.hull[t >= cut], cap])), unit.raw[~below]))


def _bisections(part: _Part) -> list[tuple[tuple[_Unit, ...], tuple[_Unit, ...]]]:
    """Candidate splits of a part in two: by planes across its capsule's axis, and by groups of its units
    ordered along that axis."""
    axis = part.capsule.b - part.capsule.a
    hull = np.vstack([u.hull for u in part.units])
    axis = axis / np.linalg.norm(axis) if part.capsule.length > 0 else _principal_axes(hull)[-1]
    t = hull @ axis
    splits = []
    for f in np.arange(1, BISECTIONS + 1) / (BISECTIONS + 1):
        pieces = [_clip(u, axis, t.min() + f * np.ptp(t)) for u in part.units]
        splits.append((tuple(p for p, _ in pieces if p is not None), tuple(p for _, p in pieces if p is not None)))
    order = sorted(part.units, key=lambda u: float((u.hull @ axis).mean()))
    cuts = np.unique(np.linspace(1, len(order) - 1, min(BISECTIONS, len(order) - 1)).round().astype(int))
    splits += [(tuple(order[:k]), tuple(order[k:])) for k in cuts if 0 < k < len(order)]
    return [s for s in splits if s[0] and s[1]]


def _best_bisection(part: _Part, directions: int) -> tuple[_Part, _Part] | None:
    """The split of part in two with the smallest total capsule volume (quick fits), None if none."""
    quick = max(directions // 4, 20)
    best, best_volume = None, math.inf
    for below, above in _bisections(part):
        pair = _fit_part(below, quick, False), _fit_part(above, quick, False)
        volume = pair[0].capsule.volume + pair[1].capsule.volume
        if volume < best_volume:
            best, best_volume = pair, volume
    return best


def _split(whole: _Part, split_above: float, max_split: int, directions: int) -> list[_Part]:
    """whole split greedily (the part and bisection that lower the total volume most, while a part's volume
    ratio is > split_above) in up to max_split parts, refitted; [whole] unless that lowers the total capsule
    volume to <= SPLIT_GAIN times whole's."""
    parts = [whole]
    while len(parts) < max_split:
        best, gain = None, 0.0
        for i, part in enumerate(parts):
            halves = _best_bisection(part, directions) if part.ratio > split_above else None
            if halves is not None and part.capsule.volume - sum(h.capsule.volume for h in halves) > gain:
                best, gain = (i, halves), part.capsule.volume - sum(h.capsule.volume for h in halves)
        if best is None:
            break
        parts[best[0]:best[0] + 1] = best[1]
    if len(parts) == 1:
        return parts
    parts = [_fit_part(p.units, directions, True) for p in parts]
    return parts if sum(p.capsule.volume for p in parts) <= SPLIT_GAIN * whole.capsule.volume else [whole]


def _source(units) -> str:
    sources = frozenset().union(*(u.sources for u in units))
    return "+".join(s for s in ("collision", "visual") if s in sources)


def _fits(frame: str, whole: _Part, parts: list[_Part], notes: list[str], taken: set[str]) -> list[CapsuleFit]:
    """The CapsuleFits of the parts of the body of frame (named frame, or frame_1, frame_2... if split, with
    "_" appended while a name is in taken; the names are added to taken)."""
    if len(parts) > 1:
        after = sum(p.capsule.volume for p in parts) / whole.hull_volume if whole.hull_volume > 0 else math.inf
        notes = [f"split in {len(parts)} (volume ratio {whole.ratio:.1f} -> {after:.1f})", *notes]
    fits = []
    for i, part in enumerate(parts):
        label = frame if len(parts) == 1 else f"{frame}_{i + 1}"
        while label in taken:
            label += "_"
        taken.add(label)
        raw = np.vstack([u.raw for u in part.units])
        links = tuple(dict.fromkeys(link for u in part.units for link in u.links))
        enclosed = enclosed_fraction(raw, part.capsule) if len(raw) else 1.0
        fits.append(CapsuleFit(label, frame, part.capsule, links, _source(part.units), len(raw), enclosed,
                               part.ratio, "; ".join(notes)))
    return fits


def fit_capsules(model: pin.Model, collision: pin.GeometryModel, visual: pin.GeometryModel | None = None, *,
                 merge_below: float = 0.03, split_above: float = 2.5, max_split: int = 3,
                 directions: int = 200) -> list[CapsuleFit]:
    """Capsules enclosing a robot's geometry, in model joint order: one per body (the links joined by
    fixed joints, with the geometry of each: collision, or visual for a link without collision geometry),
    in the body's first BODY frame; bodies without geometry get none.

    A 1-DoF body whose geometry extent (largest distance between two points) is < merge_below (m) is
    merged into its parent body: its points, moved through its joint's range (samples at most
    SWEEP_STEP apart, pushed out radially for a revolute joint so the arcs between are enclosed), are
    added to the parent's. A body whose capsule's volume ratio is > split_above is split, by planes
    across the capsule axis or by groups of its geometries, in up to max_split capsules, if that lowers
    its total capsule volume by >= 25 %. directions: see :func:`enclosing_capsule`.
    """
    check_model(model)
    for name, geometry in (("collision", collision), ("visual", visual)):
        if not (isinstance(geometry, pin.GeometryModel) or (name == "visual" and geometry is None)):
            raise ValueError(f"{name} must be a pinocchio.GeometryModel{' or None' * (name == 'visual')}, "
                             f"got {geometry!r}")
    merge_below = scalar("merge_below", merge_below)
    if not (isinstance(split_above, float) and split_above == math.inf):
        split_above = positive("split_above", split_above)
    max_split = integer("max_split", max_split, 1)
    directions = integer("directions", directions, 1)
    units = _link_units(model, collision, visual)
    notes = _merge_tiny(model, units, merge_below)
    taken = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    fits: list[CapsuleFit] = []
    for j in sorted(units):
        frame = model.frames[_body_frame(model, j)].name
        taken.discard(frame)
        whole = _fit_part(tuple(units[j]), directions, True)
        parts = _split(whole, split_above, max_split, directions)
        fits += _fits(frame, whole, parts, notes.get(j, []), taken)
    return fits
