"""Our qp mode without collision rows against TSID (LAAS's C++ task-space inverse dynamics,
PyPI ``tsid``) on Justin's collision-free problem, tick by tick in one run.

TSID pins other pinocchio versions than ours, so it lives in a virtual environment of its own,
``build/tsid-venv`` (:func:`ensure_venv` builds it from PyPI when missing), and runs in a worker
process (benchmarks/tsid_worker.py) that serves ticks over pipes: the parent sends (t, q, v) as
float64 bytes, the worker answers the torque and the time it measured itself around
``computeProblemData``, the solve and ``getActuatorForces``, so the pipe is not timed. Our tick
and the worker's alternate in rounds on the same states (common.interleaved). The states are the
Justin experiments' trajectory (bench_tick.trajectory, sum mode), every ``len // subset``-th.
Run: .venv/bin/python benchmarks/bench_tsid.py

How the two problems correspond
-------------------------------
- Robot: the same URDF (robots/justin/justin.urdf), 18 revolute joints, fixed base, loaded by
  pinocchio on both sides (ours 3.8, TSID's 3.4: the same model and gravity). torso_4 is an
  ordinary actuated joint on both, as bench_placo's ``coupled=False``: ours is :func:`free_robot`,
  Justin's model without the coupling q4 = -(q2 + q3) and without skeleton pairs. The coupled
  trajectory's states are mapped to the 18 joints by ``robot.full`` (they keep the coupling).
- Tasks. Ours (:func:`controller`): ``justin_stack(robot, "qp")`` without its SkeletonAvoidance,
  summed into tau0: gravity compensation g(q), both TCP impedances (400 N/m, 4 N m/rad, damping
  ratio 0.7, holding the TCPs' neutral poses), the joint posture (5 N m/rad towards the neutral
  posture, critically damped with M_ii) and JointLimitAvoidance (a repulsion within 0.2 rad of a
  position limit, zero elsewhere). TSID: a TaskSE3Equality per TCP (the same frames and targets,
  world-aligned errors) and a TaskJointPosture (the same reference), all at priority 1 (costs)
  with weight WEIGHT = 1 (ours sums the torques unweighted); gravity and Coriolis are in its
  inverse dynamics; nothing in it corresponds to JointLimitAvoidance.
- Gains. TSID's tasks are acceleration tasks (a_des = kp e + kd de, 1/s^2 and 1/s), ours
  impedances (N/m and N m/rad), so :func:`problem` converts them with inertias at the neutral
  posture: per TCP axis kp = K / Lambda_ii, Lambda = (J M^-1 J^T)^-1 the TCP's operational-space
  inertia (world axes, kg and kg m^2), the natural frequency of our spring on it; for the
  posture kp = K / m, m = trace(M) / nv the mean joint inertia; kd = 2 zeta sqrt(kp) with our
  damping ratios (0.7 and critical), capped at our loop's damping rate. (Per-joint M_ii would give
  the wrist roll joints kp = 13,000 1/s^2, whose accelerations TSID's unweighted acceleration cost
  trades against the TCP tasks': TSID then saturated torso_2 on 62 % of the states.) Away from the
  neutral posture ours follows the inertia, TSID's gains stay.
- Formulation. TSID's InverseDynamicsFormulationAccForce solves for the accelerations qdd (18
  variables; tau = M qdd + h follows) minimising sum_k w_k ||J_k qdd + Jdot_k v - a_des,k||^2
  under hard rows, every tick, with SolverHQuadProgFast (eiquadprog). Ours is a torque QP: the
  torque nearest to tau0 in the metric M^-1 (18 torques, and the slacks of the joint rows and of
  the pair barriers, which have no rows), and skips the solver when tau0 meets every row and bound
  ("unconstrained"). So the torques differ; :func:`run` reports their difference.
- Limits. The URDF's effort limits are hard on both (ours: box bounds on tau; TSID:
  TaskActuationBounds, priority 0). Joint position and speed limits: ours, two acceleration rows
  per joint (the barrier kq2 (hi - q) - kq1 v within 0.3 rad of a limit, (vmax - v) / T_v near
  the speed limit; inactive elsewhere; relaxed by a slack); TSID's TaskJointPosVelAccBounds
  (priority 0, hard) with the same position and speed limits over dt = our period (1 ms): the
  accelerations that keep both after one step; its viability and acceleration bounds are off
  (the model has no acceleration limits).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import bench_tick  # noqa: E402
from common import interleaved, stats, ticker  # noqa: E402
from tsid_worker import read_exact, read_message, write_message  # noqa: E402
from wbc.tasks import CartesianImpedance, JointPosture  # noqa: E402

import wbc  # noqa: E402
from wbc.sim.scenarios import justin_stack  # noqa: E402
from wbc.state import State  # noqa: E402

VENV = HERE.parent / "build" / "tsid-venv"  #: TSID's virtual environment (build/ is not versioned)
#: what the venv gets from PyPI: the versions that ran (pip takes tsid 1.7.1 for pin 3.4.0; the caps keep the
#: urdfdom and tinyxml2 that pin 3.4.0's libraries link, liburdfdom_model.so.4.0: pip would take 6.0 and 11.0)
REQUIREMENTS = ("tsid==1.7.1", "pin==3.4.0", "cmeel-urdfdom<5", "cmeel-tinyxml2<11")
MARKER = ".wbc-requirements"  #: written into the venv once its TSID imports: the requirements it holds
WORKER = HERE / "tsid_worker.py"
WEIGHT = 1.0  #: the weight of each of TSID's tasks (ours sums the tasks' torques unweighted)
TARGET = 1.5  #: the issue's target: our median at most this times TSID's


class TsidUnavailable(RuntimeError):
    """TSID's virtual environment could not be built or does not import TSID."""


