"""TSID's side of benchmarks/bench_tsid.py: a process that builds TSID's
``InverseDynamicsFormulationAccForce`` for the problem it is sent and serves control ticks over its
stdin and stdout. It runs with the python of TSID's own virtual environment
(``bench_tsid.ensure_venv``) and imports only the standard library, numpy, and (in :func:`build`)
pinocchio and tsid; bench_tsid and the tests import the framing from here.

Protocol (little-endian):

- setup: the parent writes one message (an unsigned 64-bit byte count, then that many bytes of
  UTF-8 JSON: the problem, ``bench_tsid.problem``); the worker answers one message, {"nq", "nv",
  "joints", "n_var", "n_eq", "n_in", "versions"} or {"error": why} (and then exits).
- tick: the parent writes 1 + nq + nv float64, t (s), q (rad), v (rad/s); the worker answers
  nv + 2 float64: tau (N m), the tick's own time (s: perf_counter around computeProblemData, the
  solve and getActuatorForces, so the pipe is not in it) and the solver's status (0: solved).
- end: the parent closes the worker's stdin; the worker exits.

The protocol's stdout is a duplicate of file descriptor 1 taken before anything else runs; fd 1
itself is pointed at stderr, so that whatever TSID's C++ code prints cannot corrupt the replies.
Run: build/tsid-venv/bin/python -I benchmarks/tsid_worker.py (bench_tsid.Worker does).
"""

from __future__ import annotations

import json
import os
import struct
import sys
import time
from collections.abc import Callable
from importlib.metadata import version
from typing import BinaryIO

import numpy as np

HEADER = struct.Struct("<Q")  #: a message's byte count
#: tick(t, q, v, out): writes tau (nv,), the tick's seconds and the solver's status into out (nv + 2,)
Tick = Callable[[float, np.ndarray, np.ndarray, np.ndarray], None]


def write_message(stream: BinaryIO, obj: dict) -> None:
    """One message: obj as JSON after its byte count; flushed."""
    data = json.dumps(obj).encode()
    stream.write(HEADER.pack(len(data)) + data)
    stream.flush()


def read_exact(stream: BinaryIO, buf: bytearray | memoryview) -> bool:
    """Fill buf from stream; False at the end of the stream before its first byte, EOFError if
    the stream ends inside it."""
    view, got = memoryview(buf), 0
    while got < len(view):
        n = stream.readinto(view[got:])
        if not n:
            if got == 0:
                return False
            raise EOFError(f"the stream ended after {got} of {len(view)} bytes")
        got += n
    return True


def read_message(stream: BinaryIO) -> dict | None:
    """One message (see :func:`write_message`), or None at the end of the stream."""
    head = bytearray(HEADER.size)
    if not read_exact(stream, head):
        return None
    data = bytearray(HEADER.unpack(head)[0])
    if not read_exact(stream, data):
        raise EOFError("the stream ended after a message's byte count")
    return json.loads(data)


def serve(setup: Callable[[dict], tuple[dict, Tick]], stdin: BinaryIO, stdout: BinaryIO) -> None:
    """The worker's loop: read the problem, answer setup(problem)'s info (it must hold "nq" and
    "nv") or {"error": ...}, then answer ticks until stdin ends (see the module docstring)."""
    problem = read_message(stdin)
    if problem is None:
        return
    try:
        info, tick = setup(problem)
    except Exception as exc:  # the parent reports why the worker could not start
        write_message(stdout, {"error": f"{type(exc).__name__}: {exc}"})
        return
    write_message(stdout, info)
    nq, nv = info["nq"], info["nv"]
    buf = bytearray(8 * (1 + nq + nv))
    x = np.frombuffer(buf)
    q, v = x[1:1 + nq], x[1 + nq:]
    out = np.zeros(nv + 2)
    while read_exact(stdin, buf):
        tick(float(x[0]), q, v, out)
        stdout.write(out.data)
        stdout.flush()


