"""Our standing tick against placo's DynamicsSolver on the same humanoid problem, interleaved.

The robot is ``g1_full`` (G1 29-DoF on a free base, nv 35): both sides load the same URDF, with a
fixed frame added at each sole's centre for placo (its planar contact is centred on its frame).
placo's problem, built the way its documentation builds a standing humanoid:

- each sole: a hard ``add_frame_task`` with kp 0 (the sole held still, J qdd = -kd J v, as our
  contacts' rows) and ``add_planar_contact`` on it with the sole's length and width and mu =
  CONTACT_FRICTION, our contacts' (placo's unilateral contact: centre of pressure inside the rectangle,
  friction pyramid);
- ``add_com_task`` at the neutral's centre of mass and ``add_orientation_task`` on the pelvis
  (upright), soft, weight 1, kp COM_KP and TRUNK_KP;
- a soft frame task at each hand's TCP holding its neutral pose (kp FRAME_KP, weight 1);
- ``add_joints_task`` towards the neutral posture (soft, POSTURE_WEIGHT, kp POSTURE_KP);
- torque and joint limits on, and the self-collision constraint (hard) over our capsules and pairs
  (:func:`bench_placo._capsules`), triggered at our d_start with placo's margin.

Ours is :func:`wbc.sim.humanoid.humanoid_stack` in each mode (the same tasks as impedances, the
skeleton's repulsion in sum mode, its barriers in qp mode). The states are every 4th tick of a
:func:`wbc.sim.humanoid.stand_push` run in sum mode (MuJoCo, pushes up to 60 N). Without the
self-collision constraint placo's tick is also timed (``placo_free``), the problem the issue
quotes. Run: .venv/bin/python benchmarks/bench_humanoid.py"""

from __future__ import annotations

import os
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import placo

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_placo  # noqa: E402
from common import interleaved, placo_line, stats, ticker  # noqa: E402

import wbc  # noqa: E402
from wbc.sim.humanoid import CONTACT_FRICTION, humanoid_stack, stand_push  # noqa: E402

ROBOT = "g1_full"
DT = 1e-3
COM_KP = 30.0  #: 1/s^2, about our 1000 N/m over G1's 33 kg
TRUNK_KP = 100.0
FRAME_KP = 100.0
POSTURE_KP = 25.0
POSTURE_WEIGHT = 1e-2
MARGIN = bench_placo.MARGIN


def sole_urdf(robot: wbc.Robot, folder: Path) -> Path:
    """The robot's URDF with a massless link ``<sole>_sole`` fixed at each sole's centre (written into
    folder)."""
    tree = ET.parse(robot.urdf_path)
    root = tree.getroot()
    for sole in robot.soles.values():
        link = ET.SubElement(root, "link", name=f"{sole.name}_sole")
        link.tail = "\n"
        joint = ET.SubElement(root, "joint", name=f"{sole.name}_sole_joint", type="fixed")
        ET.SubElement(joint, "parent", link=sole.frame)
        ET.SubElement(joint, "child", link=f"{sole.name}_sole")
        ET.SubElement(joint, "origin", xyz=" ".join(f"{x:.9g}" for x in sole.centre), rpy="0 0 0")
    path = folder / f"{robot.name}_soles.urdf"
    tree.write(path)
    return path


