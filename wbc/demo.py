"""`make demo`: Justin's skeleton, then the paper's two experiments in summation mode, headless.

Prints the pair table at the neutral posture, runs experiment 1 (a user drives the right arm into
the left, paper Fig. 5) and experiment 2 (both hands pushed together and held, paper Fig. 6),
writes their Fig. 6 plots as PNG and their replays as self-contained HTML under out/, and prints a
summary of each run.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import wbc
from wbc import viz
from wbc.collision.pairs import PairEvaluator
from wbc.sim import report
from wbc.sim.scenarios import D_START


def main(argv: list[str] | None = None) -> None:
    """Run the demo with command-line arguments argv (default: sys.argv[1:]): --out, --mode."""
    parser = argparse.ArgumentParser(prog="wbc demo", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="folder for the figures (default: out)")
    parser.add_argument("--mode", default="sum", choices=wbc.control.controller.MODES)
    args = parser.parse_args(argv)
    robot = wbc.robots.load("justin")
    print(robot)
    res = PairEvaluator(robot).evaluate(robot.neutral())
    print(f"Skeleton pairs of {robot.name} at the neutral posture (m):")
    print(robot.skeleton.table(res.d, res.clearance))
    out = Path(args.out)
    for name, run, window in (("experiment1", wbc.scenarios.experiment1, (1.0, 4.0)),
                              ("experiment2", wbc.scenarios.experiment2, (1.5, 4.5))):
        log = run(args.mode)
        print(f"\n{name} ({args.mode} mode, {log.t[-1] + log.t[1]:.1f} s at 1 kHz):")
        print(report.summary(log, D_START))
        if name == "experiment2":
            share = report.torso_share(log, robot, window)
            print(f"torso / arm RMS of the avoidance torque change while the hands are held: {share:.3f}")
        for path in report.fig6(log, robot, D_START, out, name):
            print(f"wrote {path}")
        viz.replay_html(log, robot, out / f"{name}.html")
        print(f"wrote {out / f'{name}.html'} (open it in a browser)")


if __name__ == "__main__":
    main()
