"""The simulator's real-time factor at 1 kHz: simulated time over wall time for the paper's two
experiments (controller tick, dynamics and logging included), in both modes.
Run: .venv/bin/python benchmarks/bench_sim.py"""

from __future__ import annotations

import time

import wbc


def run(repeats: int = 2) -> dict:
    robot = wbc.robots.load("justin")
    out = {}
    for mode in ("sum", "qp"):
        best = {}
        for name, exp in (("experiment1", wbc.scenarios.experiment1), ("experiment2", wbc.scenarios.experiment2)):
            walls = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                log = exp(mode, robot=robot, progress=False)
                walls.append(time.perf_counter() - t0)
            simulated = len(log.t) * float(log.t[1] - log.t[0])
            best[name] = {"simulated_s": simulated, "wall_s": min(walls), "rtf": simulated / min(walls)}
        out[mode] = best
    return out


def report(res: dict) -> str:
    lines = ["simulator real-time factor at 1 kHz (simulated / wall time, best of the repeats):"]
    for mode, exps in res.items():
        parts = [f"{name} {r['rtf']:.2f} ({r['simulated_s']:.0f} s in {r['wall_s']:.2f} s)" for name, r in exps.items()]
        lines.append(f"  {mode:<4} " + ", ".join(parts))
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