def build(robot: wbc.Robot, urdf: Path, collisions: bool = True):
    """(placo_robot, solver, to_placo): placo's standing problem (module docstring) and the map of
    our (q, v) to placo's state."""
    placo_robot = placo.RobotWrapper(str(urdf), placo.Flags.ignore_collisions)
    bench_placo._capsules(robot, placo_robot)
    names = list(robot.model.names)[2:]  # the joints after the free base
    iq = np.array([placo_robot.get_joint_offset(j) for j in names])
    iv = np.array([placo_robot.get_joint_v_offset(j) for j in names])

    def to_placo(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        qp, qdp = np.zeros(placo_robot.model.nq), np.zeros(placo_robot.model.nv)
        qp[:7], qdp[:6] = q[:7], v[:6]  # the same free-flyer convention (pinocchio's)
        qp[iq], qdp[iv] = q[7:], v[6:]
        return qp, qdp

    st = placo_robot.state
    st.q, st.qd = to_placo(robot.neutral(), np.zeros(robot.nv))
    placo_robot.update_kinematics()
    solver = placo.DynamicsSolver(placo_robot)
    solver.dt = DT
    solver.enable_torque_limits(True)
    solver.enable_joint_limits(True)
    for sole in robot.soles.values():
        frame = f"{sole.name}_sole"
        task = solver.add_frame_task(frame, placo_robot.get_T_world_frame(frame))
        task.configure(frame, "hard", 1.0, 1.0)
        task.position().kp = task.orientation().kp = 0.0  # held still, as our contacts' rows: J qdd = -kd J v
        contact = solver.add_planar_contact(task)
        contact.length, contact.width, contact.mu = sole.size[0], sole.size[1], CONTACT_FRICTION
    com = solver.add_com_task(placo_robot.com_world())
    com.configure("com", "soft", 1.0)
    com.kp = COM_KP
    trunk = solver.add_orientation_task("pelvis", np.eye(3))
    trunk.configure("trunk", "soft", 1.0)
    trunk.kp = TRUNK_KP
    for name, arm in robot.arms.items():
        task = solver.add_frame_task(arm.tcp, placo_robot.get_T_world_frame(arm.tcp))
        task.configure(f"tcp_{name}", "soft", 1.0, 1.0)
        task.position().kp = task.orientation().kp = FRAME_KP
    posture = solver.add_joints_task()
    posture.set_joints({j: float(x) for j, x in zip(names, robot.neutral()[7:], strict=True)})
    posture.configure("posture", "soft", POSTURE_WEIGHT)
    posture.kp = POSTURE_KP
    if collisions:
        avoid = solver.add_avoid_self_collisions_constraint()
        avoid.configure("self_collisions", "hard")
        avoid.self_collisions_trigger = robot.d_start
        avoid.self_collisions_margin = MARGIN
    return placo_robot, solver, to_placo


def run(rounds: int = 5, duration: float = 3.0) -> dict:
    """Interleaved samples of our sum and qp ticks and placo's, with and without its self-collision."""
    robot = wbc.robots.load(ROBOT)
    if "ROS_PACKAGE_PATH" not in os.environ:
        os.environ["ROS_PACKAGE_PATH"] = os.pathsep.join(str(d) for d in robot.source.package_dirs)
    rec = stand_push(robot, "sum", duration=duration, pushes=4, record=("q", "v", "clearance"))
    log = rec.log
    with tempfile.TemporaryDirectory() as folder:
        urdf = sole_urdf(robot, Path(folder))
        placo_robot, solver, to_placo = build(robot, urdf)
        free_robot, free_solver, _ = build(robot, urdf, collisions=False)
    states = [(log.q[k], log.v[k], log.t[k]) for k in range(0, len(log.t), 4)]
    tick, free_tick = bench_placo.make_tick(placo_robot, solver), bench_placo.make_tick(free_robot, free_solver)
    inputs = [(q, vv, t, to_placo(q, vv)) for q, vv, t in states]
    ours = {"sum": humanoid_stack(robot, "sum"), "qp": humanoid_stack(robot, "qp")}
    fns = {k: ticker(c) for k, c in ours.items()} | {"placo": lambda x: tick(x[3]),
                                                     "placo_free": lambda x: free_tick(x[3])}
    samples = interleaved(fns, inputs, rounds=rounds)
    out = {"robot": ROBOT, "nv": robot.nv, "pairs": len(robot.skeleton.pairs), "states": len(inputs),
           "controllers": {k: stats(s) for k, s in samples.items()},
           "placo_failures": int(sum(not tick(x[3]).success for x in inputs)),
           "answered": dict(ours["qp"].qp.path.answered),
           "run": {k: round(x, 4) for k, x in rec.worst().items()}}
    p = out["controllers"]["placo"]
    for r in out["controllers"].values():
        r["ratio_placo"] = {k: r[k] / p[k] for k in ("median_us", "p99_us")}
    over = {k: int(np.sum(s > 1e-3)) for k, s in samples.items()}
    out["over_1ms"] = over
    return out


def report(r: dict) -> str:
    lines = [f"our standing tick against placo's DynamicsSolver on {r['robot']} (nv {r['nv']}, {r['pairs']} pairs, "
             f"{r['states']} states of a stand_push run; interleaved); placo failed on {r['placo_failures']}; our "
             f"QPs answered by {r['answered']}; ticks over 1 ms {r['over_1ms']}"]
    lines += [placo_line(k, c, 11, 7) for k, c in r["controllers"].items()]
    return "\n".join(lines)


if __name__ == "__main__":
    print(report(run()))