def build(problem: dict) -> tuple[dict, Tick]:
    """TSID's formulation, tasks and solver for the problem (``bench_tsid.problem``): the URDF as a
    fixed-base RobotWrapper, a TaskSE3Equality per frame (world-aligned errors, its kp, kd and
    weight, priority 1), a TaskJointPosture (its kp, kd and weight, priority 1),
    TaskActuationBounds |tau| <= problem["torque_limit"] (priority 0) and TaskJointPosVelAccBounds
    with the position and speed limits over problem["dt"] (priority 0; viability and acceleration
    bounds off), solved by SolverHQuadProgFast (eiquadprog)."""
    import pinocchio as pin
    import tsid.tsid_pywrap as tsid  # the wheel's tsid/tsid/__init__.py imports .tsid_pywrap from the wrong folder

    robot = tsid.RobotWrapper(problem["urdf"], [], False)
    model = robot.model()
    joints = [model.names[j] for j in range(1, model.njoints)]
    if joints != problem["joints"]:
        raise ValueError(f"TSID's model has the joints {joints}, the problem {problem['joints']}")
    formulation = tsid.InverseDynamicsFormulationAccForce("tsid", robot, False)
    keep = []  # the tasks and trajectories, which the formulation references but does not own
    for f in problem["frames"]:
        task = tsid.TaskSE3Equality(f["frame"], robot, f["frame"])
        task.useLocalFrame(False)
        task.setKp(np.array(f["kp"]))
        task.setKd(np.array(f["kd"]))
        traj = tsid.TrajectorySE3Constant(f["frame"], pin.SE3(np.array(f["target"])))
        task.setReference(traj.computeNext())
        formulation.addMotionTask(task, f["weight"], 1, 0.0)
        keep += [task, traj]
    p = problem["posture"]
    posture = tsid.TaskJointPosture("posture", robot)
    posture.setKp(np.array(p["kp"]))
    posture.setKd(np.array(p["kd"]))
    traj = tsid.TrajectoryEuclidianConstant("posture", np.array(p["q_ref"]))
    posture.setReference(traj.computeNext())
    formulation.addMotionTask(posture, p["weight"], 1, 0.0)
    actuation = tsid.TaskActuationBounds("torque_limits", robot)
    limit = np.array(problem["torque_limit"])
    actuation.setBounds(-limit, limit)
    formulation.addActuationTask(actuation, 1.0, 0, 0.0)
    bounds = tsid.TaskJointPosVelAccBounds("joint_limits", robot, problem["dt"], False)
    bounds.setPositionBounds(np.array(problem["lower"]), np.array(problem["upper"]))
    bounds.setVelocityBounds(np.array(problem["speed_limit"]))
    bounds.setImposeBounds(True, True, False, False)
    formulation.addMotionTask(bounds, 1.0, 0, 0.0)
    keep += [traj, posture, actuation, bounds]
    solver = tsid.SolverHQuadProgFast("eiquadprog-fast")
    solver.resize(formulation.nVar, formulation.nEq, formulation.nIn)
    nv = model.nv
    clock, compute, solve, forces = time.perf_counter, formulation.computeProblemData, solver.solve, \
        formulation.getActuatorForces

    def tick(t: float, q: np.ndarray, v: np.ndarray, out: np.ndarray, _keep: list = keep) -> None:
        t0 = clock()
        sol = solve(compute(t, q, v))
        tau = forces(sol)
        t1 = clock()
        out[:nv] = tau
        out[nv] = t1 - t0
        out[nv + 1] = sol.status

    info = {"nq": model.nq, "nv": nv, "joints": joints, "n_var": formulation.nVar, "n_eq": formulation.nEq,
            "n_in": formulation.nIn, "versions": {d: version(d) for d in ("tsid", "pin", "eiquadprog")}}
    return info, tick


def main(setup: Callable[[dict], tuple[dict, Tick]] = build) -> None:
    """Serve setup's problem (TSID's) on stdin and on a duplicate of stdout, with file descriptor
    1 and sys.stdout pointed at stderr (see the module docstring)."""
    replies = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    serve(setup, sys.stdin.buffer, replies)


if __name__ == "__main__":
    main()
