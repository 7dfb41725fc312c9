"""G1 on its feet in MuJoCo, pushed on the pelvis and torso (up to 60 N for 0.2 s); the figure shows
the centre of mass against the support polygon, the soles' centres of pressure, the floor's forces
against their friction cones and the skeleton's clearance.
Run: python examples/humanoid_push.py [--duration S] [--mode sum|qp]; writes out/humanoid_push.png"""

import sys
from pathlib import Path

from _common import arguments

import wbc
from wbc.sim.report import standing

mode = "qp"
if "--mode" in sys.argv:
    i = sys.argv.index("--mode")
    mode = sys.argv[i + 1]
    del sys.argv[i:i + 2]
args = arguments(__doc__.splitlines()[0], duration=6.0)
robot = wbc.robots.load("g1_full")
pushes = max(1, int(2 * (args.duration - 1.0)))
rec = wbc.scenarios.stand_push(robot, mode, duration=args.duration, pushes=pushes, record=("q", "clearance"))
worst = rec.worst()
print(f"{mode}: {pushes} pushes, fell: {rec.fell}; soles slipped {1000 * worst['slip']:.1f} mm; "
      f"smallest clearance {worst['clearance']:.3f} m; controller fallbacks {rec.fallbacks}")
out = Path("out/humanoid_push.png")
out.parent.mkdir(exist_ok=True)
standing(rec, f"G1 full, {mode} mode: {pushes} pushes").savefig(out, dpi=110)
print(f"wrote {out}")
