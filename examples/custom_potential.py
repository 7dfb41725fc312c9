"""A user-defined repulsion shape h with its potential U, checked against finite differences, then
used on Justin. Run: python examples/custom_potential.py [--view] [--duration S]"""

import numpy as np
from _common import arguments, viewer

import wbc
from wbc.collision.repulsion import CustomShape
from wbc.sim.scenarios import HumanPush, justin_stack

args = arguments(__doc__.splitlines()[0], duration=3.0)
D_START = 0.30
K = 2000.0  # N/m^2


def h(c):
    """Quadratic repulsion magnitude (N) of the clearance c (m): soft at d_start, stiff near contact."""
    return K * (D_START - c) ** 2


def potential(c):
    """U(c) = int_c^d_start h (J)."""
    return K * (D_START - c) ** 3 / 3.0


c = np.linspace(0.0, D_START, 301)[1:-1]
eps = 1e-6
fd = -(potential(c + eps) - potential(c - eps)) / (2 * eps)
print(f"potential check: max |-dU/dc - h| = {np.abs(fd - h(c)).max():.2e} N over {c.size} clearances")

robot = wbc.robots.load("justin")
shape = CustomShape(h, potential)  # SkeletonAvoidance checks it again when it is built
ctrl = justin_stack(robot, avoidance={"shape": shape})
push = HumanPush("right_tcp", target=[0.55, 0.35, 1.15], stiffness=400.0, max_force=80.0, start=0.3,
                 duration=0.6 * args.duration)
with viewer(robot, args.view, pushes=[push.name]) as view:
    log = wbc.Simulator(robot, ctrl).run(args.duration, disturbance=push, viewer=view)
print(f"minimum clearance with the quadratic shape: {log.min_clearance:.3f} m")
