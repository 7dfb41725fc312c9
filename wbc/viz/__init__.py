"""Meshcat visualisation: the scene of a robot and its skeleton (its URDF's shapes and meshes
under the capsules), live viewing on 127.0.0.1 and HTML replays."""

from .viewer import (
    FORCE_SCALE,
    LiveViewer,
    Overlay,
    SceneBuilder,
    Update,
    clearance_level,
    decimate_mesh,
    overlay_from_log,
    preview_html,
    replay_html,
    snapshot_html,
    start_server,
    static_html,
    stop_server,
)

__all__ = ["FORCE_SCALE", "LiveViewer", "Overlay", "SceneBuilder", "Update", "clearance_level", "decimate_mesh",
           "overlay_from_log", "preview_html", "replay_html", "snapshot_html", "start_server", "static_html",
           "stop_server"]
