"""The ``wbc`` command line: ``wbc demo``, ``wbc sim <scenario>``, ``wbc view <robot>``,
``wbc skeleton <URDF>``, ``wbc campaign <robot>``. A robot is a shipped name (``wbc.robots.available()``)
or a robot.toml path.

A bad input (an argument argparse refuses, or a ValueError, SkeletonError or OSError such as
FileNotFoundError from the command) prints one line ``wbc <cmd>: error: <message>`` to stderr and
exits with status 2; ``wbc --debug <cmd> ...`` shows the traceback instead."""

from __future__ import annotations

import argparse
import contextlib
import shlex
import signal
import sys
import threading
import time
from pathlib import Path

import wbc
from wbc import demo, viz
from wbc.model import export, generate, matrix
from wbc.model.urdf import build, source_of
from wbc.sim import campaign, campaign_report, report
from wbc.warmup import warmup

INPUT_ERRORS = (ValueError, OSError)  #: a bad input: SkeletonError and TOMLDecodeError are ValueErrors
SCENARIOS = ("experiment1", "experiment2", "master_slave_left", "master_slave_right", "arm_push", "human_reach")


def _run_scenario(name: str, mode: str, duration: float | None, robot):
    kwargs = {} if duration is None else {"duration": duration}
    if name == "arm_push":
        return wbc.scenarios.arm_push(robot, mode, **kwargs)
    if name.startswith("master_slave_"):
        return wbc.scenarios.master_slave(name.rsplit("_", 1)[1], mode, robot=robot, **kwargs)[0]
    return getattr(wbc.sim.scenarios, name)(mode, robot=robot, **kwargs)


class UsageError(Exception):
    """An argument the parser prog (``wbc`` or ``wbc <cmd>``) refused, with argparse's message."""

    def __init__(self, prog: str, message: str):
        super().__init__(message)
        self.prog = prog


class _Parser(argparse.ArgumentParser):
    """argparse's parser, raising UsageError where argparse prints the usage and exits."""

    def error(self, message: str):
        raise UsageError(self.prog, message)


def _robot(name: str):
    """A shipped robot by name, or the robot of a robot.toml path."""
    if name in wbc.robots.available():
        return wbc.robots.load(name)
    if Path(name).is_file():
        return wbc.robots.load_spec(name)
    raise ValueError(f"robot {name!r} is neither a shipped robot ({', '.join(wbc.robots.available())}) nor a "
                     "robot.toml file: give one of those names or the path of a robot.toml")


def _output(option: str, value: str | None) -> None:
    """Refuse, before a run, an output path that cannot be written: a folder, or under a file."""
    if value is None:
        return
    path = Path(value)
    if path.is_dir():
        raise ValueError(f"{option} must be a file to write, got the folder {value!r}: add a file name")
    parent = next((p for p in path.parents if p.exists()), None)
    if parent is not None and not parent.is_dir():
        raise ValueError(f"{option}: {str(parent)!r} is a file, not a folder, so {value!r} cannot be written")


def cmd_demo(args) -> int:
    """``wbc demo``: the paper's experiments headless (see :mod:`wbc.demo`)."""
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise ValueError(f"--out must be a folder (made if missing), got the file {args.out!r}")
    demo.main(["--out", args.out, "--mode", args.mode])
    return 0


def cmd_sim(args) -> int:
    """``wbc sim``: simulate a scenario, print its summary, write a replay and plots if asked."""
    _output("--html", args.html)
    _output("--plot", args.plot)
    robot = _robot(args.robot)
    log = _run_scenario(args.scenario, args.mode, args.duration, robot)
    d_start = log.d_start or 0.30
    print(f"{args.scenario} ({args.mode} mode, {len(log.t) * (log.t[1] - log.t[0]):.1f} s):")
    print(report.summary(log, d_start))
    if args.html:
        viz.replay_html(log, robot, args.html)
        print(f"wrote {args.html}")
    if args.plot:
        out = Path(args.plot)
        for path in report.fig6(log, robot, d_start, out.parent, out.stem):
            print(f"wrote {path}")
    return 0


