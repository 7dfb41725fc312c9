"""The live view: a meshcat scene fed by a control loop at any rate, redrawn from a thread of its own
at a display rate decoupled from the loop, on a meshcat server of its own (:mod:`wbc.viz.server`)."""

from __future__ import annotations

import threading
import time
from dataclasses import replace

import meshcat
import numpy as np
import zmq
from meshcat.visualizer import ViewerWindow

from wbc.checks import positive
from wbc.model.robot import Robot
from wbc.viz.scene import Overlay, SceneBuilder, overlay_from_log, update_commands
from wbc.viz.server import start_server, stop_server


class LiveViewer:
    """A live meshcat view, fed by a control loop at any rate and redrawn at ``rate`` Hz.

    ``update(q, overlay)`` only stores a copy of the latest state; a thread of the viewer's own
    sends it to the meshcat server, so viewing never slows control. Unless zmq_url names a server
    to use, the viewer starts its own (:func:`start_server`): a subprocess whose web and ZeroMQ
    ports listen on 127.0.0.1 only (``server_proc``, ``zmq_url``, ``url``). ``close()`` (or
    leaving a ``with`` block) stops the thread and that server.

    Args:
        robot: the robot.
        d_start: the avoidance's starting clearance (m).
        rate: display rate (Hz).
        targets, pushes: names of the TCP targets and pushes in the overlays.
        zmq_url: an existing meshcat server to use instead of starting one.
    """

    def __init__(self, robot: Robot, d_start: float = 0.30, rate: float = 30.0, targets=(), pushes=(),
                 zmq_url: str | None = None):
        self.period = 1.0 / positive("rate", rate)
        self.scene = SceneBuilder(robot, d_start, targets, pushes)
        self.server_proc = None
        if zmq_url is None:
            self.server_proc, zmq_url, _ = start_server()
        self.zmq_url = zmq_url
        self._closed = False
        try:
            window = ViewerWindow(zmq_url, start_server=False, server_args=[])
            window.server_proc = self.server_proc
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, 30_000)  # a dead server fails the send, not hangs it
            self.vis = meshcat.Visualizer(window=window)
            self.url = self.vis.url()
            self._send(self.scene.objects())
        except BaseException:
            if self.server_proc is not None:
                stop_server(self.server_proc)
            raise
        self._latest: tuple[np.ndarray, Overlay | None] | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.frames_drawn = 0
        self.error: BaseException | None = None  #: what stopped the redraw thread, if anything did
        self.update(robot.neutral())
        self._thread = threading.Thread(target=self._run, name="wbc-viewer", daemon=True)
        self._thread.start()

    def _send(self, cmds) -> None:
        for c in cmds:
            self.vis.window.send(c)

    def update(self, q: np.ndarray, overlay: Overlay | None = None) -> None:
        """Show configuration q (nv,) with its overlay at the next redraw (the externals where
        they are now unless the overlay gives them)."""
        if self.scene.robot.skeleton.externals and (overlay is None or overlay.externals is None):
            overlay = replace(overlay or Overlay(), externals=self.scene.external_ends())
        with self._lock:
            self._latest = (np.array(q, dtype=float), overlay)

    def update_from_log(self, q: np.ndarray, log, i: int) -> None:
        """Show configuration q (nv,) with the overlay of row i of a simulation Log (what
        :meth:`wbc.Simulator.run` calls with its viewer as it records)."""
        self.update(q, overlay_from_log(log, i))

    def _run(self) -> None:
        while not self._stop.is_set():
            t0 = time.perf_counter()
            with self._lock:
                latest, self._latest = self._latest, None
            if latest is not None:
                try:
                    self._send(update_commands(self.scene.updates(*latest)))
                except Exception as exc:  # the server is gone or the state is bad: stop drawing
                    self.error = exc
                    return
                self.frames_drawn += 1
            self._stop.wait(max(0.0, self.period - (time.perf_counter() - t0)))

    def close(self) -> None:
        """Stop the redraw thread and the meshcat server this viewer started (again: nothing)."""
        if self._closed:
            return
        self._closed = True
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.vis.window.zmq_socket.close(linger=0)
        if self.server_proc is not None:
            stop_server(self.server_proc)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
