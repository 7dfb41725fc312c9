"""Our tick against placo's on TALOS and G1, interleaved: the same reduced model on both sides (the
joints our specs lock made fixed in the URDF placo loads, bench_placo.reduced_urdf), the same
capsules and pairs, two TCP frame tasks holding their neutral poses, a weak posture task, torque,
joint and velocity limits, and hard self-collision (placo) or the skeleton (ours) with the robot's
d_start; ours is wbc.scenarios.arm_stack in each mode. The states are every 4th tick of the robot's
arm_push simulated in sum mode. placo resolves the URDF's package:// meshes through
ROS_PACKAGE_PATH, set here to the robot's package folders when unset.
Run: .venv/bin/python benchmarks/bench_placo_robots.py"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_placo  # noqa: E402
from common import interleaved, placo_line, stats, ticker  # noqa: E402

import wbc  # noqa: E402
from wbc.sim.scenarios import arm_stack  # noqa: E402

ROBOTS = ("talos", "g1")


def run_robot(name: str, rounds: int = 5) -> dict:
    """Interleaved samples of our sum and qp ticks and placo's on one robot; stats and ratios."""
    robot = wbc.robots.load(name)
    if "ROS_PACKAGE_PATH" not in os.environ:
        os.environ["ROS_PACKAGE_PATH"] = os.pathsep.join(str(d) for d in robot.source.package_dirs)
    d_start = robot.d_start or 0.30
    log = wbc.scenarios.arm_push(robot, "sum", progress=False)
    sub = list(zip(log.q[::4], log.v[::4], log.t[::4], strict=True))
    with tempfile.TemporaryDirectory() as folder:
        placo_robot, solver, to_placo, _ = bench_placo.build(robot, d_start=d_start, coupled=False,
                                                             urdf=bench_placo.reduced_urdf(robot, Path(folder)))
    tick = bench_placo.make_tick(placo_robot, solver)
    inputs = [(q, v, t, to_placo(q, v)) for q, v, t in sub]
    ours = {"sum": arm_stack(robot, "sum"), "qp": arm_stack(robot, "qp")}
    solved = []
    probe = ticker(ours["qp"])
    for x in inputs:
        probe(x)
        solved.append(ours["qp"].diagnostics.qp.status != "unconstrained")
    solved = np.array(solved)
    fns = {k: ticker(c) for k, c in ours.items()} | {"placo": lambda x: tick(x[3])}
    samples = interleaved(fns, inputs, rounds=rounds)
    out = {"robot": name, "nv": robot.nv, "placo_nv": int(placo_robot.model.nv) - 6, "pairs": len(robot.skeleton.pairs),
           "states": len(inputs), "solved_share": float(solved.mean()), "controllers": {}}
    for k, s in samples.items():
        out["controllers"][k] = stats(s)
    mask = np.tile(solved, rounds)
    if mask.any():
        out["controllers"]["qp_solved"] = stats(samples["qp"][mask])
    p = out["controllers"]["placo"]
    for r in out["controllers"].values():
        r["ratio_placo"] = {k: r[k] / p[k] for k in ("median_us", "p99_us")}
    out["placo_failures"] = int(sum(not tick(x[3]).success for x in inputs))
    out["answered"] = dict(ours["qp"].qp.path.answered)
    return out


def run() -> list[dict]:
    return [run_robot(name) for name in ROBOTS]


def report(res: list[dict]) -> str:
    lines = ["our tick against placo's on the reduced TALOS and G1 (interleaved):"]
    for r in res:
        lines.append(f"  {r['robot']}: nv {r['nv']} (placo {r['placo_nv']} + 6 masked base), {r['pairs']} pairs, "
                     f"{r['states']} states, our QP solves on {100 * r['solved_share']:.0f} %, placo failed on "
                     f"{r['placo_failures']}; our QPs answered by {r['answered']}")
        lines += [placo_line(k, c, 10, 6) for k, c in r["controllers"].items()]
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