def cmd_view(args) -> int:
    """``wbc view``: the robot and its skeleton in the live viewer, until Ctrl-C (SIGINT), SIGTERM or
    --seconds; the viewer's meshcat server stops with it (:mod:`wbc.viz.server`)."""
    robot = _robot(args.robot)
    with _interruptible(), viz.LiveViewer(robot) as viewer:
        print(f"meshcat viewer: {viewer.url}", flush=True)
        print(f"meshcat server: {viewer.zmq_url} (stop with Ctrl-C)", flush=True)
        viewer.update(robot.neutral())
        try:
            end = time.monotonic() + args.seconds if args.seconds else None
            while end is None or time.monotonic() < end:
                time.sleep(0.1)
        except KeyboardInterrupt:
            pass
    return 0


@contextlib.contextmanager
def _interruptible():
    """SIGINT raises KeyboardInterrupt inside the block, even in a process started with it ignored
    (a shell's background job); the main thread's handler is restored after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def cmd_skeleton(args) -> int:
    """``wbc skeleton``: fit a skeleton to a URDF and write its spec, or report on a robot's skeleton."""
    outputs = {f"--{k}": getattr(args, k) for k in ("output", "html", "srdf", "urdf", "placo")}
    for option, value in outputs.items():
        _output(option, value)
    _distinct(outputs, {"the URDF argument": args.robot, "--from-srdf": args.from_srdf})
    if args.srdf is not None and not args.srdf.endswith(".srdf"):
        raise ValueError(f"--srdf must be a file name ending in .srdf (pinocchio reads no other), got {args.srdf!r}")
    if args.capsule is not None and args.urdf is None:
        raise ValueError("--capsule says how --urdf writes the capsules: give --urdf FILE too")
    capsule = args.capsule or "cylinder"
    if not args.robot.lower().endswith(".urdf"):
        if args.from_srdf:
            raise ValueError("--from-srdf needs a URDF to fit a skeleton to; a shipped robot or robot.toml has its "
                             "pairs already")
        robot = _robot(args.robot)
        print(generate.enclosure_text(robot))
        if args.html:
            viz.preview_html(robot, path=args.html)
            print(f"wrote {args.html}")
        if args.srdf or args.urdf or args.placo:  # the spec keeps its reasons as comments: sample them again
            why = matrix.explain(robot, samples=args.samples, seed=args.seed)
            export.write(robot, why, urdf=args.urdf, srdf=args.srdf, placo=args.placo, capsule=capsule,
                         header=f"reasons sampled at {args.samples} random configurations (wbc.model.matrix.explain)")
            _wrote(args)
        return 0
    if args.from_srdf:
        export.read_srdf(args.from_srdf)  # a wrong file before the sampling
    lock = _assignments("--lock", args.lock, "finger_*=0")
    effort = _assignments("--effort", args.effort, "r_shoulder_*=30")
    speed = _assignments("--speed", args.speed, "torso_*=2")
    arms = None
    if args.arm:
        model = build(source_of(args.robot, args.package_dir, lock, args.base))[0]
        arms = {}
        for item in args.arm:
            arm, _, tcp = item.partition("=")
            if not arm or not model.existFrame(tcp):
                raise ValueError(f"--arm must be NAME=TCP_FRAME with a frame of the URDF, got {item!r}")
            arms[arm] = {"joints": generate.arm_chain(model, tcp), "tcp": tcp}
    targets = {}
    for item in args.target:
        frame, _, xyz = item.partition("=")
        try:
            targets[frame] = [float(x) for x in xyz.split(",")]
        except ValueError:
            targets[frame] = []
        if not frame or len(targets[frame]) != 3:
            raise ValueError(f"--target must be FRAME=X,Y,Z (world, m), e.g. --target left_tcp=0.4,0.3,1.0, "
                             f"got {item!r}")
    gen = generate.skeleton_from_urdf(args.robot, package_dirs=args.package_dir, lock=lock, base=args.base,
                                      arms=arms, targets=targets or None, d_start=args.d_start,
                                      samples=args.samples, seed=args.seed,
                                      allow_no_pairs=args.allow_no_pairs, effort=effort, speed=speed,
                                      srdf=args.from_srdf, name=args.name, crouch=args.crouch,
                                      stance=args.stance, limited=args.limited)
    print(gen.report())
    text = gen.toml(args.output, command=_skeleton_command(args))
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        Path(args.output).write_text(text)
        print(f"wrote {args.output}")
    else:
        print(text)
    if args.html:
        viz.preview_html(gen.robot, path=args.html)
        print(f"wrote {args.html}")
    gen.export(urdf=args.urdf, srdf=args.srdf, placo=args.placo, capsule=capsule)
    _wrote(args)
    return 0


