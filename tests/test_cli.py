"""The ``wbc`` command line: a bad input of any subcommand is one line on stderr and exit status 2
(the traceback with --debug); ``wbc view`` stops its meshcat server on SIGTERM and SIGINT."""

import os
import queue
import re
import signal
import subprocess
import sys
import threading
from urllib.parse import urlparse

import pytest
from sockets import HAS_PROC_NET, children, gone, listening, ports_free

from wbc import cli


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Bad input files: a robot.toml that is not TOML, a URDF that is not XML, one without shapes."""
    d = tmp_path_factory.mktemp("cli")
    (d / "bad.toml").write_text('name = "x"\n[[segments')
    (d / "bad.urdf").write_text('<robot name="x"><link name=')
    (d / "bare.urdf").write_text('<robot name="x"><link name="a"/></robot>')
    (d / "folder").mkdir()
    (d / "file.txt").write_text("x")
    return d


# (argv, what the one line must say); {d} is the folder of the bad input files
BAD = [
    # the global parser
    ([], r"^wbc: error: the following arguments are required: \{demo,sim,view,skeleton,campaign,warmup\}; "
         r"see 'wbc --help'$"),
    (["fly"], r"^wbc: error: argument \{demo,sim,view,skeleton,campaign,warmup\}: invalid choice: 'fly'"),
    # demo
    (["demo", "--mode", "lqr"], r"^wbc demo: error: argument --mode: invalid choice: 'lqr' \(choose from 'sum', 'qp'\)"
                                r"; see 'wbc demo --help'$"),
    (["demo", "--out", "{d}/file.txt"], r"^wbc demo: error: --out must be a folder \(made if missing\), got the file"),
    (["demo", "--fast"], r"^wbc demo: error: unrecognized arguments: --fast; see 'wbc demo --help'$"),
    # sim
    (["sim", "experiment3"], r"^wbc sim: error: argument scenario: invalid choice: 'experiment3' \(choose from "
                             r"'experiment1', 'experiment2'"),
    (["sim", "experiment1", "--mode", "lqr"], r"^wbc sim: error: .*invalid choice: 'lqr' \(choose from 'sum', 'qp'\)"),
    (["sim", "experiment1", "--duration", "-2"], r"^wbc sim: error: argument --duration: must be > 0, got '-2'"),
    (["sim", "experiment1", "--duration", "soon"], r"^wbc sim: error: argument --duration: must be a number of "
                                                   r"seconds > 0, got 'soon'"),
    (["sim", "experiment1", "--robot", "nao"], r"^wbc sim: error: robot 'nao' is neither a shipped robot \(baxter, "
                                               r".*justin.*\) nor a robot.toml file: give one of those names"),
    (["sim", "experiment1", "--robot", "{d}/bad.toml"], r"^wbc sim: error: .*bad.toml: not valid TOML"),
    (["sim", "experiment1", "--html", "{d}/folder"], r"^wbc sim: error: --html must be a file to write, got the "
                                                     r"folder .*: add a file name$"),
    (["sim", "experiment1", "--plot", "{d}/file.txt/e.png"], r"^wbc sim: error: --plot: .*file.txt' is a file, not a "
                                                             r"folder"),
    (["sim", "experiment1", "--fast"], r"^wbc sim: error: unrecognized arguments: --fast; see 'wbc sim --help'$"),
    # view
    (["view"], r"^wbc view: error: the following arguments are required: robot; see 'wbc view --help'$"),
    (["view", "nao"], r"^wbc view: error: robot 'nao' is neither a shipped robot"),
    (["view", "{d}/bad.toml"], r"^wbc view: error: .*bad.toml: not valid TOML"),
    (["view", "justin", "--seconds", "0"], r"^wbc view: error: argument --seconds: must be > 0, got '0'"),
    # skeleton
    (["skeleton", "x.urdf", "--lock", "wheel"], r"^wbc skeleton: error: --lock must be JOINT=VALUE with VALUE a "
                                                r"number .*e.g. --lock 'finger_\*=0'\), got 'wheel'$"),
    (["skeleton", "nowhere.urdf"], r"^wbc skeleton: error: urdf: no such file 'nowhere.urdf'$"),
    (["skeleton", "nao"], r"^wbc skeleton: error: robot 'nao' is neither a shipped robot"),
    (["skeleton", "x.urdf", "--target", "tcp=1,2"], r"^wbc skeleton: error: --target must be FRAME=X,Y,Z \(world, m\)"
                                                    r", e.g. .*got 'tcp=1,2'$"),
    (["skeleton", "{d}/bad.urdf"], r"^wbc skeleton: error: urdf .*bad.urdf': not a readable URDF \(XML\) file"),
    (["skeleton", "{d}/bare.urdf", "--arm", "left=tcp"], r"^wbc skeleton: error: --arm must be NAME=TCP_FRAME with a "
                                                         r"frame of the URDF, got 'left=tcp'$"),
    (["skeleton", "{d}/bare.urdf", "--samples", "many"], r"^wbc skeleton: error: argument --samples: invalid int "
                                                         r"value: 'many'"),
    (["skeleton", "{d}/bare.urdf", "-o", "{d}/folder"], r"^wbc skeleton: error: --output must be a file to write"),
    (["skeleton", "{d}/bare.urdf", "--base", "wheeled"], r"^wbc skeleton: error: argument --base: invalid choice: "
                                                         r"'wheeled' \(choose from 'fixed', 'planar', 'free'\)"),
]


@pytest.mark.parametrize("argv, message", BAD, ids=[" ".join(a) or "(none)" for a, _ in BAD])
def test_a_bad_input_is_one_line_and_exit_status_2(argv, message, files, capsys):
    assert cli.main([a.format(d=files) for a in argv]) == 2
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert len(lines) == 1, captured.err
    assert re.search(message, lines[0]), lines[0]
    assert "Traceback" not in captured.err + captured.out


@pytest.mark.parametrize("argv", [["--debug", "view", "nao"], ["view", "nao", "--debug"],
                                  ["--debug", "skeleton", "nowhere.urdf"]])
def test_debug_shows_the_traceback(argv):
    with pytest.raises(ValueError, match="nao|no such file"):
        cli.main(argv)


def test_debug_after_the_command_does_not_hide_the_global_flag(capsys):
    assert cli.parser().parse_args(["--debug", "view", "justin"]).debug
    assert cli.parser().parse_args(["view", "justin", "--debug"]).debug
    assert not cli.parser().parse_args(["view", "justin"]).debug


def test_the_console_script_prints_one_line_and_exits_2():
    run = subprocess.run([sys.executable, "-m", "wbc.cli", "sim", "experiment1", "--robot", "nao"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.startswith("wbc sim: error: robot 'nao'") and run.stderr.count("\n") == 1


def test_cli_sim_writes_replay_and_plots(tmp_path, capsys):
    assert cli.main(["sim", "experiment2", "--duration", "1.0", "--html", str(tmp_path / "e.html"),
                     "--plot", str(tmp_path / "e.png")]) == 0
    out = capsys.readouterr().out
    assert "capsules touched: no" in out and (tmp_path / "e.html").stat().st_size > 100_000
    assert (tmp_path / "e_fig6a_distances.png").exists() and (tmp_path / "e_fig6b_torques.png").exists()


def test_cli_view_prints_its_url():
    out = subprocess.run([sys.executable, "-m", "wbc.cli", "view", "justin", "--seconds", "1"], capture_output=True,
                         text=True, timeout=60, check=True).stdout
    assert "meshcat viewer: http://127.0.0.1:" in out and "meshcat server: tcp://127.0.0.1:" in out


def start_view(**kw) -> tuple[subprocess.Popen, int, int, int]:
    """``wbc view justin`` in a subprocess, once it has printed its URLs (within 120 s): (process,
    web port, ZeroMQ port, pid of its meshcat server)."""
    view = subprocess.Popen([sys.executable, "-m", "wbc.cli", "view", "justin"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)
    lines = queue.Queue()

    def read():
        for line in iter(view.stdout.readline, ""):
            lines.put(line)
        lines.put("")  # its stdout closed

    threading.Thread(target=read, daemon=True).start()
    seen = []
    try:
        while not seen or not seen[-1].startswith("meshcat server:"):
            seen.append(lines.get(timeout=120))
            assert seen[-1], f"wbc view exited before printing its URLs: {''.join(seen)}{view.stderr.read()}"
    except BaseException:
        view.kill()
        view.wait()
        raise
    web = urlparse(next(x for x in seen if x.startswith("meshcat viewer:")).split()[-1]).port
    zmq = int(seen[-1].split()[2].rsplit(":", 1)[1])
    return view, web, zmq, children(view.pid)[0]


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a shell starts a background job: wbc view must still stop


@pytest.mark.skipif(not HAS_PROC_NET, reason="reads the listening sockets from Linux's /proc")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_wbc_view_stops_its_server_on(sig):
    view, web, zmq, server = start_view(preexec_fn=_ignore_sigint)
    try:
        assert children(view.pid) == [server]
        assert listening(server) == sorted([("127.0.0.1", web), ("127.0.0.1", zmq)])  # 127.0.0.1 only
        view.send_signal(sig)
        code = view.wait(timeout=30)
    finally:
        if view.poll() is None:
            view.kill()
            view.wait()
    assert code == (-signal.SIGTERM if sig == signal.SIGTERM else 0), view.stderr.read()
    assert gone(server, timeout=0), f"the meshcat server {server} outlived wbc view"  # stopped before it exits
    assert ports_free({web, zmq}, timeout=10), f"something still listens on {web} or {zmq}"


@pytest.mark.skipif(not HAS_PROC_NET, reason="reads the listening sockets from Linux's /proc")
def test_a_server_outlives_no_killed_parent():
    # SIGKILL runs no handler: the server notices its parent is gone and exits by itself
    view, web, zmq, server = start_view()
    ports = {web, zmq}
    try:
        assert {port for _, port in listening(server)} == ports
        os.kill(view.pid, signal.SIGKILL)
        view.wait(timeout=30)
    finally:
        if view.poll() is None:
            view.kill()
            view.wait()
    assert gone(server, timeout=10) and ports_free(ports, timeout=10)
