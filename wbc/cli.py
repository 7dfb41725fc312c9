"""The ``wbc`` command line: ``wbc demo``, ``wbc sim <scenario>``, ``wbc view <robot>``,
``wbc skeleton <URDF>``. A robot is a shipped name (``wbc.robots.available()``) or a robot.toml path."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import wbc
from wbc import demo, viz
from wbc.model import generate
from wbc.model.urdf import build, source_of
from wbc.sim import report

SCENARIOS = ("experiment1", "experiment2", "master_slave_left", "master_slave_right", "arm_push", "human_reach")


def _run_scenario(name: str, mode: str, duration: float | None, robot):
    kwargs = {} if duration is None else {"duration": duration}
    if name == "arm_push":
        return wbc.scenarios.arm_push(robot, mode, **kwargs)
    if name.startswith("master_slave_"):
        return wbc.scenarios.master_slave(name.rsplit("_", 1)[1], mode, robot=robot, **kwargs)[0]
    return getattr(wbc.sim.scenarios, name)(mode, robot=robot, **kwargs)


def _robot(name: str):
    """A shipped robot by name, or the robot of a robot.toml path."""
    if name in wbc.robots.available():
        return wbc.robots.load(name)
    if Path(name).is_file():
        return wbc.robots.load_spec(name)
    raise SystemExit(f"wbc: robot {name!r} is neither a shipped robot {wbc.robots.available()} nor a robot.toml file")


def cmd_demo(args) -> int:
    """``wbc demo``: the paper's experiments headless (see :mod:`wbc.demo`)."""
    demo.main(["--out", args.out, "--mode", args.mode])
    return 0


def cmd_sim(args) -> int:
    """``wbc sim``: simulate a scenario, print its summary, write a replay and plots if asked."""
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
    """``wbc view``: the robot and its skeleton in the live viewer, until Ctrl-C or --seconds."""
    robot = _robot(args.robot)
    with viz.LiveViewer(robot) as viewer:
        print(f"meshcat viewer: {viewer.url}", flush=True)
        viewer.update(robot.neutral())
        try:
            end = time.monotonic() + args.seconds if args.seconds else None
            while end is None or time.monotonic() < end:
                time.sleep(0.1)
        except KeyboardInterrupt:
            pass
    return 0


