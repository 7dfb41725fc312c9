"""The control tick, ctrl.compute(q, v, t), on Justin with gravity, two TCP impedances, posture and
skeleton avoidance, replayed along the trajectories of the paper's two experiments (real
configurations with active pairs). Run: .venv/bin/python benchmarks/bench_tick.py [sum|qp]"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import sample, stats, ticker  # noqa: E402

import wbc  # noqa: E402
from wbc.sim.scenarios import justin_stack  # noqa: E402


def trajectory(robot: wbc.Robot, mode: str) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(q, v, t) of every tick of both experiments, simulated in `mode`."""
    out = []
    for run in (wbc.scenarios.experiment1, wbc.scenarios.experiment2):
        log = run(mode, robot=robot, progress=False)
        out += [(q.copy(), v.copy(), t) for q, v, t in zip(log.q, log.v, log.t, strict=True)]
    return out


def run(mode: str = "sum", min_ticks: int = 20000, states=None) -> dict:
    """ctrl.compute timed along `states` (default: both experiments simulated in `mode`)."""
    robot = wbc.robots.load("justin")
    states = trajectory(robot, mode) if states is None else states
    ctrl = justin_stack(robot, mode)
    repeat = max(1, -(-min_ticks // len(states)))
    tick = ticker(ctrl)
    s = sample(tick, states, repeat=repeat)
    active = []
    tick = ticker(ctrl)
    for x in states[::50]:
        tick(x)
        active.append(len(ctrl.diagnostics.active))
    return {"mode": mode, **stats(s), "mean_active_pairs": float(np.mean(active)),
            "max_active_pairs": int(max(active))}


def report(res: dict) -> str:
    return (f"ctrl.compute ({res['mode']} mode) along experiments 1+2: median {res['median_us']:.1f} us, "
            f"p99 {res['p99_us']:.1f} us, p99.9 {res['p999_us']:.1f} us over {res['n']} ticks "
            f"(active pairs: mean {res['mean_active_pairs']:.1f}, max {res['max_active_pairs']})")


if __name__ == "__main__":
    print(report(run(sys.argv[1] if len(sys.argv) > 1 else "sum")))