def ensure_venv(venv: Path = VENV, python3: str = "python3") -> Path:
    """The python of TSID's virtual environment at venv, built when missing: ``python3 -m venv``,
    then pip from PyPI with REQUIREMENTS, then a check that TSID imports with the worker's
    environment. Idempotent: a venv whose MARKER lists REQUIREMENTS is returned as it is (a venv
    whose install failed has none, and the install is run again). Raises TsidUnavailable naming
    the command that failed and the end of its output."""
    python = venv / "bin" / "python"
    marker = venv / MARKER
    want = "\n".join(REQUIREMENTS)
    if python.is_file() and marker.is_file() and marker.read_text() == want:
        return python
    base = shutil.which(python3)
    if base is None:
        raise TsidUnavailable(f"no {python3!r} on PATH to build TSID's virtual environment at {venv}")
    venv.parent.mkdir(parents=True, exist_ok=True)
    _step([base, "-m", "venv", str(venv)], venv)
    _step([str(python), "-m", "pip", "install", "--quiet", *REQUIREMENTS], venv)
    _step([str(python), "-I", "-c", "import tsid.tsid_pywrap, pinocchio"], venv, worker_env(venv))
    marker.write_text(want)
    return python


def _step(cmd: list[str], venv: Path, env: dict[str, str] | None = None) -> None:
    """Run one step of :func:`ensure_venv`; TsidUnavailable if it fails (up to 30 min)."""
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, env=env)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise TsidUnavailable(f"building TSID's venv at {venv}: {' '.join(cmd)} failed: {exc}") from None
    if out.returncode != 0:
        tail = (out.stderr or out.stdout).strip().splitlines()[-12:]
        raise TsidUnavailable(f"building TSID's venv at {venv}: {' '.join(cmd)} exited {out.returncode}:\n"
                              + "\n".join(tail))


def worker_env(venv: Path = VENV) -> dict[str, str]:
    """The environment of TSID's python: this one with TSID's lib folder (its cmeel.prefix/lib) first
    on LD_LIBRARY_PATH, so that no library folder a caller put there shadows TSID's pinocchio 3.4
    (LD_LIBRARY_PATH is searched before the wheels' RUNPATH)."""
    libs = sorted(venv.glob("lib/python3*/site-packages/cmeel.prefix/lib"))
    env = dict(os.environ)
    if libs:
        env["LD_LIBRARY_PATH"] = os.pathsep.join([str(libs[0])] + ([env["LD_LIBRARY_PATH"]]
                                                                   if env.get("LD_LIBRARY_PATH") else []))
    return env


