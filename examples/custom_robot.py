"""Bring your own robot: a small two-arm robot defined here as a URDF string, its skeleton spec
written by hand, a controller, and a push of one arm into the other.
Run: python examples/custom_robot.py [--view] [--duration S]"""

import numpy as np
import pinocchio as pin
from _common import arguments, viewer
from wbc.tasks import CartesianImpedance, GravityCompensation, JointPosture, SkeletonAvoidance

import wbc


def link(name, length, mass=1.0, radius=0.04):
    i = mass * (3 * radius**2 + length**2) / 12
    return (f'<link name="{name}"><inertial><origin xyz="0 0 {length / 2}"/><mass value="{mass}"/>'
            f'<inertia ixx="{i}" iyy="{i}" izz="{mass * radius**2 / 2}" ixy="0" ixz="0" iyz="0"/></inertial>'
            f'<visual><origin xyz="0 0 {length / 2}"/><geometry><cylinder radius="{radius}" length="{length}"/>'
            f'</geometry></visual></link>')


def joint(name, parent, child, xyz, axis, rpy="0 0 0"):
    return (f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="-2.5" upper="2.5" effort="50" velocity="2"/></joint>')


parts = ['<robot name="twoarm">', link("base", 0.5, 5.0, 0.08)]
for side, y in (("l", 0.2), ("r", -0.2)):  # arms mounted pointing forward (their z along the base's x)
    parts += [joint(f"{side}1", "base", f"{side}_upper", f"0 {y} 0.5", "0 1 0", "0 1.5708 0"),
              link(f"{side}_upper", 0.3),
              joint(f"{side}2", f"{side}_upper", f"{side}_fore", "0 0 0.3", "1 0 0"), link(f"{side}_fore", 0.3),
              joint(f"{side}3", f"{side}_fore", f"{side}_hand", "0 0 0.3", "0 1 0"), link(f"{side}_hand", 0.1, 0.3),
              f'<joint name="{side}_tcp_joint" type="fixed"><parent link="{side}_hand"/><child link="{side}_tcp"/>'
              f'<origin xyz="0 0 0.1"/></joint><link name="{side}_tcp"/>']
parts.append("</robot>")
model = pin.buildModelFromXML("".join(parts))

# The skeleton: one capsule per link, endpoints in the link's own frame, radii enclosing the links.
segments = [wbc.Segment("body", "base", (0, 0, 0.1), (0, 0, 0.45), 0.10)]
for side in ("l", "r"):
    segments += [wbc.Segment(f"{side}_upper", f"{side}_upper", (0, 0, 0), (0, 0, 0.3), 0.05),
                 wbc.Segment(f"{side}_fore", f"{side}_fore", (0, 0, 0), (0, 0, 0.3), 0.05),
                 wbc.Segment(f"{side}_hand", f"{side}_hand", (0, 0, 0), (0, 0, 0.12), 0.045)]
robot = wbc.Robot(model, segments,
                  exclude=[("body", "l_upper"), ("body", "r_upper")],  # the shoulders sit on the body
                  arms={"left": {"joints": ["l1", "l2", "l3"], "tcp": "l_tcp"},
                        "right": {"joints": ["r1", "r2", "r3"], "tcp": "r_tcp"}},
                  neutral={"l1": 0.3, "l2": -0.2, "l3": 0.6, "r1": 0.3, "r2": 0.2, "r3": 0.6}, name="twoarm")
res = wbc.collision.pairs.PairEvaluator(robot).evaluate(robot.neutral())
print(robot)
print(robot.skeleton.table(res.d, res.clearance))

args = arguments(__doc__.splitlines()[0], duration=3.0)
ctrl = wbc.Controller(robot, [GravityCompensation(robot), CartesianImpedance(robot, "l_tcp", stiffness=200.0),
                              CartesianImpedance(robot, "r_tcp", stiffness=50.0),
                              JointPosture(robot, robot.neutral(), stiffness=2.0),
                              SkeletonAvoidance(robot, d_start=0.15, stiffness=300.0, max_force=60.0)])
data = model.createData()
pin.framesForwardKinematics(model, data, robot.neutral())
left = data.oMf[robot.frame_id("l_tcp")].translation
push = wbc.scenarios.HumanPush("r_tcp", target=left, stiffness=300.0, max_force=30.0, start=0.2,
                               duration=0.6 * args.duration)
with viewer(robot, args.view, d_start=0.15, pushes=[push.name]) as view:
    log = wbc.Simulator(robot, ctrl).run(args.duration, disturbance=push, viewer=view)
k = int(np.argmin(log.clearance.min(axis=0)))
print(f"minimum clearance: {log.min_clearance:.3f} m ({' - '.join(log.pair_names[k])})")