def _skeleton_command(args) -> str:
    """The ``wbc skeleton`` command line of args, for the spec's first comment: the URDF as given,
    then every option given, in the parser's order."""
    words = ["wbc", "skeleton", args.robot]
    for option, value, default in (("--base", args.base, "fixed"), ("--d-start", args.d_start, 0.10),
                                   ("--samples", args.samples, 2000), ("--seed", args.seed, 0),
                                   ("--crouch", args.crouch, generate.CROUCH), ("--stance", args.stance, 0.0),
                                   ("--name", args.name, None),
                                   ("--from-srdf", args.from_srdf, None)):
        if value != default:
            words += [option, f"{value:g}" if isinstance(value, float) else str(value)]
    for option, values in (("--lock", args.lock), ("--effort", args.effort), ("--speed", args.speed),
                           ("--arm", args.arm), ("--target", args.target), ("--package-dir", args.package_dir)):
        for value in values:
            words += [option, value]
    if args.allow_no_pairs:
        words.append("--allow-no-pairs")
    if args.limited:
        words.append("--limited")
    if args.output:
        words += ["-o", args.output]
    return " ".join(shlex.quote(w) for w in words)


def _distinct(outputs: dict[str, str | None], inputs: dict[str, str | None]) -> None:
    """Refuse an output path that is an input's or another output's."""
    seen = {Path(v).resolve(): k for k, v in inputs.items() if v is not None and Path(v).exists()}
    for option, value in outputs.items():
        if value is None:
            continue
        path = Path(value).resolve()
        if path in seen:
            raise ValueError(f"{option} {value!r} is also {seen[path]}: it would be overwritten; write to another file")
        seen[path] = option


def _wrote(args) -> None:
    """Say which export files were written (the SRDF over the exported URDF's links when both)."""
    if args.urdf:
        print(f"wrote {args.urdf} (collision geometry: the skeleton's capsules)")
    links = args.urdf if args.urdf else "the robot's URDF"
    if args.srdf:
        print(f"wrote {args.srdf} (MoveIt's disabled collisions over the links of {links})")
    if args.placo:
        print(f"wrote {args.placo} (placo's collision pairs over the links of {links})")


def cmd_campaign(args) -> int:
    """``wbc campaign``: a push campaign (:func:`wbc.sim.campaign.run_campaign`), its robot x mode
    table printed; outcomes appended to --jsonl (and resumed from it), the report written to --report."""
    _output("--jsonl", args.jsonl)
    if args.report and Path(args.report).exists() and not Path(args.report).is_dir():
        raise ValueError(f"--report must be a folder (made if missing), got the file {args.report!r}")
    outcomes = campaign.run_campaign(args.robot, args.n, tuple(args.modes), args.duration, seed=args.seed,
                                     forces=tuple(args.forces), within=args.within_drives, jsonl=args.jsonl,
                                     scheduler=args.scheduler, workers=args.workers, progress=not args.no_progress,
                                     engine=args.engine)
    print(campaign_report.table_text(outcomes))
    for path in campaign_report.campaign_report(outcomes, args.report).values() if args.report else ():
        print(f"wrote {path}")
    return 0


