"""Shared command-line handling of the examples: --view opens the live viewer, --duration shortens
the run (CI sets WBC_EXAMPLE_DURATION for its smoke tests)."""

from __future__ import annotations

import argparse
import contextlib
import os


def arguments(description: str, duration: float) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--view", action="store_true", help="show the run in the live meshcat viewer")
    p.add_argument("--duration", type=float, default=float(os.environ.get("WBC_EXAMPLE_DURATION", duration)),
                   help=f"simulated time in s (default {duration})")
    return p.parse_args()


def viewer(robot, enabled: bool, **kwargs):
    """A LiveViewer when enabled (printing its URL), else a context that yields None."""
    if not enabled:
        return contextlib.nullcontext(None)
    from wbc.viz import LiveViewer

    v = LiveViewer(robot, **kwargs)
    print(f"viewer: {v.url}")
    return v
