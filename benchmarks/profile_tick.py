"""Where the sum-mode tick spends its time: the tick taken apart into its calls, each timed with
perf_counter in the loop along the experiment trajectories (medians; their sum is close to the
whole tick's median). Run: .venv/bin/python benchmarks/profile_tick.py [sum|qp] [--unfused]"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_tick  # noqa: E402

import wbc  # noqa: E402
from wbc.control.controller import _sum_rows  # noqa: E402
from wbc.sim.scenarios import justin_stack  # noqa: E402


def run(states=None, mode: str = "sum", fused: bool = True) -> dict:
    robot = wbc.robots.load("justin")
    states = bench_tick.trajectory(robot, mode) if states is None else states
    ctrl = justin_stack(robot, mode)
    if not fused:
        ctrl = wbc.Controller(robot, ctrl.tasks, mode=mode, fused=False)
    st = ctrl.state
    clock = time.perf_counter
    acc: dict[str, list[float]] = {}

    def rec(name, dt):
        acc.setdefault(name, []).append(dt)

    ft = ctrl._fused
    for q, v, t in states:
        t0 = clock()
        rows = np.empty((len(ctrl.tasks), robot.nv))
        U = np.empty(len(ctrl.tasks))
        if ft is None:
            st.update(q, v, t)
            rec("State.update (input checks, kinematics, pairs, M, g, L, frames)", clock() - t0)
            python_rows = range(len(ctrl.tasks))
        else:
            ft.update(st, q, v, t, rows, U)
            rec("fused tick (State.update and the library's tasks, one compiled call)", clock() - t0)
            python_rows = ft.python_rows
        for k in python_rows:
            task = ctrl.tasks[k]
            a = clock()
            U[k] = task.compute(st, rows[k])
            rec(f"task {task.name}", clock() - a)
        a = clock()
        tau = np.empty(robot.nv)
        _sum_rows(rows, U, tau)
        b = clock()
        if mode == "qp":
            ctrl.qp.solve(st, tau)
        c = clock()
        ctrl._diagnostics(t, tau, rows, U, None)
        d = clock()
        rec("sum of the rows", b - a)
        if mode == "qp":
            rec("QP (assemble, solve)", c - b)
        rec("diagnostics record", d - c)
        rec("total", d - t0)
    return {"mode": mode, "fused": fused} | {k: float(np.median(x) * 1e6) for k, x in acc.items()}


def report(res: dict) -> str:
    total = res["total"]
    how = "fused" if res.get("fused", True) else "every task through its compute()"
    lines = [f"{res.get('mode', 'sum')}-mode tick ({how}) taken apart (median us, share of the total):"]
    for k, x in res.items():
        if k in ("mode", "fused"):
            continue
        lines.append(f"  {k:<52} {x:6.1f} us  {100 * x / total:5.1f} %")
    return "\n".join(lines)


if __name__ == "__main__":
    mode = sys.argv[1] if len(sys.argv) > 1 else "sum"
    print(report(run(mode=mode, fused="--unfused" not in sys.argv)))
