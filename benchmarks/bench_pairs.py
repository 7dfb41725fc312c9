"""Pair evaluation alone (every pair, witness points, distances, normals, Jacobians): analytic
against coal on Justin at random configurations. Run: .venv/bin/python benchmarks/bench_pairs.py"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import wbc.robots  # noqa: E402
from common import interleaved, stats  # noqa: E402

from wbc.pairs import PairEvaluator  # noqa: E402


def run(n_configs: int = 500, rounds: int = 10) -> dict:
    robot = wbc.robots.load("justin")
    rng = np.random.default_rng(0)
    qs = [robot.random_configuration(rng) for _ in range(n_configs)] + [robot.neutral()]
    evs = {b: PairEvaluator(robot, b) for b in ("analytic", "coal")}
    samples = interleaved({b: (lambda q, ev=ev: ev.evaluate(q, copy=False)) for b, ev in evs.items()},
                          qs, rounds=rounds)
    P = len(robot.skeleton.pairs)
    out = {"pairs": P}
    for b, s in samples.items():
        st = stats(s)
        st["ns_per_pair"] = st["median_us"] * 1e3 / P
        out[b] = st
    out["ratio_coal_over_analytic"] = out["coal"]["median_us"] / out["analytic"]["median_us"]
    return out


def report(res: dict) -> str:
    lines = [f"pair evaluation on Justin ({res['pairs']} pairs, with Jacobians):"]
    for b in ("analytic", "coal"):
        r = res[b]
        lines.append(f"  {b:<9} median {r['median_us']:7.1f} us  p99 {r['p99_us']:7.1f} us  "
                     f"({r['ns_per_pair']:.0f} ns/pair, n={r['n']})")
    lines.append(f"  coal / analytic = {res['ratio_coal_over_analytic']:.1f}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
