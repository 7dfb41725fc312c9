"""Self-contained HTML pages of a robot's meshcat scene: the replay of a simulation :class:`wbc.Log`
(a meshcat animation), one instant of it, a preview of a skeleton; each one file with meshcat's
viewer and the scene's commands inside, that needs no server."""

from __future__ import annotations

import base64
from pathlib import Path

import meshcat
import numpy as np
import umsgpack
from meshcat.animation import Animation
from meshcat.commands import SetAnimation
from meshcat.path import Path as MPath

from wbc.checks import output_file, positive
from wbc.model.robot import Robot, check_robot
from wbc.viz.scene import SceneBuilder, overlay_from_log, update_commands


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
    cmds += update_commands(first)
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
    html = static_html(scene.objects() + update_commands(scene.updates(log.q[i], overlay_from_log(log, i))))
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
    html = static_html(scene.objects() + update_commands(scene.updates(q)))
    if path is not None:
        path.write_text(html)
    return html


class _Root:
    """The scene's root, as meshcat's ``Animation.at_frame`` takes it (an object with a path)."""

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