def free_robot(robot: wbc.Robot) -> wbc.Robot:
    """robot's model as a Robot without its coupling (every joint actuated, torso_4 too) and without
    skeleton pairs (the segments kept): the collision-free problem's robot. Its neutral posture
    is robot's (``robot.full(robot.neutral())``)."""
    names = list(robot.model.names)[1:]
    arms = {n: {"joints": [robot.v_names[i] for i in a.joints], "tcp": a.tcp} for n, a in robot.arms.items()}
    return wbc.Robot(robot.model, robot.skeleton.segments, pairs=[], arms=arms,
                     neutral=dict(zip(names, robot.full(robot.neutral()), strict=True)),
                     name=f"{robot.name}_free", source=robot.source)


def controller(robot: wbc.Robot) -> wbc.Controller:
    """``justin_stack(robot, "qp")``'s tasks without the skeleton avoidance, in a qp-mode controller
    (robot from :func:`free_robot`: no pair, so no barrier row and no pair Jacobian)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "SkeletonAvoidance: robot .* has no skeleton pair")
        stack = justin_stack(robot, "qp")
    return wbc.Controller(robot, [t for t in stack.tasks if t.pair_d_start is None], mode="qp")


def problem(ctrl: wbc.Controller) -> dict:
    """The description of ctrl's problem that the worker builds TSID's from (JSON types): the URDF,
    the joints, per TCP task its frame, target (4 x 4 homogeneous, world, m), stiffness (6: N/m
    then N m/rad), damping ratio, the diagonal of its operational-space inertia at the neutral
    posture (6: kg, kg m^2) and TSID's kp (1/s^2) and kd (1/s) per axis; the posture's reference,
    stiffness (N m/rad), mean joint inertia (kg m^2), kp and kd; every task's weight (WEIGHT); the
    torque limits (N m), the position limits (rad), the speed limits (rad/s) and dt (s, the
    controller's period). The gains are converted as the module docstring says."""
    robot = ctrl.robot
    st = State(robot)
    st.update(robot.neutral(), np.zeros(robot.nv), 0.0)
    rate = ctrl.loop_rates[0]
    frames = []
    for task in ctrl.tasks:
        if isinstance(task, CartesianImpedance):
            J = st.frame(task.frame).J
            lam = np.diag(np.linalg.inv(J @ st.Minv @ J.T))
            K = np.concatenate([task.Kp, task.Kr])
            kp = K / lam
            R, p = task.target_at(0.0)
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R, p
            frames.append({"frame": task.frame, "target": T.tolist(), "stiffness": K.tolist(),
                           "damping_ratio": task.damping_ratio, "inertia": lam.tolist(), "kp": kp.tolist(),
                           "kd": np.minimum(2.0 * task.damping_ratio * np.sqrt(kp), rate).tolist(),
                           "weight": WEIGHT})
    (posture,) = [t for t in ctrl.tasks if isinstance(t, JointPosture)]
    if posture.damping is not None or posture.joints.size != robot.nv:
        raise ValueError("problem: the posture task must act on every joint, critically damped (damping None)")
    m = float(np.trace(st.M)) / robot.nv
    kp = posture.stiffness / m
    return {"urdf": str(robot.urdf_path), "joints": list(robot.model.names)[1:], "frames": frames,
            "posture": {"q_ref": posture.q_ref.tolist(), "stiffness": posture.stiffness.tolist(), "inertia": m,
                        "kp": kp.tolist(), "kd": np.minimum(2.0 * np.sqrt(kp), rate).tolist(), "weight": WEIGHT},
            "torque_limit": ctrl.qp.torque.limit.tolist(), "lower": robot.lower_v.tolist(),
            "upper": robot.upper_v.tolist(), "speed_limit": robot.speed_limit.tolist(), "dt": ctrl.period}


class Worker:
    """A worker process (tsid_worker's protocol): ``command`` starts it, ``problem`` is sent at once
    and its answer kept in ``info``; ``tick(request)`` sends one prepared request (``request(t, q,
    v)``) and returns the reply (nv + 2,): tau (N m), the worker's seconds, its solver's status (a
    view, overwritten by the next tick). A worker that answers {"error": ...} or ends raises
    RuntimeError. Use it as a context manager (closing its stdin ends it)."""

    def __init__(self, command: Sequence[str], problem: dict, env: dict[str, str] | None = None):
        self.proc = subprocess.Popen(list(command), stdin=subprocess.PIPE, stdout=subprocess.PIPE, env=env)
        self._in, self._out = self.proc.stdin, self.proc.stdout
        try:
            write_message(self._in, problem)
            info = read_message(self._out)
        except (BrokenPipeError, EOFError):
            info = None
        if info is None or "error" in info:
            self.close()
            why = "it ended before answering" if info is None else info["error"]
            raise RuntimeError(f"the worker {' '.join(command)} did not start: {why}")
        self.info = info
        self.nq, self.nv = int(info["nq"]), int(info["nv"])
        self._reply = bytearray(8 * (self.nv + 2))
        self.reply = np.frombuffer(self._reply)

    def request(self, t: float, q: np.ndarray, v: np.ndarray) -> bytes:
        """One tick's request: t (s), q (nq,) rad, v (nv,) rad/s as float64 bytes (ValueError for
        other sizes, which would put the pipes out of step)."""
        if np.size(q) != self.nq or np.size(v) != self.nv:
            raise ValueError(f"the worker takes q ({self.nq},) and v ({self.nv},), got {np.shape(q)} and {np.shape(v)}")
        return np.concatenate([[float(t)], q, v]).astype(np.float64).tobytes()

    def tick(self, request: bytes) -> np.ndarray:
        """Send a request, wait for the reply (see the class docstring)."""
        self._in.write(request)
        self._in.flush()
        if not read_exact(self._out, self._reply):
            raise RuntimeError(f"the worker ended (exit code {self.proc.wait()})")
        return self.reply

    def close(self) -> None:
        """Close the worker's stdin and wait for it to end."""
        if self._in and not self._in.closed:
            try:
                self._in.close()
            except BrokenPipeError:
                pass
        try:
            self.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._out.close()

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def pooled_times(times: Sequence[float], rounds: int, n: int) -> np.ndarray:
    """The worker's own times of the timed calls of common.interleaved: every call's, in order, for
    `rounds` rounds of warm-up calls then n timed calls; the warm-up calls (the same number per
    round) dropped."""
    per_round, extra = divmod(len(times), rounds)
    if extra or per_round < n:
        raise ValueError(f"{len(times)} calls are not {rounds} rounds of warm-up and {n} timed calls")
    return np.asarray(times, dtype=float).reshape(rounds, per_round)[:, per_round - n:].ravel()


def run(states=None, rounds: int = 10, subset: int = 2200, venv: Path = VENV) -> dict:
    """Interleaved samples of our collision-free qp tick and TSID's on `subset` states of the
    experiments (default every 5th), `rounds` rounds; their stats, the ratio ours / TSID, and a
    check of both torques on every state. Builds TSID's venv if needed (TsidUnavailable)."""
    robot = wbc.robots.load("justin")
    states = bench_tick.trajectory(robot, "sum") if states is None else states
    sub = states[:: max(1, len(states) // subset)]
    python = ensure_venv(venv)
    free = free_robot(robot)
    ctrl = controller(free)
    desc = problem(ctrl)
    with Worker([str(python), "-I", str(WORKER)], desc, worker_env(venv)) as worker:
        nv = worker.nv
        inputs = [(q, v, t, worker.request(t, q, v)) for q, v, t in
                  ((robot.full(q), robot.full(v), t) for q, v, t in sub)]
        ours, check = ticker(ctrl), _Check(desc["torque_limit"])
        for x in inputs:
            tau = ours(x)
            check.add(tau, ctrl.diagnostics.qp.status != "unconstrained", worker.tick(x[3]))
        times: list[float] = []

        def tsid_tick(x) -> None:
            times.append(worker.tick(x[3])[nv])

        ctrl.qp.path.answered.clear()
        samples = interleaved({"ours": ours, "tsid_round_trip": tsid_tick}, inputs, rounds=rounds)
        info = worker.info
    samples["tsid"] = pooled_times(times, rounds, len(inputs))
    out = {"states": len(inputs), "rounds": rounds, "tsid": {k: info[k] for k in ("versions", "n_var", "n_eq", "n_in")},
           "ours_qp": {"variables": int(ctrl.qp.H.shape[0]), "rows": int(ctrl.qp.C.shape[0]),
                       "answered": dict(ctrl.qp.path.answered)},
           **check.result(), "controllers": {k: stats(s) for k, s in samples.items()}}
    c = out["controllers"]
    out["ratio"] = {k: c["ours"][k] / c["tsid"][k] for k in ("median_us", "p99_us", "p999_us")}
    out["target_met"] = bool(out["ratio"]["median_us"] <= TARGET)
    return out


class _Check:
    """Both torques on every state: TSID's solver status, the largest |tau| / limit of each side, the
    torque difference, and which of our ticks solved a QP."""

    def __init__(self, limit: Sequence[float]):
        self.limit = np.asarray(limit)
        self.solved, self.failed, self.ours, self.theirs, self.diff, self.rel = [], 0, [], [], [], []

    def add(self, tau: np.ndarray, solved: bool, reply: np.ndarray) -> None:
        nv = self.limit.size
        theirs = reply[:nv]
        self.solved.append(solved)
        self.failed += int(reply[nv + 1] != 0)
        self.ours.append(float(np.max(np.abs(tau) / self.limit)))
        self.theirs.append(float(np.max(np.abs(theirs) / self.limit)))
        d = float(np.linalg.norm(tau - theirs))
        self.diff.append(d)
        self.rel.append(d / max(float(np.linalg.norm(tau)), 1e-12))

    def result(self) -> dict:
        d, r = np.array(self.diff), np.array(self.rel)
        return {"solved_share": float(np.mean(self.solved)), "tsid_failures": self.failed,
                "max_torque_share": {"ours": max(self.ours), "tsid": max(self.theirs)},
                "torque_difference": {"median_nm": float(np.median(d)), "max_nm": float(d.max()),
                                      "median_relative": float(np.median(r)), "max_relative": float(r.max())}}


def report(res: dict) -> str:
    """The run's figures as text."""
    c, r, d = res["controllers"], res["ratio"], res["torque_difference"]
    v = res["tsid"]["versions"]
    lines = [f"ours (qp mode, no collision rows) against TSID {v['tsid']} (pin {v['pin']}, eiquadprog "
             f"{v['eiquadprog']}), interleaved, {res['rounds']} rounds over {res['states']} states (our QP solves "
             f"on {100 * res['solved_share']:.1f} % of them):"]
    for name, label in (("ours", "wbc, qp mode"), ("tsid", "TSID, its own time"),
                        ("tsid_round_trip", "TSID with the pipe round trip")):
        s = c[name]
        lines.append(f"  {label:<30} median {s['median_us']:6.1f} us, p99 {s['p99_us']:6.1f} us, "
                     f"p99.9 {s['p999_us']:6.1f} us")
    lines += [f"  ours / TSID: median {r['median_us']:.2f}, p99 {r['p99_us']:.2f}; target median <= {TARGET}x: "
              f"{'met' if res['target_met'] else 'not met'}",
              f"  torques: largest |tau| / limit ours {res['max_torque_share']['ours']:.2f}, TSID "
              f"{res['max_torque_share']['tsid']:.2f}; TSID solver failures {res['tsid_failures']}; "
              f"|tau_ours - tau_tsid| median {d['median_nm']:.2f} N m (relative {d['median_relative']:.2f}), "
              f"max {d['max_nm']:.2f} N m (relative {d['max_relative']:.2f})",
              f"  sizes: ours {res['ours_qp']['variables']} variables, {res['ours_qp']['rows']} rows (+ box bounds); "
              f"TSID {res['tsid']['n_var']} variables, {res['tsid']['n_eq']} equalities, {res['tsid']['n_in']} "
              f"inequalities; who answered our QPs: {res['ours_qp']['answered']}"]
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
