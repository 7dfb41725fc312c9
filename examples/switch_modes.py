"""The same task stack in "sum" and "qp" modes, switched at run time; plots both torque histories.
Run: python examples/switch_modes.py [--view] [--duration S]"""

from pathlib import Path

import numpy as np
from _common import arguments, viewer

import wbc
from wbc.sim.scenarios import HumanPush, justin_stack

args = arguments(__doc__.splitlines()[0], duration=4.0)
robot = wbc.robots.load("justin")
pushes = [HumanPush(f"{arm}_tcp", target=[0.55, y, 1.12], stiffness=400.0, max_force=100.0, start=0.3,
                    duration=0.7 * args.duration) for arm, y in (("left", -0.10), ("right", 0.10))]
switch_at = 0.5 * args.duration
logs = {}
for first, second in (("sum", "qp"), ("qp", "sum")):
    ctrl = justin_stack(robot, first)
    compute = ctrl.compute

    def switching(q, v, t=0.0, tau_ext=None, ctrl=ctrl, compute=compute, second=second):
        if t >= switch_at and ctrl.mode != second:
            ctrl.mode = second            # between ticks; the torque is blended over ctrl.blend_time
        return compute(q, v, t, tau_ext)

    ctrl.compute = switching
    with viewer(robot, args.view and first == "sum") as view:
        logs[f"{first} -> {second}"] = wbc.Simulator(robot, ctrl).run(args.duration, disturbance=pushes, viewer=view)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
for ax, (name, log) in zip(axes, logs.items(), strict=True):
    ax.plot(log.t, log.tau[:, [3, 4, 6, 10, 11, 13]])
    ax.axvline(switch_at, color="k", ls="--", lw=1)
    ax.set_ylabel("tau (N m)")
    ax.set_title(f"{name} at t = {switch_at:.1f} s (arm joints 1, 2, 4)")
axes[-1].set_xlabel("t (s)")
fig.tight_layout()
out = Path("out")
out.mkdir(exist_ok=True)
fig.savefig(out / "switch_modes.png", dpi=100)
for name, log in logs.items():
    step = np.abs(np.diff(log.tau, axis=0)).max(axis=1)
    around = step[(log.t[1:] > switch_at - 0.01) & (log.t[1:] < switch_at + 0.3)].max()
    print(f"{name}: minimum clearance {log.min_clearance:.3f} m, largest torque step around the switch "
          f"{around:.2f} N m (elsewhere {step.max():.2f} N m)")
print(f"wrote {out / 'switch_modes.png'}")
