"""Our tick in both modes next to placo's on the same states, in interleaved rounds (one process,
one machine, the machine's noise spread over all of them alike).

Controllers: ours in sum mode; ours in qp mode with ProxQP (the default) and with DAQP; placo's
DynamicsSolver on bench_placo's problem with torso_4 coupled (gear task, passive) and with
torso_4 an ordinary actuated joint (``coupled=False``, the faster placo). The states are every
tick of experiments 1 and 2 simulated in sum mode. "moving": the same controllers with both TCP
targets set every tick, before the tick (a circle of 5 cm radius at 0.5 Hz around each neutral TCP
pose, the poses computed beforehand), as a user's trajectory would: our
``CartesianImpedance.set_target`` against placo's ``FrameTask.T_world_frame``. For our qp mode the ticks where the QP is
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
    import pinocchio as pin

    robot = wbc.robots.load("justin")
    states = bench_tick.trajectory(robot, "sum") if states is None else states
    sub = states[:: max(1, len(states) // subset)]
    ours = {"sum": justin_stack(robot, "sum"), "qp_proxqp": justin_stack(robot, "qp"),
            "qp_daqp": justin_stack(robot, "qp")}
    ours["qp_daqp"].qp.solver = wbc.qp.solvers.make_solver("daqp")
    ours["qp_daqp"].qp.warm(ours["qp_daqp"].state)
    ours["sum_moving"], ours["qp_moving"] = justin_stack(robot, "sum"), justin_stack(robot, "qp")
    placos = {"placo": bench_placo.build(robot), "placo_free": bench_placo.build(robot, coupled=False),
              "placo_moving": bench_placo.build(robot, coupled=False)}
    home = {arm: ours["sum"].tasks[1 + k].target_at(0.0) for k, arm in enumerate(robot.arms)}

    def targets(t: float) -> list[pin.SE3]:
        c, s = 0.05 * np.cos(np.pi * t), 0.05 * np.sin(np.pi * t)
        return [pin.SE3(R, p + np.array([0.0, c - 0.05, s])) for R, p in home.values()]

    inputs = [(q, v, t, placos["placo"][2](q, v), placos["placo_free"][2](q, v), targets(t),
               [M.homogeneous.copy() for M in targets(t)]) for q, v, t in sub]
    solved = []
    probe = ticker(ours["qp_proxqp"])
    for q, v, t in sub:  # which states make our QP solve (the same for both solvers: the same rows)
        probe((q, v, t))
        solved.append(ours["qp_proxqp"].diagnostics.qp.status != "unconstrained")
    solved = np.array(solved)
    fns_probe = moving(ours["qp_moving"], ours["qp_moving"].tasks[1:1 + len(robot.arms)])
    solved_moving = []
    for x in inputs:
        fns_probe(x)
        solved_moving.append(ours["qp_moving"].diagnostics.qp.status != "unconstrained")
    solved_moving = np.array(solved_moving)
    fns = {name: ticker(ctrl) for name, ctrl in ours.items() if not name.endswith("moving")}
    ticks = {k: bench_placo.make_tick(*p[:2]) for k, p in placos.items()}
    fns["placo"] = lambda x: ticks["placo"](x[3])
    fns["placo_free"] = lambda x: ticks["placo_free"](x[4])
    for name in ("sum_moving", "qp_moving"):
        fns[name] = moving(ours[name], ours[name].tasks[1:1 + len(robot.arms)])
    frame_tasks = list(placos["placo_moving"][3].values())

    def placo_moving(x, tick=ticks["placo_moving"]):
        for task, T in zip(frame_tasks, x[6], strict=True):
            task.T_world_frame = T
        return tick(x[4])

    fns["placo_moving"] = placo_moving
    for ctrl in ours.values():
        ctrl.qp.path.answered.clear()
    samples = interleaved(fns, inputs, rounds=rounds)
    masks = {False: np.tile(solved, rounds), True: np.tile(solved_moving, rounds)}
    out: dict = {"states": len(sub), "rounds": rounds, "solved_share": float(solved.mean()),
                 "solved_share_moving": float(solved_moving.mean()), "controllers": {},
                 "answered": {name: dict(ours[name].qp.path.answered) for name in ("qp_proxqp", "qp_daqp",
                                                                                   "qp_moving")}}
    for name, s in samples.items():
        out["controllers"][name] = stats(s)
        if name.startswith("qp"):
            mask = masks[name.endswith("moving")]
            out["controllers"][name + "_solved"] = stats(s[mask])
            out["controllers"][name + "_unconstrained"] = stats(s[~mask])
    for r in out["controllers"].values():
        for peer in ("placo", "placo_free", "placo_moving"):
            p = out["controllers"][peer]
            r[f"ratio_{peer}"] = {k: r[k] / p[k] for k in ("median_us", "p99_us", "p999_us")}
    return out


def moving(ctrl, tcps):
    """A ticker that sets the TCP targets x[5] (pin.SE3 per arm) before each tick."""
    tick = ticker(ctrl)

    def fn(x):
        for task, M in zip(tcps, x[5], strict=True):
            task.set_target(M)
        return tick(x)

    return fn


LABELS = {"sum": "wbc, sum mode", "qp_proxqp": "wbc, qp mode, ProxQP (default)",
          "qp_proxqp_solved": "  ticks where the QP is solved",
          "qp_proxqp_unconstrained": "  ticks where tau0 is feasible",
          "qp_daqp": "wbc, qp mode, DAQP", "qp_daqp_solved": "  ticks where the QP is solved",
          "qp_daqp_unconstrained": "  ticks where tau0 is feasible",
          "placo": "placo, torso_4 coupled (gear + passive)", "placo_free": "placo, torso_4 actuated (coupled=False)",
          "sum_moving": "wbc, sum mode, moving targets", "qp_moving": "wbc, qp mode, moving targets",
          "qp_moving_solved": "  ticks where the QP is solved",
          "qp_moving_unconstrained": "  ticks where tau0 is feasible",
          "placo_moving": "placo, torso_4 actuated, moving targets"}


def report(res: dict) -> str:
    lines = [f"interleaved, {res['rounds']} rounds over {res['states']} states (our QP solves on "
             f"{100 * res['solved_share']:.0f} % of them):"]
    for name, r in res["controllers"].items():
        f = r["ratio_placo_moving" if "moving" in name else "ratio_placo_free"]
        lines.append(f"  {LABELS[name]:<42} median {r['median_us']:6.1f} us, p99 {r['p99_us']:6.1f} us, "
                     f"p99.9 {r['p999_us']:6.1f} us; / placo free{' moving' if 'moving' in name else ''}: "
                     f"{f['median_us']:.2f}, p99 {f['p99_us']:.2f}")
    lines.append(f"  who answered our QPs: {res['answered']}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