def _count(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return n


def _assignments(option: str, items: list[str], example: str) -> dict[str, float]:
    """{joint or pattern: number} of repeated ``option JOINT=VALUE`` arguments."""
    out = {}
    for item in items:
        joint, _, value = item.partition("=")
        try:
            out[joint] = float(value)
        except ValueError:
            raise ValueError(f"{option} must be JOINT=VALUE with VALUE a number (a glob pattern may name joints, "
                             f"e.g. {option} '{example}'), got {item!r}") from None
    return out


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0, got {text!r}") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return x


def cmd_warmup(args) -> int:
    """``wbc warmup``: every kernel compiled into numba's cache (:func:`wbc.warmup.warmup`)."""
    warmup()
    return 0


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``wbc`` and its six subcommands; a refused argument raises UsageError."""
    p = _Parser(prog="wbc", description="Whole-body control with the skeleton algorithm.")
    debug = "show the traceback of an error instead of its one-line message"
    p.add_argument("--debug", action="store_true", help=debug)
    sub = p.add_subparsers(dest="command", required=True, metavar="{demo,sim,view,skeleton,campaign,warmup}")
    d = sub.add_parser("demo", help="run the paper's experiments headless, write figures and replays")
    d.add_argument("--out", default="out", help="output folder (default: out)")
    d.add_argument("--mode", default="sum", choices=wbc.control.controller.MODES, help="controller mode")
    d.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    d.set_defaults(func=cmd_demo)
    s = sub.add_parser("sim", help="simulate a scenario and print its summary")
    s.add_argument("scenario", choices=SCENARIOS, help="scenario to run")
    s.add_argument("--robot", default="justin", help="a shipped robot or a robot.toml (default: justin)")
    s.add_argument("--mode", default="sum", choices=wbc.control.controller.MODES, help="controller mode (default: sum)")
    s.add_argument("--duration", type=_positive, default=None,
                   help="simulated time (s); the scenario's default if left out")
    s.add_argument("--html", default=None, help="write a self-contained HTML replay here")
    s.add_argument("--plot", default=None, help="write the Fig. 6 plots next to this path (<stem>_fig6a/b)")
    s.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    s.set_defaults(func=cmd_sim)
    v = sub.add_parser("view", help="show a robot and its skeleton in the live meshcat viewer")
    v.add_argument("robot", help=f"a shipped robot ({', '.join(wbc.robots.available())}) or a robot.toml")
    v.add_argument("--seconds", type=_positive, default=None, help="close after this long (default: until Ctrl-C)")
    v.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    v.set_defaults(func=cmd_view)
    k = sub.add_parser("skeleton", help="fit a skeleton to a URDF and write its spec (or report on a robot's)")
    k.add_argument("robot", help="a URDF file; or a shipped robot or robot.toml to report on")
    k.add_argument("-o", "--output", default=None, help="write the robot.toml here (default: print it)")
    k.add_argument("--html", default=None, help="write a self-contained HTML preview of the capsules here")
    k.add_argument("--lock", action="append", default=[], metavar="JOINT=VALUE",
                   help="lock joints (glob patterns allowed), e.g. --lock 'finger_*=0'")
    k.add_argument("--effort", action="append", default=[], metavar="JOINT=VALUE",
                   help="an effort limit (N m or N) replacing the URDF's (glob patterns allowed), "
                        "e.g. --effort 'r_shoulder_*=30'")
    k.add_argument("--speed", action="append", default=[], metavar="JOINT=VALUE",
                   help="a velocity limit (rad/s or m/s) replacing the URDF's (glob patterns allowed), "
                        "e.g. --speed 'torso_*=2'")
    k.add_argument("--base", default="fixed", choices=("fixed", "planar", "free"),
                   help="the root link's joint; a free base with legs stands on its soles (wbc.model.standing)")
    k.add_argument("--crouch", type=float, default=generate.CROUCH, metavar="FRACTION",
                   help=f"on a free base with legs, the hips lowered by this fraction of the leg length "
                        f"(default: {generate.CROUCH:g})")
    k.add_argument("--stance", type=float, default=0.0, metavar="M",
                   help="on a free base with legs, each foot moved this far (m) outwards along y from its zero "
                        "posture's, to stand the legs apart (default: 0)")
    k.add_argument("--name", default=None, help="the robot's name (default: the URDF file's stem)")
    k.add_argument("--arm", action="append", default=[], metavar="NAME=TCP",
                   help="an arm and its TCP frame (default: guessed from the tree's leaf chains)")
    k.add_argument("--target", action="append", default=[], metavar="FRAME=X,Y,Z",
                   help="a TCP position (world, m) for the neutral posture (default: the joints' midpoints)")
    k.add_argument("--package-dir", action="append", default=[], help="a folder holding package:// packages")
    k.add_argument("--d-start", type=_positive, default=0.10, help="avoidance distance (m) for the pairs")
    k.add_argument("--samples", type=int, default=2000, help="random configurations for the collision matrix")
    k.add_argument("--seed", type=int, default=0, help="their random seed")
    k.add_argument("--allow-no-pairs", action="store_true",
                   help="accept a skeleton whose pairs are all excluded (it protects nothing)")
    k.add_argument("--limited", action="store_true",
                   help=f"also exclude the pairs at most {matrix.LIMITED_JOINTS} joints apart that never come within "
                        f"{matrix.LIMITED_MARGIN * 1000:g} mm in the samples: their joints' limits keep them apart "
                        "(wbc.model.matrix, reason limited)")
    k.add_argument("--srdf", default=None, metavar="FILE",
                   help="write the collision matrix as MoveIt's SRDF disabled collisions (over --urdf's links "
                        "when given, else the URDF's)")
    k.add_argument("--urdf", default=None, metavar="FILE",
                   help="write the URDF with the skeleton's capsules as its collision geometry")
    k.add_argument("--placo", default=None, metavar="FILE",
                   help="write placo's collision pairs (JSON, for RobotWrapper.load_collision_pairs or as "
                        "collisions.json beside the URDF)")
    k.add_argument("--capsule", default=None, choices=("cylinder", "capsule"),
                   help="how --urdf writes a capsule: a cylinder and two spheres (default), or URDF 1.1's <capsule>")
    k.add_argument("--from-srdf", default=None, metavar="FILE",
                   help="start from this SRDF's disabled collisions (the sampling only adds exclusions)")
    k.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    k.set_defaults(func=cmd_skeleton)
    c = sub.add_parser("campaign", help="run a push campaign on a robot, print its table, write its report")
    c.add_argument("robot", help="a shipped robot or a robot.toml")
    c.add_argument("--n", type=_count, default=8, help="pushes to draw, each run in every mode (default: 8)")
    c.add_argument("--seed", type=int, default=0, help="seed of the first push; push k is drawn from seed + k")
    c.add_argument("--forces", type=float, nargs=2, default=(40.0, 200.0), metavar=("LOW", "HIGH"),
                   help="bounds of the push forces (N; default: 40 200)")
    c.add_argument("--within-drives", type=float, nargs="?", const=0.5, default=None, metavar="SHARE",
                   help="cap each push's force so that holding it takes at most SHARE of what every drive "
                   "has left after gravity (default 0.5 when given)")
    c.add_argument("--engine", choices=("own", "mujoco"), default="own", help="the plant (default: own)")
    c.add_argument("--modes", nargs="+", default=list(wbc.control.controller.MODES),
                   choices=wbc.control.controller.MODES, help="controller modes (default: sum qp)")
    c.add_argument("--duration", type=_positive, default=1.5, help="simulated time of each run (s; default: 1.5)")
    c.add_argument("--jsonl", default=None, help="append each outcome here; runs already in the file are not run again")
    c.add_argument("--report", default=None, help="write report.html and clearance.png into this folder")
    c.add_argument("--scheduler", default=None, help="'local' for a Dask LocalCluster, or a Dask scheduler's address "
                   "tcp://host:port (default: local processes)")
    c.add_argument("--workers", type=_count, default=None,
                   help="worker processes (default: the CPU count; 1 runs the campaign in this process)")
    c.add_argument("--no-progress", action="store_true", help="no progress bar")
    c.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    c.set_defaults(func=cmd_campaign)
    w = sub.add_parser("warmup", help="compile the library's numba kernels into numba's cache (once per install)")
    w.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=debug)
    w.set_defaults(func=cmd_warmup)
    return p


def _fail(prog: str, message: str) -> int:
    print(f"{prog}: error: {' '.join(message.split())}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wbc`` console script; returns the exit status: 0, 2 after a bad input
    (one line on stderr; the traceback with ``--debug``), 130 after Ctrl-C."""
    try:
        args, extra = parser().parse_known_args(argv)
        if extra:
            raise UsageError(f"wbc {args.command}", f"unrecognized arguments: {' '.join(extra)}")
    except UsageError as exc:
        return _fail(exc.prog, f"{exc}; see '{exc.prog} --help'")
    prog = f"wbc {args.command}"
    try:
        return args.func(args)
    except INPUT_ERRORS as exc:
        if args.debug:
            raise
        return _fail(prog, str(exc))
    except KeyboardInterrupt:
        if args.debug:
            raise
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
