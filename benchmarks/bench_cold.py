"""Cold start: building the first sum-mode and the first qp-mode controller on Justin in a fresh
process with an empty numba cache (NUMBA_CACHE_DIR set to a new folder), as on a fresh clone;
and again with the cache that run left, as later runs see it; and a qp controller alone in a
fresh process and cache. Each build includes the first tick
(and for qp mode one tick that needs the solver). Run: .venv/bin/python benchmarks/bench_cold.py"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

import numpy as np

CHILD = r"""
import json, time
t0 = time.perf_counter()
import numpy as np
import wbc
from wbc.sim.scenarios import justin_stack
t1 = time.perf_counter()
robot = wbc.robots.load("justin")
t2 = time.perf_counter()
ctrl = justin_stack(robot, "sum")
ctrl.compute(robot.neutral(), np.zeros(robot.nv))
t3 = time.perf_counter()
qp = justin_stack(robot, "qp")
qp.compute(robot.neutral(), np.zeros(robot.nv))
q = robot.neutral()
q[robot.joint_index("left_arm_1")] += 0.45
q[robot.joint_index("right_arm_1")] -= 0.45
qp.compute(q, np.zeros(robot.nv))
qp.qp.solve(qp.state, 3.0 * qp.diagnostics.tau, None)
t4 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "load_s": t2 - t1, "sum_s": t3 - t2, "qp_s": t4 - t3}))
"""


QP_ONLY = r"""
import json, time
t0 = time.perf_counter()
import numpy as np
import wbc
from wbc.sim.scenarios import justin_stack
robot = wbc.robots.load("justin")
t1 = time.perf_counter()
qp = justin_stack(robot, "qp")
qp.compute(robot.neutral(), np.zeros(robot.nv))
qp.qp.solve(qp.state, 3.0 * qp.diagnostics.tau, None)
print(json.dumps({"qp_only_s": time.perf_counter() - t1}))
"""


def once(cache: str, child: str = CHILD) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", child], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run(repeat: int = 3) -> dict:
    """Per fresh cache: the sum then the qp controller in one process, the same again on the cache
    it left, and in another fresh cache a process that builds only a qp controller."""
    cold, warm = [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as cache:
            cold.append(once(cache))
            warm.append(once(cache))
        with tempfile.TemporaryDirectory() as cache:
            cold[-1] |= once(cache, QP_ONLY)
    res = {}
    for name, runs in (("cold", cold), ("warm", warm)):
        res[name] = {k: {"median": float(np.median([r[k] for r in runs])), "max": float(max(r[k] for r in runs))}
                     for k in runs[0]}
    res["repeat"] = repeat
    return res


def report(res: dict) -> str:
    c, w = res["cold"], res["warm"]
    return (f"cold start over {res['repeat']} fresh caches (median / max): first sum controller "
            f"{c['sum_s']['median']:.2f} / {c['sum_s']['max']:.2f} s, first qp controller {c['qp_s']['median']:.2f} / "
            f"{c['qp_s']['max']:.2f} s, a qp controller alone {c['qp_only_s']['median']:.2f} / "
            f"{c['qp_only_s']['max']:.2f} s, import {c['import_s']['median']:.2f} s; with numba's cache: "
            f"{w['sum_s']['median']:.2f} s and {w['qp_s']['median']:.2f} s")


if __name__ == "__main__":
    print(report(run()))
