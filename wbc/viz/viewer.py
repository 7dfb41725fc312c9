"""Meshcat views of the robot, its skeleton and what the avoidance does: live, and as a
self-contained HTML replay of a simulation :class:`wbc.Log`.

What is drawn (docs/visualisation.md):

- the robot's visual shapes from its URDF (``robot.geometry("visual")``): boxes, spheres, cylinders,
  capsules, cones, ellipsoids and meshes (STL, DAE, OBJ: whatever pinocchio loaded), in the URDF's
  material colour, else a neutral grey;
- the skeleton capsules, coloured by their smallest clearance c to any other segment: blue-grey for
  c >= d_start, yellow for c < d_start, orange below 2/3 d_start, red below 1/3 d_start;
- the two collision points of every pair within d_start (small dark spheres);
- the repulsion forces h n on those points as arrows, FORCE_SCALE m per N (0.5 m for 50 N);
- the TCP targets of the impedance tasks (green spheres) and the human-push points: the pushed
  frame's target (magenta sphere) and the push force (magenta arrow) while it acts;
- the external capsules (:class:`wbc.External`, ``externals/<name>``): the static environment in
  grey, the moving ones (a tracked person) in orange, at their own world end points (in a replay,
  the Log's ``externals`` rows; live, where they were at the update).

Meshes are sent as triangle lists (meshcat's ``TriangularMeshGeometry``) taken from the
triangles pinocchio loaded (the coal BVH of each GeometryObject, its meshScale already applied),
not as the mesh files: one path for every format (STL, DAE, OBJ), mirrored scales drawn right side
out, and a bounded size (Baxter's DAE files are 26 MB of XML). A mesh of more than MESH_TRIANGLES
triangles is decimated by vertex clustering to at most that many; if all meshes of a scene together
still have more than SCENE_TRIANGLES, the largest ones are decimated further to one common cap that
keeps the sum within it. A triangle costs about 24 bytes of HTML (float32 vertices, uint32 indices,
base64), so the meshes of one scene take at most about 6 MB: a snapshot of Baxter (409 k triangles
loaded, 250 k drawn) is 6.9 MB, one of Talos (159 k loaded, 155 k drawn) 4.8 MB; a replay adds its
frames (a 5 s replay at 30 fps: 7.7 MB and 5.8 MB).
The viewer computes smooth per-vertex normals.

The camera looks at the centre of the bounding box of the robot at its neutral posture (the
capsules and the visual shapes) and of the static environment's capsules, from the front (+x) and
the right (-y), a little above, at the distance where the box's circumscribed sphere fills
meshcat's vertical field of view (CAMERA_FOV, meshcat's default camera).

One :class:`SceneBuilder` produces the meshcat objects and, for a configuration and its overlays,
the per-frame updates; :class:`LiveViewer` sends them to a meshcat server of its own, a subprocess
whose web (HTTP and WebSocket) and ZeroMQ ports listen on 127.0.0.1 only, from a thread of its own
at a display rate decoupled from the control loop; :func:`replay_html` turns them into a meshcat
animation inside one HTML file that needs no server.
"""

from __future__ import annotations

import atexit
import base64
import os
import select
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import coal
import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
import zmq
from meshcat.animation import Animation
from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
from meshcat.path import Path as MPath
from meshcat.visualizer import ViewerWindow

from wbc.checks import check_robot, output_file, positive
from wbc.collision.pairs import PairEvaluator
from wbc.model.robot import Robot

FORCE_SCALE = 0.01  #: arrow length per force (m/N)
LEVEL_COLOURS = (0x8FA3B8, 0xF2D13A, 0xF28C28, 0xE0301E)  #: capsule colours, far to near
TARGET_COLOUR = 0x2BB673
PUSH_COLOUR = 0xD63CC8
POINT_COLOUR = 0x222222
FORCE_COLOUR = 0xE0301E
NEUTRAL_GREY = 0xA8A8A8  #: colour of a visual shape whose URDF gives no material
STATIC_COLOUR = 0x7F8C8D  #: colour of the static environment's capsules
MOVING_COLOUR = 0xFF8C1A  #: colour of the moving external capsules
MESH_TRIANGLES = 20_000  #: most triangles drawn for one mesh (larger ones are decimated)
SCENE_TRIANGLES = 250_000  #: most triangles drawn for all meshes of a scene together
CAMERA_FOV = 75.0  #: vertical field of view of meshcat's default camera (deg)
CAMERA_DIRECTION = (0.82, -0.44, 0.37)  #: from the box centre towards the camera (front, right, above)
SCENE_GROUPS = ("Grid", "Axes", "robot", "skeleton", "externals", "points", "forces", "targets", "pushes")  #: shifted
HOST = "127.0.0.1"  #: the only address the LiveViewer's meshcat server listens on

_Y = np.array([0.0, 1.0, 0.0])


def clearance_level(c: float, d_start: float) -> int:
    """0 (c >= d_start), 1 (c >= 2/3 d_start), 2 (c >= 1/3 d_start) or 3; d_start > 0 (m)."""
    return _level(c, positive("d_start", d_start))


def _level(c: float, d_start: float) -> int:
    """clearance_level without the check of d_start (SceneBuilder's, checked once)."""
    if c >= d_start:
        return 0
    if c >= 2.0 * d_start / 3.0:
        return 1
    if c >= d_start / 3.0:
        return 2
    return 3


