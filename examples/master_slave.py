"""Master/slave arms (paper II-D): the master arm reaches a target past the slave arm, which yields;
then the roles swap. Run: python examples/master_slave.py [--view] [--duration S] [--mode sum|qp]"""

import numpy as np
import pinocchio as pin
from _common import arguments

import wbc

args = arguments(__doc__.splitlines()[0], duration=9.0)
robot = wbc.robots.load("justin")
data = robot.model.createData()
for master in ("left", "right"):
    slave = "right" if master == "left" else "left"
    log, target = wbc.scenarios.master_slave(master, "sum", duration=args.duration, robot=robot)
    pin.framesForwardKinematics(robot.model, data, robot.full(log.q[-1]))
    error = np.linalg.norm(data.oMf[robot.frame_id(f"{master}_tcp")].translation - target)
    moved = np.abs(log.q[-1, list(robot.arms[slave].joints)] - log.q[0, list(robot.arms[slave].joints)]).max()
    print(f"master {master}: TCP error {1000 * error:.1f} mm, slave {slave} moved up to {moved:.2f} rad, "
          f"minimum clearance {log.min_clearance:.3f} m")
    if args.view:
        path = wbc.viz.replay_html(log, robot, f"out/master_{master}.html")
        print(f"replay: out/master_{master}.html")
