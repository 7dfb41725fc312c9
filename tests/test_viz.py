"""The meshcat scene: objects, per-frame updates (colours by clearance, points and arrows of active
pairs), the HTML replay, the live viewer and its server on 127.0.0.1 (stopped with its program)."""

import base64
import dataclasses
import json
import re
import signal
import subprocess
import sys
import time
import urllib.request
from html import unescape
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest
import umsgpack
from meshcat.commands import SetTransform
from sockets import HAS_PROC_NET, gone, listening, ports_free, tcp_listeners

import wbc
from wbc import viz


@pytest.fixture(scope="module", autouse=True)
def no_server_left():
    """Every meshcat server a test of this module starts is stopped by the test itself."""
    yield
    left = list(viz.server._SERVERS)
    for proc in left:
        viz.stop_server(proc)
    assert not left, f"meshcat servers left running: {[proc.pid for proc in left]}"


@pytest.fixture(scope="module")
def short_log(justin):
    return wbc.scenarios.experiment2("sum", duration=1.5, robot=justin)


def close_configuration(justin):
    q = justin.neutral()
    q[justin.joint_index("left_arm_1")] += 0.6
    q[justin.joint_index("right_arm_1")] -= 0.6
    return q


def test_colour_levels():
    assert [viz.clearance_level(c, 0.3) for c in (0.5, 0.3, 0.25, 0.15, 0.05, -0.1)] == [0, 0, 1, 2, 3, 3]


def test_updates_follow_the_clearances(justin):
    scene = viz.SceneBuilder(justin, 0.30)
    q = close_configuration(justin)
    res = wbc.collision.pairs.PairEvaluator(justin).evaluate(q)
    ups = {u.path: u for u in scene.updates(q, viz.Overlay(repulsion=np.full(len(res.names), 50.0)))}
    for k, seg in enumerate(justin.skeleton.segments):
        cmin = min(res.clearance[p] for p, ab in enumerate(justin.skeleton.pair_index) if k in ab)
        level = viz.clearance_level(cmin, 0.30)
        assert ups[f"skeleton/{seg.name}/{level}"].visible
        assert sum(ups[f"skeleton/{seg.name}/{lv}"].visible for lv in range(4)) == 1
        pose = ups[f"skeleton/{seg.name}/{level}"].pose
        axis = pose[:3, 1] * seg.length / 2  # the capsule runs along its local Y
        ends = sorted([tuple(np.round(pose[:3, 3] - axis, 9)), tuple(np.round(pose[:3, 3] + axis, 9))])
        a = scene.pairs.end_a[k]
        assert any(np.allclose(e, a, atol=1e-9) for e in ends)
    active = res.clearance < 0.30
    assert active.sum() >= 3
    for k in range(len(res.names)):
        assert ups[f"points/{k}/a"].visible == active[k] and ups[f"forces/{k}/a/shaft"].visible == active[k]
        if active[k]:
            np.testing.assert_allclose(ups[f"points/{k}/a"].pose[:3, 3], res.pa[k], atol=1e-12)
            shaft = ups[f"forces/{k}/a/shaft"]
            assert shaft.scale[1] == pytest.approx(50.0 * viz.FORCE_SCALE)
            np.testing.assert_allclose(shaft.pose[:3, 1], res.normal[k], atol=1e-9)  # along n, away from b


def test_replay_html_is_self_contained(justin, short_log, tmp_path):
    path = tmp_path / "r.html"
    html = viz.replay_html(short_log, justin, path)
    assert path.read_text() == html
    assert "MeshCat.Viewer" in html and "http" not in html.split("<script>")[-1][:200]
    blobs = re.findall(r'"([A-Za-z0-9+/=]{40,})"', html.split("var commands = ")[1])
    cmds = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    kinds = {c["type"] for c in cmds}
    assert {"set_object", "set_transform", "set_property", "set_animation"} <= kinds
    anim = next(c for c in cmds if c["type"] == "set_animation")
    paths = {a["path"] for a in anim["animations"]}
    assert "/robot/left_arm_link4_0" in paths and "/pushes/push_left_tcp/force/shaft" in paths
    assert any(p.startswith("/targets/impedance_left_tcp") for p in paths)


