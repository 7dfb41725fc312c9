"""Meshcat visualisation: the scene of a robot and its skeleton (its URDF's shapes and meshes
under the capsules), live viewing on 127.0.0.1 and HTML replays.

The modules, each importing only those before it (the server imports none of them):
:mod:`wbc.viz.meshes` (the visual shapes as meshcat geometry, meshes decimated to a bounded size),
:mod:`wbc.viz.scene` (:class:`SceneBuilder`: the meshcat objects and, for a configuration and its
overlays, the per-frame updates), :mod:`wbc.viz.html` (:func:`replay_html` and the other pages that
need no server), :mod:`wbc.viz.server` (the meshcat server subprocess, listening on 127.0.0.1 only)
and :mod:`wbc.viz.live` (:class:`LiveViewer`: the scene sent to a server from a thread of its own).
"""

from .html import legend_html, preview_html, replay_html, snapshot_html, static_html
from .live import LiveViewer
from .meshes import decimate_mesh
from .scene import FORCE_SCALE, Overlay, SceneBuilder, Update, clearance_level, overlay_from_log
from .server import start_server, stop_server

__all__ = ["FORCE_SCALE", "LiveViewer", "Overlay", "SceneBuilder", "Update", "clearance_level", "decimate_mesh",
           "legend_html", "overlay_from_log", "preview_html", "replay_html", "snapshot_html", "start_server",
           "static_html", "stop_server"]
