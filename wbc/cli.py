"""The ``wbc`` command line: ``wbc demo``, ``wbc sim <scenario>``, ``wbc view <robot>``."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

SCENARIOS = ("experiment1", "experiment2", "master_slave_left", "master_slave_right")


def _run_scenario(name: str, mode: str, duration: float | None, viewer=None):
    import wbc

    kwargs = {} if duration is None else {"duration": duration}
    if name.startswith("master_slave_"):
        return wbc.scenarios.master_slave(name.rsplit("_", 1)[1], mode, **kwargs)[0]
    return getattr(wbc.sim.scenarios, name)(mode, **kwargs)


def cmd_demo(args) -> int:
    """``wbc demo``: the paper's experiments headless (see :mod:`wbc.demo`)."""
    from wbc import demo

    demo.main(["--out", args.out, "--mode", args.mode])
    return 0


def cmd_sim(args) -> int:
    """``wbc sim``: simulate a scenario, print its summary, write a replay and plots if asked."""
    import wbc
    from wbc import viz
    from wbc.sim import report

    robot = wbc.robots.load("justin")
    log = _run_scenario(args.scenario, args.mode, args.duration)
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
    import wbc
    from wbc import viz

    robot = wbc.robots.load(args.robot)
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
    import wbc

    p = argparse.ArgumentParser(prog="wbc", description="Whole-body control with the skeleton algorithm.")
    sub = p.add_subparsers(dest="command", required=True, metavar="{demo,sim,view}")
    d = sub.add_parser("demo", help="run the paper's experiments headless, write figures and replays")
    d.add_argument("--out", default="out", help="output folder (default: out)")
    d.add_argument("--mode", default="sum", choices=wbc.control.controller.MODES, help="controller mode")
    d.set_defaults(func=cmd_demo)
    s = sub.add_parser("sim", help="simulate a scenario and print its summary")
    s.add_argument("scenario", choices=SCENARIOS, help="scenario to run")
    s.add_argument("--mode", default="sum", choices=wbc.control.controller.MODES, help="controller mode (default: sum)")
    s.add_argument("--duration", type=_positive, default=None,
                   help="simulated time (s); the scenario's default if left out")
    s.add_argument("--html", default=None, help="write a self-contained HTML replay here")
    s.add_argument("--plot", default=None, help="write the Fig. 6 plots next to this path (<stem>_fig6a/b)")
    s.set_defaults(func=cmd_sim)
    v = sub.add_parser("view", help="show a robot and its skeleton in the live meshcat viewer")
    v.add_argument("robot", choices=wbc.robots.available(), help="robot to show")
    v.add_argument("--seconds", type=_positive, default=None, help="close after this long (default: until Ctrl-C)")
    v.set_defaults(func=cmd_view)
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wbc`` console script; returns the exit status."""
    args = parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
