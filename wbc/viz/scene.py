"""The meshcat scene of a robot: its visual shapes, its skeleton capsules, the overlays of what the
avoidance does, and the camera; the objects once, and the updates that pose them for a configuration.

What is drawn (docs/visualisation.md):

- the robot's visual shapes from its URDF (``robot.geometry("visual")``): boxes, spheres, cylinders,
  capsules, cones, ellipsoids and meshes (STL, DAE, OBJ: whatever pinocchio loaded,
  :mod:`wbc.viz.meshes`), in the URDF's material colour, else a neutral grey;
- the skeleton capsules, coloured by their smallest clearance c to any other segment: blue-grey for
  c >= d_start, yellow for c < d_start, orange below 2/3 d_start, red below 1/3 d_start;
- the two collision points of every pair within d_start (small dark spheres);
- the repulsion forces h n on those points as arrows, FORCE_SCALE m per N (0.5 m for 50 N);
- the TCP targets of the impedance tasks (green spheres) and the human-push points: the pushed
  frame's target (magenta sphere) and the push force (magenta arrow) while it acts;
- the external capsules (:class:`wbc.External`, ``externals/<name>``): the static environment in
  grey, the moving ones (a tracked person) in orange, at their own world end points (in a replay,
  the Log's ``externals`` rows; live, where they were at the update).

The camera looks at the centre of the bounding box of the robot at its neutral posture (the
capsules and the visual shapes) and of the static environment's capsules, from the front (+x) and
the right (-y), a little above, at the distance where the box's circumscribed sphere fills
meshcat's vertical field of view (CAMERA_FOV, meshcat's default camera).

meshcat's grid (20 m, 0.5 m squares) lies on the floor: z = 0 (world) for a robot standing on the
ground (no point of it at its neutral posture below its root's z = 0, e.g. Justin), else the lowest
point of the robot at its neutral posture (a robot rooted at its torso or pelvis, legs or pedestal
hanging below: Baxter, Talos, G1) (``SceneBuilder.floor``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
from meshcat.commands import SetObject, SetProperty, SetTransform
from meshcat.path import Path as MPath

from wbc.checks import positive
from wbc.collision.pairs import PairEvaluator
from wbc.model.robot import Robot, check_robot
from wbc.viz.meshes import drawn_mesh, is_mesh, loaded_triangles, local_box, mesh_budget, primitive_geometry

FORCE_SCALE = 0.01  #: arrow length per force (m/N)
LEVEL_COLOURS = (0x8FA3B8, 0xF2D13A, 0xF28C28, 0xE0301E)  #: capsule colours, far to near
TARGET_COLOUR = 0x2BB673
PUSH_COLOUR = 0xD63CC8
POINT_COLOUR = 0x222222
FORCE_COLOUR = 0xE0301E
NEUTRAL_GREY = 0xA8A8A8  #: colour of a visual shape whose URDF gives no material
STATIC_COLOUR = 0x7F8C8D  #: colour of the static environment's capsules
MOVING_COLOUR = 0xFF8C1A  #: colour of the moving external capsules
CAMERA_FOV = 75.0  #: vertical field of view of meshcat's default camera (deg)
CAMERA_DIRECTION = (0.82, -0.44, 0.37)  #: from the box centre towards the camera (front, right, above)
SCENE_GROUPS = ("Grid", "Axes", "robot", "skeleton", "externals", "points", "forces", "targets", "pushes")  #: shifted
GRID_SQUARE = 0.5  #: side of meshcat's grid squares (m; a 20 m grid of 40 x 40)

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


def _bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo (3,), hi (3,)) of points (n, 3); the box [-0.5, 0.5]^3 for none."""
    if len(points) == 0:
        return np.full(3, -0.5), np.full(3, 0.5)
    return points.min(axis=0), points.max(axis=0)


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
        floor: height of the floor grid (world z, m): the lowest point of the robot at its neutral
            posture (its capsules and visual shapes), or 0 if none is below 0 (a robot on the ground).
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
        robot_points, static_points = self._neutral_points()
        self.floor = min(0.0, float(robot_points[:, 2].min())) if len(robot_points) else 0.0
        self.bounds = _bounds(np.vstack([robot_points, static_points]))
        self.camera_target, self.camera_position = _fit_camera(*self.bounds)
        self.world_shift = _pose(np.eye(3), -self.camera_target)  #: see objects()

    def _build_shapes(self) -> list[tuple[int, object, np.ndarray, object, np.ndarray | None]]:
        """[(geometry index, meshcat geometry, fixed rotation (3, 3), material, mesh vertices or
        None)] of the visual shapes that can be drawn; the others go to skipped."""
        objs = self.visual.geometryObjects
        meshes = {}
        for i, go in enumerate(objs):
            if is_mesh(go):
                try:
                    meshes[i] = len(loaded_triangles(go)[1])
                except Exception as exc:
                    self.skipped.append((go.name, f"{type(exc).__name__}: {exc}"))
        budget = mesh_budget(meshes)
        shapes = []
        for i, go in enumerate(objs):
            if is_mesh(go) and i not in meshes:
                continue
            try:
                if i in meshes:
                    V, F = drawn_mesh(go, budget[i])
                    shape, fix, local = mg.TriangularMeshGeometry(V, F), np.eye(3), loaded_triangles(go)[0]
                else:
                    shape, fix = primitive_geometry(go.geometry)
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

    def _neutral_points(self) -> tuple[np.ndarray, np.ndarray]:
        """The finite corner points (n, 3) (world, m) of the robot at its neutral posture (its
        capsules' ends plus radius, its visual shapes' boxes) and of the static external capsules."""
        robot = self.robot
        qm = robot.full(robot.neutral())
        self.pairs.evaluate_model(qm, copy=False)
        r = robot.skeleton.radius[:, None]
        A, B = self.pairs.end_a, self.pairs.end_b
        ends = np.stack([A - r, A + r, B - r, B + r], axis=1)  # (segments, 4, 3)
        static = np.zeros(len(robot.skeleton.segments), dtype=bool)
        static[self._ext[~self._moving]] = True
        own = ~robot.skeleton.external
        points = [ends[own].reshape(-1, 3)]
        pin.forwardKinematics(robot.model, self.data, qm)
        pin.updateGeometryPlacements(robot.model, self.data, self.visual, self.gdata)
        for i, _, _, _, local in self._shapes:
            corners = local_box(self.visual.geometryObjects[i], local)
            M = self.gdata.oMg[i]
            points.append(corners @ M.rotation.T + M.translation)
        P, S = np.vstack(points), ends[static].reshape(-1, 3)
        return P[np.isfinite(P).all(axis=1)], S[np.isfinite(S).all(axis=1)]

    def objects(self) -> list:
        """meshcat commands that aim the camera (the first two), shift the scene so that the
        camera's target is meshcat's origin, and create every object (robot, capsules, markers).

        meshcat's orbit controls turn about the origin of /Cameras/default but look at the world
        origin, so the camera stays at the origin and the scene moves instead: every top-level group
        of ours and meshcat's axes get the transform ``world_shift`` (a translation by
        -camera_target), the grid that transform from the floor's height; the paths' own poses stay
        in the robot's world coordinates."""
        d = self.camera_position - self.camera_target  # the camera sits in meshcat's Y-up "rotated" frame
        cmds = [SetTransform(np.eye(4), MPath(("Cameras", "default"))),
                SetProperty("position", [float(d[0]), float(d[2]), float(-d[1])],
                            MPath(("Cameras", "default", "rotated", "<object>")))]
        floor = _pose(np.eye(3), [0.0, 0.0, self.floor])
        cmds += [SetTransform(self.world_shift @ floor if group == "Grid" else self.world_shift, MPath((group,)))
                 for group in SCENE_GROUPS]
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
                cmds += update_commands(_external_updates(e.name, self._local_ends[0, k], self._local_ends[1, k]))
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

    def external_ends(self) -> np.ndarray:
        """(E, 2, 3) world end points a, b (m) of the robot's external capsules where they are now (a copy)."""
        return np.swapaxes(self.robot.skeleton.local_ends[:, self._ext], 0, 1)

    def updates(self, q: np.ndarray, overlay: Overlay | None = None) -> list[Update]:
        """The poses and visibilities for configuration q (nv,) and its overlay (the moving
        externals at ``overlay.externals``, else where they are now)."""
        robot, out = self.robot, []
        sk = robot.skeleton
        ext = overlay.externals if overlay is not None and overlay.externals is not None else self.external_ends()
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


def update_commands(updates: list[Update]) -> list:
    """The meshcat commands (SetTransform, SetProperty) that apply updates to the scene."""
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