@pytest.mark.skipif(not HAS_PROC_NET, reason="reads the listening sockets from Linux's /proc")
def test_live_viewer_server_listens_on_127_0_0_1_only_and_stops(justin):
    with viz.LiveViewer(justin, rate=50.0) as viewer:
        proc = viewer.server_proc
        assert proc is not None and proc.poll() is None
        assert viewer.url.startswith("http://127.0.0.1:") and viewer.zmq_url.startswith("tcp://127.0.0.1:")
        web, zmq_port = urlparse(viewer.url).port, int(viewer.zmq_url.rsplit(":", 1)[1])
        own = listening(proc.pid)
        assert sorted(port for _, port in own) == sorted([web, zmq_port])  # the web and zmq ports, nothing else
        assert {address for address, _ in own} == {"127.0.0.1"}  # no 0.0.0.0, no ::
        assert {address for address, port in tcp_listeners().values() if port in (web, zmq_port)} == {"127.0.0.1"}
        with urllib.request.urlopen(viewer.url, timeout=30) as page:  # and it serves the viewer there
            assert page.status == 200 and b"meshcat" in page.read().lower()
        q = close_configuration(justin)
        deadline = time.monotonic() + 30.0
        while viewer.frames_drawn < 2 and time.monotonic() < deadline and viewer.error is None:
            viewer.update(q)
            time.sleep(0.05)
        assert viewer.error is None and viewer.frames_drawn >= 2
    assert proc.poll() is not None and not Path(f"/proc/{proc.pid}").exists()  # the server is gone
    assert not [a for a in tcp_listeners().values() if a[1] in (web, zmq_port)]  # and its ports are free
    viewer.close()  # closing again does nothing


