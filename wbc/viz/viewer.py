"""Meshcat views of the robot, its skeleton and what the avoidance does: live, and as a
self-contained HTML replay of a simulation :class:`wbc.Log`.

What is drawn (docs/visualisation.md):

- the robot's visual shapes from its URDF (pinocchio's VISUAL geometry model);
- the skeleton capsules, coloured by their smallest clearance c to any other segment: blue-grey for
  c >= d_start, yellow for c < d_start, orange below 2/3 d_start, red below 1/3 d_start;
- the two collision points of every pair within d_start (small dark spheres);
- the repulsion forces h n on those points as arrows, FORCE_SCALE m per N (0.5 m for 50 N);
- the TCP targets of the impedance tasks (green spheres) and the human-push points: the pushed
  frame's target (magenta sphere) and the push force (magenta arrow) while it acts.

One :class:`SceneBuilder` produces the meshcat objects and, for a configuration and its overlays,
the per-frame updates; :class:`LiveViewer` sends them to a meshcat server on 127.0.0.1 from a
thread of its own at a display rate decoupled from the control loop, and :func:`replay_html`
turns them into a meshcat animation inside one HTML file that needs no server.
"""

from __future__ import annotations

import base64
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.animation import Animation
from meshcat.commands import SetAnimation, SetObject, SetProperty, SetTransform
from meshcat.path import Path as MPath

from wbc.checks import check_robot, positive
from wbc.collision.pairs import PairEvaluator
from wbc.model.robot import Robot

