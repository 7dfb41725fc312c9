"""A simulation saved as a self-contained HTML replay (meshcat, no server needed).
Run: python examples/replay_to_html.py [--view] [--duration S] [--out out/replay.html]"""

import sys
from pathlib import Path

from _common import arguments

import wbc
from wbc import viz

out = Path("out/replay.html")
if "--out" in sys.argv:
    i = sys.argv.index("--out")
    out = Path(sys.argv[i + 1])
    del sys.argv[i:i + 2]
args = arguments(__doc__.splitlines()[0], duration=4.0)
robot = wbc.robots.load("justin")
log = wbc.scenarios.experiment2("qp", duration=args.duration, robot=robot)
viz.replay_html(log, robot, out)
print(f"simulated {len(log.t) * (log.t[1] - log.t[0]):.1f} s, minimum clearance {log.min_clearance:.3f} m")
print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB): open it in a browser")
if args.view:
    import webbrowser

    webbrowser.open(out.resolve().as_uri())
