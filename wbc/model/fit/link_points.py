"""A robot's link geometry as point sets: the points of each coal shape whose convex hull contains
it, and each body's geometry as convex units in its body frame (collision geometry, visual geometry
for the links without); the input of the capsule fits (SI units, m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import coal
import numpy as np
import pinocchio as pin

from wbc.model.fit.capsule import _fibonacci, _hull_vertices, _vector
from wbc.model.urdf import MAX_SCALE, MIN_SCALE

CIRCLE_SIDES = 32  # sides of the polygons circumscribing the circles of cylinders and cones
BALL_POINTS = 100  # points of the polyhedron circumscribing a sphere


@cache
def _unit_ball() -> np.ndarray:
    """Points (BALL_POINTS, 3) whose convex hull contains the unit ball: a Fibonacci sphere pushed out
    so that the nearest facet plane of its hull is at distance 1."""
    from scipy.spatial import ConvexHull  # on first use (tests/test_layers.py, OPTIONAL)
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


@dataclass(frozen=True)
class _Unit:
    """One convex piece of a body's geometry, in the body frame (m): the vertices hull (m, 3) of a
    convex set that contains the points raw (n, 3) that its enclosure is reported on."""

    links: tuple[str, ...]
    sources: frozenset[str]
    hull: np.ndarray
    raw: np.ndarray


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
        where = f"{what}: geometry object {go.name!r} of link {frame.name!r}" + (
            f" (mesh {go.meshPath!r})" if isinstance(go.geometry, coal.BVHModelBase | coal.ConvexBase) else "")
        try:
            raw = shape_points(go.geometry)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        bad = int((~np.isfinite(raw).all(axis=1)).sum())
        if bad:
            raise ValueError(f"{where}: {bad} of its {len(raw)} vertices are not finite (NaN or inf); repair or "
                             "re-export the mesh")
        scale = np.abs(np.asarray(go.meshScale, dtype=float))
        if not np.all((scale >= MIN_SCALE) & (scale <= MAX_SCALE)):
            raise ValueError(f"{where}: mesh scale {np.asarray(go.meshScale).tolist()} is outside the accepted "
                             f"range: each factor's magnitude in [{MIN_SCALE:g}, {MAX_SCALE:g}]")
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