def _align_y(direction: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) taking +Y to the unit vector along direction (meshcat cylinders run along Y)."""
    n = np.linalg.norm(direction)
    if n < 1e-12:
        return np.eye(3)
    return pin.Quaternion.FromTwoVectors(_Y, direction / n).matrix()


def _pose(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def _material(colour: int, opacity: float = 1.0) -> mg.MeshLambertMaterial:
    return mg.MeshLambertMaterial(color=colour, opacity=opacity, transparent=opacity < 1.0)


def _colour(rgb) -> int:
    return int(np.dot((np.clip(np.asarray(rgb[:3], dtype=float), 0, 1) * 255).round().astype(int), [65536, 256, 1]))


def decimate_mesh(vertices: np.ndarray, faces: np.ndarray, max_triangles: int) -> tuple[np.ndarray, np.ndarray]:
    """A mesh of at most max_triangles triangles like vertices (n, 3) and faces (m, 3): unchanged if
    it is small enough, else vertex clustering on the finest cubic grid (found by bisection on the
    number of cells along the longest side) that leaves at most max_triangles; every cell's vertices
    become their mean, collapsed and repeated triangles are dropped, and the winding is kept."""
    V = np.asarray(vertices, dtype=float).reshape(-1, 3)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    max_triangles = int(max_triangles)
    if len(F) <= max_triangles:
        return V, F
    lo, extent = V.min(axis=0), float(np.ptp(V, axis=0).max())
    if not extent > 0.0 or max_triangles < 1:
        return V[:0], F[:0]
    best, low, high = None, 2, 4096
    while low <= high:
        cells = (low + high) // 2
        mesh = _cluster(V, F, lo, extent / cells)
        if len(mesh[1]) <= max_triangles:
            best, low = mesh, cells + 1
        else:
            high = cells - 1
    return best if best is not None else (V[:0], F[:0])


def _cluster(V: np.ndarray, F: np.ndarray, origin: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    key = np.floor((V - origin) / cell).astype(np.int64)
    side = int(key.max()) + 1
    _, inverse = np.unique((key[:, 0] * side + key[:, 1]) * side + key[:, 2], return_inverse=True)
    inverse = inverse.reshape(-1)
    counts = np.bincount(inverse)
    centre = np.zeros((len(counts), 3))
    np.add.at(centre, inverse, V)
    centre /= counts[:, None]
    G = inverse[F]
    G = G[(G[:, 0] != G[:, 1]) & (G[:, 1] != G[:, 2]) & (G[:, 0] != G[:, 2])]
    G = np.take_along_axis(G, (np.argmin(G, axis=1)[:, None] + np.arange(3)) % 3, axis=1)  # same winding
    n = len(counts)
    if n < 2_000_000:  # one int64 per triangle
        _, first = np.unique((G[:, 0] * n + G[:, 1]) * n + G[:, 2], return_index=True)
    else:
        _, first = np.unique(G, axis=0, return_index=True)
    G = G[np.sort(first)]
    used, G = np.unique(G, return_inverse=True)
    return centre[used], G.reshape(-1, 3)


def _capsule_mesh(radius: float, half_length: float, n: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A capsule along z (coal's): n segments around, n // 4 rings per hemisphere; outward winding."""
    m = max(2, n // 4)
    rings = [(half_length + radius * np.cos(t), radius * np.sin(t)) for t in np.linspace(0, np.pi / 2, m + 1)[1:]]
    rings += [(-z, r) for z, r in reversed(rings)]
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    V = [[0.0, 0.0, half_length + radius]]
    for z, r in rings:
        V += [[r * np.cos(a), r * np.sin(a), z] for a in phi]
    V.append([0.0, 0.0, -half_length - radius])
    F, k = [], np.arange(n)
    F += [[0, 1 + i, 1 + j] for i, j in zip(k, np.roll(k, -1), strict=True)]
    for ring in range(len(rings) - 1):
        a, b = 1 + ring * n, 1 + (ring + 1) * n
        for i, j in zip(k, np.roll(k, -1), strict=True):
            F += [[a + i, b + i, b + j], [a + i, b + j, a + j]]
    last, bottom = 1 + (len(rings) - 1) * n, len(V) - 1
    F += [[last + i, bottom, last + j] for i, j in zip(k, np.roll(k, -1), strict=True)]
    return np.array(V), np.array(F)


_TRIANGLES: dict = {}  # (mesh path, scale, vertices, triangles) -> (V, F) as loaded
_DRAWN: dict = {}  # (that key, max triangles) -> (V float32, F uint32) as drawn


def _mesh_key(go) -> tuple:
    geom = go.geometry
    return (str(go.meshPath), tuple(np.asarray(go.meshScale, dtype=float)), int(geom.num_vertices),
            int(geom.num_tris))


def _bvh_arrays(go) -> tuple[np.ndarray, np.ndarray]:
    """The triangles pinocchio loaded for a mesh GeometryObject (its coal BVH), in the object's
    frame with its meshScale applied; wound outwards again if the scale mirrors. Kept per mesh
    file and scale for the next scene."""
    key = _mesh_key(go)
    if key not in _TRIANGLES:
        geom = go.geometry
        V = np.array(geom.vertices(), dtype=float).reshape(-1, 3)
        F = np.array([[t[0], t[1], t[2]] for t in map(geom.tri_indices, range(geom.num_tris))],
                     dtype=np.int64).reshape(-1, 3)
        if len(V) == 0 or len(F) == 0:
            raise ValueError("the mesh has no triangles")
        if F.min() < 0 or F.max() >= len(V):
            raise ValueError("the mesh's triangles index missing vertices")
        if not np.isfinite(V).all():
            raise ValueError("the mesh has vertices that are not finite")
        if np.prod(np.asarray(go.meshScale, dtype=float)) < 0:
            F = F[:, ::-1].copy()
        if len(_TRIANGLES) > 256:
            _TRIANGLES.clear()
        _TRIANGLES[key] = V, F
    return _TRIANGLES[key]


def _drawn_mesh(go, max_triangles: int) -> tuple[np.ndarray, np.ndarray]:
    key = (_mesh_key(go), int(max_triangles))
    if key not in _DRAWN:
        V, F = decimate_mesh(*_bvh_arrays(go), max_triangles)
        if len(F) == 0:
            raise ValueError("the mesh has no triangles left after decimation")
        if len(_DRAWN) > 256:
            _DRAWN.clear()
        _DRAWN[key] = V.astype(np.float32), F.astype(np.uint32)
    return _DRAWN[key]


def _is_mesh(go) -> bool:
    return isinstance(go.geometry, coal.BVHModelBase)


def _local_box(go, mesh_vertices: np.ndarray | None) -> np.ndarray:
    """The 8 corners (8, 3) of a shape's box in its own frame."""
    geom, kind = go.geometry, type(go.geometry).__name__
    if mesh_vertices is not None:
        lo, hi = mesh_vertices.min(axis=0), mesh_vertices.max(axis=0)
    elif kind == "Box":
        hi = np.asarray(geom.halfSide, dtype=float)
        lo = -hi
    elif kind == "Sphere":
        lo, hi = -np.full(3, geom.radius), np.full(3, geom.radius)
    elif kind in ("Cylinder", "Cone", "Capsule"):
        h = geom.halfLength + (geom.radius if kind == "Capsule" else 0.0)
        hi = np.array([geom.radius, geom.radius, h])
        lo = -hi
    elif kind == "Ellipsoid":
        hi = np.asarray(geom.radii, dtype=float)
        lo = -hi
    else:
        return np.zeros((0, 3))
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _primitive(geom) -> tuple[object, np.ndarray]:
    """(meshcat geometry, rotation (3, 3) from it to the coal shape's frame) of a primitive shape
    (coal's round shapes run along z, meshcat's along y)."""
    kind = type(geom).__name__
    to_z = pin.utils.rotate("x", np.pi / 2)
    if kind == "Box":
        return mg.Box(list(2 * np.asarray(geom.halfSide, dtype=float))), np.eye(3)
    if kind == "Sphere":
        return mg.Sphere(geom.radius), np.eye(3)
    if kind == "Cylinder":
        return mg.Cylinder(2 * geom.halfLength, geom.radius), to_z
    if kind == "Cone":
        return mg.Cylinder(2 * geom.halfLength, radiusTop=0.0, radiusBottom=geom.radius), to_z
    if kind == "Ellipsoid":
        return mg.Ellipsoid(list(np.asarray(geom.radii, dtype=float))), np.eye(3)
    if kind == "Capsule":
        return mg.TriangularMeshGeometry(*_capsule_mesh(geom.radius, geom.halfLength)), np.eye(3)
    raise ValueError(f"meshcat cannot draw a {kind}")


def _mesh_budget(sizes: dict[int, int]) -> dict[int, int]:
    """The most triangles to draw per mesh: at most MESH_TRIANGLES each, and the largest cap
    common to all meshes that keeps their sum within SCENE_TRIANGLES (the small meshes stay whole,
    the large ones give up triangles)."""
    cap = MESH_TRIANGLES
    if sum(min(n, cap) for n in sizes.values()) > SCENE_TRIANGLES:
        low, high = 12, cap
        while low < high:
            mid = (low + high + 1) // 2
            low, high = (mid, high) if sum(min(n, mid) for n in sizes.values()) <= SCENE_TRIANGLES else (low, mid - 1)
        cap = low
    return {i: min(n, cap) for i, n in sizes.items()}


def _fit_camera(lo: np.ndarray, hi: np.ndarray, margin: float = 1.08) -> tuple[np.ndarray, np.ndarray]:
    """(target, position) of a camera that sees the box [lo, hi] whole: the target at the box's
    centre, the camera along CAMERA_DIRECTION (up +z) at the least distance where every corner is
    within CAMERA_FOV both up-down and left-right (the vertical field of view, the narrower one
    on a screen wider than tall), with margin on the angles' tangents."""
    centre = 0.5 * (lo + hi)
    half = np.maximum(0.5 * (hi - lo), 0.025)
    back = np.asarray(CAMERA_DIRECTION, dtype=float)
    back /= np.linalg.norm(back)
    right = np.cross(-back, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, -back)
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * half
    tan = np.tan(np.radians(CAMERA_FOV) / 2) / margin
    # a corner u (from the centre) is seen at depth D - u.back, off-axis by u.right and u.up
    need = np.maximum(np.abs(corners @ right), np.abs(corners @ up)) / tan + corners @ back
    distance = float(need.max())
    return centre, centre + distance * back


@dataclass
class Update:
    """A change to one scene path: its pose (4, 4), visibility and scale (3,), each None if unchanged."""

    path: str
    pose: np.ndarray | None = None
    visible: bool | None = None
    scale: list[float] | None = None


@dataclass
class Overlay:
    """What is drawn on top of the robot at one instant.

    repulsion: (pairs,) repulsion magnitude h per pair (N); targets: {name: position (3,)};
    pushes: {name: (frame, target (3,), force (3,))}; externals: (E, 2, 3) world end points a, b (m)
    of the robot's external capsules, None: where they are now.
    """

    repulsion: np.ndarray | None = None
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    pushes: dict[str, tuple[str, np.ndarray, np.ndarray]] = field(default_factory=dict)
    externals: np.ndarray | None = None


class SceneBuilder:
    """The meshcat objects for a robot and the updates that pose them.

    Args:
        robot: the robot.
        d_start: the avoidance's starting clearance (m), for the colours and the collision points.
        targets, pushes: names of the TCP targets and human pushes that will be drawn.
        visual: the shapes to draw under the capsules, default ``robot.geometry("visual")`` (the
            URDF's visual shapes on robot.model; none for a robot without URDF).

    Attributes:
        skipped: [(geometry object name, reason)] of the visual shapes that are not drawn (a mesh
            that could not be read or has no triangles, a shape meshcat cannot draw such as a plane);
            ("visual geometry", reason) if the robot's visual geometry could not be built at all.
        drawn: names of the visual shapes that are drawn, each at ``robot/<name>/shape``.
        bounds: (lo (3,), hi (3,)) of the bounding box of the robot at its neutral posture and of
            the static external capsules (m).
        camera_target, camera_position: where the camera looks and where it is (world, m).
        world_shift: the transform (4, 4) of the scene's top-level groups, see :meth:`objects`.
    """

    def __init__(self, robot: Robot, d_start: float = 0.30, targets=(), pushes=(), visual=None):
        self.robot = robot = check_robot(robot)
        self.d_start = positive("d_start", d_start)
        self.skipped: list[tuple[str, str]] = []
        if visual is None:
            try:
                visual = robot.geometry("visual")
            except Exception as exc:  # a URDF whose meshes cannot be read: draw the skeleton alone
                self.skipped.append(("visual geometry", f"{type(exc).__name__}: {exc}"))
                visual = pin.GeometryModel()
        elif not isinstance(visual, pin.GeometryModel):
            raise ValueError(f"visual must be a pinocchio GeometryModel, got {visual!r}")
        self.visual = visual
        self.data = robot.model.createData()
        self.gdata = pin.GeometryData(self.visual)
        self.pairs = PairEvaluator(robot)
        # the scene's own end points, so that it poses the externals where an overlay has them
        # without moving the robot's (whose arrays External.set writes)
        sk = robot.skeleton
        ends = sk.local_ends.copy()
        self.pairs.kernel_args = tuple(ends if a is self.pairs.local_ends else a for a in self.pairs.kernel_args)
        self.pairs.local_ends = self._local_ends = ends
        self._ext = np.flatnonzero(sk.external)  #: segment indices of the externals
        self._moving = np.array([not e.static for e in sk.externals], dtype=bool)  #: (E,)
        self.target_names = list(targets)
        self.push_names = list(pushes)
        self._pair_index = robot.skeleton.pair_index
        self._shapes = self._build_shapes()
        self.drawn = [self.visual.geometryObjects[i].name for i, *_ in self._shapes]
        self.bounds = self._neutral_bounds()
        self.camera_target, self.camera_position = _fit_camera(*self.bounds)
        self.world_shift = _pose(np.eye(3), -self.camera_target)  #: see objects()

    def _build_shapes(self) -> list[tuple[int, object, np.ndarray, object, np.ndarray | None]]:
        """[(geometry index, meshcat geometry, fixed rotation (3, 3), material, mesh vertices or
        None)] of the visual shapes that can be drawn; the others go to skipped."""
        objs = self.visual.geometryObjects
        meshes = {}
        for i, go in enumerate(objs):
            if _is_mesh(go):
                try:
                    meshes[i] = len(_bvh_arrays(go)[1])
                except Exception as exc:
                    self.skipped.append((go.name, f"{type(exc).__name__}: {exc}"))
        budget = _mesh_budget(meshes)
        shapes = []
        for i, go in enumerate(objs):
            if _is_mesh(go) and i not in meshes:
                continue
            try:
                if i in meshes:
                    V, F = _drawn_mesh(go, budget[i])
                    shape, fix, local = mg.TriangularMeshGeometry(V, F), np.eye(3), _bvh_arrays(go)[0]
                else:
                    shape, fix = _primitive(go.geometry)
                    local = None
                rgba = np.asarray(go.meshColor, dtype=float) if go.overrideMaterial else None
                if rgba is not None and not np.isfinite(rgba).all():
                    rgba = None
                colour = NEUTRAL_GREY if rgba is None else _colour(rgba)
                opacity = 1.0 if rgba is None else float(np.clip(rgba[3], 0.05, 1.0))
                shapes.append((i, shape, fix, _material(colour, opacity), local))
            except Exception as exc:
                self.skipped.append((go.name, f"{type(exc).__name__}: {exc}"))
        return shapes

    def _neutral_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        robot = self.robot
        qm = robot.full(robot.neutral())
        self.pairs.evaluate_model(qm, copy=False)
        keep = np.ones(len(robot.skeleton.segments), dtype=bool)
        keep[self._ext[self._moving]] = False
        r = robot.skeleton.radius[keep, None]
        A, B = self.pairs.end_a[keep], self.pairs.end_b[keep]
        points = [A - r, A + r, B - r, B + r]
        pin.forwardKinematics(robot.model, self.data, qm)
        pin.updateGeometryPlacements(robot.model, self.data, self.visual, self.gdata)
        for i, _, _, _, local in self._shapes:
            corners = _local_box(self.visual.geometryObjects[i], local)
            M = self.gdata.oMg[i]
            points.append(corners @ M.rotation.T + M.translation)
        P = np.vstack(points)
        P = P[np.isfinite(P).all(axis=1)]
        if len(P) == 0:
            return np.full(3, -0.5), np.full(3, 0.5)
        return P.min(axis=0), P.max(axis=0)

    def objects(self) -> list:
        """meshcat commands that aim the camera (the first two), shift the scene so that the
        camera's target is meshcat's origin, and create every object (robot, capsules, markers).

        meshcat's orbit controls turn about the origin of /Cameras/default but look at the world
        origin, so the camera stays at the origin and the scene moves instead: every top-level group
        of ours and meshcat's grid and axes get the transform ``world_shift`` (a translation by
        -camera_target); the paths' own poses stay in the robot's world coordinates."""
        d = self.camera_position - self.camera_target  # the camera sits in meshcat's Y-up "rotated" frame
        cmds = [SetTransform(np.eye(4), MPath(("Cameras", "default"))),
                SetProperty("position", [float(d[0]), float(d[2]), float(-d[1])],
                            MPath(("Cameras", "default", "rotated", "<object>")))]
        cmds += [SetTransform(self.world_shift, MPath((group,))) for group in SCENE_GROUPS]
        for i, shape, fix, material, _ in self._shapes:
            path = MPath(("robot", self.visual.geometryObjects[i].name, "shape"))
            cmds.append(SetObject(shape, material, path))
            if not np.array_equal(fix, np.eye(3)):
                cmds.append(SetTransform(_pose(fix, np.zeros(3)), path))
        sk = self.robot.skeleton
        for k, e in zip(self._ext, sk.externals, strict=True):
            mat = _material(STATIC_COLOUR if e.static else MOVING_COLOUR, 0.6)
            cmds.append(SetObject(mg.Cylinder(1.0, e.radius), mat, MPath(("externals", e.name, "body", "mesh"))))
            for end in ("a", "b"):
                cmds.append(SetObject(mg.Sphere(e.radius), mat, MPath(("externals", e.name, end))))
            if e.static:
                cmds += _commands(_external_updates(e.name, self._local_ends[0, k], self._local_ends[1, k]))
        for seg in sk.segments[:len(sk.segments) - len(sk.externals)]:
            length = seg.length
            for level, colour in enumerate(LEVEL_COLOURS):
                base = ("skeleton", seg.name, str(level))
                mat = _material(colour, 0.45)
                cmds.append(SetObject(mg.Cylinder(max(length, 1e-6), seg.radius), mat, MPath(base + ("body",))))
                for end, y in (("a", -length / 2), ("b", length / 2)):
                    p = MPath(base + (end,))
                    cmds.append(SetObject(mg.Sphere(seg.radius), mat, p))
                    cmds.append(SetTransform(_pose(np.eye(3), np.array([0.0, y, 0.0])), p))
        for k in range(len(self.robot.skeleton.pairs)):
            for side in ("a", "b"):
                cmds.append(SetObject(mg.Sphere(0.02), _material(POINT_COLOUR), MPath(("points", str(k), side))))
                cmds += _arrow_objects(("forces", str(k), side), FORCE_COLOUR)
        for name in self.target_names:
            cmds.append(SetObject(mg.Sphere(0.02), _material(TARGET_COLOUR, 0.8), MPath(("targets", name))))
        for name in self.push_names:
            cmds.append(SetObject(mg.Sphere(0.025), _material(PUSH_COLOUR, 0.8), MPath(("pushes", name, "target"))))
            cmds += _arrow_objects(("pushes", name, "force"), PUSH_COLOUR)
        return cmds

    def updates(self, q: np.ndarray, overlay: Overlay | None = None) -> list[Update]:
        """The poses and visibilities for configuration q (nv,) and its overlay (the moving
        externals at ``overlay.externals``, else where they are now)."""
        robot, out = self.robot, []
        sk = robot.skeleton
        ext = overlay.externals if overlay is not None and overlay.externals is not None else \
            np.swapaxes(sk.local_ends[:, self._ext], 0, 1)
        ext = np.asarray(ext, dtype=float)
        if ext.shape != (len(self._ext), 2, 3):
            raise ValueError(f"overlay.externals must be the end points ({len(self._ext)}, 2, 3) of the robot's "
                             f"externals {[e.name for e in sk.externals]} (m), got shape {ext.shape}")
        self._local_ends[:, self._ext] = np.swapaxes(ext, 0, 1)
        qm = robot.full(q)
        pin.forwardKinematics(robot.model, self.data, qm)
        pin.updateGeometryPlacements(robot.model, self.data, self.visual, self.gdata)
        objs = self.visual.geometryObjects
        for i, *_ in self._shapes:
            out.append(Update(f"robot/{objs[i].name}", pose=self.gdata.oMg[i].homogeneous))
        res = self.pairs.evaluate_model(qm, copy=False)
        seg_min = np.full(len(sk.segments), np.inf)
        np.minimum.at(seg_min, self._pair_index[:, 0], res.clearance)
        np.minimum.at(seg_min, self._pair_index[:, 1], res.clearance)
        A, B = self.pairs.end_a, self.pairs.end_b
        for k in self._ext[self._moving]:
            out += _external_updates(sk.segments[k].name, A[k], B[k])
        for k, seg in enumerate(sk.segments[:len(sk.segments) - len(sk.externals)]):
            a, b = A[k], B[k]
            pose = _pose(_align_y(b - a), 0.5 * (a + b))
            level = _level(seg_min[k], self.d_start)
            for lv in range(len(LEVEL_COLOURS)):
                path = f"skeleton/{seg.name}/{lv}"
                out.append(Update(path, pose=pose if lv == level else None, visible=lv == level))
        h = overlay.repulsion if overlay is not None and overlay.repulsion is not None else None
        for k in range(len(sk.pairs)):
            active = res.clearance[k] < self.d_start
            for side, p, sign in (("a", res.pa[k], 1.0), ("b", res.pb[k], -1.0)):
                out.append(Update(f"points/{k}/{side}", pose=_pose(np.eye(3), p) if active else None,
                                  visible=bool(active)))
                f = sign * (h[k] if h is not None else 0.0) * res.normal[k]
                out += _arrow_updates(f"forces/{k}/{side}", p, f, bool(active and h is not None and h[k] > 1e-6))
        if overlay is not None:
            for name in self.target_names:
                p = overlay.targets.get(name)
                out.append(Update(f"targets/{name}", pose=None if p is None else _pose(np.eye(3), p),
                                  visible=p is not None))
            for name in self.push_names:
                frame, target, force = overlay.pushes.get(name, (None, None, np.zeros(3)))
                on = frame is not None and np.linalg.norm(force) > 1e-6
                out.append(Update(f"pushes/{name}/target", pose=None if target is None else _pose(np.eye(3), target),
                                  visible=target is not None))
                origin = np.zeros(3)
                if frame is not None:
                    origin = pin.updateFramePlacement(robot.model, self.data, robot.frame_id(frame)).translation
                out += _arrow_updates(f"pushes/{name}/force", origin, force, bool(on))
        return out


def _arrow_objects(path: tuple[str, ...], colour: int) -> list:
    """An arrow along +Y of unit length: a shaft (scaled to the length) and a head (moved to its tip)."""
    mat = _material(colour)
    shaft = MPath(path + ("shaft", "mesh"))
    head = MPath(path + ("head", "mesh"))
    return [SetObject(mg.Cylinder(1.0, 0.008), mat, shaft), SetTransform(_pose(np.eye(3), [0, 0.5, 0]), shaft),
            SetObject(mg.Cylinder(0.04, radiusTop=0.0, radiusBottom=0.018), mat, head),
            SetTransform(_pose(np.eye(3), [0, -0.02, 0]), head)]


def _arrow_updates(path: str, origin: np.ndarray, force: np.ndarray, visible: bool) -> list[Update]:
    if not visible:
        return [Update(f"{path}/shaft", visible=False), Update(f"{path}/head", visible=False)]
    length = max(float(np.linalg.norm(force)) * FORCE_SCALE, 1e-4)
    R = _align_y(force)
    return [Update(f"{path}/shaft", pose=_pose(R, origin), visible=True, scale=[1.0, length, 1.0]),
            Update(f"{path}/head", pose=_pose(R, origin + length * (R @ _Y)), visible=True)]


def _external_updates(name: str, a: np.ndarray, b: np.ndarray) -> list[Update]:
    """The poses of an external capsule's parts for its end points a, b (3,) (m): the unit
    cylinder ``body`` stretched to |b - a| along its axis, the spheres ``a`` and ``b``."""
    length = max(float(np.linalg.norm(b - a)), 1e-6)
    return [Update(f"externals/{name}/body", pose=_pose(_align_y(b - a), 0.5 * (a + b)), scale=[1.0, length, 1.0]),
            Update(f"externals/{name}/a", pose=_pose(np.eye(3), a)),
            Update(f"externals/{name}/b", pose=_pose(np.eye(3), b))]


def _commands(updates: list[Update]) -> list:
    cmds = []
    for u in updates:
        path = MPath(tuple(u.path.split("/")))
        if u.pose is not None:
            cmds.append(SetTransform(u.pose, path))
        if u.visible is not None:
            cmds.append(SetProperty("visible", bool(u.visible), path))
        if u.scale is not None:
            cmds.append(SetProperty("scale", list(u.scale), path))
    return cmds


def overlay_from_log(log, i: int) -> Overlay:
    """The overlay of tick i of a simulation Log."""
    pushes = {name: (log.force_frames.get(name), log.force_targets.get(name), log.forces[name][i])
              for name in log.forces}
    externals = getattr(log, "externals", None)
    return Overlay(repulsion=None if log.repulsion is None else log.repulsion[i],
                   targets={name: p[i] for name, p in log.targets.items()}, pushes=pushes,
                   externals=None if externals is None else externals[i])


def _check_log_externals(log, robot: Robot) -> None:
    """A Log that recorded externals must have recorded this robot's."""
    if getattr(log, "externals", None) is None:
        return
    names = [e.name for e in check_robot(robot).skeleton.externals]
    if list(log.external_names) != names:
        raise ValueError(f"log: its externals {list(log.external_names)} are not the robot's {names}; replay a log "
                         "with the robot it was simulated with")


def replay_html(log, robot: Robot, path: str | Path | None = None, fps: float = 30.0) -> str:
    """A self-contained HTML page (meshcat viewer and an animation of the run) for a Log; written to
    path if given. Frames are taken every 1/fps s of simulated time."""
    fps = positive("fps", fps)
    _check_log_externals(log, robot)
    d_start = log.d_start if log.d_start is not None else 0.30
    scene = SceneBuilder(robot, d_start, targets=list(log.targets), pushes=list(log.forces))
    cmds = scene.objects()
    dt = float(log.t[1] - log.t[0]) if len(log.t) > 1 else 1.0 / fps
    step = max(1, int(round(1.0 / (fps * dt))))
    anim = Animation(default_framerate=fps)
    first = scene.updates(log.q[0], overlay_from_log(log, 0))
    cmds += _commands(first)
    for frame, i in enumerate(range(0, len(log.t), step)):
        for u in scene.updates(log.q[i], overlay_from_log(log, i)):
            clip = anim.at_frame(_Root(), frame)[u.path]
            if u.pose is not None:
                clip.set_transform(u.pose)
            if u.visible is not None:
                clip.set_property("visible", "boolean", bool(u.visible))
            if u.scale is not None:
                clip.set_property("scale", "vector3", list(u.scale))
    cmds.append(SetAnimation(anim, play=True, repetitions=0))
    html = static_html(cmds)
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(html)
    return html


def snapshot_html(log, robot: Robot, i: int, path: str | Path | None = None) -> str:
    """A self-contained HTML page of tick i of a Log (negative from the end), without animation
    (for pictures)."""
    n = len(log.t)
    if isinstance(i, bool | np.bool_) or not isinstance(i, int | np.integer) or not -n <= i < n:
        raise ValueError(f"i must be a tick index of the log, an integer in [-{n}, {n}), got {i!r}")
    _check_log_externals(log, robot)
    d_start = log.d_start if log.d_start is not None else 0.30
    scene = SceneBuilder(robot, d_start, targets=list(log.targets), pushes=list(log.forces))
    html = static_html(scene.objects() + _commands(scene.updates(log.q[i], overlay_from_log(log, i))))
    if path is not None:
        Path(path).write_text(html)
    return html


def preview_html(robot: Robot, q: np.ndarray | None = None, path: str | Path | None = None,
                 d_start: float | None = None) -> str:
    """A self-contained HTML page of the robot's capsules over its meshes at configuration q (nq,)
    (default: the neutral posture), coloured by clearance against d_start (default robot.d_start,
    else 0.30 m); the page ``wbc skeleton --html`` writes, to path (a file in an existing folder)
    if given."""
    check_robot(robot)
    q = robot.neutral() if q is None else robot.check_configuration(q)
    d_start = (robot.d_start or 0.30) if d_start is None else d_start
    path = None if path is None else output_file("path", path)
    scene = SceneBuilder(robot, d_start)
    html = static_html(scene.objects() + _commands(scene.updates(q)))
    if path is not None:
        path.write_text(html)
    return html


class _Root:
    path = MPath(())


def static_html(commands: list) -> str:
    """meshcat's viewer and the commands, as one HTML page that needs no server (the page a meshcat
    server would write for its scene)."""
    js = (Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js").read_text()
    blobs = []
    for cmd in commands:
        data = base64.b64encode(umsgpack.packb(cmd.lower())).decode("ascii")
        blobs.append(f'"{data}"')
    return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>wbc replay</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script>{js}</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var commands = [{",".join(blobs)}];
for (var i = 0; i < commands.length; i++) {{
  var raw = atob(commands[i]);
  var bytes = new Uint8Array(raw.length);
  for (var j = 0; j < raw.length; j++) bytes[j] = raw.charCodeAt(j);
  viewer.handle_command_bytearray(bytes);
}}
</script>
</body>
</html>
"""


_SERVER = """
import os, sys
from meshcat.servers import zmqserver

host = sys.argv[1]


class Bridge(zmqserver.ZMQWebSocketBridge):
    # meshcat's bridge binds its ZeroMQ socket to host but lets tornado listen on every address
    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kw: listen(port, address=host, **kw)
        return app


bridge = Bridge(host=host)
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
null = os.open(os.devnull, os.O_WRONLY)
os.dup2(null, 1)  # nothing more for the parent to read
try:
    bridge.run()
except KeyboardInterrupt:
    pass
"""


def start_server(host: str = HOST, timeout: float = 60.0) -> tuple[subprocess.Popen, str, str]:
    """Start a meshcat server (meshcat's ZMQWebSocketBridge) in a subprocess whose ZeroMQ port
    (6000 or the next free one) and web port (HTTP and WebSocket, 7000 or the next free one) both
    listen on host only; (process, zmq_url, web_url). Stop it with :func:`stop_server`."""
    timeout = positive("timeout", timeout)
    with tempfile.TemporaryFile() as err:  # the server's stderr, read if it does not start
        proc = subprocess.Popen([sys.executable, "-u", "-c", _SERVER, host], stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=err, start_new_session=True)
        out, deadline = b"", time.monotonic() + timeout
        fd = proc.stdout.fileno()
        while out.count(b"\n") < 2:
            left = deadline - time.monotonic()
            ready = select.select([fd], [], [], left)[0] if left > 0 else []
            chunk = os.read(fd, 4096) if ready else b""
            if not chunk:  # not ready: the time is up; ready but empty: its stdout closed, it is exiting
                try:
                    exited = proc.wait(timeout=5) if ready else None
                except subprocess.TimeoutExpired:
                    exited = None
                stop_server(proc)
                err.seek(0)
                why = err.read().decode(errors="replace").strip().splitlines()[-3:]
                how = f"exited with code {exited}" if exited is not None else \
                    f"gave no URLs within {timeout:g} s" if not ready else "closed its output and did not exit"
                raise RuntimeError(f"the meshcat server did not start: it {how}; it printed "
                                   f"{out.decode(errors='replace')!r}, its stderr ends {why!r}")
            out += chunk
    proc.stdout.close()
    urls = dict(line.split("=", 1) for line in out.decode().split() if "=" in line)
    _SERVERS.add(proc)
    return proc, urls["zmq_url"], urls["web_url"]


def stop_server(proc: subprocess.Popen) -> None:
    """Stop a server process started by :func:`start_server` and wait for it to exit."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdout is not None and not proc.stdout.closed:
        proc.stdout.close()
    _SERVERS.discard(proc)


_SERVERS: set[subprocess.Popen] = set()  # started and not stopped yet: stopped when Python exits


@atexit.register
def _stop_servers() -> None:
    for proc in list(_SERVERS):
        stop_server(proc)


class LiveViewer:
    """A live meshcat view, fed by a control loop at any rate and redrawn at ``rate`` Hz.

    ``update(q, overlay)`` only stores a copy of the latest state; a thread of the viewer's own
    sends it to the meshcat server, so viewing never slows control. Unless zmq_url names a server
    to use, the viewer starts its own (:func:`start_server`): a subprocess whose web and ZeroMQ
    ports listen on 127.0.0.1 only (``server_proc``, ``zmq_url``, ``url``). ``close()`` (or
    leaving a ``with`` block) stops the thread and that server.

    Args:
        robot: the robot.
        d_start: the avoidance's starting clearance (m).
        rate: display rate (Hz).
        targets, pushes: names of the TCP targets and pushes in the overlays.
        zmq_url: an existing meshcat server to use instead of starting one.
    """

    def __init__(self, robot: Robot, d_start: float = 0.30, rate: float = 30.0, targets=(), pushes=(),
                 zmq_url: str | None = None):
        self.period = 1.0 / positive("rate", rate)
        self.scene = SceneBuilder(robot, d_start, targets, pushes)
        self.server_proc = None
        if zmq_url is None:
            self.server_proc, zmq_url, _ = start_server()
        self.zmq_url = zmq_url
        self._closed = False
        try:
            window = ViewerWindow(zmq_url, start_server=False, server_args=[])
            window.server_proc = self.server_proc
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, 30_000)  # a dead server fails the send, not hangs it
            self.vis = meshcat.Visualizer(window=window)
            self.url = self.vis.url()
            self._send(self.scene.objects())
        except BaseException:
            if self.server_proc is not None:
                stop_server(self.server_proc)
            raise
        self._latest: tuple[np.ndarray, Overlay | None] | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.frames_drawn = 0
        self.error: BaseException | None = None  #: what stopped the redraw thread, if anything did
        self.update(robot.neutral())
        self._thread = threading.Thread(target=self._run, name="wbc-viewer", daemon=True)
        self._thread.start()

    def _send(self, cmds) -> None:
        for c in cmds:
            self.vis.window.send(c)

    def update(self, q: np.ndarray, overlay: Overlay | None = None) -> None:
        """Show configuration q (nv,) with its overlay at the next redraw (the externals where
        they are now unless the overlay gives them)."""
        scene = self.scene
        if len(scene._ext) and (overlay is None or overlay.externals is None):
            now = np.swapaxes(scene.robot.skeleton.local_ends[:, scene._ext], 0, 1)  # a copy: fancy indexing
            overlay = replace(overlay or Overlay(), externals=now)
        with self._lock:
            self._latest = (np.array(q, dtype=float), overlay)

    def _run(self) -> None:
        while not self._stop.is_set():
            t0 = time.perf_counter()
            with self._lock:
                latest, self._latest = self._latest, None
            if latest is not None:
                try:
                    self._send(_commands(self.scene.updates(*latest)))
                except Exception as exc:  # the server is gone or the state is bad: stop drawing
                    self.error = exc
                    return
                self.frames_drawn += 1
            self._stop.wait(max(0.0, self.period - (time.perf_counter() - t0)))

    def close(self) -> None:
        """Stop the redraw thread and the meshcat server this viewer started (again: nothing)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.vis.window.zmq_socket.close(linger=0)
        if self.server_proc is not None:
            stop_server(self.server_proc)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
