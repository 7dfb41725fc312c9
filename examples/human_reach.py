"""A recorded person reaches across Justin's workspace; both arms yield (pHRI, paper sec. IV).
Run: python examples/human_reach.py [--view] [--duration S] [--mode sum|qp]; writes out/human_reach.html
(--view: watch it live in meshcat)"""

import sys
from pathlib import Path

import numpy as np
from _common import arguments, viewer

import wbc
from wbc import viz
from wbc.sim.human import Human

mode = "sum"
if "--mode" in sys.argv:
    i = sys.argv.index("--mode")
    mode = sys.argv[i + 1]
    del sys.argv[i:i + 2]
args = arguments(__doc__.splitlines()[0], duration=6.0)
robot = wbc.robots.load("justin")
person = Human()
person.add_to(robot)  # before the viewer: it draws the robot's externals
with viewer(robot, args.view) as view:
    log = wbc.scenarios.human_reach(mode, duration=args.duration, robot=robot, human=person, progress=False,
                                    viewer=view)
human = log.clearance[:, robot.skeleton.external_pairs]
print(f"{mode}: closest approach of the person {human.min():.3f} m, "
      f"peak avoidance torque {np.abs(log.task_torques['skeleton']).max():.1f} N m")
out = Path("out/human_reach.html")
out.parent.mkdir(exist_ok=True)
viz.replay_html(log, robot, out)
print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB): open it in a browser")