FORCE_SCALE = 0.01  #: arrow length per force (m/N)
LEVEL_COLOURS = (0x8FA3B8, 0xF2D13A, 0xF28C28, 0xE0301E)  #: capsule colours, far to near
TARGET_COLOUR = 0x2BB673
PUSH_COLOUR = 0xD63CC8
POINT_COLOUR = 0x222222
FORCE_COLOUR = 0xE0301E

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
    pushes: {name: (frame, target (3,), force (3,))}.
    """

    repulsion: np.ndarray | None = None
    targets: dict[str, np.ndarray] = field(default_factory=dict)
    pushes: dict[str, tuple[str, np.ndarray, np.ndarray]] = field(default_factory=dict)


class SceneBuilder:
    """The meshcat objects for a robot and the updates that pose them.

    Args:
        robot: the robot.
        d_start: the avoidance's starting clearance (m), for the colours and the collision points.
        targets, pushes: names of the TCP targets and human pushes that will be drawn.
    """

    def __init__(self, robot: Robot, d_start: float = 0.30, targets=(), pushes=()):
        self.robot = robot = check_robot(robot)
        self.d_start = positive("d_start", d_start)
        self.visual = pin.buildGeomFromUrdf(robot.model, str(robot.urdf_path), pin.GeometryType.VISUAL) \
            if robot.urdf_path is not None else pin.GeometryModel()
        self.data = robot.model.createData()
        self.gdata = pin.GeometryData(self.visual)
        self.pairs = PairEvaluator(robot)
        self.target_names = list(targets)
        self.push_names = list(pushes)
        sk = robot.skeleton
        self._pair_index = sk.pair_index

    def objects(self) -> list:
        """meshcat commands that create every object (robot, capsules, markers) and aim the camera."""
        cmds = [SetTransform(_pose(np.eye(3), np.array([0.0, 0.0, 1.1])), MPath(("Cameras", "default"))),
                SetProperty("position", [2.4, 0.5, 1.3], MPath(("Cameras", "default", "rotated", "<object>")))]
        for go in self.visual.geometryObjects:
            geom, shape = go.geometry, None
            kind = type(geom).__name__
            if kind == "Cylinder":
                shape, fix = mg.Cylinder(2 * geom.halfLength, geom.radius), pin.utils.rotate("x", np.pi / 2)
            elif kind == "Box":
                shape, fix = mg.Box(list(2 * np.asarray(geom.halfSide))), np.eye(3)
            elif kind == "Sphere":
                shape, fix = mg.Sphere(geom.radius), np.eye(3)
            elif kind == "Capsule":
                shape, fix = mg.Cylinder(2 * geom.halfLength, geom.radius), pin.utils.rotate("x", np.pi / 2)
            if shape is None:
                continue  # meshes are not drawn: the reference robots use primitives
            colour = int(np.dot((np.clip(go.meshColor[:3], 0, 1) * 255).astype(int), [65536, 256, 1]))
            path = MPath(("robot", go.name, "shape"))
            cmds.append(SetObject(shape, _material(colour), path))
            cmds.append(SetTransform(_pose(fix, np.zeros(3)), path))
        for seg in self.robot.skeleton.segments:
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
        """The poses and visibilities for configuration q (nv,) and its overlay."""
        robot, out = self.robot, []
        qm = robot.full(q)
        pin.forwardKinematics(robot.model, self.data, qm)
        pin.updateGeometryPlacements(robot.model, self.data, self.visual, self.gdata)
        for go, M in zip(self.visual.geometryObjects, self.gdata.oMg, strict=True):
            out.append(Update(f"robot/{go.name}", pose=M.homogeneous))
        res = self.pairs.evaluate_model(qm, copy=False)
        sk = robot.skeleton
        seg_min = np.full(len(sk.segments), np.inf)
        np.minimum.at(seg_min, self._pair_index[:, 0], res.clearance)
        np.minimum.at(seg_min, self._pair_index[:, 1], res.clearance)
        A, B = self.pairs.end_a, self.pairs.end_b
        for k, seg in enumerate(sk.segments):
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
    return Overlay(repulsion=None if log.repulsion is None else log.repulsion[i],
                   targets={name: p[i] for name, p in log.targets.items()}, pushes=pushes)


def replay_html(log, robot: Robot, path: str | Path | None = None, fps: float = 30.0) -> str:
    """A self-contained HTML page (meshcat viewer and an animation of the run) for a Log; written to
    path if given. Frames are taken every 1/fps s of simulated time."""
    fps = positive("fps", fps)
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
    d_start = log.d_start if log.d_start is not None else 0.30
    scene = SceneBuilder(robot, d_start, targets=list(log.targets), pushes=list(log.forces))
    html = static_html(scene.objects() + _commands(scene.updates(log.q[i], overlay_from_log(log, i))))
    if path is not None:
        Path(path).write_text(html)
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


class LiveViewer:
    """A live meshcat view, fed by a control loop at any rate and redrawn at ``rate`` Hz.

    ``update(q, overlay)`` only stores a copy of the latest state; a thread of the viewer's own
    sends it to the meshcat server, which binds to 127.0.0.1, so viewing never slows control.
    ``close()`` (or leaving a ``with`` block) stops the thread and the server.

    Args:
        robot: the robot.
        d_start: the avoidance's starting clearance (m).
        rate: display rate (Hz).
        targets, pushes: names of the TCP targets and pushes in the overlays.
        zmq_url: an existing meshcat server to use instead of starting one.
    """

    def __init__(self, robot: Robot, d_start: float = 0.30, rate: float = 30.0, targets=(), pushes=(),
                 zmq_url: str | None = None):
        self.scene = SceneBuilder(robot, d_start, targets, pushes)
        self.vis = meshcat.Visualizer(zmq_url=zmq_url)
        self.url = self.vis.url()
        self.period = 1.0 / float(rate)
        self._send(self.scene.objects())
        self._latest: tuple[np.ndarray, Overlay | None] | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.frames_drawn = 0
        self.update(robot.neutral())
        self._thread = threading.Thread(target=self._run, name="wbc-viewer", daemon=True)
        self._thread.start()

    def _send(self, cmds) -> None:
        for c in cmds:
            self.vis.window.send(c)

    def update(self, q: np.ndarray, overlay: Overlay | None = None) -> None:
        """Show configuration q (nv,) with its overlay at the next redraw."""
        with self._lock:
            self._latest = (np.array(q, dtype=float), overlay)

    def _run(self) -> None:
        while not self._stop.is_set():
            t0 = time.perf_counter()
            with self._lock:
                latest, self._latest = self._latest, None
            if latest is not None:
                self._send(_commands(self.scene.updates(*latest)))
                self.frames_drawn += 1
            self._stop.wait(max(0.0, self.period - (time.perf_counter() - t0)))

    def close(self) -> None:
        """Stop the redraw thread and the meshcat server this viewer started."""
        self._stop.set()
        self._thread.join(timeout=2.0)
        proc = getattr(self.vis.window, "server_proc", None)
        if proc is not None:
            proc.kill()
            proc.wait(timeout=5)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
