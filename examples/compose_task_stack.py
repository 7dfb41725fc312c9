"""Build a task stack on Justin from scratch, run a push into the other arm, print the minimum
clearance. Run: python examples/compose_task_stack.py [--view] [--duration S]"""

import numpy as np
from _common import arguments, viewer
from wbc.tasks import CartesianImpedance, GravityCompensation, JointPosture, SkeletonAvoidance

import wbc

args = arguments(__doc__.splitlines()[0], duration=4.0)
robot = wbc.robots.load("justin")
tasks = [
    GravityCompensation(robot),                                                   # tau = g(q)
    CartesianImpedance(robot, "left_tcp", stiffness=400.0, damping_ratio=0.7),    # hold the neutral pose
    CartesianImpedance(robot, "right_tcp", stiffness=100.0, damping_ratio=0.7),   # a softer right arm
    JointPosture(robot, robot.neutral(), stiffness=5.0),                          # critical damping by default
    SkeletonAvoidance(robot, d_start=0.30, shape="linear", stiffness=200.0),      # paper eq. (12)-(20)
]
ctrl = wbc.Controller(robot, tasks, mode="sum")
push = wbc.scenarios.HumanPush("right_tcp", target=[0.55, 0.35, 1.15], stiffness=400.0, max_force=80.0,
                               start=0.3, duration=0.6 * args.duration)
with viewer(robot, args.view, pushes=[push.name]) as view:
    log = wbc.Simulator(robot, ctrl, dt=1e-3).run(args.duration, disturbance=push, viewer=view)
k = int(np.argmin(log.clearance.min(axis=0)))
print(f"tasks: {', '.join(ctrl.task_names)}")
print(f"minimum clearance: {log.min_clearance:.3f} m ({' - '.join(log.pair_names[k])})")
print("capsules touched: " + ("YES" if log.min_clearance <= 0 else "no"))
