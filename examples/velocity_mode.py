"""Velocity (IK) mode for a position-controlled robot: a TCP target dragged through the other arm.
Run: python examples/velocity_mode.py [--duration S]"""

from _common import arguments

import wbc
from wbc.kinematic import scenarios

args = arguments(__doc__.splitlines()[0], duration=4.0)
robot = wbc.robots.load("justin")
for mode in ("sum", "qp"):
    log = scenarios.experiment1(mode, duration=args.duration, robot=robot)
    print(f"{mode}: minimum clearance {log.min_clearance:.3f} m, joints past their limits by "
          f"{log.limit_excess:.1e} at most, solver fallbacks {log.fallbacks}")
