"""Our tick in both modes next to placo's on the same states, in interleaved rounds (one process,
one machine, the machine's noise spread over all of them alike).

Controllers: ours in sum mode; ours in qp mode with ProxQP (the default) and with DAQP; placo's
DynamicsSolver on bench_placo's problem with torso_4 coupled (gear task, passive) and with
torso_4 an ordinary actuated joint (``coupled=False``, the faster placo). The states are every
tick of experiments 1 and 2 simulated in sum mode. For our qp mode the ticks where the QP is
actually solved (tau0 violates a row, the solver runs) are reported apart from those where the
summation torque meets every row. Run: .venv/bin/python benchmarks/bench_compare.py
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_tick  # noqa: E402
from common import interleaved, stats, ticker  # noqa: E402

import wbc  # noqa: E402
from wbc.sim.scenarios import justin_stack  # noqa: E402


def run(states=None, rounds: int = 10, subset: int = 2200) -> dict:
    """Interleaved samples of every controller on `subset` states (default: every 5th of both
    experiments), `rounds` rounds; stats per controller and the ratios to both placos."""
    import bench_placo

    robot = wbc.robots.load("justin")
    states = bench_tick.trajectory(robot, "sum") if states is None else states
    sub = states[:: max(1, len(states) // subset)]
    ours = {"sum": justin_stack(robot, "sum"), "qp_proxqp": justin_stack(robot, "qp"),
            "qp_daqp": justin_stack(robot, "qp")}
    ours["qp_daqp"].qp.solver = wbc.qp.solvers.make_solver("daqp")
    ours["qp_daqp"].qp.warm(ours["qp_daqp"].state)
    placos = {"placo": bench_placo.build(robot), "placo_free": bench_placo.build(robot, coupled=False)}
    inputs = [(q, v, t, placos["placo"][2](q, v), placos["placo_free"][2](q, v)) for q, v, t in sub]
    solved = []
    probe = ticker(ours["qp_proxqp"])
    for q, v, t in sub:  # which states make our QP solve (the same for both solvers: the same rows)
        probe((q, v, t))
        solved.append(ours["qp_proxqp"].diagnostics.qp.status != "unconstrained")
    solved = np.array(solved)
    fns = {name: ticker(ctrl) for name, ctrl in ours.items()}
    ticks = {k: bench_placo.make_tick(*p[:2]) for k, p in placos.items()}
    fns["placo"] = lambda x: ticks["placo"](x[3])
    fns["placo_free"] = lambda x: ticks["placo_free"](x[4])
    samples = interleaved(fns, inputs, rounds=rounds)
    mask = np.tile(solved, rounds)
    out: dict = {"states": len(sub), "rounds": rounds, "solved_share": float(solved.mean()), "controllers": {}}
    for name, s in samples.items():
        out["controllers"][name] = stats(s)
        if name.startswith("qp"):
            out["controllers"][name + "_solved"] = stats(s[mask])
            out["controllers"][name + "_unconstrained"] = stats(s[~mask])
    for r in out["controllers"].values():
        for peer in ("placo", "placo_free"):
            p = out["controllers"][peer]
            r[f"ratio_{peer}"] = {k: r[k] / p[k] for k in ("median_us", "p99_us", "p999_us")}
    return out


LABELS = {"sum": "wbc, sum mode", "qp_proxqp": "wbc, qp mode, ProxQP (default)",
          "qp_proxqp_solved": "  ticks where the QP is solved",
          "qp_proxqp_unconstrained": "  ticks where tau0 is feasible",
          "qp_daqp": "wbc, qp mode, DAQP", "qp_daqp_solved": "  ticks where the QP is solved",
          "qp_daqp_unconstrained": "  ticks where tau0 is feasible",
          "placo": "placo, torso_4 coupled (gear + passive)", "placo_free": "placo, torso_4 actuated (coupled=False)"}


def report(res: dict) -> str:
    lines = [f"interleaved, {res['rounds']} rounds over {res['states']} states (our QP solves on "
             f"{100 * res['solved_share']:.0f} % of them):"]
    for name, r in res["controllers"].items():
        f = r["ratio_placo_free"]
        lines.append(f"  {LABELS[name]:<42} median {r['median_us']:6.1f} us, p99 {r['p99_us']:6.1f} us, "
                     f"p99.9 {r['p999_us']:6.1f} us; / placo free: {f['median_us']:.2f}, p99 {f['p99_us']:.2f}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
