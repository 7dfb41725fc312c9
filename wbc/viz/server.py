"""The meshcat server of a live view: meshcat's ZMQWebSocketBridge in a subprocess whose web (HTTP and
WebSocket) and ZeroMQ ports listen on one address only, 127.0.0.1 by default.

Every server started here is stopped: by :func:`stop_server`; when Python exits; on SIGTERM and
SIGHUP, by a handler that stops the servers and then lets the signal do what it did before (end
the process, or call the handler it replaced); on Ctrl-C (SIGINT), by the KeyboardInterrupt that
Python raises, which leaves ``with LiveViewer(...)`` blocks and ends the program (a program that
catches it keeps its viewer); and, whatever kills the process (SIGKILL too), by the server itself,
which exits within a second of its parent's death."""

from __future__ import annotations

import atexit
import os
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time

from wbc.checks import positive

HOST = "127.0.0.1"  #: the only address the LiveViewer's meshcat server listens on


_SERVER = """
import os, sys, threading, time
from meshcat.servers import zmqserver

host, parent = sys.argv[1], int(sys.argv[2])


def orphaned():
    # the parent died without stopping this server (SIGKILL, a crash): exit, freeing the ports
    while os.getppid() == parent:
        time.sleep(0.25)
    os._exit(0)


threading.Thread(target=orphaned, daemon=True).start()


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
    listen on host only; (process, zmq_url, web_url). Stop it with :func:`stop_server`; it also
    stops when Python exits or is stopped by a signal (see the module's docstring)."""
    timeout = positive("timeout", timeout)
    _handle_signals()
    with tempfile.TemporaryFile() as err:  # the server's stderr, read if it does not start
        proc = subprocess.Popen([sys.executable, "-u", "-c", _SERVER, host, str(os.getpid())],
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=err, start_new_session=True)
        _SERVERS.add(proc)  # from now on: a signal while it starts stops it too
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
#: signals on which every server is stopped first (SIGHUP: not on Windows)
STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name))
_PREVIOUS: dict[int, object] = {}  # signal: the handler _on_signal replaced


@atexit.register
def _stop_servers() -> None:
    for proc in list(_SERVERS):
        stop_server(proc)


def _handle_signals() -> None:
    """Install _on_signal for STOP_SIGNALS, once, where Python allows it (in the main thread) and
    where the signal is not ignored."""
    if threading.current_thread() is not threading.main_thread():
        return
    for sig in STOP_SIGNALS:
        current = signal.getsignal(sig)
        if current not in (_on_signal, signal.SIG_IGN, None):
            _PREVIOUS[sig] = current
            signal.signal(sig, _on_signal)


def _on_signal(signum: int, frame) -> None:
    """Stop every server, then do what the signal did before: call the handler replaced, or end
    the process by the signal (its exit status says which)."""
    _stop_servers()
    previous = _PREVIOUS.get(signum, signal.SIG_DFL)
    if callable(previous):
        previous(signum, frame)
        return
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)
