"""The shipped real robots: per robot the skeleton's size, the push scenario's smallest clearance
(over all pairs, the pushed arm's, the pushed arm to the other arm: "a2a") and the control tick in
both modes, replayed along that scenario (wbc.scenarios.arm_push) as simulated in the same mode.
Run: .venv/bin/python benchmarks/bench_robots.py [robot ...]"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import sample, stats, ticker  # noqa: E402

import wbc  # noqa: E402
from wbc.model.generate import enclosure  # noqa: E402
from wbc.sim.scenarios import arm_drag, arm_pairs, push_stack  # noqa: E402

ROBOTS = ("justin", "baxter", "talos", "g1", "tiago", "pr2", "icub", "dual_panda")


def run_robot(name: str, min_ticks: int = 5000) -> dict:
    """Skeleton counts, enclosure, the scenario's clearance and tick statistics of one robot."""
    robot = wbc.robots.load(name)
    out = {"robot": name, "nv": robot.nv, "segments": len(robot.skeleton.segments),
           "pairs": len(robot.skeleton.pairs)}
    if robot.source is not None and name != "justin":
        out["worst_enclosure"] = min(r.enclosed for r in enclosure(robot, configurations=2))
    drag = arm_drag(robot)
    for mode in ("sum", "qp"):
        log = wbc.scenarios.arm_push(robot, mode, progress=False)
        states = [(q.copy(), v.copy(), t) for q, v, t in zip(log.q, log.v, log.t, strict=True)]
        ctrl = push_stack(robot, mode)
        repeat = max(1, -(-min_ticks // len(states)))
        out[mode] = {**stats(sample(ticker(ctrl), states, repeat=repeat)),
                     "min_clearance": float(log.clearance.min()),
                     "pushed_arm_clearance": float(log.clearance[:, arm_pairs(robot, drag.pushed)].min()),
                     "arm_to_arm_clearance": float(log.clearance[:, arm_pairs(robot, drag.pushed, drag.other)].min()),
                     "active_pairs": float(np.mean((log.clearance < (robot.d_start or 0.30)).sum(axis=1)))}
    return out


def run(names=ROBOTS) -> list[dict]:
    return [run_robot(n) for n in names]


def report(res: list[dict]) -> str:
    rows = [f"{'robot':<11}{'nv':>4}{'segs':>6}{'pairs':>7}{'enclosed':>10}{'clear sum':>11}{'clear qp':>10}"
            f"{'arm sum':>9}{'arm qp':>8}{'a2a sum':>9}{'a2a qp':>8}"
            f"{'sum med':>9}{'sum p99':>9}{'qp med':>9}{'qp p99':>9}  (m, us)"]
    for r in res:
        enc = f"{100 * r['worst_enclosure']:.2f}%" if "worst_enclosure" in r else "-"
        rows.append(f"{r['robot']:<11}{r['nv']:>4}{r['segments']:>6}{r['pairs']:>7}{enc:>10}"
                    f"{r['sum']['min_clearance']:>11.3f}{r['qp']['min_clearance']:>10.3f}"
                    f"{r['sum']['pushed_arm_clearance']:>9.3f}{r['qp']['pushed_arm_clearance']:>8.3f}"
                    f"{r['sum']['arm_to_arm_clearance']:>9.3f}{r['qp']['arm_to_arm_clearance']:>8.3f}"
                    f"{r['sum']['median_us']:>9.1f}{r['sum']['p99_us']:>9.1f}"
                    f"{r['qp']['median_us']:>9.1f}{r['qp']['p99_us']:>9.1f}")
    return "\n".join(rows)


if __name__ == "__main__":
    print(report(run(sys.argv[1:] or ROBOTS)))
