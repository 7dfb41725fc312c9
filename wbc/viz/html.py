"""Self-contained HTML pages of a robot's meshcat scene: the replay of a simulation :class:`wbc.Log`
(a meshcat animation), one instant of it, a preview of a skeleton; each one file with meshcat's
viewer and the scene's commands inside, that needs no server.

Each page explains itself: a legend (bottom left) names the capsule colours with their clearance
thresholds, the collision points, the force arrows with their scale, the targets, pushes and
externals drawn, and the floor grid's height; a replay shows (top left) the simulated time, the
closest pair's names and its clearance at the frame on screen, read from the log's clearances
(``clearance`` (N, P)) and updated from meshcat's animation clock, playing or scrubbed; a
snapshot shows the same for its tick."""

from __future__ import annotations

import base64
import html as escape
import json
from pathlib import Path

import meshcat
import numpy as np
import umsgpack
from meshcat.animation import Animation
from meshcat.commands import SetAnimation
from meshcat.path import Path as MPath

from wbc.checks import output_file, positive
from wbc.model.robot import Robot, check_robot
from wbc.viz.scene import (
    FORCE_COLOUR,
    FORCE_SCALE,
    GRID_SQUARE,
    LEVEL_COLOURS,
    MOVING_COLOUR,
    POINT_COLOUR,
    PUSH_COLOUR,
    STATIC_COLOUR,
    TARGET_COLOUR,
    SceneBuilder,
    clearance_level,
    overlay_from_log,
    update_commands,
)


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
    ticks = np.arange(0, len(log.t), step)
    html = static_html(cmds, legend_html(scene) + _closest_html(log, ticks, scene.d_start, fps))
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
    html = static_html(scene.objects() + update_commands(scene.updates(log.q[i], overlay_from_log(log, i))),
                       legend_html(scene) + _closest_html(log, np.array([i % n]), scene.d_start, None))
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
    html = static_html(scene.objects() + update_commands(scene.updates(q)), legend_html(scene))
    if path is not None:
        path.write_text(html)
    return html


def _swatch(colour: int, label: str, shape: str = "box") -> str:
    style = {"box": "width:14px;height:10px;border-radius:5px", "dot": "width:8px;height:8px;border-radius:4px",
             "arrow": "width:18px;height:3px"}[shape]
    return (f'<div><span style="display:inline-block;{style};margin-right:6px;background:#{colour:06x}"></span>'
            f"{escape.escape(label)}</div>")


def legend_html(scene: SceneBuilder) -> str:
    """The legend of a scene's page (an HTML overlay, ``id="wbc-legend"``): the capsule colours
    against the scene's d_start, the collision points, the repulsion arrows and their scale
    (FORCE_SCALE), the targets, pushes and externals the scene draws, and the floor grid's height."""
    d = scene.d_start
    rows = [_swatch(LEVEL_COLOURS[0], f"capsule, clearance \u2265 {d:.3g} m (d_start)"),
            _swatch(LEVEL_COLOURS[1], f"capsule, clearance < {d:.3g} m"),
            _swatch(LEVEL_COLOURS[2], f"capsule, clearance < {2 * d / 3:.3g} m"),
            _swatch(LEVEL_COLOURS[3], f"capsule, clearance < {d / 3:.3g} m"),
            _swatch(POINT_COLOUR, "collision points of a pair within d_start", "dot"),
            _swatch(FORCE_COLOUR, f"repulsion force, {FORCE_SCALE * 100:.3g} cm per N "
                                  f"({0.1 / FORCE_SCALE:.3g} N = 10 cm)", "arrow")]
    if scene.target_names:
        rows.append(_swatch(TARGET_COLOUR, "TCP impedance target", "dot"))
    if scene.push_names:
        rows.append(_swatch(PUSH_COLOUR, "human push: its target and force (same scale)", "arrow"))
    statics = [e.static for e in scene.robot.skeleton.externals]
    if any(statics):
        rows.append(_swatch(STATIC_COLOUR, "static environment capsule"))
    if not all(statics):
        rows.append(_swatch(MOVING_COLOUR, "moving external capsule (a person, an object)"))
    floor = (f"at the robot's lowest point at its neutral posture, z = {scene.floor:.3f} m" if scene.floor < 0
             else "at z = 0 m, the ground the robot stands on")
    rows.append(f"<div>grid: {GRID_SQUARE:g} m squares, {floor}</div>")
    return ('<div id="wbc-legend" style="position:absolute;left:8px;bottom:8px;padding:6px 8px;'
            'font:12px/1.5 sans-serif;color:#111;background:rgba(255,255,255,0.85);border-radius:4px;'
            'pointer-events:none">' + "".join(rows) + "</div>\n")


def _closest_html(log, ticks: np.ndarray, d_start: float, fps: float | None) -> str:
    """The overlay (``id="wbc-clearance"``) naming the closest pair and its clearance at the log's
    ticks (frames,), one per animation frame at fps (None: a still page of ticks[0])."""
    box = ('<div id="wbc-clearance" style="position:absolute;left:8px;top:8px;padding:6px 10px;'
           'font:bold 15px/1.4 sans-serif;color:#111;background:rgba(255,255,255,0.85);border-left:6px solid '
           '#{colour:06x};border-radius:4px;pointer-events:none">{text}</div>\n')
    if log.clearance is None or log.clearance.shape[1] == 0:
        why = "not recorded in this log" if log.clearance is None else "no skeleton pairs"
        return box.format(colour=LEVEL_COLOURS[0], text=f"closest pair: {why}")
    C = log.clearance[ticks]
    k = np.argmin(C, axis=1)
    c = C[np.arange(len(ticks)), k]
    names = [f"{a} \u2013 {b}" for a, b in log.pair_names]
    text = [f"t = {log.t[i]:.2f} s &middot; closest pair {escape.escape(names[j])}: clearance {x:.3f} m"
            for i, j, x in zip(ticks, k, c, strict=True)]
    colours = [f"#{LEVEL_COLOURS[clearance_level(x, d_start)]:06x}" for x in c]
    html = box.format(colour=LEVEL_COLOURS[clearance_level(c[0], d_start)], text=text[0])
    if fps is None:
        return html
    frames = json.dumps({"fps": fps, "text": text, "colour": colours})
    return html + f"""<script id="wbc-clearance-frames" type="application/json">{frames}</script>
<script>
(function () {{
  var frames = JSON.parse(document.getElementById("wbc-clearance-frames").textContent);
  var box = document.getElementById("wbc-clearance"), shown = 0;
  function show() {{  // the frame meshcat's animation clock (playing or scrubbed) is on
    var k = Math.min(frames.text.length - 1, Math.max(0, Math.round(viewer.animator.time * frames.fps)));
    if (k !== shown) {{
      box.innerHTML = frames.text[k];
      box.style.borderLeftColor = frames.colour[k];
      shown = k;
    }}
    requestAnimationFrame(show);
  }}
  requestAnimationFrame(show);
}})();
</script>
"""


class _Root:
    """The scene's root, as meshcat's ``Animation.at_frame`` takes it (an object with a path)."""

    path = MPath(())


def static_html(commands: list, overlay: str = "") -> str:
    """meshcat's viewer and the commands, as one HTML page that needs no server (the page a meshcat
    server would write for its scene), with overlay (HTML, e.g. :func:`legend_html`) over the view."""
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
{overlay}</body>
</html>
"""
