"""The meshcat server of a live view: meshcat's ZMQWebSocketBridge in a subprocess whose web (HTTP and
WebSocket) and ZeroMQ ports listen on one address only, 127.0.0.1 by default; every server started
here is stopped, by :func:`stop_server` or when Python exits."""

from __future__ import annotations

import atexit
import os
import select
import subprocess
import sys
import tempfile
import time

from wbc.checks import positive

HOST = "127.0.0.1"  #: the only address the LiveViewer's meshcat server listens on


_SERVER = """
import os, sys
from meshcat.servers import zmqserver

host = sys.argv[1]


class Bridge(zmqserver.ZMQWebSocketBridge):
    # meshcat's bridge binds its ZeroMQ socket to host but lets tornado listen on every address
    def make_app(self):
        app = super().make_app()
        listen = app.listen
        app.listen = lambda port, **kw: listen(port, address=host, **kw)
        return app


bridge = Bridge(host=host)
print("zmq_url=" + bridge.zmq_url, flush=True)
print("web_url=" + bridge.web_url, flush=True)
null = os.open(os.devnull, os.O_WRONLY)
os.dup2(null, 1)  # nothing more for the parent to read
try:
    bridge.run()
except KeyboardInterrupt:
    pass
"""


def start_server(host: str = HOST, timeout: float = 60.0) -> tuple[subprocess.Popen, str, str]:
    """Start a meshcat server (meshcat's ZMQWebSocketBridge) in a subprocess whose ZeroMQ port
    (6000 or the next free one) and web port (HTTP and WebSocket, 7000 or the next free one) both
    listen on host only; (process, zmq_url, web_url). Stop it with :func:`stop_server`."""
    timeout = positive("timeout", timeout)
    with tempfile.TemporaryFile() as err:  # the server's stderr, read if it does not start
        proc = subprocess.Popen([sys.executable, "-u", "-c", _SERVER, host], stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=err, start_new_session=True)
        out, deadline = b"", time.monotonic() + timeout
        fd = proc.stdout.fileno()
        while out.count(b"\n") < 2:
            left = deadline - time.monotonic()
            ready = select.select([fd], [], [], left)[0] if left > 0 else []
            chunk = os.read(fd, 4096) if ready else b""
            if not chunk:  # not ready: the time is up; ready but empty: its stdout closed, it is exiting
                try:
                    exited = proc.wait(timeout=5) if ready else None
                except subprocess.TimeoutExpired:
                    exited = None
                stop_server(proc)
                err.seek(0)
                why = err.read().decode(errors="replace").strip().splitlines()[-3:]
                how = f"exited with code {exited}" if exited is not None else \
                    f"gave no URLs within {timeout:g} s" if not ready else "closed its output and did not exit"
                raise RuntimeError(f"the meshcat server did not start: it {how}; it printed "
                                   f"{out.decode(errors='replace')!r}, its stderr ends {why!r}")
            out += chunk
    proc.stdout.close()
    urls = dict(line.split("=", 1) for line in out.decode().split() if "=" in line)
    _SERVERS.add(proc)
    return proc, urls["zmq_url"], urls["web_url"]


def stop_server(proc: subprocess.Popen) -> None:
    """Stop a server process started by :func:`start_server` and wait for it to exit."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    if proc.stdout is not None and not proc.stdout.closed:
        proc.stdout.close()
    _SERVERS.discard(proc)


_SERVERS: set[subprocess.Popen] = set()  # started and not stopped yet: stopped when Python exits


@atexit.register
def _stop_servers() -> None:
    for proc in list(_SERVERS):
        stop_server(proc)
