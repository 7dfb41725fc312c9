"""A minimal-volume capsule around a point set, and the point-set measures of a fit (SI units, m).

:func:`enclosing_capsule` finds the capsule by an axis search; :func:`hull_volume` and
:func:`enclosed_fraction` measure how well a capsule fits the points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wbc.checks import integer, numbers, scalar, vector

RADIUS_FLOOR = 1e-4  # m, smallest radius of a fitted capsule (a single point or points on a line)
INFLATE = 1e-6  # relative growth of a fitted radius, so that rounding leaves no input point outside
_MEC_ITERATIONS = 100
_REFINE_ROUNDS = 40
_REFINE_STEP = 1e-3  # rad, angular step at which the local refinement of an axis stops
_REFINE_BEST = 3  # distinct best axes of the coarse search refined
_SEARCH_GRIDS = (17, 9)  # radius grids of an axis in the search (relative resolution ~1.5e-2 of the range)
_FINAL_GRIDS = (17, 9, 9, 9)  # and of the axis found (~1.5e-3)
_SEARCH_POINTS = 400  # hull vertices beyond which the axis search runs on extreme points only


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
    from scipy.spatial import ConvexHull, QhullError  # on first use (tests/test_layers.py, OPTIONAL)
    if len(points) > 4:
        for options in (None, "QJ"):
            try:
                return points[ConvexHull(points, qhull_options=options).vertices]
            except (QhullError, ValueError):
                pass
    return np.unique(points, axis=0)


def hull_volume(points) -> float:
    """Volume (m^3) of the convex hull of points (n, 3); 0 for a flat set (coplanar within rounding)."""
    from scipy.spatial import ConvexHull, QhullError  # on first use (tests/test_layers.py, OPTIONAL)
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
