"""Meshcat visualisation: the scene of a robot and its skeleton, live viewing and HTML replays."""

from .viewer import (
    FORCE_SCALE,
    LiveViewer,
    Overlay,
    SceneBuilder,
    Update,
    clearance_level,
    overlay_from_log,
    replay_html,
    snapshot_html,
    static_html,
)

__all__ = ["FORCE_SCALE", "LiveViewer", "Overlay", "SceneBuilder", "Update", "clearance_level", "overlay_from_log",
           "replay_html", "snapshot_html", "static_html"]
