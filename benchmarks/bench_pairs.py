"""Pair evaluation alone (every pair: witness points, distances, normals, Jacobians): analytic
against coal, on Justin at random configurations and on synthetic skeletons of 16, 32 and 64
segments, to show how the cost grows with the number of pairs.
Run: .venv/bin/python benchmarks/bench_pairs.py"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import interleaved, stats  # noqa: E402

import wbc  # noqa: E402
from wbc.collision.pairs import PairEvaluator  # noqa: E402


def synthetic_robot(n_segments: int) -> wbc.Robot:
    """Four chains of revolute joints (axes cycling x, y, z) from a common base, one capsule per
    body (0.2 m long, radius 0.03 m); pairs: all minus chain neighbours."""
    model = pin.Model()
    segments = []
    per_chain = n_segments // 4
    axes = [pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ]
    for c in range(4):
        parent = 0
        angle = c * np.pi / 2
        base = pin.SE3(pin.utils.rotate("z", angle), np.array([0.3 * np.cos(angle), 0.3 * np.sin(angle), 0.0]))
        for k in range(per_chain):
            placement = base if k == 0 else pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.2]))
            j = model.addJoint(parent, axes[(k + c) % 3](), placement, f"c{c}_j{k}")
            model.lowerPositionLimit[model.joints[j].idx_q] = -np.pi
            model.upperPositionLimit[model.joints[j].idx_q] = np.pi
            inertia = pin.Inertia.FromCylinder(0.5, 0.03, 0.2)
            model.appendBodyToJoint(j, inertia, pin.SE3.Identity())
            model.addFrame(pin.Frame(f"c{c}_l{k}", j, pin.SE3.Identity(), pin.FrameType.BODY))
            segments.append(wbc.Segment(f"s{c}_{k}", f"c{c}_l{k}", (0, 0, 0), (0, 0, 0.2), 0.03))
            parent = j
    model.lowerPositionLimit[:] = -np.pi
    model.upperPositionLimit[:] = np.pi
    model.effortLimit[:] = 10.0
    model.velocityLimit[:] = 2.0
    return wbc.Robot(model, segments, name=f"synthetic{n_segments}")


def measure(robot: wbc.Robot, n_configs: int = 200, rounds: int = 10) -> dict:
    rng = np.random.default_rng(0)
    qs = [robot.random_configuration(rng) for _ in range(n_configs)]
    evs = {b: PairEvaluator(robot, b) for b in ("analytic", "coal")}
    samples = interleaved({b: (lambda q, ev=ev: ev.evaluate(q, copy=False)) for b, ev in evs.items()},
                          qs, rounds=rounds)
    P = len(robot.skeleton.pairs)
    out = {"robot": robot.name, "segments": len(robot.skeleton.segments), "pairs": P}
    for b, s in samples.items():
        st = stats(s)
        st["ns_per_pair"] = st["median_us"] * 1e3 / P
        out[b] = st
    out["ratio_coal_over_analytic"] = out["coal"]["median_us"] / out["analytic"]["median_us"]
    return out


def run() -> list[dict]:
    robots = [wbc.robots.load("justin")] + [synthetic_robot(n) for n in (16, 32, 64)]
    return [measure(r, n_configs=500 if r.name == "justin" else 100) for r in robots]


def report(results: list[dict]) -> str:
    lines = ["pair evaluation with Jacobians (median per call, per pair):"]
    for r in results:
        a, c = r["analytic"], r["coal"]
        lines.append(f"  {r['robot']:<12} {r['segments']:>3} segments {r['pairs']:>5} pairs: analytic "
                     f"{a['median_us']:8.1f} us ({a['ns_per_pair']:6.0f} ns/pair), coal {c['median_us']:8.1f} us "
                     f"({c['ns_per_pair']:6.0f} ns/pair), coal/analytic {r['ratio_coal_over_analytic']:.1f}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
