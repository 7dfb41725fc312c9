"""Where the tick spends its time: the controller's steps timed one by one with perf_counter in
the loop along the experiment trajectories (medians; their sum is close to the whole tick's
median). Run: .venv/bin/python benchmarks/profile_tick.py [sum|qp]"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_tick  # noqa: E402

import wbc  # noqa: E402
from wbc.control.controller import _sum_rows  # noqa: E402
from wbc.control.diagnostics import Diagnostics  # noqa: E402
from wbc.control.saturation import saturate  # noqa: E402
from wbc.sim.scenarios import justin_stack  # noqa: E402


def run(states=None, mode: str = "sum") -> dict:
    robot = wbc.robots.load("justin")
    states = bench_tick.trajectory(robot, mode) if states is None else states
    ctrl = justin_stack(robot, mode)
    st, qp = ctrl.state, ctrl.qp
    clock = time.perf_counter
    acc: dict[str, list[float]] = {}
    bad = np.zeros(len(ctrl.tasks), dtype=np.bool_)

    def rec(name, dt):
        acc.setdefault(name, []).append(dt)

    for q, v, t in states:
        t0 = clock()
        st.update(q, v, t)
        rec("State.update (checks, crba, gravity, pairs, M, L, frames)", clock() - t0)
        rows = np.empty((len(ctrl.tasks), robot.nv))
        U = np.empty(len(ctrl.tasks))
        for k, task in enumerate(ctrl.tasks):
            a = clock()
            U[k] = task.compute(st, rows[k])
            rec(f"task {task.name}", clock() - a)
        a = clock()
        tau = np.empty(robot.nv)
        _sum_rows(rows, U, tau, bad)
        rec("sum of the rows", clock() - a)
        a = clock()
        tau_sat = np.empty(robot.nv)
        saturate(tau, rows, ctrl._protected, ctrl._torque_limit, tau_sat)
        rec("saturation (safety first)", clock() - a)
        info = None
        if mode == "qp":
            a = clock()
            _ = st.nle
            b = clock()
            feasible = qp.assemble(st, tau)
            c = clock()
            rec("QP: nonlinear effects (pinocchio)", b - a)
            rec("QP: rows and the check of tau0", c - b)
            if not feasible:
                tau, info = qp.solve(st, tau, None, (), tau_sat)
                rec("QP: form and solve (solved ticks only, share of all)", (clock() - c) * 1.0)
            else:
                rec("QP: form and solve (solved ticks only, share of all)", 0.0)
        a = clock()
        Diagnostics(t=t, mode=mode, tau=tau, torques=rows, task_names=ctrl.task_names, potentials=U,
                    active_mask=ctrl.tasks[-1].active.copy(), min_clearance=st.pairs.clearance[0], min_pair=("", ""),
                    T=st.T, avoidance=[4], pair_names=[], fallback=None, qp=info, blend=1.0)
        rec("diagnostics record", clock() - a)
        rec("total", clock() - t0)
    return {"mode": mode} | {k: float(np.mean(x) * 1e6) if "solved ticks" in k else float(np.median(x) * 1e6)
                             for k, x in acc.items()}


def report(res: dict) -> str:
    total = res["total"]
    lines = [f"{res.get('mode', 'sum')}-mode tick taken apart (median us, share of the total median; the solve "
             "row is the mean over all ticks):"]
    for k, x in res.items():
        if k != "mode":
            lines.append(f"  {k:<58} {x:6.1f} us  {100 * x / total:5.1f} %")
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run(mode=sys.argv[1] if len(sys.argv) > 1 else "sum")))
