"""Fill numba's cache with the library's kernels ahead of the first control tick (``wbc warmup``;
``make .venv`` runs it after the install). Runs every path of a tick once on Justin: both torque
modes, the torque QP where its rows bind (the active-set guesses, ProxQP and DAQP) and with
priority levels, an external capsule, the simulator, and the velocity mode's two controllers."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import wbc
from wbc.compiled import stats
from wbc.kinematic import scenarios as kinematic_scenarios
from wbc.sim.scenarios import experiment1, human_reach, justin_stack, master_slave

__all__ = ["Warmup", "warmup"]


@dataclass(frozen=True)
class Warmup:
    """What :func:`warmup` did: kernel signatures compiled and loaded from the cache, seconds."""

    compiled: int
    loaded: int
    seconds: float


def warmup(out=None) -> Warmup:
    """Run every path of a tick once (module docstring) and report on ``out`` (default stdout)."""
    out = sys.stdout if out is None else out
    start = time.perf_counter()
    robot = wbc.robots.load("justin")
    for mode in ("sum", "qp"):
        experiment1(mode, duration=0.2, robot=robot, progress=False)
    log = experiment1("sum", duration=1.5, robot=robot, progress=False)
    ctrl = justin_stack(robot, "qp")  # the sum mode's states: the QP's rows bind on most of them
    for q, v, t in zip(log.q[::25], log.v[::25], log.t[::25], strict=True):
        ctrl.compute(q, v, t)
    for solver in (ctrl.qp.chain.solver, ctrl.qp.chain.rescue):
        solver.solve("warmup", *ctrl.qp.problem)
    master_slave(mode="qp", duration=0.2, robot=robot, progress=False)
    human_reach("qp", duration=0.2, progress=False)  # its own robot: it adds a capsule to it
    for mode in ("sum", "qp"):
        kin = kinematic_scenarios.stack(robot, mode)
        q = robot.neutral()
        for _ in range(3):
            q = kin.step(q)
    compiled, loaded = stats()
    took = Warmup(compiled, loaded, time.perf_counter() - start)
    print(f"wbc warmup: {compiled} kernel signatures compiled, {loaded} loaded from numba's cache, "
          f"{took.seconds:.1f} s", file=out)
    return took

