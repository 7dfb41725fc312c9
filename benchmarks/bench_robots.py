"""The shipped real robots: per robot the skeleton's size, the push scenario's smallest clearance
and the control tick in both modes, replayed along that scenario (wbc.scenarios.arm_push) as
simulated in the same mode. Run: .venv/bin/python benchmarks/bench_robots.py [robot ...]"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import sample, stats, ticker  # noqa: E402

import wbc  # noqa: E402
from wbc.model.generate import enclosure  # noqa: E402
from wbc.sim.scenarios import arm_stack  # noqa: E402

ROBOTS = ("justin", "baxter", "talos", "g1", "tiago", "pr2", "icub", "dual_panda")


def cross_pairs(robot: wbc.Robot, arm: str) -> np.ndarray:
    """(pairs,) bool: the pairs with one segment the arm moves and one it does not (the pushed arm
    against the other arm and the torso)."""
    sk, cols = robot.skeleton, list(robot.arms[arm].joints)
    moved = np.array([np.any((robot.support[int(j)] @ robot.coupling)[cols] != 0) for j in sk.joint])
    i, k = sk.pair_index.T
    return moved[i] != moved[k]


def run_robot(name: str, min_ticks: int = 5000) -> dict:
    """Skeleton counts, enclosure, the scenario's clearance and tick statistics of one robot."""
    robot = wbc.robots.load(name)
    out = {"robot": name, "nv": robot.nv, "segments": len(robot.skeleton.segments),
           "pairs": len(robot.skeleton.pairs)}
    if robot.source is not None and name != "justin":
        out["worst_enclosure"] = min(r.enclosed for r in enclosure(robot, configurations=2))
    for mode in ("sum", "qp"):
        log = wbc.scenarios.arm_push(robot, mode, progress=False)
        states = [(q.copy(), v.copy(), t) for q, v, t in zip(log.q, log.v, log.t, strict=True)]
        ctrl = arm_stack(robot, mode, tcp_stiffness={"right": 50.0})
        repeat = max(1, -(-min_ticks // len(states)))
        out[mode] = {**stats(sample(ticker(ctrl), states, repeat=repeat)),
                     "min_clearance": float(log.clearance.min()),
                     "pushed_arm_clearance": float(log.clearance[:, cross_pairs(robot, "right")].min()),
                     "active_pairs": float(np.mean((log.clearance < (robot.d_start or 0.30)).sum(axis=1)))}
    return out


def run(names=ROBOTS) -> list[dict]:
    return [run_robot(n) for n in names]


def report(res: list[dict]) -> str:
    rows = [f"{'robot':<11}{'nv':>4}{'segs':>6}{'pairs':>7}{'enclosed':>10}{'clear sum':>11}{'clear qp':>10}"
            f"{'arm sum':>9}{'arm qp':>8}"
            f"{'sum med':>9}{'sum p99':>9}{'qp med':>9}{'qp p99':>9}  (m, us)"]
    for r in res:
        enc = f"{100 * r['worst_enclosure']:.2f}%" if "worst_enclosure" in r else "-"
        rows.append(f"{r['robot']:<11}{r['nv']:>4}{r['segments']:>6}{r['pairs']:>7}{enc:>10}"
                    f"{r['sum']['min_clearance']:>11.3f}{r['qp']['min_clearance']:>10.3f}"
                    f"{r['sum']['pushed_arm_clearance']:>9.3f}{r['qp']['pushed_arm_clearance']:>8.3f}"
                    f"{r['sum']['median_us']:>9.1f}{r['sum']['p99_us']:>9.1f}"
                    f"{r['qp']['median_us']:>9.1f}{r['qp']['p99_us']:>9.1f}")
    return "\n".join(rows)


if __name__ == "__main__":
    print(report(run(sys.argv[1:] or ROBOTS)))
