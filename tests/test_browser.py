"""A real browser opens the HTML replay: headless Chromium renders it with WebGL (SwiftShader) and
the screenshot shows the robot, not an empty scene, and the legend; the closest pair's clearance
follows the animation as it plays.

Set WBC_SCREENSHOTS=1 to also write the screenshot to docs/img/replay.png (docs/visualisation.md).
"""

import json
import os
import re
import shutil
import signal
import subprocess
from html import unescape
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

import wbc
from wbc import viz

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (.ci/run installs Debian's "
                                                         "'chromium'; here it could not be had)")


def screenshot(html: Path, png: Path, profile: Path, budget_ms: int, attempts: int = 3) -> np.ndarray:
    """Chromium's headless screenshot of a page; a run that hangs is killed (with its children) and
    tried again with a new profile."""
    for attempt in range(attempts):
        user_dir = profile.with_name(f"{profile.name}_{attempt}")
        user_dir.mkdir()
        cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
               "--use-angle=swiftshader", "--no-first-run", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
               f"--user-data-dir={user_dir}", f"--virtual-time-budget={budget_ms}", "--window-size=1000,700",
               f"--screenshot={png}", html.as_uri()]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            proc.wait(timeout=90)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        if png.exists():
            return imread(png)[..., :3]
    raise AssertionError(f"Chromium wrote no screenshot of {html.name} in {attempts} attempts")


def dom(html: Path, profile: Path, budget_ms: int) -> str:
    """The page's DOM after Chromium ran its scripts for budget_ms of virtual time."""
    profile.mkdir()
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--use-angle=swiftshader", "--no-first-run", "--disable-background-networking", "--disable-dev-shm-usage",
           f"--user-data-dir={profile}", f"--virtual-time-budget={budget_ms}", "--dump-dom", html.as_uri()]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, start_new_session=True).stdout


def test_replay_shows_the_robot(justin, tmp_path):
    log = wbc.scenarios.experiment2("sum", duration=3.0, robot=justin)
    replay = tmp_path / "replay.html"
    viz.replay_html(log, justin, replay)
    empty = tmp_path / "empty.html"
    empty.write_text(viz.static_html(viz.SceneBuilder(justin).objects()[:2]))  # the camera only
    shot = screenshot(replay, tmp_path / "replay.png", tmp_path / "p1", 2500)
    blank = screenshot(empty, tmp_path / "empty.png", tmp_path / "p2", 1500)
    assert shot.shape == blank.shape
    # the legend: a light box in the bottom-left corner, over the dark lower sky of a page without it
    corner = (slice(-40, -12), slice(12, 300))
    assert shot[corner].mean() > 0.7 and blank[corner].mean() < 0.4
    # the closest pair's clearance follows meshcat's animation clock: past the first frame once played
    frames = json.loads(re.search(r'<script id="wbc-clearance-frames" type="application/json">(.*?)</script>',
                                  replay.read_text()).group(1))["text"]
    shown = re.search(r'<div id="wbc-clearance"[^>]*>(.*?)</div>', dom(replay, tmp_path / "p_dom", 2500)).group(1)
    assert unescape(shown) in [unescape(text) for text in frames[1:]], shown
    differs = np.abs(shot - blank).max(axis=2) > 0.08
    assert differs.mean() > 0.03  # the robot covers a good part of the view
    # robot and capsule colours: grey links, orange links, and a capsule tinted by its clearance
    orange = (shot[..., 0] > 0.75) & (shot[..., 1] > 0.35) & (shot[..., 1] < 0.75) & (shot[..., 2] < 0.35)
    assert orange.sum() > 200
    # experiment 1 at its closest approach against its first tick: more capsules shade, and the
    # repulsion arrows (red) and the push arrow (magenta) appear
    log1 = wbc.scenarios.experiment1("sum", robot=justin)
    cols = [k for k, (a, b) in enumerate(log1.pair_names) if a.startswith("left") and b.startswith("right")]
    closest = int(np.argmin(log1.clearance[:, cols].min(axis=1)))
    pictures = {}
    for name, tick in (("rest", 0), ("held", closest)):
        page = tmp_path / f"{name}.html"
        viz.snapshot_html(log1, justin, tick, page)
        pictures[name] = screenshot(page, tmp_path / f"{name}.png", tmp_path / f"p_{name}", 1500)

    def arrows(img):
        img = img.copy()
        img[-200:, :480] = 0.0  # not the legend's swatches (bottom left)
        red = (img[..., 0] > 0.7) & (img[..., 1] < 0.3) & (img[..., 2] < 0.3)
        magenta = (img[..., 0] > 0.7) & (img[..., 1] < 0.4) & (img[..., 2] > 0.6)
        return red.sum(), magenta.sum()

    red_rest, magenta_rest = arrows(pictures["rest"])
    red_held, magenta_held = arrows(pictures["held"])
    assert red_held > 100 and red_held > 3 * red_rest
    assert magenta_held > magenta_rest
    if os.environ.get("WBC_SCREENSHOTS"):
        out = Path(__file__).resolve().parents[1] / "docs" / "img"
        out.mkdir(parents=True, exist_ok=True)
        shutil.copy(tmp_path / "replay.png", out / "replay.png")
        shutil.copy(tmp_path / "held.png", out / "experiment1_closest.png")