def cmd_skeleton(args) -> int:
    """``wbc skeleton``: fit a skeleton to a URDF and write its spec, or report on a robot's skeleton."""
    if not args.robot.lower().endswith(".urdf"):
        robot = _robot(args.robot)
        print(generate.enclosure_text(robot))
        if args.html:
            viz.preview_html(robot, path=args.html)
            print(f"wrote {args.html}")
        return 0
    lock = {}
    for item in args.lock:
        joint, _, value = item.partition("=")
        try:
            lock[joint] = float(value)
        except ValueError:
            raise SystemExit(f"wbc skeleton: --lock must be JOINT=VALUE (a glob pattern may name joints), "
                             f"got {item!r}") from None
    arms = None
    if args.arm:
        model = build(source_of(args.robot, args.package_dir, lock, args.base))[0]
        arms = {}
        for item in args.arm:
            arm, _, tcp = item.partition("=")
            if not arm or not model.existFrame(tcp):
                raise SystemExit(f"wbc skeleton: --arm must be NAME=TCP_FRAME with a frame of the URDF, got {item!r}")
            arms[arm] = {"joints": generate.arm_chain(model, tcp), "tcp": tcp}
    targets = {}
    for item in args.target:
        frame, _, xyz = item.partition("=")
        try:
            targets[frame] = [float(x) for x in xyz.split(",")]
        except ValueError:
            targets[frame] = []
        if not frame or len(targets[frame]) != 3:
            raise SystemExit(f"wbc skeleton: --target must be FRAME=X,Y,Z (world, m), got {item!r}")
    try:
        gen = generate.skeleton_from_urdf(args.robot, package_dirs=args.package_dir, lock=lock, base=args.base,
                                          arms=arms, targets=targets or None, d_start=args.d_start,
                                          samples=args.samples, seed=args.seed)
    except ValueError as exc:
        raise SystemExit(f"wbc skeleton: {exc}") from None
    print(gen.report())
    text = gen.toml(args.output)
    if args.output:
        Path(args.output).parent.mkdir(parents=True, exist_ok=True)
        Path(args.output).write_text(text)
        print(f"wrote {args.output}")
    else:
        print(text)
    if args.html:
        viz.preview_html(gen.robot, path=args.html)
        print(f"wrote {args.html}")
    return 0


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0, got {text!r}") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return x


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``wbc`` and its three subcommands."""
    p = argparse.ArgumentParser(prog="wbc", description="Whole-body control with the skeleton algorithm.")
    sub = p.add_subparsers(dest="command", required=True, metavar="{demo,sim,view,skeleton}")
    d = sub.add_parser("demo", help="run the paper's experiments headless, write figures and replays")
    d.add_argument("--out", default="out", help="output folder (default: out)")
    d.add_argument("--mode", default="sum", choices=wbc.control.controller.MODES, help="controller mode")
    d.set_defaults(func=cmd_demo)
    s = sub.add_parser("sim", help="simulate a scenario and print its summary")
    s.add_argument("scenario", choices=SCENARIOS, help="scenario to run")
    s.add_argument("--robot", default="justin", help="a shipped robot or a robot.toml (default: justin)")
    s.add_argument("--mode", default="sum", choices=wbc.control.controller.MODES, help="controller mode (default: sum)")
    s.add_argument("--duration", type=_positive, default=None,
                   help="simulated time (s); the scenario's default if left out")
    s.add_argument("--html", default=None, help="write a self-contained HTML replay here")
    s.add_argument("--plot", default=None, help="write the Fig. 6 plots next to this path (<stem>_fig6a/b)")
    s.set_defaults(func=cmd_sim)
    v = sub.add_parser("view", help="show a robot and its skeleton in the live meshcat viewer")
    v.add_argument("robot", help=f"a shipped robot ({', '.join(wbc.robots.available())}) or a robot.toml")
    v.add_argument("--seconds", type=_positive, default=None, help="close after this long (default: until Ctrl-C)")
    v.set_defaults(func=cmd_view)
    k = sub.add_parser("skeleton", help="fit a skeleton to a URDF and write its spec (or report on a robot's)")
    k.add_argument("robot", help="a URDF file; or a shipped robot or robot.toml to report on")
    k.add_argument("-o", "--output", default=None, help="write the robot.toml here (default: print it)")
    k.add_argument("--html", default=None, help="write a self-contained HTML preview of the capsules here")
    k.add_argument("--lock", action="append", default=[], metavar="JOINT=VALUE",
                   help="lock joints (glob patterns allowed), e.g. --lock 'finger_*=0'")
    k.add_argument("--base", default="fixed", choices=("fixed", "planar", "free"), help="the root link's joint")
    k.add_argument("--arm", action="append", default=[], metavar="NAME=TCP",
                   help="an arm and its TCP frame (default: guessed from the tree's leaf chains)")
    k.add_argument("--target", action="append", default=[], metavar="FRAME=X,Y,Z",
                   help="a TCP position (world, m) for the neutral posture (default: the joints' midpoints)")
    k.add_argument("--package-dir", action="append", default=[], help="a folder holding package:// packages")
    k.add_argument("--d-start", type=_positive, default=0.10, help="avoidance distance (m) for the pairs")
    k.add_argument("--samples", type=int, default=2000, help="random configurations for the collision matrix")
    k.add_argument("--seed", type=int, default=0, help="their random seed")
    k.set_defaults(func=cmd_skeleton)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wbc`` console script; returns the exit status."""
    args = parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