def test_the_replay_explains_itself(justin, short_log):
    html = viz.replay_html(short_log, justin)
    legend = unescape(re.search(r'<div id="wbc-legend".*?</div>\n', html, re.S).group(0))
    for text in ("capsule, clearance \u2265 0.3 m (d_start)", "clearance < 0.3 m", "clearance < 0.2 m",
                 "clearance < 0.1 m", "collision points", "repulsion force, 1 cm per N", "TCP impedance target",
                 "human push", "grid: 0.5 m squares, at z = 0 m"):
        assert text in legend, text
    for colour in viz.scene.LEVEL_COLOURS + (viz.scene.FORCE_COLOUR, viz.scene.PUSH_COLOUR):
        assert f"#{colour:06x}" in legend
    assert "static environment" not in legend  # Justin alone: no externals to explain
    # the closest pair per animation frame, as the page's script reads it with meshcat's clock
    frames = json.loads(re.search(r'<script id="wbc-clearance-frames" type="application/json">(.*?)</script>',
                                  html).group(1))
    ticks = np.arange(0, len(short_log.t), 33)  # 1 kHz at 30 frames per second
    assert frames["fps"] == 30.0 and len(frames["text"]) == len(ticks) == len(frames["colour"])
    C = short_log.clearance[ticks]
    for k in (0, len(ticks) // 2, len(ticks) - 1):
        j = int(np.argmin(C[k]))
        a, b = short_log.pair_names[j]
        assert frames["text"][k] == (f"t = {short_log.t[ticks[k]]:.2f} s &middot; closest pair {a} \u2013 {b}: "
                                     f"clearance {C[k, j]:.3f} m")
        assert frames["colour"][k] == f"#{viz.scene.LEVEL_COLOURS[viz.clearance_level(C[k, j], 0.3)]:06x}"
    assert "viewer.animator.time * frames.fps" in html
    assert '<div id="wbc-clearance"' in html and frames["text"][0] in html.split('id="wbc-clearance"')[1]


def test_a_snapshot_names_its_closest_pair_and_a_preview_has_the_legend(justin, short_log):
    html = viz.snapshot_html(short_log, justin, -1)
    j = int(np.argmin(short_log.clearance[-1]))
    assert f"clearance {short_log.clearance[-1, j]:.3f} m" in html and "wbc-clearance-frames" not in html
    assert 'id="wbc-legend"' in html
    preview = viz.preview_html(justin)
    assert 'id="wbc-legend"' in preview and 'id="wbc-clearance"' not in preview


def test_a_log_without_clearances_says_so(justin, short_log):
    log = dataclasses.replace(short_log, clearance=None)
    assert "closest pair: not recorded in this log" in viz.replay_html(log, justin)


def grid_height(scene) -> float:
    """World z (m) of the floor grid in the scene's commands (its transform less the scene's shift)."""
    (grid,) = [c for c in scene.objects() if isinstance(c, SetTransform) and c.path.lower() == "/Grid"]
    return float(grid.matrix[2, 3] - scene.world_shift[2, 3])


def test_the_grid_is_at_the_floor(justin, baxter):
    # Justin stands on the ground at z = 0; Baxter's model is rooted at its torso, its pedestal below
    assert viz.SceneBuilder(justin).floor == 0.0 and grid_height(viz.SceneBuilder(justin)) == 0.0
    scene = viz.SceneBuilder(baxter)
    assert scene.floor < -0.1  # below its root: not the root's height
    assert grid_height(scene) == pytest.approx(scene.floor, abs=1e-12)
    assert scene.floor == pytest.approx(scene.bounds[0][2], abs=1e-12)  # its lowest point at the neutral
    assert "at the robot's lowest point at its neutral posture, z = " in viz.legend_html(scene)
    for c in scene.objects():  # every other group only shifted
        if isinstance(c, SetTransform) and c.path.lower() in [f"/{g}" for g in viz.scene.SCENE_GROUPS if g != "Grid"]:
            np.testing.assert_array_equal(c.matrix, scene.world_shift)


def test_a_server_that_cannot_start_says_why():
    # 192.0.2.1 (TEST-NET-1) is no address of this host: meshcat's bridge finds no port to bind
    with pytest.raises(RuntimeError, match=r"did not start: it exited with code 1.*Could not find an available port"):
        viz.start_server(host="192.0.2.1")


def test_simulator_feeds_a_viewer_without_waiting_for_it(justin):
    class Recorder:
        def __init__(self):
            self.n = 0

        def update_from_log(self, q, log, i):
            self.n += 1
            assert "push_left_tcp" in viz.overlay_from_log(log, i).pushes

    rec = Recorder()
    ctrl = wbc.scenarios.justin_stack(justin)
    push = wbc.scenarios.HumanPush("left_tcp", target=[0.5, 0.0, 1.1], start=0.0, duration=0.1)
    wbc.Simulator(justin, ctrl).run(0.05, disturbance=push, viewer=rec)
    assert rec.n == 50


SERVER_SCRIPT = """
import signal, sys
from wbc import viz

if sys.argv[1] == "own":
    def own(signum, frame):
        print("own handler", flush=True)
        sys.exit(3)
    signal.signal(signal.SIGTERM, own)
proc, zmq_url, web_url = viz.start_server()
print(proc.pid, zmq_url, web_url, flush=True)
signal.pause()
"""


@pytest.mark.skipif(not HAS_PROC_NET, reason="reads the listening sockets from Linux's /proc")
@pytest.mark.parametrize("handler", ["default", "own"])
def test_a_server_stops_when_its_program_gets_sigterm(handler):
    # a program that started a server and is terminated: the server goes first, then the signal
    # does what it did before (end the program, or call the program's own handler)
    prog = subprocess.Popen([sys.executable, "-c", SERVER_SCRIPT, handler], stdout=subprocess.PIPE, text=True)
    try:
        pid, zmq_url, web_url = prog.stdout.readline().split()
        pid, ports = int(pid), {urlparse(web_url).port, int(zmq_url.rsplit(":", 1)[1])}
        assert {port for _, port in listening(pid)} == ports
        prog.send_signal(signal.SIGTERM)
        code = prog.wait(timeout=30)
    finally:
        if prog.poll() is None:
            prog.kill()
            prog.wait()
    assert gone(pid, timeout=0) and ports_free(ports, timeout=10)  # stopped before the program ended
    if handler == "own":
        assert code == 3 and prog.stdout.read() == "own handler\n"
    else:
        assert code == -signal.SIGTERM
